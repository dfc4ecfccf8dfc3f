"""Out-of-plane Floquet exponents of the planar beating with hydrodynamic interactions (issue 14, 3D).

The second method beside the kicked simulations of ``benchmarks/hydro_3d.py`` (docs/hydrodynamics.md,
"Interactions in three dimensions"): the planar beating as a periodic orbit of the planar paper
scheme's step map — :class:`~elastoquincke.numerics.hydro_stepper.HydroPaperStepper` with
``hydrodynamics="rpy"``, the paper's :class:`~elastoquincke.numerics.paper_numpy.PaperStepper` (compiled)
without —, found by Newton–GMRES shooting (:func:`elastoquincke.stability.periodic.shoot`) from the
end of a planar run from the paper's start, then embedded in 3D along E (mean tilt θ_m = 0) and its
out-of-plane monodromy taken by differences of the 3D step map
(:func:`elastoquincke.stability.three_d.planar_floquet_3d`; with interactions that of
:class:`~elastoquincke.numerics.hydro_stepper_3d.HydroThreeDStepper`, lagged mobility included). The
exponent log|m|/T of the leading out-of-plane multiplier m is the growth rate a kicked simulation
fits. Ē = 1.5, α = 0.3. Rows are appended to a JSON-lines file (``--out``); a row already there is not
computed again.

Run: ``OMP_NUM_THREADS=1 nice -n 10 python benchmarks/hydro_floquet.py --mu 700 825 --n 31`` (with
interactions ≈ (N + 7) runs of one period of the 3D step, ≈ 0.8 ms per step at N = 31, plus the
planar run and shooting: ≈ 200 CPU s at N = 31, 400–520 s at N = 51); ``--theta-mean run`` places the
orbit at the planar run's mean tilt (the kicked runs' own), ``--eps`` sets the difference step of the
monodromy (for multipliers ≳ 1e4 take 1e-10: at 1e-7 single columns leave the linear range, N = 51);
``--kicked`` redoes the kicked simulation with its growth over whole periods (:func:`kicked_rates`),
``--power`` the leading multiplier by power iteration (:func:`power_rate`).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from elastoquincke.params import Params
from elastoquincke.stability import periodic
from elastoquincke.stability import three_d as t3

#: σ_oop fitted by the kicked simulations (benchmarks/hydro_3d.py --kick 300 300 --kick-size 1e-12,
#: docs/hydrodynamics.md "Interactions in three dimensions"): (model, μ̄, N) -> (σ_oop, fit window)
SIMULATION_FITS = {
    ("local", 700.0, 31): (0.1063, (339, 494)), ("rpy", 700.0, 31): (0.2857, (315, 371)),
    ("local", 825.0, 31): (0.3259, (314, 364)), ("rpy", 825.0, 31): (0.4246, (307, 346)),
    ("local", 700.0, 51): (0.1390, (329, 442)), ("rpy", 700.0, 51): (0.3528, (314, 361)),
    ("local", 825.0, 51): (0.3922, (309, 349)), ("rpy", 825.0, 51): (0.4459, (314, 345)),
}


def _key(model, mu, n, dt, t_settle, theta_mean, eps) -> str:
    th = "run" if theta_mean is None else f"{theta_mean:g}"
    return f"{model}:{mu:g}:{n}:{dt:g}:{t_settle:g}:{th}" + ("" if eps == 1e-7 else f":{eps:g}")


def _planar_run(p: Params, n: int, dt: float, t_end: float):
    """The planar run (the registry's paper stepper for ``p``) from the paper's start to ``t_end``:
    (last state, Ω and θ at every step, the steps where Ω crosses its mean over the second half
    upwards)."""
    stp = periodic.make_fast_stepper(p, n, dt)
    st = stp.initial_state()
    k_end = int(round(t_end / dt))
    om, th = np.empty(k_end), np.empty(k_end)
    for k in range(k_end):
        st = stp.step(st)
        om[k], th[k] = st.omega, st.theta
    x = om[k_end // 2:] - om[k_end // 2:].mean()
    return st, om, th, np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))


def planar_orbit(p: Params, n: int, dt: float, t_settle: float, tol: float = 1e-8):
    """The planar beating: a planar run (the registry's paper stepper for ``p``) from the paper's start
    to ``t_settle``, its period from the upward crossings of Ω through its mean over the second half,
    then shooting (Δt = T/K within half a step of ``dt``). Returns (orbit, info) with the run's
    period and mean tilt over its last period."""
    st, om, th, up = _planar_run(p, n, dt, t_settle)
    T_run = float(np.mean(np.diff(up[-6:]))) * dt
    K_run = int(round(T_run / dt))
    rm = periodic.ReducedMap(p, n, dt)
    orb = periodic.shoot(p, n, rm.from_state(st), T_run, dt, tol=tol)
    if int(round(orb.period / dt)) != orb.K:  # T_run was off (a transient): again with K = round(T/Δt)
        orb = periodic.shoot(p, n, orb.z, orb.period, dt, tol=tol)
    return orb, {"T_run": T_run, "theta_mean_run": float(th[-K_run:].mean()),
                 "omega_amplitude_run": float(0.5 * (om[-K_run:].max() - om[-K_run:].min()))}


def kicked_rates(model: str, mu: float, n: int, dt: float, t_kick: float, t_more: float,
                 kick: float = 1e-12) -> dict:
    """Method (a) again, for the fit's uncertainty: the planar run to ``t_kick`` (the 3D stepper
    started in the plane is the planar one term by term, docs/hydrodynamics.md), embedded in 3D,
    kicked by P_N = ``kick``·|P| and run ``t_more`` (or until max |x| > 1e-2) with the registry's 3D
    stepper. Returns the fit of ``benchmarks/hydro_3d.py`` (least-squares slope of log max_j |x_j|
    over [1e-10, 1e-3]) and the growth over whole periods, (log x(t + T) − log x(t))/T with T the
    run's period, at every sample of that window (its median and range, and the median over its last
    period, where the subdominant modes have decayed most): the periodic modulation of the mode's
    shape cancels there. The odd components start from exact zeros, so a tiny ``kick`` (1e-30) is
    linear from the start and lengthens the window."""
    from elastoquincke.numerics.registry import make_stepper
    from elastoquincke.params import Numerics

    p = Params(E=1.5, mu=mu, alpha=0.3, hydrodynamics=model)
    t0 = time.process_time()
    st, om, th, up = _planar_run(p, n, dt, t_kick)
    K = int(round(np.mean(np.diff(up[-4:]))))
    s3 = make_stepper(p.replace(motion="3d"), Numerics(n=n, dt=dt, scheme="paper"))
    st3 = t3.planar_to_3d(st)
    st3.P[0] = kick * np.linalg.norm(st3.P)
    oop = np.full(int(round(t_more / dt)), np.inf)
    for k in range(oop.size):
        st3 = s3.step(st3)
        oop[k] = np.max(np.abs(st3.r[:, 0]))
        if oop[k] > 1e-2:  # well past the linear phase
            break
    ts = t_kick + dt * np.arange(1, oop.size + 1)
    lin = (oop > max(1e2 * kick, 1e-10)) & (oop < 1e-3)  # the fit of benchmarks/hydro_3d.py
    fit = float(np.polyfit(ts[lin], np.log(oop[lin]), 1)[0])
    i = np.flatnonzero((oop > 1e2 * kick) & (oop < 1e-3))
    i = i[i + K <= i[-1]]
    per = (np.log(oop[i + K]) - np.log(oop[i])) / (K * dt)
    return {"model": model, "mu": mu, "n": n, "dt": dt, "t_kick": t_kick, "K_run": K, "fit": fit,
            "theta_mean_run": float(th[-K:].mean()),
            "window": [float(ts[lin][0]), float(ts[lin][-1])], "per_period_median": float(np.median(per)),
            "per_period_range": [float(per.min()), float(per.max())],
            "per_period_last": float(np.median(per[-K:])), "cpu_s": time.process_time() - t0}


def power_rate(model: str, mu: float, n: int, dt: float, t_settle: float, eps: float = 1e-10,
               iterations: int = 6) -> dict:
    """The leading out-of-plane multiplier by power iteration on the linearised period map of the 3D
    step (one-sided differences of step ``eps`` in the scaled norm along the current vector, from a
    random odd vector), the orbit placed as :func:`floquet_row` does with the run's θ_m: a check of the
    dense monodromy that needs one period per iteration and no eigen-decomposition."""
    from elastoquincke.physics import quincke3d as q3

    p = Params(E=1.5, mu=mu, alpha=0.3, hydrodynamics=model)
    orb, info = planar_orbit(p, n, dt, t_settle)
    stp = periodic.ReducedMap(p, n, dt).lift(orb.z, orb.dt)
    rm0 = t3.Reduced3DMap(p, n, orb.dt, theta_ref=stp.theta)
    z0 = rm0.reduce(t3.planar_to_3d(stp))
    th, st = [], rm0.lift(z0)
    for _ in range(orb.K):  # the placement of planar_floquet_3d
        st = rm0.stepper.step(st)
        th.append(2.0 * math.atan2(st.q[1], st.q[0]))
    g = q3.quat_from_planar(info["theta_mean_run"] - float(np.mean(np.unwrap(th))))
    G = q3.rotation_matrix(g)
    rm = t3.Reduced3DMap(p, n, orb.dt, q_ref=q3.quat_mul(g, rm0.q_ref))
    z = z0.copy()
    z[rm.sl_w], z[rm.sl_U] = G @ z0[rm.sl_w], G @ z0[rm.sl_U]
    z[rm.sl_r] = (z0[rm.sl_r].reshape(-1, 3) @ G.T).ravel()
    base = rm.advance(z, orb.K)
    v = np.zeros(rm.size)
    v[rm.odd] = np.random.default_rng(0).standard_normal(rm.odd.size) * rm.scale[rm.odd]
    v /= np.linalg.norm(v / rm.scale)
    rates = []
    for _ in range(iterations):
        w = np.zeros(rm.size)
        w[rm.odd] = (rm.advance(z + eps * v, orb.K) - base)[rm.odd] / eps
        lam = float(np.linalg.norm(w / rm.scale))
        rates.append(math.log(lam) / orb.period)
        v = w / lam
    return {"model": model, "mu": mu, "n": n, "K": orb.K, "period": orb.period, "eps": eps,
            "theta_mean": info["theta_mean_run"], "rates": rates, "multiplier": lam}


def floquet_row(model: str, mu: float, n: int, dt: float, t_settle: float, theta_mean: float | None = 0.0,
                eps: float = 1e-7) -> dict:
    """One row: the orbit (:func:`planar_orbit`) embedded with mean tilt ``theta_mean`` (None: that of
    the planar run's last period, as in the kicked simulations) and its out-of-plane multipliers."""
    p = Params(E=1.5, mu=mu, alpha=0.3, hydrodynamics=model)
    t0 = time.process_time()
    orb, info = planar_orbit(p, n, dt, t_settle)
    t1 = time.process_time()
    f = t3.planar_floquet_3d(p, periodic.ReducedMap(p, n, dt).lift(orb.z, orb.dt), orb.K, orb.dt,
                             theta_mean=info["theta_mean_run"] if theta_mean is None else theta_mean, eps=eps)
    m = f.multipliers
    fit = SIMULATION_FITS.get((model, float(mu), int(n)))
    return {"key": _key(model, mu, n, dt, t_settle, theta_mean, eps), "model": model, "eps": eps, "mu": mu,
            "n": n, "dt": dt, "dt_orbit": orb.dt, "K": orb.K, "period": orb.period,
            "shoot_residual": orb.residual, "drift": orb.drift, "omega_amplitude": orb.omega_amplitude,
            "closure_3d": f.closure,
            "theta_mean": f.theta_mean, "leading": [m[0].real, m[0].imag], "second": [m[1].real, m[1].imag],
            "neutral": float(np.min(np.abs(m - 1.0))), "exponent": f.exponent,
            "sim_fit": None if fit is None else fit[0], "sim_window": None if fit is None else fit[1],
            "cpu_orbit_s": t1 - t0, "cpu_floquet_s": time.process_time() - t1, **info}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mu", type=float, nargs="+", default=[700.0, 825.0])
    ap.add_argument("--n", type=int, nargs="+", default=[31])
    ap.add_argument("--dt", type=float, default=5e-3)
    ap.add_argument("--t-settle", type=float, default=300.0, help="planar run before the shooting")
    ap.add_argument("--models", nargs="+", default=["rpy", "local"], choices=["rpy", "local"])
    ap.add_argument("--out", type=Path, default=Path("hydro_floquet.jsonl"))
    ap.add_argument("--theta-mean", type=lambda v: None if v == "run" else float(v), default=0.0,
                    help="mean tilt of the embedded orbit (default 0: along E; 'run': the planar run's)")
    ap.add_argument("--eps", type=float, default=1e-7,
                    help="difference step of the monodromy (planar_floquet_3d); keep eps·|m| ≪ 1")
    ap.add_argument("--kicked", action="store_true",
                    help="instead: the kicked simulation's fit and its growth over whole periods "
                    "(kicked_rates), kicked at --t-settle and run --t-more longer")
    ap.add_argument("--t-more", type=float, default=250.0)
    ap.add_argument("--kick-size", type=float, default=1e-12, help="P_N/|P| of the kick (kicked_rates)")
    ap.add_argument("--power", action="store_true",
                    help="instead: the leading multiplier by power iteration (power_rate; eps default 1e-10)")
    a = ap.parse_args()
    if a.power:
        for n in a.n:
            for mu in a.mu:
                for model in a.models:
                    eps = 1e-10 if a.eps == 1e-7 else a.eps
                    print(json.dumps(power_rate(model, mu, n, a.dt, a.t_settle, eps)), flush=True)
        return
    if a.kicked:
        for n in a.n:
            for mu in a.mu:
                for model in a.models:
                    r = kicked_rates(model, mu, n, a.dt, a.t_settle, a.t_more, a.kick_size)
                    print(json.dumps(r), flush=True)
        return
    rows = []
    for n in a.n:
        for mu in a.mu:
            for model in a.models:
                key = _key(model, mu, n, a.dt, a.t_settle, a.theta_mean, a.eps)
                old = [json.loads(s) for s in a.out.read_text().splitlines()] if a.out.exists() else []
                row = next((r for r in old if r["key"] == key), None)
                if row is None:
                    row = floquet_row(model, mu, n, a.dt, a.t_settle, a.theta_mean, a.eps)
                    with a.out.open("a") as fh:
                        fh.write(json.dumps(row, default=float) + "\n")
                rows.append(row)
                print(f"{model:>5} N={n} mu={mu:g}: T={row['period']:.4f} K={row['K']} "
                      f"exponent={row['exponent']:.4f} sim={row['sim_fit']} cpu="
                      f"{row['cpu_orbit_s'] + row['cpu_floquet_s']:.0f}s", flush=True)
    print("\n| model | μ̄ | N | Δt (orbit) | K | T | shoot residual | 3D closure | drift | m (leading) | "
          "|m − 1| min | log|m|/T | simulation σ_oop (window) | Ω amplitude |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        w = r["sim_window"]
        sim = "—" if r["sim_fit"] is None else f"{r['sim_fit']:.4f} ({w[0]}–{w[1]})"
        m = complex(*r["leading"])
        ms = f"{m.real:.4g}" if m.imag == 0.0 else f"{m.real:.4g}{m.imag:+.4g}i"
        print(f"| {r['model']} | {r['mu']:g} | {r['n']} | {r['theta_mean']:.4f} | {r['dt_orbit']:.7f} | "
              f"{r['K']} | {r['period']:.4f} | {r['shoot_residual']:.1e} | {r['closure_3d']:.1e} | "
              f"{r['drift']:.1e} | {ms} | {r['neutral']:.1e} | {r['exponent']:.4f} | {sim} | "
              f"{r['omega_amplitude']:.4f} |")


if __name__ == "__main__":
    main()
