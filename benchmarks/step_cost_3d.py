"""Cost of one 3D time step against the planar one (issue 13: ≤ 2.5× the planar step at the same N).

Two pairs, each scheme against its own planar counterpart:

* ``paper``: planar :class:`elastoquincke.numerics.fast.FastPaperStepper` (the paper's scheme, compiled)
  against :class:`elastoquincke.numerics.three_d_fast.FastThreeDStepper` (the same scheme in 3D),
  Δt = 5e-3, one ``step`` call per step;
* ``bdf2`` (the default scheme): planar :class:`elastoquincke.numerics.bdf2.BDF2Stepper` against
  :class:`elastoquincke.numerics.three_d_bdf2.ThreeDBDF2Stepper`, Δt = 0.025 (the default), timed
  through ``advance`` (many steps per compiled call, as a run takes them).

The 3D runs start from a generic 3D state (θ₀ = 0.3, ε_P = 0.1, ε_out = 0.05), the planar ones from
the same state in the plane. The steppers of a pair are timed side by side in the same process, in
alternating blocks, from a state 50 steps into a run (Ē = 1.5, μ̄ = 635, α = 0.3); the table gives the
median and the minimum over the blocks of the CPU time per step (``time.process_time``).

Run: ``python benchmarks/step_cost_3d.py`` (a few seconds after compilation); ``--n 101 201 401``,
``--blocks 7``, ``--steps 200``, ``--schemes paper bdf2``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from elastoquincke.numerics.bdf2 import BDF2Stepper
from elastoquincke.numerics.fast import FastPaperStepper
from elastoquincke.numerics.three_d_bdf2 import ThreeDBDF2Stepper
from elastoquincke.numerics.three_d_fast import make_stepper_3d
from elastoquincke.params import Numerics, Params

PARAMS = Params(E=1.5, mu=635.0, alpha=0.3)


def _block(stepper, st, steps: int, advance: bool) -> tuple[float, object]:
    t0 = time.process_time()
    if advance:
        st, _ = stepper.advance(st, steps)
    else:
        for _ in range(steps):
            st = stepper.step(st)
    return (time.process_time() - t0) / steps, st


def _pair(scheme: str, n: int) -> dict:
    if scheme == "paper":
        nm = Numerics(n=n, dt=5e-3, scheme="paper", eps_P=0.1, theta0=0.3)
        return {"planar": FastPaperStepper(PARAMS, nm), "3d": make_stepper_3d(PARAMS, nm, eps_P_out=0.05)}
    nm = Numerics(n=n, dt=0.025, scheme="bdf2", eps_P=0.1, theta0=0.3)
    return {"planar": BDF2Stepper(PARAMS, nm),
            "3d": ThreeDBDF2Stepper(PARAMS.replace(motion="3d"), nm, eps_P_out=0.05)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[101, 201, 401])
    ap.add_argument("--blocks", type=int, default=7)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--schemes", nargs="+", default=["paper", "bdf2"], choices=["paper", "bdf2"])
    a = ap.parse_args()
    print(f"{'scheme':>6} {'N':>5} {'planar us':>10} {'3D us':>10} {'ratio':>6}   (median; min in brackets)")
    for scheme in a.schemes:
        for n in a.n:
            steppers = _pair(scheme, n)
            states = {}
            for k, s in steppers.items():
                st = s.initial_state()
                for _ in range(50):
                    st = s.step(st)
                states[k] = st
            times = {k: [] for k in steppers}
            for _ in range(a.blocks):
                for k, s in steppers.items():
                    dt, states[k] = _block(s, states[k], a.steps, advance=scheme == "bdf2")
                    times[k].append(dt * 1e6)
            med = {k: float(np.median(v)) for k, v in times.items()}
            mn = {k: float(np.min(v)) for k, v in times.items()}
            print(f"{scheme:>6} {n:>5} {med['planar']:>10.1f} {med['3d']:>10.1f} "
                  f"{med['3d'] / med['planar']:>6.2f}   "
                  f"({mn['planar']:.1f}, {mn['3d']:.1f}, {mn['3d'] / mn['planar']:.2f})")


if __name__ == "__main__":
    main()
