"""Cost of one time step: the straightforward NumPy/SciPy step against the compiled fast path.

Baseline: :class:`elastoquincke.numerics.paper_numpy.PaperStepper` — the paper's scheme (Appendix A)
written the straightforward way (banded matrix assembled with NumPy, ``scipy.linalg.solve_banded``).
Fast: :class:`elastoquincke.numerics.fast.FastPaperStepper` — the same scheme, the whole step one
numba kernel. Also shown: the second-order scheme ``bdf2`` (:class:`~elastoquincke.numerics.bdf2.
BDF2Stepper`, tension solved with the shape: a wider band) and what LAPACK's ``dgbsv`` alone costs on
the baseline's banded system.

For each N the steppers are timed side by side in the same process, in alternating blocks, from a
state 200 steps into a run (Ē = 1.5, μ̄ = 635, α = 0.3, Δt = 5e-3); the table gives the median over
the blocks of the CPU time per step (``time.process_time``: on a shared machine the wall clock also
counts other jobs' time slices) and the minimum, which is what the code costs when nothing else runs.
``diagnostics`` (called at every saved sample) is timed the same way. Compile time: a fresh
interpreter with an empty numba cache (cold) and again with the cache filled (warm), measured
around the first use of each kernel set.

The second table: the compiled paper and bdf2 steppers driven step by step from Python
(``state = stepper.step(state)``: one kernel call and one ``State`` object per step) against
``stepper.advance(state, k)`` (k = 10 steps, one saved sample at the default Δt and ``save_every``,
in one compiled call; the same numbers bit for bit), CPU µs per step.

Run: ``python benchmarks/step_cost.py`` (about a minute; ``taskset -c 1`` pins it to one core).
Options: ``--n 101 201``, ``--blocks 7``, ``--json``, ``--advance-only`` (the second table alone).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.linalg import lapack

from elastoquincke import Numerics, Params
from elastoquincke.numerics import fast
from elastoquincke.numerics.bdf2 import BDF2Stepper
from elastoquincke.numerics.paper_numpy import PaperStepper

PARAMS = Params(E=1.5, mu=635.0, alpha=0.3)
DT = 5e-3

_COMPILE_SNIPPET = r"""
import json, time
t0 = time.perf_counter()
from elastoquincke.numerics import fast
k = fast.load_kernels()
t1 = time.perf_counter()
from elastoquincke import Numerics, Params
from elastoquincke.numerics.bdf2 import BDF2Stepper
s = BDF2Stepper(Params(E=1.5, mu=635.0, alpha=0.3), Numerics(n=11, dt=1e-2, t_end=1.0))
st = s.step(s.step(s.initial_state()))
t2 = time.perf_counter()
print(json.dumps({"paper": t1 - t0, "bdf2": t2 - t1, "ok": k is not None}))
"""


def compile_times() -> dict[str, dict[str, float]]:
    """Seconds to first use of the kernels in a fresh process: cold (empty cache) and warm."""
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("cold", "warm"):
            res = subprocess.run([sys.executable, "-c", _COMPILE_SNIPPET], env=env, capture_output=True,
                                 text=True, check=True)
            out[label] = json.loads(res.stdout.strip().splitlines()[-1])
    return out


def _prepared(cls, n: int, dt: float = DT):
    s = cls(PARAMS, Numerics(n=n, dt=dt, t_end=1e3))
    st = s.initial_state()
    for _ in range(200):
        st = s.step(st)
    return s, st


def _block(s, st, steps: int) -> float:
    t0 = time.process_time()
    x = st
    for _ in range(steps):
        x = s.step(x)
    return (time.process_time() - t0) / steps


def measure(n: int, blocks: int) -> dict[str, float]:
    base, sb = _prepared(PaperStepper, n)
    fst, sf = _prepared(fast.FastPaperStepper, n)
    bdf, sd = _prepared(BDF2Stepper, n)
    # LAPACK dgbsv alone on the baseline's system (what a LAPACK-based fast path would pay at least)
    T = base.solve_tension(sb)
    ab, rhs = base.assemble(sb, T)
    kl, ku = base.kl, base.ku
    ab2 = np.zeros((2 * kl + ku + 1, ab.shape[1]))
    ab2[kl:] = ab
    n_base = max(20, int(0.05 / 5e-4 * 201 / n))
    n_fast = 20 * n_base
    res = {"baseline": [], "fast": [], "bdf2": [], "dgbsv": [], "diag_baseline": [], "diag_fast": []}
    for _ in range(blocks):
        for key, s in (("diag_baseline", base), ("diag_fast", fst)):
            t0 = time.process_time()
            for _ in range(n_base):
                s.diagnostics(sb)
            res[key].append((time.process_time() - t0) / n_base)
        res["baseline"].append(_block(base, sb, n_base))
        res["fast"].append(_block(fst, sf, n_fast))
        res["bdf2"].append(_block(bdf, sd, n_fast // 2))
        t0 = time.process_time()
        for _ in range(n_base):
            lapack.dgbsv(kl, ku, ab2, rhs, overwrite_ab=False, overwrite_b=False)
        res["dgbsv"].append((time.process_time() - t0) / n_base)
    out = {"n": n}
    for k, v in res.items():
        out[k + "_us"] = 1e6 * float(np.median(v))
        out[k + "_min_us"] = 1e6 * float(np.min(v))
    out["ratio"] = out["baseline_us"] / out["fast_us"]
    out["ratio_min"] = out["baseline_min_us"] / out["fast_min_us"]
    return out


def measure_advance(n: int, blocks: int, k: int = 10) -> dict[str, float]:
    """CPU µs per step: ``step`` in a Python loop against ``advance(state, k)`` (compiled loop)."""
    out = {"n": n, "k": k}
    for cls in (fast.FastPaperStepper, BDF2Stepper):
        s, st = _prepared(cls, n)
        name = "paper" if cls is fast.FastPaperStepper else "bdf2"
        steps = 2000 if name == "paper" else 1000
        loop, adv = [], []
        for _ in range(blocks):
            loop.append(_block(s, st, steps))
            t0 = time.process_time()
            x = st
            for _ in range(steps // k):
                x, _done = s.advance(x, k)
            adv.append((time.process_time() - t0) / (steps // k * k))
        for key, v in ((name + "_step", loop), (name + "_advance", adv)):
            out[key + "_us"] = 1e6 * float(np.median(v))
            out[key + "_min_us"] = 1e6 * float(np.min(v))
    return out


def print_advance(rows: list[dict]) -> None:
    print(f"# compiled steppers, CPU µs/step: step() in a Python loop vs advance(state, {rows[0]['k']}) "
          "(one compiled call per saved sample), median (min)")
    print("| N | paper step() | paper advance | bdf2 step() | bdf2 advance |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['n']} | " + " | ".join(
            f"{r[k + '_us']:.1f} ({r[k + '_min_us']:.1f})"
            for k in ("paper_step", "paper_advance", "bdf2_step", "bdf2_advance")) + " |")


def machine_load() -> str:
    try:
        la = os.getloadavg()
        return f"load average {la[0]:.2f} / {la[1]:.2f} / {la[2]:.2f} on {os.cpu_count()} cores"
    except OSError:  # pragma: no cover
        return "load average unavailable"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[101, 201, 401, 801])
    ap.add_argument("--blocks", type=int, default=7)
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    ap.add_argument("--no-compile", action="store_true", help="skip the compile-time measurement")
    ap.add_argument("--advance-only", action="store_true", help="only the step() vs advance() table")
    args = ap.parse_args(argv)
    if fast.load_kernels() is None:
        print("numba kernels unavailable: nothing to compare")
        return
    if args.advance_only:
        print(f"# {machine_load()}")
        print_advance([measure_advance(n, args.blocks) for n in args.n])
        return
    load_before = machine_load()
    comp = None if args.no_compile else compile_times()
    rows = [measure(n, args.blocks) for n in args.n]
    adv_rows = [measure_advance(n, args.blocks) for n in args.n]
    load_after = machine_load()
    if args.json:
        print(json.dumps({"rows": rows, "advance": adv_rows, "compile_s": comp,
                          "load": [load_before, load_after]}))
        return
    print(f"# step cost, Ē=1.5 μ̄=635 α=0.3 Δt={DT:g}; CPU µs/step, median (min) of {args.blocks} blocks")
    print(f"# {load_before} (before), {load_after} (after)")
    hdr = ("N", "baseline", "fast", "ratio", "µs per unit t (fast)", "bdf2", "dgbsv alone",
           "diagnostics baseline / fast")
    print("| " + " | ".join(hdr) + " |")
    print("|" + "---|" * len(hdr))
    for r in rows:
        print(f"| {r['n']} | {r['baseline_us']:.0f} ({r['baseline_min_us']:.0f}) | {r['fast_us']:.1f} "
              f"({r['fast_min_us']:.1f}) | {r['ratio']:.1f} ({r['ratio_min']:.1f}) | "
              f"{r['fast_us'] / DT:.0f} | {r['bdf2_us']:.1f} ({r['bdf2_min_us']:.1f}) | "
              f"{r['dgbsv_us']:.1f} | {r['diag_baseline_us']:.1f} / {r['diag_fast_us']:.2f} |")
    if len(rows) > 1:
        ns = np.array([r["n"] for r in rows], dtype=float)
        for key in ("baseline", "fast", "bdf2"):
            c = np.array([r[key + "_us"] for r in rows])
            slope = np.polyfit(np.log(ns), np.log(c), 1)[0]
            print(f"# {key}: cost ∝ N^{slope:.2f} over N = {int(ns[0])}..{int(ns[-1])}")
    print_advance(adv_rows)
    if comp is not None:
        print("# first use of the kernels in a fresh process (s): "
              f"cold cache: paper {comp['cold']['paper']:.1f}, bdf2 {comp['cold']['bdf2']:.1f}; "
              f"warm cache: paper {comp['warm']['paper']:.2f}, bdf2 {comp['warm']['bdf2']:.2f}")


if __name__ == "__main__":
    main()
