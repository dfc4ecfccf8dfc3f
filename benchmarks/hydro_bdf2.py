"""The second-order scheme with interactions (``numerics/hydro_bdf2.py``) against the paper-scheme one.

``cost``: CPU ms per step of :class:`~elastoquincke.numerics.hydro_bdf2.HydroBDF2Stepper` and of
:class:`~elastoquincke.numerics.hydro_stepper.HydroPaperStepper` (Ē = 1.5, μ̄ = 635, α = 0.3, from a
state 50 steps into a run, minimum over blocks of steps), and the bdf2 step's parts (bdf2's band
system, the interaction rows, the dense LU).

``runs``: decided runs (``Numerics(stop="decided")``, t_end ≤ 2000, save_every = 0.1) from the paper's
initial condition, summarised by :func:`elastoquincke.analysis.summarize` exactly as
``benchmarks/hydro_numbers.py`` makes and summarises the paper-scheme ones (regime, Ω amplitude, period,
𝒰, inextensibility error, CPU seconds of the whole run); rows appended to ``--out`` (JSON lines).

Run: ``OMP_NUM_THREADS=1 nice -n 10 python benchmarks/hydro_bdf2.py cost --n 51 101 201`` and
``... runs --scheme bdf2 --n 51 --mu 825 --dt 0.025 0.0125``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
from scipy.linalg import lu_factor, lu_solve

from elastoquincke.analysis import summarize
from elastoquincke.numerics.hydro_bdf2 import HydroBDF2Stepper
from elastoquincke.numerics.hydro_stepper import HydroPaperStepper
from elastoquincke.params import Numerics, Params
from elastoquincke.simulation import simulate

KEEP = ("regime", "reason", "omega_amplitude", "omega_mean", "period", "swim_speed", "t_end",
        "max_inextensibility_error", "growth_rate", "status")


def _cpu_per_step(fn, st, steps: int, blocks: int) -> tuple[float, object]:
    best = math.inf
    for _ in range(blocks):
        t0 = time.process_time()
        for _ in range(steps):
            st = fn(st)
        best = min(best, (time.process_time() - t0) / steps)
    return 1e3 * best, st


def cost(ns, steps: int, blocks: int) -> None:
    p = Params(E=1.5, mu=635.0, alpha=0.3, hydrodynamics="rpy")
    print("N | paper-rpy (dt 5e-3) | bdf2-rpy (dt 0.025) | of which: band system | interaction rows | LU")
    for n in ns:
        paper = HydroPaperStepper(p, Numerics(n=n, dt=5e-3, scheme="paper"))
        st = paper.initial_state()
        for _ in range(50):
            st = paper.step(st)
        t_paper, _ = _cpu_per_step(paper.step, st, steps, blocks)
        bdf = HydroBDF2Stepper(p, Numerics(n=n, dt=0.025))
        sb = bdf.initial_state()
        for _ in range(50):
            sb = bdf.step(sb)
        t_bdf, _ = _cpu_per_step(bdf.step, sb, steps, blocks)
        parts = {"band": math.inf, "rows": math.inf, "lu": math.inf}
        for _ in range(blocks):
            tt = {"band": 0.0, "rows": 0.0, "lu": 0.0}
            for _ in range(steps):
                t0 = time.process_time()
                a, b, a0, r_ext, xp_ext, _hist = bdf.bdf_matrix(sb)
                t1 = time.process_time()
                bdf.add_interactions(a, b, sb, r_ext, xp_ext)
                t2 = time.process_time()
                lu_solve(lu_factor(a, overwrite_a=True, check_finite=False), b, check_finite=False)
                t3 = time.process_time()
                tt["band"] += t1 - t0
                tt["rows"] += t2 - t1
                tt["lu"] += t3 - t2
            for k in parts:
                parts[k] = min(parts[k], 1e3 * tt[k] / steps)
        print(f"{n} | {t_paper:.3f} | {t_bdf:.3f} | {parts['band']:.3f} | {parts['rows']:.3f} | "
              f"{parts['lu']:.3f}", flush=True)


def run_one(scheme: str, n: int, mu: float, dt: float, t_end: float, out: Path) -> dict:
    p = Params(E=1.5, mu=mu, alpha=0.3, hydrodynamics="rpy")
    nm = Numerics(n=n, dt=dt, t_end=t_end, save_every=0.1, shape_every=10.0, scheme=scheme, stop="decided")
    t0 = time.process_time()
    res = simulate(p, nm)
    cpu = time.process_time() - t0
    s = summarize(res.dataset)
    row = {"scheme": scheme, "n": n, "mu": mu, "dt": dt, "t_end_requested": t_end,
           **{k: s.get(k, math.nan) for k in KEEP}, "cpu_s": cpu}
    row = {k: (float(v) if isinstance(v, np.floating) else v) for k, v in row.items()}
    with out.open("a") as f:
        f.write(json.dumps(row) + "\n")
    print(json.dumps(row), flush=True)
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("cost")
    c.add_argument("--n", type=int, nargs="+", default=[51, 101, 201])
    c.add_argument("--steps", type=int, default=20)
    c.add_argument("--blocks", type=int, default=3)
    r = sub.add_parser("runs")
    r.add_argument("--scheme", default="bdf2")
    r.add_argument("--n", type=int, nargs="+", default=[51])
    r.add_argument("--mu", type=float, nargs="+", default=[825.0])
    r.add_argument("--dt", type=float, nargs="+", default=[0.025])
    r.add_argument("--t-end", type=float, default=2000.0)
    r.add_argument("--out", type=Path, default=Path("hydro_bdf2_runs.jsonl"))
    a = ap.parse_args()
    if a.cmd == "cost":
        cost(a.n, a.steps, a.blocks)
    else:
        for n in a.n:
            for mu in a.mu:
                for dt in a.dt:
                    run_one(a.scheme, n, mu, dt, a.t_end, a.out)


if __name__ == "__main__":
    main()
