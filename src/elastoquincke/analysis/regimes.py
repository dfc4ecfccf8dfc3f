"""Regime classification of a run from its rotational velocity Ω(t) (paper §3, Figs. 3 and 6).

:func:`classify` returns a :class:`Classification` with ``regime`` one of :data:`REGIMES` and a
human-readable ``reason``. It never guesses: a run that has not settled is ``"undecided"`` with a
reason that says what to do (usually "run longer"). The rules, in order (thresholds are keyword
arguments; defaults in brackets, documented in ``docs/analysis.md``):

0. ``status`` other than ``"completed"`` → undecided ("run <status>: <message>").
1. fewer than ``min_samples`` [20] samples → undecided ("too few samples"); a non-finite Ω →
   undecided ("run blown up: …").
2. **stationary** if max |Ω| over the last window (final ``window_frac`` [10 %] of the run) is below
   ``zero_tol`` [1e-6] × Ω_QR (the lone-sphere Quincke rate; × 1, i.e. absolute, when Ω_QR is 0
   or not given).
3. relative variation v = (max Ω - min Ω)/|mean Ω| over the last window:
   v < ``const_floor`` [1e-8] → **spinning** (Ω constant to round-off, |mean| above the zero tolerance).
4. **oscillating** if the periodic state has converged (:func:`~.signals.periodic_state`: the last
   ``n_periods`` [5] periods repeat within ``period_rtol`` [1e-3] in spacing, peak values and
   half-ranges) — the oscillation may be about a nonzero mean.
5. **spinning** if v < ``spin_rtol`` [1e-3] and Ω is not oscillating with growing amplitude
   (a constant approached monotonically or through a decaying oscillation).
6. **stationary** if Ω decays: the growth fit (:func:`~.signals.fit_growth_rate`) gives σ_r < 0
   with σ_r + 3·stderr < 0, |Ω| is still decreasing across the last window, and either

   a. the last window has max |Ω| < ``decay_frac`` [1e-2] × max |Ω| of the run, or
   b. the decay is well fitted: the fit window reaches into the final 2 × ``window_frac`` of the
      run and spans at least ``decay_efolds`` [2] e-folds, |σ_r|·(t_fit,end - t_fit,start) ≥ 2
      (the linear decay towards Ω = 0 is established; the perturbation keeps falling at σ_r).

   The reason gives σ_r, its standard error and the fit window.
7. otherwise **undecided**: "still growing: run longer", "still decaying: run longer",
   "oscillation decaying towards a constant: run longer", "peaks not yet converged: run longer
   (…)" or "too few periods: run longer".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .signals import (
    N_PERIODS,
    PERIOD_RTOL,
    WINDOW_FRAC,
    as_series,
    cycle_amplitudes,
    fit_growth_rate,
    last_window,
    local_peaks,
    mean_between,
    periodic_state,
)

__all__ = ["REGIMES", "Classification", "classify", "ZERO_TOL", "SPIN_RTOL", "CONST_FLOOR", "DECAY_FRAC",
           "DECAY_EFOLDS", "MIN_SAMPLES"]

REGIMES = ("stationary", "oscillating", "spinning", "undecided")

#: |Ω| below ZERO_TOL × Ω_QR over the last window is "zero" (stationary).
ZERO_TOL = 1e-6
#: Relative variation of Ω over the last window below which Ω counts as a constant (spinning).
SPIN_RTOL = 1e-3
#: Relative variation below which Ω is constant to round-off whatever its wiggles.
CONST_FLOOR = 1e-8
#: A decaying Ω must have fallen below DECAY_FRAC × its maximum to be called stationary.
DECAY_FRAC = 1e-2
#: A well-fitted decay must span at least DECAY_EFOLDS e-folds, |sigma_r| (t_fit,end - t_fit,start).
DECAY_EFOLDS = 2.0
#: Fewest samples to classify at all.
MIN_SAMPLES = 20


@dataclass(frozen=True)
class Classification:
    """``regime`` (one of :data:`REGIMES`), ``reason`` (why, in words) and ``details`` (numbers)."""

    regime: str
    reason: str
    details: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"regime": self.regime, "reason": self.reason, **self.details}


def _undecided(reason: str, **details) -> Classification:
    return Classification("undecided", reason, details)


def classify(
    t,
    omega,
    *,
    status: str = "completed",
    message: str = "",
    quincke_rate: float | None = None,
    kappa: float | None = None,
    zero_tol: float = ZERO_TOL,
    window_frac: float = WINDOW_FRAC,
    spin_rtol: float = SPIN_RTOL,
    const_floor: float = CONST_FLOOR,
    decay_frac: float = DECAY_FRAC,
    decay_efolds: float = DECAY_EFOLDS,
    n_periods: int = N_PERIODS,
    period_rtol: float = PERIOD_RTOL,
    min_samples: int = MIN_SAMPLES,
) -> Classification:
    """Classify Ω(t) as stationary / oscillating / spinning, or undecided with a reason.

    See the module docstring for the rules. ``quincke_rate`` Ω_QR sets the scale of "zero";
    ``kappa`` the transient skipped by the growth fit (t < 10/κ).
    """
    status = str(status)
    if status != "completed":
        msg = f": {message}" if message else ""
        return _undecided(f"run {status}{msg}", status=status)
    t, omega = as_series(t, omega)
    if t.size < min_samples:
        return _undecided(f"too few samples ({t.size} < {min_samples})")
    bad = np.flatnonzero(~np.isfinite(omega))
    if bad.size:
        return _undecided(f"run blown up: non-finite omega from t={t[bad[0]]:g}")

    scale = quincke_rate if (quincke_rate is not None and quincke_rate > 0) else 1.0
    zero = zero_tol * scale
    win = last_window(t, window_frac)
    tw, w = t[win], omega[win]
    w_absmax = float(np.max(np.abs(w)))
    run_absmax = float(np.max(np.abs(omega)))
    details: dict = {"last_window_max_abs": w_absmax, "zero_tolerance": zero}
    if w_absmax < zero:
        return Classification("stationary", f"max |omega| = {w_absmax:.2e} < {zero:.1e} over the last "
                              f"{100 * window_frac:g}% of the run", details)

    w_mean = mean_between(tw, w, tw[0], tw[-1]) if tw.size >= 2 else float(w[0])
    w_var = float(w.max() - w.min())
    rel_var = w_var / abs(w_mean) if w_mean != 0 else math.inf
    details.update(last_window_mean=w_mean, last_window_rel_variation=rel_var)
    if rel_var < const_floor and abs(w_mean) >= zero:
        return Classification("spinning", f"omega constant ({w_mean:.6g}, relative variation {rel_var:.1e}) "
                              f"over the last {100 * window_frac:g}% of the run", details)

    ps = periodic_state(t, omega, n_periods=n_periods, rtol=period_rtol)
    details.update(periodic=ps.to_dict())
    if ps.converged:
        spread = max(ps.spacing_spread, ps.value_spread, ps.amplitude_spread)
        return Classification("oscillating", f"periodic: period {ps.period:.6g}, amplitude "
                              f"{ps.amplitude:.4g} about mean {ps.mean:.4g}, converged over {n_periods} "
                              f"periods (spreads {spread:.1e})", details)

    trend, trend_txt = _oscillation_trend(t, omega, n_periods)
    details.update(cycle_amplitude_trend=trend)
    if rel_var < spin_rtol and abs(w_mean) >= zero and not (trend > period_rtol):
        return Classification("spinning", f"omega -> {w_mean:.6g} (relative variation {rel_var:.1e} < "
                              f"{spin_rtol:g} over the last {100 * window_frac:g}% of the run)", details)

    gf = fit_growth_rate(t, omega, kappa=kappa, window_frac=window_frac)
    details.update(growth_rate=gf.rate, growth_rate_stderr=gf.stderr)
    half = tw.size // 2
    still_decreasing = half >= 2 and np.max(np.abs(w[half:])) < np.max(np.abs(w[:half]))
    if (
        math.isfinite(gf.rate)
        and gf.rate < 0
        and (not math.isfinite(gf.stderr) or gf.rate + 3 * gf.stderr < 0)
        and still_decreasing
    ):
        fell = w_absmax < decay_frac * run_absmax
        efolds = -gf.rate * (gf.t_end - gf.t_start)
        well_fitted = gf.t_end >= t[-1] - 2 * window_frac * (t[-1] - t[0]) and efolds >= decay_efolds
        if fell or well_fitted:
            return Classification("stationary", f"decaying: growth rate {gf.rate:.4g} +- {gf.stderr:.1g} "
                                  f"fitted over t = {gf.t_start:.4g} ... {gf.t_end:.4g} ({efolds:.3g} "
                                  f"e-folds), max |omega| fell to {w_absmax / run_absmax:.1e} of its "
                                  "maximum", details)

    # ---- undecided: say why
    if math.isfinite(trend):
        if trend > period_rtol:
            return _undecided(f"still growing: run longer ({trend_txt})", **details)
        if trend < -period_rtol:
            if abs(ps.mean if math.isfinite(ps.mean) else w_mean) < 0.1 * (0.5 * w_var):
                return _undecided(f"still decaying: run longer ({trend_txt})", **details)
            return _undecided(f"oscillation decaying towards a constant: run longer ({trend_txt})", **details)
        if ps.reason.startswith("too few"):
            return _undecided(f"too few periods: run longer ({ps.reason})", **details)
        return _undecided(f"peaks not yet converged: run longer ({ps.reason})", **details)
    # no oscillation to speak of: monotone drift
    growing = abs(w[-1]) > abs(w[0])
    if growing:
        return _undecided(f"still growing: run longer (|omega| rose from {abs(w[0]):.3g} to {abs(w[-1]):.3g} "
                          f"over the last {100 * window_frac:g}% of the run)", **details)
    if ps.reason.startswith("too few") and len(local_peaks(t, omega, "max")) > 0:
        return _undecided(f"too few periods: run longer ({ps.reason})", **details)
    return _undecided(f"still decaying: run longer (|omega| fell from {abs(w[0]):.3g} to "
                      f"{abs(w[-1]):.3g} over the last {100 * window_frac:g}% of the run, not yet below "
                      f"{zero:.1e})", **details)


def _oscillation_trend(t: np.ndarray, omega: np.ndarray, n_periods: int) -> tuple[float, str]:
    """Relative change of the per-cycle half-range over the last (up to ``n_periods``) cycles.

    Cycles run from one local maximum of Ω to the next. NaN when there are fewer than 3 maxima.
    """
    mx = local_peaks(t, omega, "max")
    if len(mx) < 3:
        return math.nan, ""
    starts = mx.t[-(n_periods + 1):]
    c = cycle_amplitudes(t, omega, starts)
    if c.size < 2 or not np.all(c > 0):
        return math.nan, ""
    trend = float((c[-1] - c[0]) / np.mean(c))
    return trend, (f"cycle half-range {c[0]:.4g} -> {c[-1]:.4g} over the last {c.size} cycles, "
                   f"relative change {trend:+.2e}")
