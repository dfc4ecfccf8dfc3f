"""Studies made of several minimal-model runs: the regime reached from an initial state, the growth
rate fitted from a simulation (Fig. 16b symbols) and the points of Fig. 16a (:func:`compute_diagram`).

The μ̆_cri2 bisection is :func:`elastoquincke.thresholds.find_mu_cri2`; the drawing of Fig. 16 is
:mod:`elastoquincke.figures.fig16`.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import xarray as xr

from .._version import __version__
from ..params import Params
from .analysis import _window, classify_minimal, fit_linear_mode
from .run import simulate_minimal

__all__ = [
    "recommended_t_end",
    "regime_at",
    "simulated_growth_rate",
    "diagram_point",
    "compute_diagram",
    "diagram_dataset",
]


def recommended_t_end(params: Params, base: float = 4000.0, cap: float = 40000.0) -> float:
    """A run length that lets the oscillation saturate: max(base, 30/|σ_r|), at most ``cap``."""
    from ..theory.minimal_lsa import leading_growth_rate

    sr = abs(leading_growth_rate(params).real)
    return float(min(cap, max(base, 30.0 / sr if sr > 0 else cap)))


def regime_at(params: Params, *, t_end: float = 6000.0, initial: Any = None, **kw) -> str:
    """Regime reached from ``initial`` (default: the paper's initial state), by :func:`classify_minimal`
    on the final 10 % (spinning vs oscillating is unambiguous there: Ω₁ → 0 or not)."""
    res = simulate_minimal(params, t_end=t_end, initial=initial, save_every=kw.pop("save_every", 0.1), **kw)
    return classify_minimal(res.dataset)[0]


def simulated_growth_rate(
    params: Params, *, eps_P: float = 1e-6, periods: float = 25.0, t_relax: float | None = None
) -> dict[str, float]:
    """Simulate from a tiny kick and fit σ over ``periods`` oscillation periods after the dipole
    transient (t_relax, default 30/κ)."""
    from ..theory.minimal_lsa import leading_growth_rate

    s = leading_growth_rate(params)
    T = 2 * math.pi / s.imag if s.imag > 0 else 50.0
    t0 = 30.0 / params.kappa if t_relax is None else t_relax
    res = simulate_minimal(params, t_end=t0 + periods * T, eps_P=eps_P, save_every=min(0.05, T / 200))
    fit = fit_linear_mode(res.dataset, t_start=t0)
    fit.update(mu=params.mu, lsa_sigma_r=s.real, lsa_sigma_i=s.imag)
    return fit


def diagram_point(
    E: float,
    alpha: float,
    mu: float,
    *,
    t_end: float | None = None,
    initial: Any = None,
    method: str = "LSODA",
    stop: str | None = None,
    **kw,
) -> dict[str, Any]:
    """One point of Fig. 16a: regime and the magnitudes Ω^mag, Ω₁^mag (max |·| over the last 10 %).

    Default LSODA at rtol = atol = 1e-10: on stationary and spinning points it needs 4–5× fewer
    evaluations than DOP853 (it switches to BDF once the state settles), and the cycle amplitude is
    still right to 4e-9 and the spinning Ω to 2e-10 (docs/minimal.md), ample for a diagram;
    :func:`compute_diagram` picks per point (``_diagram_method``).

    ``stop`` (``MinimalNumerics.stop``; default ``"decided"`` from the paper's initial state,
    ``"t_end"`` from any other, see :func:`elastoquincke.thresholds.find_mu_cri2`): the run ends once
    the shared classifier has decided its regime — a diagram needs the regime and Ω^mag, not the
    whole series. Measured at
    (1.5, 0.3) against full runs of ``recommended_t_end``: the same regimes at μ̆ = 1500 … 6000,
    Ω^mag and Ω₁^mag within 6e-4 at μ̆ = 2600 (just above μ̆_cri1, the slowest approach to the
    cycle), ≤ 3e-6 elsewhere, 2–5× less CPU time; a stationary point's Ω^mag is then ~1e-6 (the
    zero tolerance) instead of ~1e-17 — zero on the diagram either way."""
    p = Params(E=E, mu=mu, alpha=alpha, **kw)
    te = recommended_t_end(p) if t_end is None else t_end
    cpu0 = time.process_time()
    if stop is None:
        stop = "decided" if initial is None or (isinstance(initial, str) and initial == "paper") else "t_end"
    res = simulate_minimal(p, t_end=te, save_every=0.1, initial=initial, method=method, stop=stop)
    out_method = method
    w = _window(res.dataset, 0.1)
    regime, reason = classify_minimal(res.dataset)
    return {
        "mu": mu,
        "regime": regime,
        "reason": reason,
        "t_end": te,
        "t_reached": float(res.dataset["t"].values[-1]),
        "omega_magnitude": float(np.max(np.abs(w["omega"].values))),
        "omega1_magnitude": float(np.max(np.abs(w["omega1"].values))),
        "omega_mean": float(w["omega"].mean()),
        "method": out_method,
        "wall_time": res.wall_time,
        "cpu_time": time.process_time() - cpu0,
    }


def _diagram_method(p: Params) -> str:
    """Integrator for one diagram point, by measured CPU time (docs/minimal.md, §4): LSODA where the
    run settles on a fixed point of the reduced system — fast decay to the stationary state
    (σ_r < −0.01) or a spinning state exists (μ̆ > μ̆_sn; 4× cheaper there) — else DOP853, which is
    1.6× cheaper on the slowly growing small oscillations just above μ̆_cri1."""
    from ..theory.minimal_lsa import leading_growth_rate, spinning_state

    if leading_growth_rate(p).real < -0.01 or spinning_state(p) is not None:
        return "LSODA"
    return "DOP853"


def _diagram_worker(args):
    E, alpha, mu, fast, kw = args
    p = Params(E=E, mu=mu, alpha=alpha, **kw)
    te = recommended_t_end(p, base=3000.0 if fast else 5000.0, cap=12000.0 if fast else 40000.0)
    return diagram_point(E, alpha, mu, t_end=te, method=_diagram_method(p), **kw)


def compute_diagram(
    E: float, alpha: float, mus, *, fast: bool = False, workers: int = 2, progress: bool = True, **kw
) -> tuple[list[dict[str, Any]], float]:
    """Run :func:`diagram_point` for every μ̆ (in parallel processes, tqdm progress on stderr)."""
    import sys
    from concurrent.futures import ProcessPoolExecutor

    from tqdm import tqdm

    mus = [float(m) for m in mus]
    jobs = [(E, alpha, m, fast, kw) for m in mus]
    t0 = time.perf_counter()
    bar = tqdm(total=len(jobs), desc="minimal diagram", file=sys.stderr, disable=not progress)
    if workers == 1:
        out = []
        for j in jobs:
            out.append(_diagram_worker(j))
            bar.update()
    else:
        with ProcessPoolExecutor(max_workers=workers) as ex:
            futs = [ex.submit(_diagram_worker, j) for j in jobs]
            for f in futs:
                f.add_done_callback(lambda _f: bar.update())
            out = [f.result() for f in futs]
    bar.close()
    return out, time.perf_counter() - t0


def diagram_dataset(E: float, alpha: float, points: list[dict[str, Any]], **kw) -> xr.Dataset:
    """The points of Fig. 16a as a Dataset on dimension ``mu``."""
    mu = np.array([p["mu"] for p in points])
    meta = lambda ln: {"units": "1", "long_name": ln}  # noqa: E731
    ds = xr.Dataset(
        {
            "omega_magnitude": ("mu", [p["omega_magnitude"] for p in points], meta("max |Omega|, last 10 %")),
            "omega1_magnitude": (
                "mu",
                [p["omega1_magnitude"] for p in points],
                meta("max |Omega1|, last 10 %"),
            ),
            "omega_mean": ("mu", [p["omega_mean"] for p in points], meta("mean Omega, last 10 %")),
            "t_end": ("mu", [p["t_end"] for p in points], meta("run length")),
            "t_reached": (
                "mu",
                [p.get("t_reached", p["t_end"]) for p in points],
                meta("time reached (earlier than t_end when the run stopped when decided)"),
            ),
            "regime": ("mu", np.array([p["regime"] for p in points], dtype=str)),
        },
        coords={"mu": ("mu", mu, meta("EEV number of the minimal model"))},
        attrs={
            "E": E,
            "alpha": alpha,
            "model": "minimal",
            "elastoquincke_version": __version__,
            **{k: v for k, v in kw.items()},
        },
    )
    return ds
