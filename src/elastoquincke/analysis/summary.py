"""One-dictionary summary of a result Dataset (the contract of ``docs/conventions.md``).

:func:`summarize` accepts an ``xarray.Dataset``, anything with a ``.dataset`` attribute (a
``Result``) or the path of a netCDF file, and returns plain Python values: floats (NaN where a
quantity cannot be defined — never a made-up number), ints and strings. :func:`summary_to_json`
turns NaN into ``None`` for JSON.

It is the one summary of a run, whoever asks (``Result.summary()``, the sweep, the CLI): it picks
the summariser of the dataset's ``model`` attribute from :data:`SUMMARISERS` —
``"full"`` (also when the attribute is missing) and ``"particle"``: :func:`summarize_planar`;
``"minimal"``: :func:`summarize_minimal`; ``"prescribed"``: :func:`summarize_prescribed`;
``"full3d"`` and ``"particle3d"`` (the 3D model): :func:`~.three_d.summarize_3d`.

Keys of :func:`summarize_planar` (definitions in ``docs/analysis.md``):

* ``regime``, ``reason`` — :func:`~.regimes.classify` on ``omega``;
* ``omega_amplitude`` Ω^mag — oscillating: (max Ω - min Ω)/2 over the last whole periods;
  spinning: |mean Ω| over the last window; stationary: max |Ω| over the last window (≈ 0, the
  measured residual); undecided: NaN;
* ``omega_mean`` — mean Ω over the same whole periods / last window (NaN when undecided);
* ``period`` — period of the oscillating state (NaN otherwise);
* ``growth_rate``, ``growth_rate_stderr``, ``frequency`` — σ_r, its standard error and σ_i of the
  linear phase (:func:`~.signals.fit_growth_rate`, κ from the attributes, ``growth_options`` override;
  also for undecided runs, e.g. "still growing"; NaN for blown-up runs), with
  ``growth_fit_t_start``, ``growth_fit_t_end``, ``growth_fit_points``, ``growth_fit_method``;
* ``swim_speed`` 𝒰 with ``swim_U_y``, ``swim_U_z`` (:func:`~.swimming.swim_speed`);
* ``max_inextensibility_error`` (full model), ``max_torque_residual`` = max |Γ^{f→p} + Γ^{elec} +
  Γ^{hydro}| and ``opposite_sign_fraction`` (Fig. 9b; over the whole periods when oscillating, else
  the whole run) when the torques exist, ``omega1_amplitude`` (minimal model, the Ω^mag definition
  applied to ``omega1`` over the same window);
* ``status``, ``message``, ``model``, ``t_end`` (last time reached), ``t_end_requested``.

:func:`summarize_minimal` adds ``omega_magnitude`` and ``omega1_magnitude``: max |Ω| and max |Ω₁|
over the last 10 % of the run (the Ω^mag of Fig. 16a, which is |Ω| when spinning).
:func:`summarize_prescribed` gives, besides ``status``, ``message``, ``model``, ``t_end`` and
``max_inextensibility_error``, ``<name>_amplitude`` (half of max - min) and ``<name>_mean`` of each
time series over the last whole period 2π/σ_i of the prescribed motion (NaN for a shorter run).
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from .regimes import classify
from .signals import (
    WINDOW_FRAC,
    _extremes_between,
    fit_growth_rate,
    last_window,
    local_peaks,
    mean_between,
    periodic_state,
)
from .swimming import swim_speed
from .three_d import summarize_3d
from .torques import torque_balance

__all__ = ["summarize", "summarize_planar", "summarize_minimal", "summarize_prescribed", "SUMMARISERS",
           "summary_to_json", "load_dataset", "quincke_rate_from_attrs"]

NAN = math.nan


def load_dataset(obj):
    """An ``xarray.Dataset`` from a Dataset, an object with ``.dataset`` or a netCDF path (h5netcdf)."""
    import xarray as xr

    if isinstance(obj, xr.Dataset):
        return obj
    if isinstance(obj, (str, os.PathLike)):
        with xr.open_dataset(obj, engine="h5netcdf") as ds:
            return ds.load()
    if hasattr(obj, "dataset"):
        return obj.dataset
    raise TypeError(f"expected an xarray.Dataset, a Result or a netCDF path, got {type(obj).__name__}")


def _attr_float(attrs: dict, name: str) -> float | None:
    v = attrs.get(name)
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _attr_str(attrs: dict, name: str, default: str = "") -> str:
    v = attrs.get(name, default)
    if isinstance(v, bytes):
        v = v.decode()
    return str(v)


def quincke_rate_from_attrs(attrs: dict) -> float | None:
    """Ω_QR = κ √(Ē² - 1) for Ē > 1, else 0 (eq. non_omega_QR), from the ``E`` and ``kappa`` (or
    ``R``, ``S``) attributes; ``None`` when they are missing."""
    q = _attr_float(attrs, "quincke_rate")
    if q is not None:
        return q
    E = _attr_float(attrs, "E")
    kappa = _attr_float(attrs, "kappa")
    if kappa is None:
        R, S = _attr_float(attrs, "R"), _attr_float(attrs, "S")
        if R is not None and S is not None:
            kappa = (R + 2.0) / (S + 2.0)
    if E is None or kappa is None:
        return None
    return kappa * math.sqrt(E * E - 1.0) if E > 1.0 else 0.0


def _kappa(attrs: dict) -> float | None:
    k = _attr_float(attrs, "kappa")
    if k is None:
        R, S = _attr_float(attrs, "R"), _attr_float(attrs, "S")
        if R is not None and S is not None:
            k = (R + 2.0) / (S + 2.0)
    return k


def _series(ds, name: str) -> np.ndarray | None:
    if name not in ds.variables:
        return None
    return np.asarray(ds[name].values, dtype=float).ravel()


def _amplitude_for(regime: str, t, x, ps, window_frac: float) -> tuple[float, float]:
    """(amplitude, mean) of x by regime: the Ω^mag definitions of the module docstring.

    Oscillating: over the whole periods [ps.t_start, ps.t_end] of Ω (parabola-refined extremes).
    """
    if regime == "oscillating":
        if ps is None or not ps.converged:
            return NAN, NAN
        hi, lo = _extremes_between(t, x, local_peaks(t, x, "max"), local_peaks(t, x, "min"),
                                   ps.t_start, ps.t_end)
        return 0.5 * (hi - lo), mean_between(t, x, ps.t_start, ps.t_end)
    win = last_window(t, window_frac)
    tw, xw = t[win], x[win]
    m = mean_between(tw, xw, tw[0], tw[-1]) if tw.size >= 2 else float(xw[0])
    if regime == "spinning":
        return abs(m), m
    if regime == "stationary":
        return float(np.max(np.abs(xw))), m
    return NAN, NAN


def summarize(ds_or_path, **options: Any) -> dict:
    """The summary dict of a run, by its ``model`` attribute (:data:`SUMMARISERS`; module docstring).

    Keywords go to the model's summariser.
    """
    ds = load_dataset(ds_or_path)
    model = _attr_str(ds.attrs, "model", "full") or "full"
    try:
        summariser = SUMMARISERS[model]
    except KeyError:
        raise ValueError(f"no summary for model {model!r}; known models: {', '.join(SUMMARISERS)}") from None
    return summariser(ds, **options)


def summarize_planar(ds_or_path, *, window_frac: float = WINDOW_FRAC, growth_options: dict | None = None,
                     **classify_options: Any) -> dict:
    """Summary dict of a run of the planar sphere(–filament) model (keys in the module docstring).

    ``growth_options`` go to :func:`~.signals.fit_growth_rate` (e.g. ``t_skip`` for a fast lone-sphere
    growth that is over before the default 10/κ); extra keywords go to :func:`~.regimes.classify`.
    """
    ds = load_dataset(ds_or_path)
    attrs = dict(ds.attrs)
    status = _attr_str(attrs, "status", "completed")
    message = _attr_str(attrs, "message", "")
    out: dict[str, Any] = {
        "regime": "undecided",
        "reason": "",
        "omega_amplitude": NAN,
        "omega_mean": NAN,
        "period": NAN,
        "growth_rate": NAN,
        "growth_rate_stderr": NAN,
        "frequency": NAN,
        "growth_fit_t_start": NAN,
        "growth_fit_t_end": NAN,
        "growth_fit_points": 0,
        "growth_fit_method": "none",
        "swim_speed": NAN,
        "swim_U_y": NAN,
        "swim_U_z": NAN,
        "status": status,
        "message": message,
        "model": _attr_str(attrs, "model", ""),
        "t_end": NAN,
        "t_end_requested": _attr_float(attrs, "t_end") if _attr_float(attrs, "t_end") is not None else NAN,
    }
    omega = _series(ds, "omega")
    if omega is None or "t" not in ds.variables:
        out["reason"] = "no omega(t) in the dataset"
        return out
    t = np.asarray(ds["t"].values, dtype=float).ravel()
    if t.size:
        out["t_end"] = float(t[-1])
    kappa = _kappa(attrs)
    qr = quincke_rate_from_attrs(attrs)

    cls = classify(t, omega, status=status, message=message, quincke_rate=qr, kappa=kappa,
                   window_frac=window_frac, **classify_options)
    out["regime"], out["reason"] = cls.regime, cls.reason
    regime = cls.regime

    # ---- amplitude, mean, period
    ps = None
    if regime == "oscillating":
        n_periods = classify_options.get("n_periods")
        rtol = classify_options.get("period_rtol")
        kw = {k: v for k, v in (("n_periods", n_periods), ("rtol", rtol)) if v is not None}
        ps = periodic_state(t, omega, **kw)
        out["omega_amplitude"], out["omega_mean"], out["period"] = ps.amplitude, ps.mean, ps.period
    elif regime in ("spinning", "stationary"):
        out["omega_amplitude"], out["omega_mean"] = _amplitude_for(regime, t, omega, None, window_frac)

    # ---- growth rate of the linear phase
    if status != "blown_up" and t.size >= 5:
        gopts = {"kappa": kappa, "window_frac": window_frac, **(growth_options or {})}
        gf = fit_growth_rate(t, omega, **gopts)
        out.update(growth_rate=gf.rate, growth_rate_stderr=gf.stderr, frequency=gf.frequency,
                   growth_fit_t_start=gf.t_start, growth_fit_t_end=gf.t_end, growth_fit_points=gf.n_points,
                   growth_fit_method=gf.method)

    # ---- swimming speed
    y, z = _series(ds, "y_p"), _series(ds, "z_p")
    if y is not None and z is not None and regime != "undecided":
        sw = swim_speed(t, y, z, omega, regime=regime,
                        phase_times=ps.phase_times if ps is not None else None, window_frac=window_frac)
        out.update(swim_speed=sw.speed, swim_U_y=sw.U_y, swim_U_z=sw.U_z)

    # ---- optional variables
    err = _series(ds, "inextensibility_error")
    if err is not None:
        fin = err[np.isfinite(err)]
        out["max_inextensibility_error"] = float(fin.max()) if fin.size else NAN
    tq = [_series(ds, k) for k in ("torque_elastic", "torque_electric", "torque_hydro")]
    if all(v is not None for v in tq):
        tb_all = torque_balance(t, *tq)
        out["max_torque_residual"] = tb_all.max_abs_residual
        out["max_relative_torque_residual"] = tb_all.max_relative_residual
        if ps is not None:
            out["opposite_sign_fraction"] = torque_balance(t, *tq, t_start=ps.t_start,
                                                           t_end=ps.t_end).opposite_sign_fraction
        else:
            out["opposite_sign_fraction"] = tb_all.opposite_sign_fraction
    om1 = _series(ds, "omega1")
    if om1 is not None:
        if regime == "undecided" or not np.all(np.isfinite(om1)):
            out["omega1_amplitude"] = NAN
        else:
            out["omega1_amplitude"] = _amplitude_for(regime, t, om1, ps, window_frac)[0]
    return {k: _plain(v) for k, v in out.items()}


def summarize_minimal(ds_or_path, **options: Any) -> dict:
    """Summary dict of a run of the two-rod minimal model (§5): :func:`summarize_planar` (keywords
    pass through) plus ``omega_magnitude`` and ``omega1_magnitude`` (module docstring)."""
    ds = load_dataset(ds_or_path)
    out = summarize_planar(ds, **options)
    t = np.asarray(ds["t"].values, dtype=float).ravel() if "t" in ds.variables else np.empty(0)
    win = last_window(t, 0.1, min_samples=1)
    for name in ("omega", "omega1"):
        x = _series(ds, name)
        ok = x is not None and t.size > 0
        out[f"{name}_magnitude"] = float(np.max(np.abs(x[win]))) if ok else NAN
    return out


def summarize_prescribed(ds_or_path, **_options: Any) -> dict:
    """Summary dict of a prescribed-oscillation run (§4.2, Table 1; keys in the module docstring)."""
    ds = load_dataset(ds_or_path)
    attrs = dict(ds.attrs)
    out: dict[str, Any] = {
        "status": _attr_str(attrs, "status", "completed"),
        "message": _attr_str(attrs, "message", ""),
        "model": _attr_str(attrs, "model", ""),
        "t_end": NAN,
        "t_end_requested": _attr_float(attrs, "t_end") if _attr_float(attrs, "t_end") is not None else NAN,
    }
    t = np.asarray(ds["t"].values, dtype=float).ravel() if "t" in ds.variables else np.empty(0)
    if t.size:
        out["t_end"] = float(t[-1])
    sigma_i = _attr_float(attrs, "sigma_i")
    period = 2.0 * math.pi / sigma_i if sigma_i else NAN
    whole = t.size >= 2 and math.isfinite(period) and t[-1] - period >= t[0]
    ta, tb = (float(t[-1] - period), float(t[-1])) if whole else (NAN, NAN)
    for name, var in ds.data_vars.items():
        if var.dims != ("t",):
            continue
        x = np.asarray(var.values, dtype=float)
        if name == "inextensibility_error":
            fin = x[np.isfinite(x)]
            out["max_inextensibility_error"] = float(fin.max()) if fin.size else NAN
            continue
        if not whole:
            out[f"{name}_amplitude"], out[f"{name}_mean"] = NAN, NAN
            continue
        inner = (t >= ta) & (t <= tb)
        out[f"{name}_amplitude"] = 0.5 * float(np.max(x[inner]) - np.min(x[inner]))
        out[f"{name}_mean"] = mean_between(t, x, ta, tb)
    return {k: _plain(v) for k, v in out.items()}


#: model attribute → summariser (:func:`summarize` dispatches on it). A new model registers here.
SUMMARISERS = {
    "full": summarize_planar,
    "particle": summarize_planar,
    "minimal": summarize_minimal,
    "prescribed": summarize_prescribed,
    "full3d": summarize_3d,  # the three-dimensional model (Params(motion="3d")), analysis/three_d.py
    "particle3d": summarize_3d,
    "multi3d": summarize_3d,  # several filaments in 3D (Params.clamps); the sphere's series are the same
}


def _plain(v):
    """numpy scalars to Python scalars."""
    if isinstance(v, np.generic):
        return v.item()
    return v


def summary_to_json(summary: dict) -> dict:
    """A copy of ``summary`` that ``json.dumps`` accepts strictly: NaN and ±inf become ``None``."""
    out = {}
    for k, v in summary.items():
        v = _plain(v)
        if isinstance(v, float) and not math.isfinite(v):
            v = None
        elif isinstance(v, dict):
            v = summary_to_json(v)
        elif isinstance(v, (list, tuple)):  # e.g. the 3D swim_velocity
            v = [None if isinstance(x, float) and not math.isfinite(x) else _plain(x) for x in v]
        out[k] = v
    return out
