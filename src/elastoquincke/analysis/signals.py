"""Signal tools on plain NumPy arrays: local peaks, the log-linear growth fit, the periodic state.

Everything here works on a sampled time series ``(t, x)`` — ``t`` strictly increasing (not
necessarily uniform), ``x`` real — and knows nothing about the physics. The definitions follow §3
of Zhu & Stone (JFM) and are written out in ``docs/analysis.md``:

* :func:`local_peaks` — local maxima of x (``kind="max"``), of -x (``"min"``) or of |x| (``"abs"``),
  each refined by the parabola through the top sample and its two neighbours (the paper's local
  peaks Ω^lpk, Fig. 4a).
* :func:`parabola_vertex` — the vertex of the parabola through three samples (any spacing): the
  one peak refinement of the package (of Ω(t), and of any sampled curve such as 𝒰(μ̄)).
* :func:`fit_growth_rate` — σ_r from a least-squares fit of log|peak| against peak time over the
  linear phase, chosen automatically (the inset of Fig. 4a), and σ_i = 2π / (mean peak spacing)
  there; :func:`fit_growth_rate_between` — the same fit over all peaks in a window the caller
  chooses.
* :func:`periodic_state` — period, amplitude Ω^mag = (max - min)/2 and mean over the last whole
  periods, with a convergence check of peak spacing and peak values.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

__all__ = [
    "Peaks",
    "GrowthFit",
    "PeriodicState",
    "local_peaks",
    "parabola_vertex",
    "fit_growth_rate",
    "fit_growth_rate_between",
    "periodic_state",
    "cycle_amplitudes",
    "interp_quadratic",
    "mean_between",
    "last_window",
    "as_series",
]

# ---- defaults (documented in docs/analysis.md) -------------------------------------------------
#: Dipole relaxation: the fit skips t < t[0] + N_RELAX/kappa (e^{-10} ~ 5e-5 of the initial transient).
N_RELAX = 10.0
#: Linear phase = peaks below AMP_FRAC x the final amplitude. For a Stuart-Landau saturation
#: dA/dt = sigma A - l A^3 the instantaneous rate is sigma (1 - (A/A_sat)^2): <= 1 % low at 10 %.
AMP_FRAC = 0.1
#: A decaying fit stops at peaks below FLOOR_REL x the first fitted peak (round-off floor).
FLOOR_REL = 1e-12
#: Local rates in the fit window agree with the reference rate within
#: RATE_RTOL |rate| + RATE_ATOL_FRAC x sigma_i.
RATE_RTOL = 0.05
RATE_ATOL_FRAC = 1e-3
#: Fewest peaks of a log-linear peak fit (two degrees of freedom for the standard error).
MIN_PEAKS = 4
#: Fewest samples of the fallback fit on log|x(t)| (non-oscillatory growth or decay); that fit is
#: kept only when log|x| spans an e-fold and its rms residual is below SAMPLES_RMS.
MIN_SAMPLES = 8
SAMPLES_RMS = 0.05
#: Growth has saturated when the latest local rate is below SATURATION_FRAC x the largest one;
#: a run still growing at its full rate uses all its peaks (no amplitude cap).
SATURATION_FRAC = 0.5
#: The "last window" of a run: its final 10 % (and at least 3 samples).
WINDOW_FRAC = 0.1
#: Periodic state: the last N_PERIODS whole periods, spacings and peak values converged to PERIOD_RTOL.
N_PERIODS = 5
PERIOD_RTOL = 1e-3
#: Most local maxima per period tried when looking for the period (asymmetric wave forms).
MAX_LAG = 4


def as_series(t, x) -> tuple[np.ndarray, np.ndarray]:
    """``(t, x)`` as 1-d float arrays of equal length, ``t`` strictly increasing (else ValueError)."""
    t = np.asarray(t, dtype=float).ravel()
    x = np.asarray(x, dtype=float).ravel()
    if t.shape != x.shape:
        raise ValueError(f"t and x must have the same length, got {t.size} and {x.size}")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        raise ValueError("t must be strictly increasing")
    return t, x


def last_window(t: np.ndarray, frac: float = WINDOW_FRAC, min_samples: int = 3) -> slice:
    """Slice of the samples with t >= t_end - frac (t_end - t_0), at least ``min_samples`` of them."""
    n = t.size
    if n == 0:
        return slice(0, 0)
    t_cut = t[-1] - frac * (t[-1] - t[0])
    i0 = int(np.searchsorted(t, t_cut, side="left"))
    return slice(max(0, min(i0, n - min_samples)), n)


# ---- local peaks ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Peaks:
    """Local peaks of a sampled signal.

    ``t`` and ``value`` are the parabola-refined time and value of each peak (``value`` carries the
    sign of x, also for ``kind="abs"``); ``index`` is the sample at the top. A flat top (equal
    samples) is one peak at the middle of the plateau with the plateau value, unrefined.
    """

    t: np.ndarray
    value: np.ndarray
    index: np.ndarray
    kind: str = "max"

    def __len__(self) -> int:
        return int(self.t.size)

    def select(self, mask) -> Peaks:
        """The peaks where ``mask`` (boolean array or slice) holds."""
        return Peaks(self.t[mask], self.value[mask], self.index[mask], self.kind)


def parabola_vertex(t, y, i) -> tuple[np.ndarray, np.ndarray]:
    """Vertex (t_v, y_v) of the parabola through (t, y) at samples i-1, i, i+1 (any spacing).

    ``i`` is an index or an array of indices with 1 <= i <= len(t) - 2. The vertex time is kept
    inside [t[i-1], t[i+1]] (a straight line gives t[i], y[i]); at a sampled maximum or minimum it
    lies inside anyway. For a smooth curve sampled every h the error is O(h^2) in t_v and O(h^3)
    in y_v.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    i = np.asarray(i, dtype=int)
    u0 = t[i - 1] - t[i]
    u2 = t[i + 1] - t[i]
    d0 = y[i - 1] - y[i]
    d2 = y[i + 1] - y[i]
    det = u0 * u2 * (u0 - u2)
    a = (d0 * u2 - d2 * u0) / det
    b = (d2 * u0**2 - d0 * u2**2) / det
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(a != 0, -b / (2.0 * a), 0.0)
    u = np.clip(u, u0, u2)
    return t[i] + u, y[i] + b * u + a * u * u


def local_peaks(t, x, kind: str = "max") -> Peaks:
    """Local maxima of x (``kind="max"``), minima (``"min"``) or maxima of |x| (``"abs"``).

    A sample (or a plateau of equal samples) is a peak when it is strictly above the samples on
    both sides; the first and last samples are never peaks. Each single-sample top at index i is
    refined by the parabola through samples i-1, i, i+1: its vertex gives the peak time and value
    (for a smooth signal sampled every h: error O(h^2) in time, O(h^3) in value, smaller for a
    symmetric peak). Non-finite samples never make peaks.
    """
    if kind not in ("max", "min", "abs"):
        raise ValueError(f"kind must be 'max', 'min' or 'abs', got {kind!r}")
    t, x = as_series(t, x)
    y = {"max": x, "min": -x, "abs": np.abs(x)}[kind]
    empty = Peaks(np.empty(0), np.empty(0), np.empty(0, dtype=int), kind)
    if y.size < 3:
        return empty
    # runs of equal samples
    starts = np.r_[0, np.flatnonzero(np.diff(y) != 0) + 1]
    ends = np.r_[starts[1:] - 1, y.size - 1]
    vals = y[starts]
    dv = np.diff(vals)
    with np.errstate(invalid="ignore"):
        k = np.flatnonzero((dv[:-1] > 0) & (dv[1:] < 0)) + 1
    k = k[np.isfinite(vals[k])]
    if k.size == 0:
        return empty
    s, e = starts[k], ends[k]
    single = s == e
    idx = (s + e) // 2
    tp = 0.5 * (t[s] + t[e])
    yp = y[idx].copy()
    if np.any(single):
        tv, yv = parabola_vertex(t, y, s[single])
        tp[single] = tv
        yp[single] = yv
    if kind == "max":
        val = yp
    elif kind == "min":
        val = -yp
    else:
        val = np.sign(x[idx]) * yp
    return Peaks(tp, val, idx.astype(int), kind)


# ---- small numerical helpers ----------------------------------------------------------------------
def interp_quadratic(t, x, tq) -> np.ndarray:
    """x at times ``tq`` by the parabola through the three samples nearest each query (error O(h^3)).

    Queries outside [t_0, t_end] give NaN.
    """
    t, x = as_series(t, x)
    tq = np.atleast_1d(np.asarray(tq, dtype=float))
    out = np.full(tq.shape, np.nan)
    if t.size < 3:
        if t.size >= 2:
            inside = (tq >= t[0]) & (tq <= t[-1])
            out[inside] = np.interp(tq[inside], t, x)
        return out
    inside = (tq >= t[0]) & (tq <= t[-1])
    q = tq[inside]
    j = np.clip(np.searchsorted(t, q), 1, t.size - 1)  # t[j-1] <= q <= t[j]
    # centre sample: the nearer of j-1 and j, kept off the ends
    c = np.where(q - t[j - 1] < t[j] - q, j - 1, j)
    c = np.clip(c, 1, t.size - 2)
    t0, t1, t2 = t[c - 1], t[c], t[c + 1]
    x0, x1, x2 = x[c - 1], x[c], x[c + 1]
    l0 = (q - t1) * (q - t2) / ((t0 - t1) * (t0 - t2))
    l1 = (q - t0) * (q - t2) / ((t1 - t0) * (t1 - t2))
    l2 = (q - t0) * (q - t1) / ((t2 - t0) * (t2 - t1))
    out[inside] = l0 * x0 + l1 * x1 + l2 * x2
    return out


def mean_between(t, x, ta: float, tb: float) -> float:
    """Time average of x over [ta, tb] (trapezoidal rule, end values linearly interpolated)."""
    t, x = as_series(t, x)
    if not (tb > ta):
        return math.nan
    inner = (t > ta) & (t < tb)
    tt = np.r_[ta, t[inner], tb]
    xx = np.r_[np.interp(ta, t, x), x[inner], np.interp(tb, t, x)]
    return float(np.sum(0.5 * (xx[1:] + xx[:-1]) * np.diff(tt)) / (tb - ta))


def _extremes_between(t, x, maxima: Peaks, minima: Peaks, ta: float, tb: float) -> tuple[float, float]:
    """Largest and smallest value of x on [ta, tb]: samples and parabola-refined peaks inside."""
    inner = (t >= ta) & (t <= tb)
    hi = [x[inner].max()] if np.any(inner) else []
    lo = [x[inner].min()] if np.any(inner) else []
    mi = (maxima.t >= ta) & (maxima.t <= tb)
    ni = (minima.t >= ta) & (minima.t <= tb)
    hi += list(maxima.value[mi])
    lo += list(minima.value[ni])
    if not hi:
        return math.nan, math.nan
    return float(max(hi)), float(min(lo))


def _ols(t: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Least-squares line y = intercept + slope t: (slope, standard error of the slope, intercept)."""
    n = t.size
    tm = t.mean()
    dt = t - tm
    sxx = float(np.sum(dt * dt))
    slope = float(np.sum(dt * (y - y.mean())) / sxx)
    intercept = float(y.mean() - slope * tm)
    if n > 2:
        res = y - (intercept + slope * t)
        stderr = math.sqrt(float(np.sum(res * res)) / (n - 2) / sxx)
    else:
        stderr = math.nan
    return slope, stderr, intercept


# ---- growth rate ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GrowthFit:
    """Result of :func:`fit_growth_rate` and :func:`fit_growth_rate_between`.

    ``rate`` σ_r (negative when decaying) and ``stderr`` its ordinary-least-squares standard error;
    ``frequency`` σ_i = 2π / (mean spacing of same-sign peaks) in the window (0 for the
    non-oscillatory ``"samples"`` fit); ``t_start``, ``t_end`` the fit window; ``n_points`` how many
    peaks (or samples) were fitted; ``method`` ``"peaks"``, ``"samples"`` or ``"none"``;
    ``intercept`` of log|Ω| = intercept + rate t; ``reason`` why there is no fit, or notes.
    """

    rate: float = math.nan
    stderr: float = math.nan
    frequency: float = math.nan
    t_start: float = math.nan
    t_end: float = math.nan
    n_points: int = 0
    method: str = "none"
    intercept: float = math.nan
    branch: str = ""
    reason: str = ""
    peak_t: np.ndarray = field(default_factory=lambda: np.empty(0), repr=False)
    peak_value: np.ndarray = field(default_factory=lambda: np.empty(0), repr=False)

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("peak_t")
        d.pop("peak_value")
        return d


def _lag(values: np.ndarray) -> int:
    """2 when successive peaks alternate in sign (oscillation about 0), else 1."""
    if values.size >= 2 and np.all(np.sign(values[1:]) != np.sign(values[:-1])):
        return 2
    return 1


def _local_rates(tp: np.ndarray, ap: np.ndarray, lag: int) -> np.ndarray:
    """Growth rates between peaks ``lag`` apart: (log a_{j+lag} - log a_j) / (t_{j+lag} - t_j)."""
    if tp.size <= lag:
        return np.empty(0)
    return (np.log(ap[lag:]) - np.log(ap[:-lag])) / (tp[lag:] - tp[:-lag])


def _longest_run(ok: np.ndarray) -> tuple[int, int]:
    """[start, stop) of the longest run of True in ``ok`` (the earliest of equal length); (0, 0) if none."""
    best = (0, 0)
    j = 0
    while j < ok.size:
        if ok[j]:
            k = j
            while k < ok.size and ok[k]:
                k += 1
            if k - j > best[1] - best[0]:
                best = (j, k)
            j = k
        else:
            j += 1
    return best


def _still_growing(pk: Peaks) -> bool:
    """Do the peaks grow at their full rate to the end? True when the median of the last three
    local rates is positive and at least SATURATION_FRAC x the largest running-median local rate,
    and the peaks grew by at least a factor e overall."""
    v = pk.value
    if v.size < 2:
        return False
    lag = 2 if np.mean(np.sign(v[1:]) != np.sign(v[:-1])) >= 0.5 else 1
    r = _local_rates(pk.t, np.abs(v), lag)
    if r.size < 3:
        return False
    smooth = np.array([np.median(r[max(0, j - 1) : j + 2]) for j in range(r.size)])
    r_end = float(np.median(r[-3:]))
    grew = math.log(abs(v[-1]) / abs(v[0])) >= 1.0 if v[0] != 0 else False
    return r_end > 0 and r_end >= SATURATION_FRAC * float(smooth.max()) and grew


def _fit_samples(t, x, i0: int, i1: int, branch: str, note: str, rate_rtol: float = RATE_RTOL) -> GrowthFit:
    """Fallback: least squares of log|x| on samples i0..i1-1 (non-oscillatory growth or decay).

    Within [i0, i1) only the run of samples whose local slope d log|x|/dt agrees with the reference
    slope within ``rate_rtol`` is kept: growing — the reference is the median slope of the last
    tenth, and the run extends back from the end; decaying — the longest run agreeing with the
    median slope.
    """
    tt, aa = t[i0:i1], np.abs(x[i0:i1])
    ok = aa > 0
    tt, aa = tt[ok], aa[ok]
    if tt.size < MIN_SAMPLES:
        return GrowthFit(branch=branch, reason=f"no linear phase: {note}; only {tt.size} usable samples")
    la = np.log(aa)
    slope = np.diff(la) / np.diff(tt)
    if branch == "growing":
        ref = float(np.median(slope[-max(1, slope.size // 10):]))
        good = np.abs(slope - ref) <= rate_rtol * abs(ref)
        a = slope.size
        while a - 1 >= 0 and good[a - 1]:
            a -= 1
        b = slope.size
    else:
        ref = float(np.median(slope))
        a, b = _longest_run(np.abs(slope - ref) <= rate_rtol * abs(ref))
    tt, la = tt[a : b + 1], la[a : b + 1]
    if tt.size < MIN_SAMPLES:
        return GrowthFit(branch=branch, reason=f"no linear phase: {note}; the log|x| slope of the samples "
                         "is not constant")
    rate, stderr, icpt = _ols(tt, la)
    rms = float(np.sqrt(np.mean((la - icpt - rate * tt) ** 2)))
    if rms > SAMPLES_RMS or abs(la[-1] - la[0]) < 1.0:
        return GrowthFit(branch=branch, reason=f"no linear phase: {note}, and log|x| of the samples is not "
                         f"a line over an e-fold (rms {rms:.2g})")
    return GrowthFit(rate, stderr, 0.0, float(tt[0]), float(tt[-1]), int(tt.size), "samples", icpt, branch,
                     f"non-oscillatory fit of log|x| on samples ({note}); stderr ignores the "
                     "correlation of successive residuals")


def fit_growth_rate(
    t,
    x,
    *,
    t_skip: float | None = None,
    kappa: float | None = None,
    n_relax: float = N_RELAX,
    amp_frac: float = AMP_FRAC,
    floor_rel: float = FLOOR_REL,
    floor_abs: float = 0.0,
    rate_rtol: float = RATE_RTOL,
    rate_atol_frac: float = RATE_ATOL_FRAC,
    min_peaks: int = MIN_PEAKS,
    window_frac: float = WINDOW_FRAC,
) -> GrowthFit:
    """Growth (or decay) rate σ_r and frequency σ_i of the linear phase (Fig. 4a inset).

    Rule, step by step:

    1. Samples from the first non-finite value on are dropped (blown-up runs).
    2. Initial transients are skipped: only t >= ``t_skip`` is used, by default
       t_0 + ``n_relax``/``kappa`` (dipole relaxation e^{-κt}: e^{-10} ≈ 5e-5 with the default),
       or t_0 when ``kappa`` is not given.
    3. Peaks are the local maxima of |x| (:func:`local_peaks`, ``kind="abs"``), signed.
       A_ref = max |x| over the last window (final ``window_frac`` of the run).
    4. *Growing* (A_ref > max |x| over the first ``window_frac`` of the run after ``t_skip``):

       * if the run ends still growing at its full rate (the median of the last three local
         rates is positive and at least ``SATURATION_FRAC`` = 1/2 of the largest one, and the
         peaks grew by at least a factor e), every peak is a candidate — there is no
         nonlinearity to stay clear of;
       * otherwise (saturated) the candidates are the peaks before |x| first reaches
         ``amp_frac`` × A_ref (default 10 %: for Stuart–Landau saturation the instantaneous rate
         is σ_r (1 - (A/A_sat)²), ≤ 1 % low at the cap).

       The window then extends back from the last candidate while the local rates agree with
       the median of the last three (the purest linear phase is the latest one).
    5. *Decaying* (otherwise): the candidates are the peaks down to
       max(``floor_rel`` × first peak, ``floor_abs``) (default 1e-12: round-off floor); the window
       is the longest run of local rates that agree with their median (fast modes die first and
       round-off garbles the tail).
    6. Local rates r_j = Δ log|peak| / Δt between peaks of the same sign (two apart when most
       successive peaks alternate in sign, else neighbours). "Agree" means
       |r_j - ref| <= ``rate_rtol``·|ref| + ``rate_atol_frac``·σ_i (defaults 5 % and 1e-3). Inside
       the window, the longest run of peak spacings within 25 % of their median is kept (spurious
       round-off peaks come in bunches).
    7. σ_r and its standard error: ordinary least squares of log|peak| against peak time over the
       window, at least ``min_peaks`` (4) peaks; σ_i = 2π / (mean spacing of same-sign peaks).
       The window must show an oscillation about 0 (≥ 90 % of successive peaks alternate in
       sign) or change by at least an e-fold; otherwise it is a saturated oscillation about a
       nonzero mean, not a linear phase (NaN).
    8. With too few peaks (non-oscillatory growth or decay) log|x| of the samples is fitted
       instead, after the last peak / sign change and before the amplitude cap or floor, on the
       run of samples whose slope d log|x|/dt agrees with the reference slope (as in 4–5)
       (``method="samples"``, ``frequency`` 0); kept only if log|x| spans an e-fold and the rms
       residual is below 0.05; its stderr ignores the correlation of successive residuals.

    Otherwise the result is NaN with a ``reason``. The base state is x = 0 (the stationary
    equilibrium Ω = 0): a linear phase about a nonzero mean is not what this fits. The result is
    invariant to the scale of x and to a shift of t (with ``t_skip`` shifted alike).
    """
    t, x = as_series(t, x)
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        t, x = t[: bad[0]], x[: bad[0]]
    if t.size < 5:
        return GrowthFit(reason=f"too few samples ({t.size})")
    if t_skip is None:
        t_skip = t[0] + (n_relax / kappa if kappa and kappa > 0 else 0.0)
    i_skip = int(np.searchsorted(t, t_skip, side="left"))
    if i_skip >= t.size - 3:
        return GrowthFit(reason=f"too few samples after t_skip={t_skip:g}")
    a_ref = float(np.max(np.abs(x[last_window(t, window_frac)])))
    pk = local_peaks(t, x, "abs")
    pk = pk.select(pk.t >= t_skip)
    a_all = np.abs(pk.value)
    a_first = float(a_all[0]) if len(pk) else float(abs(x[i_skip]))
    if not (a_first > 0):
        return GrowthFit(reason="signal is zero after t_skip")

    # growing or decaying: the last window against the first window_frac of the run after t_skip
    early = (t >= t_skip) & (t <= t_skip + window_frac * (t[-1] - t_skip))
    a_early = float(np.max(np.abs(x[early]))) if np.any(early) else a_first
    if a_ref > a_early:  # ---- growing
        branch = "growing"
        if len(pk) >= min_peaks and _still_growing(pk):
            # still growing at its full rate at the end of the run: no nonlinearity to stay clear of
            cand = pk
        else:
            cap = amp_frac * a_ref
            above = np.flatnonzero(np.abs(x[i_skip:]) >= cap)
            i_cross = i_skip + int(above[0]) if above.size else t.size
            if i_cross == i_skip:
                return GrowthFit(branch=branch, reason=f"no linear phase: |x| >= {amp_frac:g} x final "
                                 f"amplitude already at t_skip={t_skip:g}")
            t_cross = t[i_cross] if i_cross < t.size else math.inf
            cand = pk.select((pk.t < t_cross) & (a_all < cap))
            spacing = float(np.mean(np.diff(cand.t))) if len(cand) >= 2 else math.inf
            if len(cand) < min_peaks or t_cross - cand.t[-1] > 2.5 * spacing:
                last_peak = cand.t[-1] if len(cand) else -math.inf
                sgn = np.sign(x[i_skip:i_cross])
                flips = np.flatnonzero(sgn[1:] != sgn[:-1])
                t_flip = t[i_skip + flips[-1] + 1] if flips.size else -math.inf
                i0 = int(np.searchsorted(t, max(t_skip, last_peak, t_flip), side="right"))
                return _fit_samples(t, x, i0, i_cross, branch, "too few peaks before the amplitude cap",
                                    rate_rtol)
        end = len(cand)
    else:  # ---- decaying
        branch = "decaying"
        floor = max(floor_rel * a_first, floor_abs)
        low = np.flatnonzero(a_all < floor)
        cand = pk.select(slice(0, int(low[0]) if low.size else len(pk)))
        if len(cand) < min_peaks:
            i0 = int(np.searchsorted(t, max(t_skip, cand.t[-1] if len(cand) else -math.inf), side="right"))
            a0 = abs(x[min(i0, t.size - 1)])
            flo = max(floor_rel * a0, floor_abs)
            stop = np.flatnonzero((np.abs(x[i0:]) < flo) | (np.sign(x[i0:]) != np.sign(x[i0])))
            i1 = i0 + int(stop[0]) if stop.size else t.size
            return _fit_samples(t, x, i0, i1, branch, "too few peaks", rate_rtol)
        end = len(cand)

    tp, vp = cand.t[:end], cand.value[:end]
    ap = np.abs(vp)
    lag = 2 if np.mean(np.sign(vp[1:]) != np.sign(vp[:-1])) >= 0.5 else 1
    omega_est = 2.0 * math.pi / (lag * float(np.median(np.diff(tp))))

    def tol(ref: float) -> float:
        return rate_rtol * abs(ref) + rate_atol_frac * omega_est

    r = _local_rates(tp, ap, lag)
    if r.size == 0:
        return GrowthFit(branch=branch, reason=f"no linear phase: {end} candidate peak(s)")
    if branch == "growing":
        # the purest linear phase is the latest one below the cap: walk back from there
        ref = float(np.median(r[-3:]))
        stop = r.size
        start = r.size - 1
        while start - 1 >= 0 and abs(r[start - 1] - ref) <= tol(ref):
            start -= 1
    else:
        # fast modes die first and round-off garbles the tail: the longest run of local rates
        # that agree with the median rate
        ref = float(np.median(r))
        start, stop = _longest_run(np.abs(r - ref) <= tol(ref))
        if stop == start:
            return GrowthFit(branch=branch, reason="no consistent linear phase: local rates scatter")
    end = stop + lag  # local rate r_j uses peaks j and j + lag
    tw, vw = tp[start:end], vp[start:end]
    if tw.size >= 3:
        # spurious peaks (round-off near the floor) break the regular peak spacing: keep the longest
        # run of spacings within 25 % of the median spacing
        d = np.diff(tw)
        a, b = _longest_run(np.abs(d - np.median(d)) <= 0.25 * np.median(d))
        tw, vw = tw[a : b + 1], vw[a : b + 1]
    if tw.size < min_peaks:
        return GrowthFit(branch=branch, reason=f"no consistent linear phase: only {tw.size} peaks agree "
                         f"(need {min_peaks})", peak_t=tw, peak_value=vw)
    la = np.log(np.abs(vw))
    alternating = float(np.mean(np.sign(vw[1:]) != np.sign(vw[:-1])))
    if alternating < 0.9 and abs(la[-1] - la[0]) < 1.0:
        return GrowthFit(branch=branch, reason="no linear phase about 0: the peaks neither alternate in sign "
                         "nor change by an e-fold (an oscillation about a nonzero mean?)",
                         peak_t=tw, peak_value=vw)
    rate, stderr, icpt = _ols(tw, la)
    lag = _lag(vw)
    freq = float(2.0 * math.pi * (tw.size - 1) / (lag * (tw[-1] - tw[0])))
    return GrowthFit(rate, stderr, freq, float(tw[0]), float(tw[-1]), int(tw.size), "peaks", icpt, branch,
                     "", tw, vw)


def fit_growth_rate_between(t, x, t_start: float, t_stop: float | None = None, *, kind: str = "max",
                            min_peaks: int = 3) -> GrowthFit:
    """σ_r and σ_i from every local peak of x in a window the caller chooses (no automatic window).

    The samples in [``t_start``, ``t_stop``] (default: to the end) are kept, their local peaks found
    and parabola-refined (:func:`local_peaks`, ``kind`` ``"max"``, ``"min"`` or ``"abs"``); peaks on
    the wrong side of 0 (``"max"``: value ≤ 0, ``"min"``: ≥ 0, ``"abs"``: = 0) are dropped. σ_r is
    the least-squares slope of log|peak| against peak time with its standard error, σ_i =
    2π (n - 1) / (m (t_last - t_first)) with m = 2 when successive peaks alternate in sign, else 1
    (for maxima: 2π / mean peak spacing). In the linear phase Ω(t) = Re(A e^{σt}), so successive
    maxima are 2π/σ_i apart with ratio e^{2πσ_r/σ_i} (Fig. 16b, Fig. 13 symbols). Fewer than
    ``min_peaks`` peaks: NaN with a reason (``n_points`` = the peaks found).
    """
    t, x = as_series(t, x)
    tb = t[-1] if t_stop is None else t_stop
    sel = (t >= t_start) & (t <= tb)
    pk = local_peaks(t[sel], x[sel], kind)
    keep = {"max": pk.value > 0, "min": pk.value < 0, "abs": pk.value != 0}[kind]
    pk = pk.select(keep)
    if len(pk) < min_peaks:
        return GrowthFit(n_points=len(pk), t_start=float(t_start), t_end=float(tb),
                         reason=f"only {len(pk)} peaks in [{t_start:g}, {tb:g}] (need {min_peaks})")
    la = np.log(np.abs(pk.value))
    rate, stderr, icpt = _ols(pk.t, la)
    lag = _lag(pk.value)
    freq = float(2.0 * math.pi * (len(pk) - 1) / (lag * (pk.t[-1] - pk.t[0])))
    return GrowthFit(rate, stderr, freq, float(pk.t[0]), float(pk.t[-1]), len(pk), "peaks", icpt,
                     "growing" if rate > 0 else "decaying", "", pk.t, pk.value)


# ---- periodic state -------------------------------------------------------------------------------
@dataclass(frozen=True)
class PeriodicState:
    """Result of :func:`periodic_state`.

    ``converged`` tells whether the last ``n_periods`` periods repeat (spacings, peak values and
    per-period half-ranges within ``rtol``). ``period``, ``amplitude`` (half of max - min: the
    paper's Ω^mag of the oscillating state), ``mean`` are over the whole periods
    [``t_start``, ``t_end``] and NaN unless converged. ``lag`` = local maxima per period;
    ``phase_times`` the times of the maxima that start each period (n_periods + 1 of them).
    """

    converged: bool = False
    period: float = math.nan
    amplitude: float = math.nan
    mean: float = math.nan
    t_start: float = math.nan
    t_end: float = math.nan
    n_periods: int = 0
    lag: int = 0
    spacing_spread: float = math.nan
    value_spread: float = math.nan
    amplitude_spread: float = math.nan
    n_maxima: int = 0
    reason: str = ""
    phase_times: np.ndarray = field(default_factory=lambda: np.empty(0), repr=False)

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("phase_times")
        return d


def cycle_amplitudes(t, x, starts) -> np.ndarray:
    """Half of (max - min) of x over each interval [starts[k], starts[k+1]] (refined extremes)."""
    t, x = as_series(t, x)
    starts = np.asarray(starts, dtype=float)
    mx, mn = local_peaks(t, x, "max"), local_peaks(t, x, "min")
    out = np.empty(max(0, starts.size - 1))
    for k in range(out.size):
        hi, lo = _extremes_between(t, x, mx, mn, starts[k], starts[k + 1])
        out[k] = 0.5 * (hi - lo)
    return out


def periodic_state(t, x, *, n_periods: int = N_PERIODS, rtol: float = PERIOD_RTOL,
                   max_lag: int = MAX_LAG) -> PeriodicState:
    """Period, amplitude and mean of a time-periodic signal over its last ``n_periods`` periods.

    The maxima of x are refined by :func:`local_peaks`. For lag m = 1, 2, … ``max_lag`` (local
    maxima per period; m > 1 for asymmetric wave forms with secondary maxima) the last
    m·n_periods + 1 maxima τ_j, v_j are taken and the state is *converged* when

    * spacing spread  (max - min)/mean of τ_{j+m} - τ_j            < ``rtol``,
    * value spread    max |v_{j+m} - v_j| / (max x - min x)        < ``rtol``,
    * amplitude spread (max - min)/mean of the per-period half-ranges < ``rtol``.

    The smallest m that passes wins. Then ``period`` = (τ_last - τ_0)/n_periods, ``amplitude`` =
    (max x - min x)/2 and ``mean`` = time average of x over [τ_0, τ_last] (whole periods).
    """
    t, x = as_series(t, x)
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        t, x = t[: bad[0]], x[: bad[0]]
    mx = local_peaks(t, x, "max")
    mn = local_peaks(t, x, "min")
    first_fail: PeriodicState | None = None
    for m in range(1, max_lag + 1):
        need = m * n_periods + 1
        if len(mx) < need:
            if first_fail is None:
                first_fail = PeriodicState(n_maxima=len(mx), reason=f"too few local maxima ({len(mx)}; "
                                           f"{need} needed for {n_periods} periods)")
            break
        tau = mx.t[-need:]
        v = mx.value[-need:]
        ta, tb = float(tau[0]), float(tau[-1])
        hi, lo = _extremes_between(t, x, mx, mn, ta, tb)
        rng = hi - lo
        d = tau[m:] - tau[:-m]
        sp = float((d.max() - d.min()) / d.mean())
        vs = float(np.max(np.abs(v[m:] - v[:-m])) / rng) if rng > 0 else math.inf
        starts = tau[::m]
        c = np.array([0.5 * np.subtract(*_extremes_between(t, x, mx, mn, starts[k], starts[k + 1]))
                      for k in range(n_periods)])
        cs = float((c.max() - c.min()) / c.mean()) if c.mean() > 0 else math.inf
        state = dict(spacing_spread=sp, value_spread=vs, amplitude_spread=cs, n_maxima=len(mx), lag=m,
                     t_start=ta, t_end=tb, n_periods=n_periods)
        if sp < rtol and vs < rtol and cs < rtol:
            return PeriodicState(True, (tb - ta) / n_periods, 0.5 * rng, mean_between(t, x, ta, tb),
                                 reason="", phase_times=starts, **state)
        if first_fail is None:
            first_fail = PeriodicState(
                reason=(f"peaks not converged over the last {n_periods} periods: spacing spread "
                        f"{sp:.2e}, peak-value spread {vs:.2e}, amplitude spread {cs:.2e} "
                        f"(tolerance {rtol:g})"),
                phase_times=starts, **state)
    assert first_fail is not None
    return first_fail
