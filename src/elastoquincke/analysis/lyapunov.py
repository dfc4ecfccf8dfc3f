r"""The largest Lyapunov exponent of a time stepper: two nearby runs with renormalisation (Benettin's
method), generic over any map that advances a state vector by a fixed time.

Method (Benettin, Galgani, Giorgilli & Strelcyn, Meccanica 15, 1980). A reference run x(t) and a run
y(t) = x(t) + δ(t) started at a distance ‖δ(0)‖ = d₀ are advanced together by the interval τ; after
each interval the distance d_j = ‖δ‖ is recorded and δ is scaled back to length d₀ along its current
direction. The direction aligns with the most unstable one, and

    λ₁ ≈ (1/(Mτ)) Σ_{j=1..M} log(d_j/d₀)

over M intervals after a transient. d₀ must be small enough that δ stays in the linear regime over
one interval (d₀ e^{λτ} ≪ the size of the attractor) and large enough to sit above round-off.

The norm is ‖(y − x)/scale‖₂ with ``scale`` per component (the state's natural units), so that
components of very different size count alike. Neutral directions (a limit cycle's phase, a
continuous symmetry such as the rotation of a 3D state about the field axis) give λ₁ = 0, reached
like O(1/T).

Validated in ``tests/test_lyapunov.py`` on the Lorenz system (σ = 10, ρ = 28, β = 8/3: λ₁ = 0.9056),
a stable limit cycle (van der Pol, λ₁ = 0) and a linear decay (λ₁ = the leading eigenvalue).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError

__all__ = ["LyapunovResult", "largest_lyapunov"]


@dataclass
class LyapunovResult:
    """What :func:`largest_lyapunov` returns.

    ``exponent``: λ₁ over the intervals after the transient; ``stderr``: the standard error of that mean
    from 10 blocks of intervals (a finite-time spread, not a bound on the bias); ``times``: the end time
    of every interval (from the start, transient included); ``log_growth``: log(d_j/d₀) per interval;
    ``running``: the running estimate (cumulative mean of log_growth/τ after the transient; NaN inside
    it); ``tau``, ``d0``, ``n_transient``; ``x_final``: the reference state at the end.
    """

    exponent: float
    stderr: float
    tau: float
    d0: float
    n_transient: int
    times: np.ndarray = field(repr=False)
    log_growth: np.ndarray = field(repr=False)
    running: np.ndarray = field(repr=False)
    x_final: np.ndarray = field(repr=False)

    def finite_time(self, t0: float, t1: float) -> float:
        """The exponent over the intervals that end in (t0, t1] (e.g. the transient alone)."""
        m = (self.times > t0) & (self.times <= t1)
        return float(np.mean(self.log_growth[m]) / self.tau) if m.any() else math.nan


def largest_lyapunov(
    advance: Callable[[np.ndarray], np.ndarray],
    x0,
    *,
    tau: float,
    n_intervals: int,
    n_transient: int = 0,
    d0: float = 1e-8,
    scale=None,
    direction=None,
    seed: int = 0,
) -> LyapunovResult:
    """λ₁ of the map ``advance`` (a state vector → the state a time ``tau`` later) from ``x0``.

    ``n_transient`` intervals are run first with the pair (so the separation direction has aligned)
    but not counted; then ``n_intervals`` are averaged. ``scale``: per-component units of the norm
    (default 1); ``direction``: the first separation (default random, ``seed``).
    """
    tau = float(tau)
    d0 = float(d0)
    if not (math.isfinite(tau) and tau > 0):
        raise ParameterError(f"tau must be a positive time, got {tau}")
    if not (math.isfinite(d0) and d0 > 0):
        raise ParameterError(f"d0 must be a positive distance, got {d0}")
    if int(n_intervals) < 1:
        raise ParameterError(f"n_intervals must be >= 1, got {n_intervals}")
    if int(n_transient) < 0:
        raise ParameterError(f"n_transient must be >= 0, got {n_transient}")
    x = np.array(x0, dtype=float).ravel()
    sc = np.ones_like(x) if scale is None else np.broadcast_to(np.asarray(scale, float), x.shape).copy()
    if direction is None:
        v = np.random.default_rng(seed).standard_normal(x.size)
    else:
        v = np.asarray(direction, float).ravel() / sc
    nv = float(np.linalg.norm(v))
    if not nv > 0:
        raise ParameterError("direction must be a nonzero vector")
    y = x + (d0 / nv) * v * sc
    total = int(n_transient) + int(n_intervals)
    logs = np.empty(total)
    for j in range(total):
        x = np.asarray(advance(x), float).ravel()
        y = np.asarray(advance(y), float).ravel()
        dv = (y - x) / sc
        d = float(np.linalg.norm(dv))
        if not (math.isfinite(d) and d > 0):
            raise FloatingPointError(f"separation became {d} in interval {j}: lower d0 or tau")
        logs[j] = math.log(d / d0)
        y = x + (d0 / d) * dv * sc
    times = tau * np.arange(1, total + 1)
    counted = logs[int(n_transient):]
    running = np.full(total, math.nan)
    running[int(n_transient):] = np.cumsum(counted) / (tau * np.arange(1, counted.size + 1))
    lam = float(np.mean(counted) / tau)
    nb = 10 if counted.size >= 20 else 0
    if nb:
        blocks = np.array([b.mean() / tau for b in np.array_split(counted, nb)])
        err = float(blocks.std(ddof=1) / math.sqrt(nb))
    else:
        err = math.nan
    return LyapunovResult(lam, err, tau, d0, int(n_transient), times, logs, running, x)
