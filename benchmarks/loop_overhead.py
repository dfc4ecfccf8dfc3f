"""Cost of the Python run loop around the compiled step (issue 12.6), in µs per step.

Runs the default scheme at N = 201 (E = 1.5, μ̄ = 825, α = 0.3, default Δt and save_every) in memory,
and compares, per step:

* ``simulate`` as it runs (``advance`` between saved samples when the stepper has it);
* ``simulate`` with the stepper seen without ``advance`` (the plain loop of ``step``);
* a bare Python loop ``st = stepper.step(st)`` (the step and its State object, no checks, no saving);
* one bare ``stepper.advance(st, n)`` call (compiled code only), when the stepper has it.

The loop's overhead is the difference to the last line. Each figure is the median of ``--repeat``
interleaved runs, in CPU time of the process (``time.process_time``), which a loaded machine disturbs
less than wall time. Usage: ``python benchmarks/loop_overhead.py [--t-end 20] [--repeat 5]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

from elastoquincke import Numerics, Params
from elastoquincke import simulation as sim
from elastoquincke.numerics.registry import make_stepper


class _NoAdvance:
    def __init__(self, inner):
        self._inner = inner

    def __getattr__(self, name):
        if name == "advance":
            raise AttributeError(name)
        return getattr(self._inner, name)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    clock = time.process_time  # CPU time of this process: less sensitive than wall time to a loaded machine
    params, numerics = Params(E=1.5, mu=825, alpha=0.3), Numerics(dt=5e-3, t_end=a.t_end)  # 10 steps a sample
    n = numerics.n_steps
    stepper = make_stepper(params, numerics)
    st0 = stepper.step(stepper.initial_state())  # compiled kernels loaded and warm
    real = sim.make_stepper

    short = numerics.replace(t_end=2 * numerics.save_stride * numerics.dt)

    def run(wrap):  # the run minus a run of two samples: the loop's steps without the set-up
        sim.make_stepper = lambda p, q: wrap(real(p, q))
        try:
            t0 = clock()
            sim.simulate(params, numerics)
            t1 = clock()
            sim.simulate(params, short)
            t2 = clock()
            return ((t1 - t0) - (t2 - t1)) / (n - short.n_steps) * 1e6
        finally:
            sim.make_stepper = real

    def bare_step():
        st, t0 = st0, clock()
        for _ in range(n):
            st = stepper.step(st)
        return (clock() - t0) / n * 1e6

    def bare_advance():
        t0 = clock()
        stepper.advance(st0, n)
        return (clock() - t0) / n * 1e6

    rows = {"simulate (as it runs)": lambda: run(lambda s: s),
            "simulate, plain loop of step": lambda: run(_NoAdvance),
            "bare loop of stepper.step": bare_step}
    if hasattr(stepper, "advance"):
        rows["one stepper.advance call"] = bare_advance
    times: dict[str, list[float]] = {k: [] for k in rows}
    for _ in range(a.repeat):  # interleaved, so that a change of the machine's load hits all rows alike
        for k, f in rows.items():
            times[k].append(f())
    res = {k: statistics.median(v) for k, v in times.items()}
    print(f"scheme {numerics.scheme}, N = {numerics.n}, dt = {numerics.dt:g}, {n} steps, "
          f"save every {numerics.save_stride} steps; medians of {a.repeat}, µs of CPU time "
          "(time.process_time) per step")
    base = res.get("one stepper.advance call")
    for k, v in res.items():
        extra = f"   (+{v - base:.2f} over compiled only)" if base is not None else ""
        print(f"  {k:32s} {v:8.2f}{extra}")


if __name__ == "__main__":
    main()
