"""The paper's numbers with and without hydrodynamic interactions (planar, Ē = 1.5, α = 0.3).

Each run is :func:`elastoquincke.simulate` with the paper's scheme from the paper's initial condition,
``Numerics(n=N, dt=5e-3, t_end=T, save_every=0.1, stop="decided")`` — it ends as soon as its regime is
decided (a periodic state repeating over 5 periods, converged spinning or decay) — and is summarised by
:func:`elastoquincke.analysis.summarize` (regime, Ω amplitude and mean over the periodic state, swimming
speed 𝒰 over its last periods). ``hydrodynamics="local"`` is the paper's model, ``"rpy"`` the RPY
interactions (``docs/hydrodynamics.md``).

``runs``: one row per (model, N, μ̄). ``cri2``: bisection for μ̄_cri2 (the end of the oscillating
range: oscillating below, spinning above) between ``--lo`` (must oscillate) and ``--hi`` (must spin).
Rows are appended to ``--out`` (JSON lines) and read back, so that a run is never repeated.

``plot``: Fig. 7b with and without interactions (𝒰 of the oscillating runs against μ̄, per model and N)
from the rows of ``--out``, into ``--png``; the docs' figure is ``docs/figures/hydro_fig7b.png``, drawn
from the rows of the table in ``docs/hydrodynamics.md``, ``docs/figures/hydro_fig7b.jsonl`` (the
defaults of ``plot``).

Run: ``OMP_NUM_THREADS=1 python benchmarks/hydro_numbers.py runs --model rpy --n 51 --mu 635 825``
(a few minutes per run with interactions at N = 51; seconds for the local model).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from elastoquincke.analysis import summarize
from elastoquincke.params import Numerics, Params
from elastoquincke.simulation import simulate

KEEP = ("regime", "reason", "omega_amplitude", "omega_mean", "period", "swim_speed", "t_end",
        "max_inextensibility_error", "growth_rate", "status")


def _key(model: str, n: int, mu: float, dt: float, t_end: float) -> str:
    return f"{model}|{n}|{mu:.6g}|{dt:g}|{t_end:g}"


def _load(out: Path) -> dict[str, dict]:
    rows = {}
    if out.exists():
        for line in out.read_text().splitlines():
            if line.strip():
                r = json.loads(line)
                rows[r["key"]] = r
    return rows


def run_one(model: str, n: int, mu: float, dt: float, t_end: float, out: Path) -> dict:
    """The summary row of one run (from ``out`` when it is there)."""
    key = _key(model, n, mu, dt, t_end)
    done = _load(out)
    if key in done:
        return done[key]
    p = Params(E=1.5, mu=mu, alpha=0.3, hydrodynamics=model)
    nm = Numerics(n=n, dt=dt, t_end=t_end, save_every=0.1, shape_every=10.0, scheme="paper",
                  stop="decided")
    t0 = time.process_time()
    res = simulate(p, nm)
    s = summarize(res.dataset)
    row = {"key": key, "model": model, "n": n, "mu": mu, "dt": dt, "t_end_requested": t_end,
           **{k: s.get(k, math.nan) for k in KEEP}, "cpu_s": time.process_time() - t0}
    with out.open("a") as f:
        f.write(json.dumps(row) + "\n")
    return row


def _print(r: dict) -> None:
    print(f"{r['model']:>5} N={r['n']:<4d} mu={r['mu']:<8g} {r['regime']:>12} amp={r['omega_amplitude']:.5g} "
          f"mean={r['omega_mean']:.5g} U={r['swim_speed']:.5g} t={r['t_end']:.1f} "
          f"inext={r['max_inextensibility_error']:.1e} cpu={r['cpu_s']:.0f}s", flush=True)


def cri2(model: str, n: int, lo: float, hi: float, tol: float, dt: float, t_end: float, out: Path):
    """(lo, hi) with lo oscillating and hi spinning, hi − lo ≤ tol."""
    for m, want in ((lo, "oscillating"), (hi, "spinning")):
        r = run_one(model, n, m, dt, t_end, out)
        _print(r)
        if r["regime"] != want:
            raise SystemExit(f"mu = {m:g} is {r['regime']}, not {want}")
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        r = run_one(model, n, mid, dt, t_end, out)
        _print(r)
        if r["regime"] == "oscillating":
            lo = mid
        elif r["regime"] == "spinning":
            hi = mid
        else:
            raise SystemExit(f"mu = {mid:g} is {r['regime']}: widen t_end")
    print(f"{model} N={n}: mu_cri2 in ({lo:g}, {hi:g})")
    return lo, hi


def plot(out: Path, png: Path) -> None:
    """Fig. 7b with and without interactions from the rows of ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in _load(out).values() if r["regime"] == "oscillating" and r["dt"] == 5e-3]
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    style = {"local": ("C0", "paper's local drag"), "rpy": ("C3", "with RPY interactions")}
    marks = ((51, "o--"), (101, "s-"), (201, "^:"))
    for (model, n), mark in (((m, n), mk) for m in ("local", "rpy") for n, mk in marks):
        pts = sorted((r["mu"], r["swim_speed"]) for r in rows if r["model"] == model and r["n"] == n)
        if pts:
            mu, u = zip(*pts)
            ax.plot(mu, 1e3 * np.asarray(u), mark, color=style[model][0], ms=4,
                    label=f"{style[model][1]}, N = {n}")
    ax.set_xlabel("μ̄")
    ax.set_ylabel(r"swimming speed $\mathcal{U}$ × 10³")
    ax.set_title("Fig. 7b with and without interactions (Ē = 1.5, α = 0.3, Δt = 5e-3)", fontsize=9)
    ax.set_ylim(0.0, 7.6)
    ax.legend(fontsize=7, loc="upper left", ncol=2)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    print(png)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="what", required=True)
    for name in ("runs", "cri2"):
        s = sub.add_parser(name)
        s.add_argument("--model", choices=["local", "rpy"], default="rpy")
        s.add_argument("--n", type=int, default=51)
        s.add_argument("--dt", type=float, default=5e-3)
        s.add_argument("--t-end", type=float, default=2000.0)
        s.add_argument("--out", type=Path, default=Path("hydro_numbers.jsonl"))
    sub.choices["runs"].add_argument("--mu", type=float, nargs="+", required=True)
    c = sub.choices["cri2"]
    c.add_argument("--lo", type=float, required=True)
    c.add_argument("--hi", type=float, required=True)
    c.add_argument("--tol", type=float, default=2.0)
    pl = sub.add_parser("plot")
    pl.add_argument("--out", type=Path, default=Path("docs/figures/hydro_fig7b.jsonl"))
    pl.add_argument("--png", type=Path, default=Path("docs/figures/hydro_fig7b.png"))
    a = ap.parse_args()
    if a.what == "plot":
        plot(a.out, a.png)
    elif a.what == "runs":
        for mu in a.mu:
            _print(run_one(a.model, a.n, mu, a.dt, a.t_end, a.out))
    else:
        cri2(a.model, a.n, a.lo, a.hi, a.tol, a.dt, a.t_end, a.out)


if __name__ == "__main__":
    main()
