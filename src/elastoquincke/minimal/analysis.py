"""Analysis of a minimal-model run, through the shared :mod:`elastoquincke.analysis` layer.

* :func:`summarize_minimal` — :func:`elastoquincke.analysis.summarize_minimal` (re-exported): the
  planar summary (regime, Ω^mag, period, growth rate, swim speed, ``omega1_amplitude`` …) plus the
  magnitudes of Fig. 16a; :func:`elastoquincke.analysis.summarize` picks it for a dataset with
  ``model="minimal"``, so it is what ``Result.summary()`` of a minimal run returns and what a sweep
  stores for a minimal point;
* :func:`classify_minimal` — the regime and reason of that summary (one classifier for every model);
* :func:`cycle_metrics` — precise period and amplitudes of a converged oscillation (integrator and
  Hopf comparisons, the period scaling at μ̆_cri2);
* :func:`fit_linear_mode` — σ_r and σ_i from the peaks of Ω in a given window of the linear phase
  (Fig. 16b symbols).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ..analysis import local_peaks, summarize, summarize_minimal

__all__ = ["summarize_minimal", "classify_minimal", "cycle_metrics", "fit_linear_mode"]


def _window(ds: xr.Dataset, frac: float) -> xr.Dataset:
    t = ds["t"].values
    return ds.sel(t=slice(t[-1] - frac * (t[-1] - t[0]), None))


def classify_minimal(ds: xr.Dataset) -> tuple[str, str]:
    """``(regime, reason)`` of a minimal run: those of its summary (:func:`summarize_minimal`), i.e. of
    :func:`elastoquincke.analysis.classify` on Ω(t) — stationary, oscillating (wiggling), spinning
    (Ω constant; Ω₁ → 0 follows) or undecided with a reason."""
    s = summarize(ds)
    return s["regime"], s["reason"]


def _upward_crossings(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Times where x crosses zero upwards, by cubic interpolation through 4 samples."""
    i = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    i = i[(i >= 1) & (i + 2 < x.size)]
    out = []
    for j in i:
        tt, xx = t[j - 1 : j + 3], x[j - 1 : j + 3]
        coef = np.polyfit(tt - tt[1], xx, 3)
        roots = np.roots(coef)
        h = tt[2] - tt[1]
        r = [z.real for z in roots if abs(z.imag) < 1e-12 and -1e-12 <= z.real <= h + 1e-12]
        out.append(tt[1] + (r[0] if r else h * (-xx[1] / (xx[2] - xx[1]))))
    return np.array(out)


def cycle_metrics(ds: xr.Dataset, *, frac: float = 0.25, variable: str = "theta1") -> dict[str, float]:
    """Period and amplitudes of a (converged) oscillation over the final ``frac`` of the run.

    Period: mean spacing of the upward zero crossings of ``variable − mean`` (θ₁ by default: it
    oscillates about 0 on the symmetric limit cycle), located by cubic interpolation; amplitudes:
    half the difference of the mean parabola-refined maxima and minima
    (:func:`elastoquincke.analysis.local_peaks`) of Ω, Ω₁, θ, θ₁ between the first and last crossing
    (whole periods), and their means over those periods. Intended for precise comparisons
    (integrators, the Hopf fit, the period scaling); for classification use :func:`summarize_minimal`.
    """
    w = _window(ds, frac)
    t = w["t"].values
    x = w[variable].values
    tc = _upward_crossings(t, x - x.mean())
    out = {
        "period": float(np.mean(np.diff(tc))) if tc.size >= 2 else math.nan,
        "period_spread": float(np.ptp(np.diff(tc))) if tc.size >= 3 else math.nan,
        "n_periods": int(max(tc.size - 1, 0)),
    }
    sel = (t >= tc[0]) & (t <= tc[-1]) if tc.size >= 2 else np.ones(t.size, bool)
    for name in ("omega", "omega1", "theta", "theta1"):
        v = w[name].values[sel]
        ts = t[sel]
        hi = local_peaks(ts, v, "max").value if v.size >= 3 else np.zeros(0)
        lo = local_peaks(ts, v, "min").value if v.size >= 3 else np.zeros(0)
        out[f"{name}_amplitude"] = 0.5 * float(np.mean(hi) - np.mean(lo)) if hi.size and lo.size else 0.0
        out[f"{name}_mean"] = float(v.mean()) if v.size else math.nan
    return out


def fit_linear_mode(
    ds: xr.Dataset, *, t_start: float, t_stop: float | None = None, variable: str = "omega"
) -> dict[str, float]:
    """σ_r and σ_i from the parabola-refined positive maxima of ``variable`` in [t_start, t_stop].

    In the linear phase Ω(t) = Re(A e^{σt}) exactly (the neutral and the dipole modes do not enter Ω),
    so successive maxima (:func:`elastoquincke.analysis.local_peaks`) are spaced by 2π/σ_i and their
    ratio is e^{σ_r 2π/σ_i}: σ_r is the slope of log(max) against the maximum's time (least squares)
    and σ_i = 2π/(mean spacing). Unlike :func:`elastoquincke.analysis.growth_rate`, which finds the
    linear phase itself, the window is given (it starts after the dipole transient).
    """
    t = ds["t"].values
    x = ds[variable].values
    sel = (t >= t_start) & (t <= (t[-1] if t_stop is None else t_stop))
    t, x = t[sel], x[sel]
    pk = local_peaks(t, x, "max") if t.size >= 3 else None
    if pk is not None:
        pk = pk.select(pk.value > 0)
    if pk is None or len(pk) < 3:
        return {"sigma_r": math.nan, "sigma_i": math.nan, "n_peaks": 0 if pk is None else len(pk)}
    tp, vp = pk.t, pk.value
    slope = np.polyfit(tp, np.log(vp), 1)[0]
    return {
        "sigma_r": float(slope),
        "sigma_i": float(2 * math.pi / np.mean(np.diff(tp))),
        "n_peaks": len(pk),
        "t_first": float(tp[0]),
        "t_last": float(tp[-1]),
    }
