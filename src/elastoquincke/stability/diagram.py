r"""Branches of the full model versus μ̄ as one dataset, simulation points, and the bifurcation diagram.

* stationary branch — the straight state exists for every μ̄; its leading eigenvalue (exact, lab-frame
  DAE) on a logarithmic μ̄ grid, stable where σ_r < 0; μ̄_cri1 (Hopf) marked;
* spinning branch — relative equilibria continued from the largest μ̄ down through the fold
  (:func:`.spinning.spinning_branch`), |Ω| with stability;
* periodic branch — limit cycles of the simulator's step map continued from a cycle found by a
  simulation (:mod:`.periodic`), amplitude (max Ω − min Ω)/2 with stability (Floquet multipliers);
* simulation points — runs of the simulator (compiled stepper when available) from the paper's
  initial condition (eq. bp_perturb), classified by the last quarter of Ω(t).

:func:`branches_dataset` collects them in an ``xarray.Dataset`` (one dimension per branch,
``<branch>_point``; special points as attributes) that :func:`plot_diagram` draws.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..params import Numerics, Params
from . import linear, periodic, spinning

__all__ = ["stationary_branch", "spinning_rows", "periodic_rows", "simulate_point", "branches_dataset",
           "plot_diagram", "BRANCHES"]

BRANCHES = ("stationary", "spinning", "periodic")


def stationary_branch(E: float, alpha: float, mus, n: int = 101, **kw) -> dict:
    """Leading eigenvalue of the stationary state at each μ̄ (exact), and μ̄_cri1."""
    rows = []
    for mu in mus:
        sig, _ = linear.leading_eigenvalue(Params(E=E, mu=float(mu), alpha=alpha, **kw), n)
        rows.append({"mu": float(mu), "sigma_r": sig.real, "sigma_i": abs(sig.imag), "stable": sig.real < 0,
                     "omega": 0.0})
    return {"rows": rows, "mu_cri1": linear.critical_mu(E, alpha, n, **kw)}


def spinning_rows(E: float, alpha: float, mu_min: float, mu_max: float, n: int = 101, **kw) -> dict:
    """The spinning branch from μ̄_max downwards through its fold (both the stable and the unstable
    part), as rows, with the fold."""
    p = Params(E=E, mu=mu_max, alpha=alpha, **kw)
    start = spinning.solve_spinning(p, min(n, 51))
    if n != start.n:
        start = spinning.solve_spinning(p, n, guess=start.q, guess_n=start.n)
    br = spinning.spinning_branch(start, mu_min, mu_max * 1.0001, direction=-1, max_steps=200)
    rows = []
    for pt in br.points:
        eig = pt.info["eig"]
        rows.append({"mu": pt.info["mu"], "omega": abs(pt.info["omega"]), "speed": pt.info["speed"],
                     "sigma_r": float(eig[0].real), "sigma_i": float(abs(eig[0].imag)),
                     "stable": bool(eig[0].real < 0)})
    folds = [s for s in br.special if s.kind == "fold"]
    fold = {"mu": folds[0].info["mu"], "omega": abs(folds[0].info["omega"])} if folds else None
    return {"rows": rows, "fold": fold, "stopped": br.stopped}


def simulate_point(E: float, alpha: float, mu: float, n: int = 101, dt: float = 5e-3, t_end: float = 1500.0,
                   state=None, **kw) -> dict:
    """One simulation (compiled stepper if available) from eq. bp_perturb or ``state``; regime and
    Ω amplitude from the last quarter."""
    from ..numerics.stepper import PaperStepper

    p = Params(E=E, mu=mu, alpha=alpha, **kw)
    stp = periodic.make_fast_stepper(p, n, dt)
    st = state if state is not None else PaperStepper(p, Numerics(n=n, dt=dt)).initial_state()
    K = int(round(t_end / dt))
    k0 = int(0.75 * K)
    om = np.empty(K - k0)
    t0 = time.perf_counter()
    for k in range(K):
        st = stp.step(st)
        if k >= k0:
            om[k - k0] = st.omega
    lo, hi, mean = float(om.min()), float(om.max()), float(om.mean())
    amp = 0.5 * (hi - lo)
    if amp < 1e-4 * max(1.0, abs(mean)):
        regime = "spinning" if abs(mean) > 1e-3 else "stationary"
        value = abs(mean)
    else:
        regime, value = "oscillating", amp
    # period from upward zero crossings of Ω − mean
    x = om - mean
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    period = float(np.mean(np.diff(up)) * dt) if regime == "oscillating" and up.size > 2 else math.nan
    return {"mu": mu, "regime": regime, "omega": value, "omega_mean": mean, "period": period,
            "t_end": t_end, "n": n, "dt": dt, "wall_s": time.perf_counter() - t0, "state": st}


def periodic_rows(E: float, alpha: float, mu_start: float, mu_stop: float, n: int = 51, dt: float = 5e-3,
                  *, dmu: float = 20.0, max_steps: int = 25, t_spin_up: float = 800.0, verbose=False,
                  mu_low: float | None = None, **kw) -> dict:
    """The periodic branch: a simulation at ``mu_start`` to its cycle, shooting, continuation up to
    ``mu_stop`` and, with ``mu_low``, down towards it (small first step, growing secant steps; stops
    when the Ω amplitude falls below 0.02, i.e. close to the Hopf point)."""
    sim = simulate_point(E, alpha, mu_start, n, dt, t_spin_up, **kw)
    if sim["regime"] != "oscillating":
        return {"rows": [], "reason": f"simulation at mu={mu_start:g} is {sim['regime']}"}
    p = Params(E=E, mu=mu_start, alpha=alpha, **kw)
    rm = periodic.ReducedMap(p, n, dt)
    z0 = rm.from_state(sim["state"])
    orb = periodic.shoot(p, n, z0, sim["period"], dt, multipliers=4, verbose=verbose)
    orbits = periodic.periodic_branch(orb, mu_stop, dmu=dmu, max_steps=max_steps, verbose=verbose)
    if mu_low is not None:
        down_seen: list = []

        class _Small(Exception):
            pass

        def near_hopf(o):
            if o.omega_amplitude < 0.02:
                raise _Small

        down = []
        try:
            down = periodic.periodic_branch(orb, mu_low, dmu=0.002 * mu_start, max_steps=max_steps, grow=1.3,
                                            verbose=verbose, callback=lambda o: (down_seen.append(o),
                                                                                 near_hopf(o)))
        except (_Small, RuntimeError):
            down = down_seen
        down = [o for o in down if o is not orb]
        orbits = list(reversed(down)) + orbits
    rows = []
    for o in orbits:
        nontriv = periodic._nontrivial(o.multipliers) if o.multipliers is not None else np.array([])
        rows.append({"mu": o.params.mu, "omega": o.omega_amplitude, "period": o.period,
                     "omega_mean": o.omega_mean, "swim_speed": o.swim_speed,
                     "multiplier": float(np.max(np.abs(nontriv))) if nontriv.size else math.nan,
                     "stable": bool(o.stable) if o.stable is not None else True, "n": o.n})
    return {"rows": rows, "orbits": orbits}


def _rows_to_vars(ds_vars: dict, name: str, rows: list[dict], keys: list[str]):
    dim = f"{name}_point"
    for k in keys:
        vals = [r.get(k, math.nan) for r in rows]
        if k == "stable":
            vals = np.array([int(bool(v)) for v in vals], dtype="int8")
        elif k == "regime":
            vals = np.array([str(v) for v in vals], dtype=object)
        else:
            vals = np.array(vals, dtype=float)
        ds_vars[f"{name}_{k}"] = ((dim,), vals, {"units": "1", "long_name": f"{name} branch: {k}"})


def branches_dataset(E: float, alpha: float, results: dict, n: int, **attrs):
    """Collect branch results (dicts from the functions above, keyed by branch name, plus optional
    ``"simulation"`` rows) in an ``xarray.Dataset``."""
    import xarray as xr

    data = {}
    keys = {
        "stationary": ["mu", "sigma_r", "sigma_i", "stable", "omega"],
        "spinning": ["mu", "omega", "speed", "sigma_r", "sigma_i", "stable"],
        "periodic": ["mu", "omega", "period", "omega_mean", "swim_speed", "multiplier", "stable"],
        "simulation": ["mu", "omega", "omega_mean", "period", "regime"],
    }
    at = {"E": E, "alpha": alpha, "n": n, "model": "full"}
    for name, res in results.items():
        rows = res["rows"]
        if not rows:
            continue
        _rows_to_vars(data, name, rows, keys[name])
        if name == "stationary" and res.get("mu_cri1") is not None:
            at["mu_cri1"] = float(res["mu_cri1"])
        if name == "spinning" and res.get("fold"):
            at["mu_fold_spinning"] = float(res["fold"]["mu"])
            at["omega_fold_spinning"] = float(res["fold"]["omega"])
    at.update({k: v for k, v in attrs.items() if v is not None})
    ds = xr.Dataset({k: xr.Variable(*v) for k, v in data.items()}, attrs=at)
    from .._version import __version__

    ds.attrs["elastoquincke_version"] = __version__
    return ds


def plot_diagram(ds, path, title: str | None = None) -> None:
    """Bifurcation diagram: Ω amplitude (periodic), |Ω| (spinning), 0 (stationary) versus μ̄;
    solid = stable, dashed = unstable; simulation points as symbols."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    colours = {"stationary": "k", "spinning": "tab:red", "periodic": "tab:blue"}
    labels = {"stationary": "stationary", "spinning": r"spinning $|\Omega|$",
              "periodic": r"periodic $\Omega_{amp}$"}
    for name in BRANCHES:
        if f"{name}_mu" not in ds:
            continue
        mu = ds[f"{name}_mu"].values
        om = ds[f"{name}_omega"].values
        st = ds[f"{name}_stable"].values.astype(bool)
        order = np.arange(mu.size)
        if name == "stationary" or name == "periodic":
            order = np.argsort(mu)
        mu, om, st = mu[order], om[order], st[order]
        first = True
        for k in range(mu.size - 1):
            ls = "-" if (st[k] and st[k + 1]) else "--"
            ax.plot(mu[k : k + 2], om[k : k + 2], ls, color=colours[name],
                    label=labels[name] if first else None, lw=1.6)
            first = False
    if "periodic_mu" in ds and "mu_cri1" in ds.attrs:
        # supercritical Hopf: amplitude ∝ sqrt(μ − μ_cri1) between μ_cri1 and the first computed cycle
        mu_p = ds["periodic_mu"].values
        k = int(np.argmin(mu_p))
        mc, m0, a0 = ds.attrs["mu_cri1"], mu_p[k], ds["periodic_omega"].values[k]
        if m0 > mc:
            mm = np.linspace(mc, m0, 40)
            ax.plot(mm, a0 * np.sqrt((mm - mc) / (m0 - mc)), ":", color=colours["periodic"], lw=1.2,
                    label=r"$\propto(\bar\mu-\bar\mu_{cri1})^{1/2}$ to the Hopf point")
    if "simulation_mu" in ds:
        reg = ds["simulation_regime"].values
        mk = {"stationary": "s", "oscillating": "^", "spinning": "D"}
        for r in ("stationary", "oscillating", "spinning"):
            sel = reg == r
            if np.any(sel):
                ax.plot(ds["simulation_mu"].values[sel], ds["simulation_omega"].values[sel], mk[r],
                        mfc="none", color="tab:green", label=f"simulation ({r})")
    top = ax.get_ylim()[1]
    for key, lab in (("mu_cri1", r"Hopf $\bar\mu_{cri1}$"), ("mu_fold_spinning", r"fold $\bar\mu_{sn}$")):
        if key in ds.attrs:
            ax.axvline(ds.attrs[key], color="0.6", lw=0.8, ls=":")
            ax.text(ds.attrs[key], 0.12 * top, lab, rotation=90, va="center", ha="right", fontsize=8,
                    color="0.4")
    ax.set_xscale("log")
    ax.set_xlabel(r"$\bar\mu$")
    ax.set_ylabel(r"$\Omega_{amp}$ (periodic), $|\Omega|$ (spinning)")
    ax.set_title(title or rf"$\bar E$ = {ds.attrs.get('E')}, $\alpha$ = {ds.attrs.get('alpha')}, "
                          rf"N = {ds.attrs.get('n')} (solid: stable, dashed: unstable)")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
