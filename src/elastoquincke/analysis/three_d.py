"""Summary and regimes of a run of the three-dimensional model (``Params(motion="3d")``, models
``"full3d"`` and ``"particle3d"``; definitions in ``docs/three_d.md``, "Analysis").

:func:`summarize_3d` is the summariser of those models in :data:`~.summary.SUMMARISERS`. It reads the
3-vector series of the file (``omega``/``omega_y``/``omega_z`` = Ω, ``e_p_x``… = e_p, ``x_p``… = x_p)
and works on the **final window** W: the whole periods of the periodic state when there is one, else
the last ``window_frac`` of the run.

Regimes (in order; every one comes with a ``reason`` that gives the numbers):

* ``stationary`` — every component of Ω is stationary by :func:`~.regimes.classify` (|Ω| below the zero
  tolerance, or a well-fitted decay);
* by :func:`~.regimes.classify` of |Ω|(t):

  - |Ω| constant (``spinning`` there): ``axial-spinning`` when Ω ∥ e_p (mean |Ω̂·e_p| > 1 − ``AXIAL_TOL``:
    the sphere and its straight filament spin about the filament's axis) about a settled axis
    (spread of Ω̂ < ``DIRECTION_TOL``; else ``undecided``, the axis still turning while the bent
    filament straightens); ``spinning`` when the
    direction Ω̂ is fixed (spread < ``DIRECTION_TOL``) and not along E (rotation about a fixed axis,
    the planar steady spinning when that axis is ⊥ E); else ``whirling`` (Ω̂ = e_z, or |Ω| constant
    while Ω̂ turns: the rotating wave, steady in a frame rotating about the field axis — the electric
    torque P × E is ⊥ E, so a steady rotation about E needs the bent filament's torque);
  - |Ω| periodic (``oscillating`` there), or else Ω·n periodic (n the principal axis of Ω over the
    whole run: |Ω| has a cusp where Ω passes through 0, as in the planar beating, and its sampled
    minima scatter): ``oscillating`` when the motion is planar
    (``out_of_plane`` < ``PLANAR_TOL``: the paper's beating in a plane containing E), else
    ``oscillating-3d``;
  - |Ω| ``undecided`` (not repeating) over at least ``MIN_CYCLES`` oscillations of |Ω| in the last
    half of the run with a steady envelope (the range of |Ω| over each quarter of that half within
    ``ENVELOPE_TOL`` of the largest, no monotonic trend): ``quasi-periodic`` when a few spectral
    lines carry the signal (fraction of the power of |Ω| − mean in the ``N_LINES`` strongest peaks of
    the Hann-windowed spectrum ≥ ``LINE_POWER``), else ``irregular``; otherwise ``undecided`` with the
    reason of the classifier (e.g. "still growing: run longer");
* a plane-related state (``spinning``, ``oscillating``, ``oscillating-3d``) only once its distance
  from a plane is settled: ``out_of_plane`` at most ``OOP_FLOOR`` (planar to round-off), or equal over
  the final window (whole periods for a periodic state) and the window of the same duration before it
  within the classifier's ``period_rtol`` (periodic) or ``spin_rtol`` (spinning); else ``undecided``
  ("out of the plane still growing …: run longer"). In 3D the planar beating is a long
  transient: it leaves its plane by a factor 1.65 … 5·10⁶ per period (``docs/three_d.md``) while |Ω|
  stays periodic, to second order in the out-of-plane part, within ``period_rtol``.

:func:`classify_3d` is the same on arrays (t, Ω, e_p, x_p); the stop-when-decided rule of 3D runs
(:class:`~.stopping.StopWhenDecided3D`) is that function applied to the samples so far.

Keys: ``regime``, ``reason``, ``omega_magnitude_mean`` (mean |Ω| over W), ``omega_amplitude`` (half the
range over W of the component Ω·n that oscillates most, n the principal axis of the covariance of
Ω(t) over W: for planar beating n = ±e_x and this is the planar Ω^mag; ~0 when Ω is steady),
``period`` (of Ω·n, :func:`~.signals.periodic_state`; whirling: 2π/|⟨Ω_z⟩|, the period of the
rotation about E; NaN otherwise), ``swim_velocity``
(3 components, displacement of x_p over W / its duration; also ``swim_U_x``, ``swim_U_y``,
``swim_U_z``), ``swim_speed`` (its norm), ``out_of_plane`` (:func:`out_of_plane`), ``axial_alignment``
(mean |Ω̂·e_p| over W), ``max_inextensibility_error``, ``max_torque_residual`` (max over t and
components of |Γ^{f→p} + Γ^{elec} + Γ^{hydro}|), ``status``, ``message``, ``model``, ``t_end``,
``t_end_requested``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .regimes import SPIN_RTOL, classify
from .signals import PERIOD_RTOL, WINDOW_FRAC, last_window, local_peaks, periodic_state

__all__ = ["summarize_3d", "classify_3d", "out_of_plane", "REGIMES_3D", "AXIAL_TOL", "DIRECTION_TOL",
           "PLANAR_TOL", "OOP_FLOOR", "MIN_CYCLES", "N_LINES", "LINE_POWER", "ENVELOPE_TOL"]

NAN = math.nan

#: Regimes :func:`summarize_3d` can return.
REGIMES_3D = ("stationary", "spinning", "axial-spinning", "whirling", "oscillating", "oscillating-3d",
              "quasi-periodic", "irregular", "undecided")
#: Ω ∥ e_p when the mean |Ω̂·e_p| over the final window exceeds 1 − AXIAL_TOL.
AXIAL_TOL = 1e-3
#: Ω̂ is fixed when max |Ω̂ − mean Ω̂| over the final window is below DIRECTION_TOL.
DIRECTION_TOL = 1e-3
#: A periodic state is planar when ``out_of_plane`` is below PLANAR_TOL.
PLANAR_TOL = 1e-3
#: ``out_of_plane`` at or below OOP_FLOOR is planar to round-off: the measure is the square root of a sum
#: of O(1) terms, so its round-off is √(machine ε) ≈ 1.5e-8 (measured on a lone sphere spinning in a
#: plane). Above it, a plane-related state must have a settled ``out_of_plane``.
OOP_FLOOR = 1e-7
#: Oscillations of |Ω| in the last half of the run needed to call a non-repeating state
#: quasi-periodic or irregular.
MIN_CYCLES = 20
#: Spectral lines counted, and the power fraction they must carry for "quasi-periodic".
N_LINES = 8
LINE_POWER = 0.9
#: The range of |Ω| over each quarter of the last half of the run must agree within ENVELOPE_TOL
#: (relative), without a monotonic trend, for a non-repeating state to be called bounded.
ENVELOPE_TOL = 0.25


def _series(ds, name: str) -> np.ndarray | None:
    if name not in ds.variables:
        return None
    return np.asarray(ds[name].values, dtype=float).ravel()


def _vec(ds, names) -> np.ndarray | None:
    cols = [_series(ds, k) for k in names]
    if any(c is None for c in cols):
        return None
    return np.stack(cols, axis=1)


def _load(obj):
    """A Dataset from a Dataset, an object with ``.dataset`` (a Result) or a netCDF path."""
    import os

    if isinstance(obj, (str, os.PathLike)):
        import xarray as xr

        with xr.open_dataset(obj, engine="h5netcdf") as ds:
            return ds.load()
    return obj.dataset if hasattr(obj, "dataset") and not hasattr(obj, "data_vars") else obj


def _plain(v):
    return v.item() if isinstance(v, np.generic) else v


def _quincke_rate(attrs) -> float | None:
    """Ω_QR = κ√(Ē² − 1) (eq. non_omega_QR) from the ``E`` and ``kappa`` attributes, None without them."""
    try:
        E, k = float(_attr(attrs, "E")), float(_attr(attrs, "kappa"))
    except (TypeError, ValueError):
        return None
    return k * math.sqrt(E * E - 1.0) if E > 1.0 else 0.0


def _attr(attrs, name, default=None):
    v = attrs.get(name, default)
    if isinstance(v, bytes):
        v = v.decode()
    if isinstance(v, np.generic):
        v = v.item()
    return v


def out_of_plane(omega: np.ndarray, e_p: np.ndarray, *, rotation: bool = True) -> float:
    """How far a motion is from a motion in a plane Π containing the field axis e_z (dimensionless).

    Planar motion in Π (normal n ⊥ e_z) has e_p in Π and Ω ∥ n. With samples Ω(t), e_p(t) (rows) over
    the final window, the measure is

        min over unit n ⊥ e_z of  sqrt( ⟨|Ω × n|²⟩/⟨|Ω|²⟩ + ⟨(e_p·n)²⟩ ),

    i.e. sqrt(max(0, 1 + λ_min(B − A))) with A = ⟨Ω_⊥Ω_⊥ᵀ⟩/⟨|Ω|²⟩ and B = ⟨e_p⊥ e_p⊥ᵀ⟩ the 2×2
    moments of the components ⊥ e_z. It is 0 for planar motion (to round-off), 1 for spinning about
    a filament that lies ⊥ E (the rotation axis in the plane instead of normal to it), between 1 and
    √2 for whirling. ``rotation=False`` (or ⟨|Ω|²⟩ = 0) drops the Ω term: sqrt(max(0, λ_min(B))),
    the distance of the orientations alone from a plane containing e_z.
    """
    omega = np.asarray(omega, dtype=float).reshape(-1, 3)
    e_p = np.asarray(e_p, dtype=float).reshape(-1, 3)
    B = e_p[:, :2].T @ e_p[:, :2] / e_p.shape[0]
    w2 = float(np.mean(np.sum(omega**2, axis=1)))
    if not rotation or not w2 > 0.0:
        return float(math.sqrt(max(0.0, float(np.linalg.eigvalsh(B)[0]))))
    A = omega[:, :2].T @ omega[:, :2] / omega.shape[0] / w2
    return float(math.sqrt(max(0.0, 1.0 + float(np.linalg.eigvalsh(B - A)[0]))))


def _principal_component(omega: np.ndarray) -> np.ndarray:
    """Ω·n, n the principal axis of the covariance of Ω over the samples (sign: largest |n_i| > 0)."""
    d = omega - omega.mean(axis=0)
    w, v = np.linalg.eigh(d.T @ d)
    n = v[:, -1]
    if n[np.argmax(np.abs(n))] < 0:
        n = -n
    return omega @ n


def _interp_vec(t, x, ti) -> np.ndarray:
    return np.array([np.interp(ti, t, x[:, i]) for i in range(x.shape[1])])


def _spectral_lines(t, x) -> float:
    """Fraction of the power of x − mean in its N_LINES strongest spectral peaks (±2 bins each)."""
    x = np.asarray(x, dtype=float)
    x = (x - x.mean()) * np.hanning(x.size)
    p = np.abs(np.fft.rfft(x)) ** 2
    p[0] = 0.0
    total = float(p.sum())
    if not total > 0.0:
        return 1.0
    taken = np.zeros(p.size, dtype=bool)
    work = p.copy()
    for _ in range(N_LINES):
        k = int(np.argmax(work))
        lo, hi = max(0, k - 2), min(p.size, k + 3)
        taken[lo:hi] = True
        work[lo:hi] = 0.0
    return float(p[taken].sum() / total)


def _non_repeating(t, mag, reason: str) -> tuple[str, str] | None:
    """quasi-periodic / irregular for a bounded, non-repeating |Ω| (module docstring), else None."""
    if reason.startswith(("run ", "too few samples")):
        return None
    half = t >= t[0] + 0.5 * (t[-1] - t[0])
    th, xh = t[half], mag[half]
    n_peaks = int(local_peaks(th, xh, "max").t.size)
    if n_peaks < MIN_CYCLES:
        return None
    ranges = np.array([np.ptp(xh[i]) for i in np.array_split(np.arange(th.size), 4)])
    d = np.diff(ranges)
    if not (ranges.min() > 0 and np.ptp(ranges) <= ENVELOPE_TOL * ranges.max()) or np.all(d > 0) \
            or np.all(d < 0):
        return None  # envelope still changing (growing or decaying): undecided
    frac = _spectral_lines(th, xh)
    what = (f"|Omega| bounded (range steady to {np.ptp(ranges) / ranges.max():.2g} over the quarters of the "
            f"last half of the run, no trend) and not repeating over {n_peaks} oscillations; "
            f"{frac:.3f} of its spectral power in the {N_LINES} strongest lines")
    if frac >= LINE_POWER:
        return "quasi-periodic", what + f" (>= {LINE_POWER:g})"
    return "irregular", what + f" (< {LINE_POWER:g})"


def summarize_3d(ds_or_path, *, window_frac: float = WINDOW_FRAC, **classify_options: Any) -> dict:
    """Summary dict of a run of the 3D model (keys and regimes in the module docstring)."""
    ds = _load(ds_or_path)
    attrs = dict(ds.attrs)
    status = str(_attr(attrs, "status", "completed"))
    message = str(_attr(attrs, "message", ""))
    t_req = _attr(attrs, "t_end")
    omega = _vec(ds, ("omega", "omega_y", "omega_z"))
    e_p = _vec(ds, ("e_p_x", "e_p_y", "e_p_z"))
    if omega is None or e_p is None or "t" not in ds.variables:
        out = _empty(status, message, attrs, t_req)
        out["reason"] = "no Omega(t), e_p(t) 3-vectors in the dataset (not a run of the 3D model)"
        return out
    t = np.asarray(ds["t"].values, dtype=float).ravel()
    extra: dict[str, Any] = {}
    err = _series(ds, "inextensibility_error")
    if err is not None:
        fin = err[np.isfinite(err)]
        extra["max_inextensibility_error"] = float(fin.max()) if fin.size else NAN
    tq = [_vec(ds, (k, f"{k}_y", f"{k}_z")) for k in ("torque_elastic", "torque_electric", "torque_hydro")]
    if all(v is not None for v in tq):
        res = np.abs(tq[0] + tq[1] + tq[2])
        extra["max_torque_residual"] = float(np.nanmax(res)) if res.size else NAN
    return classify_3d(t, omega, e_p, _vec(ds, ("x_p", "y_p", "z_p")), status=status, message=message,
                       quincke_rate=_quincke_rate(attrs), kappa=_attr(attrs, "kappa"),
                       window_frac=window_frac, _base=_empty(status, message, attrs, t_req), _extra=extra,
                       **classify_options)


def _empty(status, message, attrs, t_req) -> dict:
    return {
        "regime": "undecided", "reason": "", "omega_magnitude_mean": NAN, "omega_amplitude": NAN,
        "period": NAN, "swim_velocity": [NAN, NAN, NAN], "swim_speed": NAN, "swim_U_x": NAN,
        "swim_U_y": NAN, "swim_U_z": NAN, "out_of_plane": NAN, "axial_alignment": NAN,
        "status": status, "message": message, "model": str(_attr(attrs, "model", "")), "t_end": NAN,
        "t_end_requested": float(t_req) if t_req is not None else NAN,
    }


def _previous_window(t, ta: float, tb: float) -> np.ndarray | None:
    """The samples of the window of the same duration just before [ta, tb], or None (run too short)."""
    t0 = 2.0 * ta - tb
    if t0 < t[0] or not tb > ta:
        return None
    prev = (t >= t0) & (t <= ta)
    return prev if int(prev.sum()) >= 2 else None


def _out_of_plane_settled(t, omega, e_p, ta, tb, oop, rtol) -> str | None:
    """None when ``oop`` (over the final window) is at most :data:`OOP_FLOOR`, or ``out_of_plane`` over
    [ta, tb] equals that over the window of the same duration just before within ``rtol`` (relative,
    plus :data:`OOP_FLOOR`; whole periods for a periodic state); else why not (a transient:
    in 3D the planar beating leaves its plane slowly — multipliers from 1.65 per period near onset,
    ``docs/three_d.md`` — while |Omega| stays periodic to second order in the out-of-plane part)."""
    if oop <= OOP_FLOOR:
        return None
    prev = _previous_window(t, ta, tb)
    if prev is None:
        return (f"out_of_plane {oop:.3g} > {OOP_FLOOR:g} and no earlier window as long as the final one "
                "to see whether it is settled: run longer")
    now = (t >= ta) & (t <= tb)
    oop, before = out_of_plane(omega[now], e_p[now]), out_of_plane(omega[prev], e_p[prev])
    if abs(oop - before) <= rtol * max(oop, before) + OOP_FLOOR:
        return None
    what = "growing" if oop > before else "decaying"
    return (f"out of the plane still {what}: out_of_plane {before:.3g} -> {oop:.3g} over the two last "
            f"windows of {tb - ta:.4g} (change above {rtol:g} relative): run longer")


def classify_3d(t, omega, e_p, x_p=None, *, status: str = "completed", message: str = "",
                quincke_rate: float | None = None, kappa: float | None = None,
                window_frac: float = WINDOW_FRAC, _base: dict | None = None, _extra: dict | None = None,
                **classify_options: Any) -> dict:
    """The regime and numbers of the 3D model from its samples: t (n,), Ω and e_p (n, 3), optionally
    x_p (n, 3) for the swimming velocity — what :func:`summarize_3d` returns for a run with these
    samples (module docstring). The stop-when-decided rule of 3D runs
    (:class:`~.stopping.StopWhenDecided3D`) calls it on the samples so far."""
    t = np.asarray(t, dtype=float).ravel()
    omega = np.asarray(omega, dtype=float).reshape(-1, 3)
    e_p = np.asarray(e_p, dtype=float).reshape(-1, 3)
    out = dict(_base) if _base is not None else _empty(status, message, {}, None)
    if t.size:
        out["t_end"] = float(t[-1])
    out.update(_extra or {})
    mag = np.linalg.norm(omega, axis=1)
    kw = dict(status=status, message=message, quincke_rate=quincke_rate, kappa=kappa,
              window_frac=window_frac, **classify_options)
    comps = [classify(t, omega[:, i], **kw) for i in range(3)]
    m = classify(t, mag, **kw)
    if m.regime == "undecided" and (t.size < 2 or not np.all(np.isfinite(mag))):
        out["reason"] = m.reason
        return {k: _plain(v) for k, v in out.items()}

    # the final window W: whole periods of Ω·n when periodic, else the last window_frac
    win = last_window(t, window_frac)
    wn = _principal_component(omega[win])
    n_axis_t = _principal_component(omega)  # over the whole run, for the period search
    # periodic: |Ω| or Ω·n repeats. |Ω| has a cusp wherever Ω passes through 0 (the planar beating),
    # where the sampled minima scatter by O(Δt_save) and the test of |Ω| alone may fail on a periodic state
    mn = classify(t, n_axis_t, **kw) if m.regime in ("oscillating", "undecided") else None
    periodic = m if m.regime == "oscillating" else (mn if mn is not None and mn.regime == "oscillating"
                                                    else None)
    what = "|Omega|" if periodic is m else "Omega.n"
    ps = None
    if periodic is not None:
        pk = {k: classify_options[k] for k in ("n_periods",) if k in classify_options}
        if "period_rtol" in classify_options:
            pk["rtol"] = classify_options["period_rtol"]
        ps = periodic_state(t, n_axis_t, **pk)
        if ps.converged:
            win = (t >= ps.t_start) & (t <= ps.t_end)
            wn = _principal_component(omega[win])
            out["period"] = ps.period
    tw = t[win]
    out["omega_magnitude_mean"] = float(np.trapezoid(mag[win], tw) / (tw[-1] - tw[0])) if tw.size > 1 \
        else float(mag[win][0])
    out["omega_amplitude"] = 0.5 * float(np.ptp(wn))
    w_hat = omega[win] / np.where(mag[win] > 0, mag[win], 1.0)[:, None]
    out["axial_alignment"] = float(np.mean(np.abs(np.sum(w_hat * e_p[win], axis=1))))
    steady = m.regime == "stationary" or all(c.regime == "stationary" for c in comps)
    oop = out_of_plane(omega[win], e_p[win], rotation=not steady)
    out["out_of_plane"] = oop
    ta, tb = (ps.t_start, ps.t_end) if ps is not None and ps.converged else (tw[0], tw[-1])
    if x_p is not None and tw.size > 1 and tb > ta:  # whole periods: the exact phase times
        v = (_interp_vec(t, x_p, tb) - _interp_vec(t, x_p, ta)) / (tb - ta)
        out["swim_velocity"] = [float(c) for c in v]
        out["swim_U_x"], out["swim_U_y"], out["swim_U_z"] = (float(c) for c in v)
        out["swim_speed"] = float(np.linalg.norm(v))

    # ---- regime
    if steady:
        why = m.reason if m.regime == "stationary" else "; ".join(f"Omega_{a}: {c.reason}"
                                                               for a, c in zip("xyz", comps))
        regime, reason = "stationary", why
    elif m.regime == "spinning":
        spread = float(np.max(np.linalg.norm(w_hat - w_hat.mean(axis=0), axis=1)))
        a = out["axial_alignment"]
        if a > 1.0 - AXIAL_TOL and spread >= DIRECTION_TOL:
            regime = "undecided"
            reason = (f"|Omega| constant ({m.reason}) and Omega parallel to e_p (mean |Omega_hat . e_p| = "
                      f"{a:.6f}), but the axis still turning (spread of Omega_hat {spread:.3g} >= "
                      f"{DIRECTION_TOL:g}): run longer")
        elif a > 1.0 - AXIAL_TOL:
            regime = "axial-spinning"
            reason = (f"|Omega| constant ({m.reason}) and Omega parallel to e_p (mean |Omega_hat . e_p| = "
                      f"{a:.6f} > 1 - {AXIAL_TOL:g}) about a fixed axis (spread of Omega_hat {spread:.2g} < "
                      f"{DIRECTION_TOL:g}): spinning about the filament's axis")
        elif spread < DIRECTION_TOL and float(np.mean(np.abs(w_hat[:, 2]))) < 1.0 - DIRECTION_TOL:
            ez = float(np.mean(np.abs(w_hat[:, 2])))
            regime = "spinning"
            reason = (f"|Omega| constant ({m.reason}) about a fixed axis (spread of Omega_hat {spread:.2g} < "
                      f"{DIRECTION_TOL:g}; |Omega_hat . e_z| = {ez:.3g})")
        elif spread < DIRECTION_TOL:
            out["period"] = 2.0 * math.pi / abs(float(np.mean(omega[win][:, 2])))
            regime = "whirling"
            reason = (f"|Omega| constant ({m.reason}) about the field axis (Omega_hat = e_z to "
                      f"{DIRECTION_TOL:g}): the rotating wave, steady in a frame rotating about E")
        else:
            wz = abs(float(np.mean(omega[win][:, 2])))
            out["period"] = 2.0 * math.pi / wz if wz > 0 else NAN
            regime = "whirling"
            reason = (f"|Omega| constant ({m.reason}) while its direction turns (spread of Omega_hat "
                      f"{spread:.3g} >= {DIRECTION_TOL:g}): a rotating wave about the field axis")
    elif periodic is not None:
        if oop < PLANAR_TOL:
            regime = "oscillating"
            reason = f"{what} periodic ({periodic.reason}); planar (out_of_plane {oop:.2g} < {PLANAR_TOL:g})"
        else:
            regime = "oscillating-3d"
            reason = (f"{what} periodic ({periodic.reason}); not planar (out_of_plane {oop:.3g} >= "
                      f"{PLANAR_TOL:g})")
    else:
        nr = _non_repeating(t, mag, m.reason) if status == "completed" else None
        regime, reason = nr if nr is not None else ("undecided", m.reason)
    if regime in ("spinning", "oscillating", "oscillating-3d"):  # the plane-related states: settled?
        rtol = (classify_options.get("spin_rtol", SPIN_RTOL) if regime == "spinning"
                else classify_options.get("period_rtol", PERIOD_RTOL))
        wa, wb = ta, tb
        if regime != "spinning" and not (ps is not None and ps.converged):
            pd = periodic.details.get("periodic", {})  # whole periods of |Ω| (or Ω·n): no phase bias
            wa, wb = float(pd.get("t_start", ta)), float(pd.get("t_end", tb))
        why = _out_of_plane_settled(t, omega, e_p, wa, wb, oop, rtol)
        if why is not None:
            c = periodic if regime != "spinning" else m
            regime, reason = "undecided", f"{what if regime != 'spinning' else '|Omega|'} {c.regime} " \
                f"({c.reason}) but {why}"
    out["regime"], out["reason"] = regime, reason
    if regime == "undecided":  # nothing settled to measure (as the planar summary)
        out["omega_magnitude_mean"] = out["omega_amplitude"] = out["swim_speed"] = NAN
        out["swim_U_x"] = out["swim_U_y"] = out["swim_U_z"] = NAN
        out["swim_velocity"] = [NAN, NAN, NAN]
    return {k: _plain(v) for k, v in out.items()}
