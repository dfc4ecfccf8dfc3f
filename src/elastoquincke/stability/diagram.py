r"""Branches of the full model versus μ̄ as one dataset, simulation points, and the bifurcation diagram.

* stationary branch — the straight state exists for every μ̄; its leading eigenvalue (exact, lab-frame
  DAE) on a logarithmic μ̄ grid, stable where σ_r < 0; μ̄_cri1 (Hopf) marked;
* spinning branch — relative equilibria continued from the largest μ̄ down through the fold
  (:func:`.spinning.spinning_branch`), |Ω| with stability;
* periodic branch — limit cycles of the simulator's step map continued from a cycle found by a
  simulation (:mod:`.periodic`), amplitude (max Ω − min Ω)/2 with stability (Floquet multipliers);
* simulation points — runs of :func:`elastoquincke.simulate` from the paper's initial condition
  (eq. bp_perturb), classified by the shared analysis layer (:mod:`elastoquincke.analysis`).

:func:`branches_dataset` collects them in an ``xarray.Dataset`` (one dimension per branch,
``<branch>_point``; special points as attributes) that
:func:`elastoquincke.figures.branches.plot_diagram` draws.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..params import Numerics, Params
from . import linear, periodic, spinning

__all__ = ["stationary_branch", "spinning_rows", "periodic_rows", "simulate_point", "branches_dataset",
           "BRANCHES"]

BRANCHES = ("stationary", "spinning", "periodic")


def stationary_branch(E: float, alpha: float, mus, n: int = 101, **kw) -> dict:
    """Leading eigenvalue of the stationary state at each μ̄ (exact), and μ̄_cri1."""
    rows = []
    for mu in mus:
        sig, _ = linear.leading_eigenvalue(Params(E=E, mu=float(mu), alpha=alpha, **kw), n)
        rows.append({"mu": float(mu), "sigma_r": sig.real, "sigma_i": abs(sig.imag), "stable": sig.real < 0,
                     "omega": 0.0})
    return {"rows": rows, "mu_cri1": linear.critical_mu1(E, alpha, n, **kw)}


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


def simulate_point(E: float, alpha: float, mu: float, n: int = 101, dt: float = 5e-3, t_end: float = 1500.0,  # noqa: N803
                   save_every: float | None = None, **kw) -> dict:
    """One run of :func:`elastoquincke.simulate` (the paper's scheme, from eq. bp_perturb), classified by
    the shared analysis (:func:`elastoquincke.analysis.summary.summarize`): regime, Ω amplitude
    (oscillating) or |mean Ω| (spinning, stationary), period; ``state`` is the final state."""
    from ..simulation import simulate

    save = 10 * dt if save_every is None else save_every
    p = Params(E=E, mu=mu, alpha=alpha, **kw)
    t0 = time.perf_counter()
    res = simulate(p, Numerics(n=n, dt=dt, t_end=t_end, save_every=save, shape_every=t_end, scheme="paper"))
    s = res.summary()
    regime = s["regime"]
    value = s["omega_amplitude"] if regime == "oscillating" else abs(s["omega_mean"])
    return {"mu": mu, "regime": regime, "omega": value, "omega_mean": s["omega_mean"], "period": s["period"],
            "reason": s["reason"], "t_end": t_end, "n": n, "dt": dt, "wall_s": time.perf_counter() - t0,
            "state": res.state}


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
