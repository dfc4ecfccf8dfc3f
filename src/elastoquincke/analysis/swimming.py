"""Effective swimming speed 𝒰 = 𝒟/(T₂ - T₁) of the particle centre (paper §3, Fig. 7a).

In the time-periodic (undulating) state the centre (y_p, z_p) follows a wavy path that propagates
along a straight line. 𝒰 is the propagation speed of that wave: the displacement 𝒟 of the centre
between two instants T₁ < T₂ at the *same phase* of the oscillation, whole periods apart, divided by
T₂ - T₁. Here the phase is fixed by the local maxima of Ω that start each period
(:attr:`~.signals.PeriodicState.phase_times`), over the last ``n_periods`` periods, and the
position at those instants is interpolated by a three-point parabola.

For the steady spinning state the same construction is applied with the revolution period
2π/|Ω| (the centre goes round a circle; the net drift over whole revolutions is ~0 and is reported
as measured). For the stationary state the drift is the displacement over the last window divided
by its duration (~0). Anything else has no defined speed (NaN).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .signals import N_PERIODS, WINDOW_FRAC, as_series, interp_quadratic, last_window, mean_between

__all__ = ["SwimResult", "swim_velocity", "swim_speed"]


@dataclass(frozen=True)
class SwimResult:
    """``speed`` = |𝒰|, its components ``U_y``, ``U_z``, ``angle`` = atan2(U_z, U_y) (radians),
    ``t1``, ``t2`` = T₁, T₂, ``n_periods`` whole periods between them, ``method``
    (``"phase"``, ``"revolution"``, ``"window"`` or ``"none"``) and ``reason`` when undefined."""

    speed: float = math.nan
    U_y: float = math.nan
    U_z: float = math.nan
    angle: float = math.nan
    t1: float = math.nan
    t2: float = math.nan
    n_periods: int = 0
    method: str = "none"
    reason: str = ""
    phase_times: np.ndarray = field(default_factory=lambda: np.empty(0), repr=False)

    @property
    def direction(self) -> tuple[float, float]:
        """Unit vector (e_y, e_z) of the swimming direction (NaN when the speed is 0 or undefined)."""
        if not (self.speed > 0):
            return (math.nan, math.nan)
        return (self.U_y / self.speed, self.U_z / self.speed)

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("phase_times")
        return d


def swim_velocity(t, y, z, phase_times, *, method: str = "phase") -> SwimResult:
    """𝒰 = (r(T₂) - r(T₁)) / (T₂ - T₁) with T₁, T₂ the first and last of ``phase_times``.

    ``phase_times`` are instants at the same phase (e.g. successive maxima of Ω); the position
    r = (y, z) there is interpolated with a three-point parabola (:func:`~.signals.interp_quadratic`).
    """
    t, y = as_series(t, y)
    _, z = as_series(t, z)
    pt = np.asarray(phase_times, dtype=float)
    pt = pt[(pt >= t[0]) & (pt <= t[-1])] if pt.size else pt
    if pt.size < 2 or not (pt[-1] > pt[0]):
        return SwimResult(reason="fewer than two phase times inside the run")
    yy = interp_quadratic(t, y, pt[[0, -1]])
    zz = interp_quadratic(t, z, pt[[0, -1]])
    if not (np.all(np.isfinite(yy)) and np.all(np.isfinite(zz))):
        return SwimResult(reason="non-finite particle position")
    dt = pt[-1] - pt[0]
    uy, uz = (yy[1] - yy[0]) / dt, (zz[1] - zz[0]) / dt
    n_per = 0 if method == "window" else int(pt.size - 1)
    return SwimResult(float(math.hypot(uy, uz)), float(uy), float(uz), float(math.atan2(uz, uy)),
                      float(pt[0]), float(pt[-1]), n_per, method, "", pt)


def swim_speed(t, y, z, omega=None, *, regime: str, phase_times=None, n_periods: int = N_PERIODS,
               window_frac: float = WINDOW_FRAC) -> SwimResult:
    """Swimming velocity by regime (see the module docstring).

    ``oscillating`` needs ``phase_times`` (from :func:`~.signals.periodic_state`); ``spinning``
    needs ``omega`` (revolution period 2π/|mean Ω| over the last window); ``stationary`` uses the
    last window; ``undecided`` (or anything else) gives NaN.
    """
    t, y = as_series(t, y)
    if regime == "oscillating":
        if phase_times is None or len(phase_times) < 2:
            return SwimResult(reason="oscillating but no phase times")
        return swim_velocity(t, y, z, phase_times, method="phase")
    if regime == "spinning":
        if omega is None:
            return SwimResult(reason="spinning: omega needed for the revolution period")
        _, om = as_series(t, omega)
        win = last_window(t, window_frac)
        w_mean = mean_between(t[win], om[win], t[win][0], t[win][-1])
        if not (abs(w_mean) > 0):
            return SwimResult(reason="spinning with zero mean omega")
        period = 2.0 * math.pi / abs(w_mean)
        # whole revolutions ending at the last sample, within the last half of the run
        k = min(n_periods, int((0.5 * (t[-1] - t[0])) // period))
        if k < 1:
            return SwimResult(reason=f"spinning: revolution period {period:.4g} longer than half the run")
        pt = t[-1] - period * np.arange(k, -1, -1)
        return swim_velocity(t, y, z, pt, method="revolution")
    if regime == "stationary":
        win = last_window(t, window_frac)
        return swim_velocity(t, y, z, t[win][[0, -1]], method="window")
    return SwimResult(reason=f"no swimming speed for regime {regime!r}")
