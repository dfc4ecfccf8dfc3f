"""Torque decomposition on the particle (paper §3, Fig. 9).

The x-components of the elastic torque of the filament on the particle Γ^{f→p}
(``torque_elastic``), the electric torque Γ^{elec} (``torque_electric``) and the hydrodynamic
torque Γ^{hydro} (``torque_hydro``) sum to Γ^{total} = 0 (the particle is torque-free); the
residual max |Γ^{total}| measures how well the balance is satisfied numerically. Fig. 9b shades
the times where Γ^{f→p} and Γ^{hydro} have opposite signs (the elastic torque then pushes the
particle the way it already turns, Γ^{hydro} ∝ -Ω: negative damping).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .signals import as_series

__all__ = ["TorqueBalance", "torque_balance"]


@dataclass(frozen=True)
class TorqueBalance:
    """Torque series and their balance over [``t_start``, ``t_end``].

    ``total`` = elastic + electric + hydro; ``max_abs_residual`` = max |total|;
    ``max_relative_residual`` = max |total| / max(|elastic|, |electric|, |hydro|);
    ``opposite_sign_fraction`` = fraction of [t_start, t_end] where elastic × hydro < 0 (both
    torques linear between samples, zeros interpolated); ``opposite_sign_intervals`` =
    [(t_a, t_b), …] of those stretches (the shaded regions of Fig. 9b).
    """

    t: np.ndarray = field(repr=False)
    elastic: np.ndarray = field(repr=False)
    electric: np.ndarray = field(repr=False)
    hydro: np.ndarray = field(repr=False)
    total: np.ndarray = field(repr=False)
    max_abs_residual: float = math.nan
    max_relative_residual: float = math.nan
    opposite_sign_fraction: float = math.nan
    opposite_sign_intervals: list = field(default_factory=list, repr=False)
    t_start: float = math.nan
    t_end: float = math.nan

    def to_dict(self) -> dict:
        return {
            "max_abs_residual": self.max_abs_residual,
            "max_relative_residual": self.max_relative_residual,
            "opposite_sign_fraction": self.opposite_sign_fraction,
            "t_start": self.t_start,
            "t_end": self.t_end,
        }


def _opposite_sign_pieces(t: np.ndarray, a: np.ndarray, b: np.ndarray,
                          good: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end times of the pieces where a·b < 0, a and b linear between samples.

    Each sample interval is cut at the (linearly interpolated) zeros of a and of b; a piece counts
    when a·b < 0 at its midpoint and its interval is ``good``. Adjacent pieces are merged. Error
    O(h^2) in the piece ends.
    """
    t0, t1 = t[:-1], t[1:]
    a0, a1, b0, b1 = a[:-1], a[1:], b[:-1], b[1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        ra = np.where(a0 * a1 < 0, a0 / (a0 - a1), 1.0)
        rb = np.where(b0 * b1 < 0, b0 / (b0 - b1), 1.0)
    bp = np.sort(np.stack([np.zeros_like(ra), ra, rb, np.ones_like(ra)]), axis=0)  # (4, n-1)
    lo, hi = bp[:-1], bp[1:]
    m = 0.5 * (lo + hi)
    neg = ((a0 + (a1 - a0) * m) * (b0 + (b1 - b0) * m) < 0) & (hi > lo) & good[None, :]
    starts = (t0 + (t1 - t0) * lo).T[neg.T]  # interval by interval, pieces in time order
    ends = (t0 + (t1 - t0) * hi).T[neg.T]
    if starts.size == 0:
        return starts, ends
    gap = starts[1:] > ends[:-1] + 1e-12 * (abs(ends[:-1]) + 1.0)
    keep_start = np.r_[True, gap]
    keep_end = np.r_[gap, True]
    return starts[keep_start], ends[keep_end]


def torque_balance(t, elastic, electric, hydro, *, t_start: float | None = None,
                   t_end: float | None = None) -> TorqueBalance:
    """Elastic, electric, hydrodynamic and total torque over [t_start, t_end] (default: all).

    Non-finite samples are dropped from the statistics (kept in the series).
    """
    t, el = as_series(t, elastic)
    _, ec = as_series(t, electric)
    _, hy = as_series(t, hydro)
    ta = t[0] if t_start is None else t_start
    tb = t[-1] if t_end is None else t_end
    sel = (t >= ta) & (t <= tb)
    t, el, ec, hy = t[sel], el[sel], ec[sel], hy[sel]
    tot = el + ec + hy
    ok = np.isfinite(tot)
    if not np.any(ok):
        return TorqueBalance(t, el, ec, hy, tot, t_start=float(ta), t_end=float(tb))
    max_res = float(np.max(np.abs(tot[ok])))
    scale = float(max(np.max(np.abs(el[ok])), np.max(np.abs(ec[ok])), np.max(np.abs(hy[ok]))))
    rel = max_res / scale if scale > 0 else (0.0 if max_res == 0 else math.inf)
    fin = np.isfinite(el) & np.isfinite(hy)
    # only sample intervals with both ends finite count, for the fraction and the intervals
    good = fin[:-1] & fin[1:]
    ps, pe = _opposite_sign_pieces(t, np.where(fin, el, 0.0), np.where(fin, hy, 0.0), good)
    span = float(np.sum(np.diff(t)[good]))
    frac = float(np.sum(pe - ps) / span) if span > 0 else math.nan
    intervals = [(float(a), float(b)) for a, b in zip(ps, pe)]
    return TorqueBalance(t, el, ec, hy, tot, max_res, rel, frac, intervals, float(ta), float(tb))
