"""The out-of-plane stability of the planar beating with hydrodynamic interactions (3D, issue 14).

Runs of the 3D paper scheme (``Params(motion="3d")``) at Ē = 1.5, α = 0.3 from the start of the 3D
figure (``figures.fig3d.START``: the paper's tilt θ₀ = 0.01 and dipole perturbation ε_P = 1e-3 plus an
out-of-plane one ε_out = 1e-3, rotated by φ₀ = 0.3 about E), ``Numerics(stop="decided")`` (the run ends
once its regime is decided) with t ≤ ``--t-end``, with ``hydrodynamics="rpy"``
(:class:`~elastoquincke.numerics.hydro_stepper_3d.HydroThreeDStepper`) and ``"local"`` (the 3D paper
stepper) side by side, summarised by :func:`elastoquincke.analysis.three_d.summarize_3d`. Each row is
appended to a JSON-lines file (``--out``), and a row already there is not run again.

Run: ``OMP_NUM_THREADS=1 nice -n 10 python benchmarks/hydro_3d.py --mu 825 --n 31`` (the interacting
run costs about 1 ms per step at N = 31 on one core).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from elastoquincke.analysis.three_d import summarize_3d
from elastoquincke.figures.fig3d import START
from elastoquincke.params import Numerics, Params
from elastoquincke.simulation import simulate

KEEP = ("regime", "reason", "omega_magnitude_mean", "omega_amplitude", "period", "swim_speed",
        "out_of_plane", "axial_alignment", "max_inextensibility_error", "t_end")


def one(model: str, mu: float, n: int, dt: float, t_end: float, out: Path) -> dict:
    key = f"{model}:{mu:g}:{n}:{dt:g}:{t_end:g}"
    if out.exists():
        for line in out.read_text().splitlines():
            row = json.loads(line)
            if row["key"] == key:
                return row
    p = Params(E=1.5, mu=mu, alpha=0.3, motion="3d", hydrodynamics=model)
    nm = Numerics(n=n, dt=dt, t_end=t_end, save_every=0.1, shape_every=10.0, scheme="paper",
                  stop="decided", **START)
    t0 = time.process_time()
    res = simulate(p, nm)
    s = summarize_3d(res.dataset)
    ds = res.dataset
    tilt = [float(v) for v in abs(ds["e_p_z"].values)]  # |e_p·E/|E||: 1 along the field, 0 ⊥ it
    om = np.stack([ds[k].values for k in ("omega", "omega_y", "omega_z")], 1)
    ep = np.stack([ds[k].values for k in ("e_p_x", "e_p_y", "e_p_z")], 1)
    axial = np.abs(np.einsum("ij,ij->i", om, ep)) / np.maximum(np.linalg.norm(om, axis=1), 1e-300)
    # the axial spin has taken over: Ω within 26° of e_p at more than half the lone-sphere rate
    hit = np.flatnonzero((axial > 0.9) & (np.linalg.norm(om, axis=1) > 0.5 * p.quincke_rate))
    t_axial = float(ds["t"].values[hit[0]]) if hit.size else None
    row = {"key": key, "model": model, "n": n, "mu": mu, "dt": dt, "t_end_requested": t_end,
           **{k: (s.get(k, math.nan) if not isinstance(s.get(k), float) or math.isfinite(s[k]) else None)
              for k in KEEP},
           "e_p_z_final": tilt[-1], "t_axial": t_axial, "cpu_s": time.process_time() - t0}
    with out.open("a") as f:
        f.write(json.dumps(row) + "\n")
    return row


def kicked(model: str, mu: float, n: int, dt: float, t_kick: float, t_more: float, out: Path,
           kick: float = 1e-6) -> dict:
    """The planar beating kicked out of its plane (docs/three_d.md's "planar beating at t = 300, kicked
    by P_N = 1e-6 |P|"): the 3D stepper from the paper's planar start (it stays in the yz-plane exactly)
    to ``t_kick``, then the body component P_N set to ``kick``·|P| and the run continued for ``t_more``.
    Returns the regime of the samples after the kick (:func:`classify_3d`), the out-of-plane growth
    rate σ_oop (least-squares slope of log max_j |x_j| — the filament's distance from its plane — while
    it lies in [100·kick, 1e-3]: the linear phase, several periods for a small kick), and when the axial
    spin took over."""
    key = f"kicked:{model}:{mu:g}:{n}:{dt:g}:{t_kick:g}:{t_more:g}:{kick:g}"
    if out.exists():
        for line in out.read_text().splitlines():
            row = json.loads(line)
            if row["key"] == key:
                return row
    from elastoquincke.analysis.three_d import classify_3d
    from elastoquincke.numerics.registry import make_stepper

    p = Params(E=1.5, mu=mu, alpha=0.3, motion="3d", hydrodynamics=model)
    nm = Numerics(n=n, dt=dt, t_end=t_kick + t_more, scheme="paper")
    s = make_stepper(p, nm)
    t0 = time.process_time()
    st = s.initial_state()
    every = max(1, int(round(0.1 / dt)))
    k_kick, k_end = int(round(t_kick / dt)), int(round((t_kick + t_more) / dt))
    ts, om, ep, xp, oop = [], [], [], [], []
    for k in range(1, k_end + 1):
        st = s.step(st)
        if k == k_kick:
            assert np.max(np.abs(st.r[:, 0])) == 0.0  # still exactly planar
            st.P[0] = kick * np.linalg.norm(st.P)
        if k > k_kick and k % every == 0:
            ts.append(st.t)
            om.append(st.omega.copy())
            ep.append(st.e_p.copy())
            xp.append(st.x_p.copy())
            oop.append(float(np.max(np.abs(st.r[:, 0]))))
    ts, om, ep, xp, oop = map(np.asarray, (ts, om, ep, xp, oop))
    c = classify_3d(ts, om, ep, xp, quincke_rate=p.quincke_rate, kappa=p.kappa)
    lin = (oop > 1e2 * kick) & (oop < 1e-3)
    sig = float(np.polyfit(ts[lin], np.log(oop[lin]), 1)[0]) if lin.sum() > 10 else None
    axial = np.abs(np.einsum("ij,ij->i", om, ep)) / np.maximum(np.linalg.norm(om, axis=1), 1e-300)
    hit = np.flatnonzero((axial > 0.9) & (np.linalg.norm(om, axis=1) > 0.5 * p.quincke_rate))
    row = {"key": key, "model": model, "n": n, "mu": mu, "dt": dt, "t_kick": t_kick, "t_more": t_more,
           "regime": c.get("regime"), "reason": c.get("reason"),
           "omega_magnitude_mean": c.get("omega_magnitude_mean"), "sigma_oop": sig,
           "oop_window": [float(ts[lin][0]), float(ts[lin][-1])] if lin.any() else None,
           "t_axial": float(ts[hit[0]]) if hit.size else None, "cpu_s": time.process_time() - t0}
    with out.open("a") as f:
        f.write(json.dumps(row, default=float) + "\n")
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mu", type=float, nargs="+", default=[825.0])
    ap.add_argument("--n", type=int, default=31)
    ap.add_argument("--dt", type=float, default=5e-3)
    ap.add_argument("--t-end", type=float, default=1500.0)
    ap.add_argument("--models", nargs="+", default=["rpy", "local"], choices=["rpy", "local"])
    ap.add_argument("--out", type=Path, default=Path("hydro_3d.jsonl"))
    ap.add_argument("--kick", type=float, nargs=2, metavar=("T_KICK", "T_MORE"), default=None,
                    help="instead: the planar beating from the paper's start, kicked out of its plane at "
                    "T_KICK and run T_MORE longer (kicked())")
    ap.add_argument("--kick-size", type=float, default=1e-6, help="P_N / |P| of the kick (default 1e-6)")
    a = ap.parse_args()
    if a.kick is not None:
        for mu in a.mu:
            for model in a.models:
                r = kicked(model, mu, a.n, a.dt, a.kick[0], a.kick[1], a.out, a.kick_size)
                print(f"kicked {a.kick_size:g} {r['model']:>5} N={r['n']} mu={r['mu']:g} {r['regime']:>15} "
                      f"sigma_oop={r['sigma_oop']} over {r['oop_window']} t_axial={r['t_axial']} "
                      f"|Omega|={r['omega_magnitude_mean']} cpu={r['cpu_s']:.0f}s | {r['reason']}",
                      flush=True)
        return
    for mu in a.mu:
        for model in a.models:
            r = one(model, mu, a.n, a.dt, a.t_end, a.out)
            print(f"{r['model']:>5} N={r['n']} mu={r['mu']:g} {r['regime']:>15} t={r['t_end']} "
                  f"|Omega|={r['omega_magnitude_mean']} amp={r['omega_amplitude']} oop={r['out_of_plane']} "
                  f"axial={r['axial_alignment']} U={r['swim_speed']} |e_p.z|={r['e_p_z_final']:.3g} "
                  f"t_axial={r['t_axial']} inext={r['max_inextensibility_error']} cpu={r['cpu_s']:.0f}s | "
                  f"{r['reason']}", flush=True)


if __name__ == "__main__":
    main()
