r"""Newton's method and pseudo-arclength continuation for sparse systems G(x, p) = 0.

Used for the relative equilibria of the full model (:mod:`.spinning`, p = log μ̄) and, with the same
code, the two-rod minimal model (:mod:`.minimal`). Keller's pseudo-arclength method: with the unit
tangent τ = (τ_x, τ_p) at a point (x₀, p₀) of the branch, the next point solves

    G(x, p) = 0,     ⟨τ, (x − x₀, p − p₀)⟩_W = Δs,

by Newton's method on the bordered system [[G_x, G_p], [τ_xᵀW, τ_p]] (sparse LU), where W is a
diagonal weight (1/scale², divided by the number of unknowns, so that the parameter and the state
count alike). The tangent is updated from [[G_x, G_p], [τ_oldᵀW, τ_old,p]]τ = (0, 1). Step length
adapts to the Newton iteration count. A fold (saddle-node) is where τ_p changes sign; an ``event``
function of the points (e.g. the largest real part of the eigenvalues) locates stability changes;
both are refined by Brent's method along the arclength from the last point before the event.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.optimize import brentq

__all__ = ["NewtonError", "newton", "BranchPoint", "Branch", "continue_branch"]


class NewtonError(RuntimeError):
    """Newton's method did not converge."""


def _solve(A, b):
    if sp.issparse(A):
        return spla.splu(sp.csc_matrix(A)).solve(b)
    return np.linalg.solve(A, b)


def newton(F: Callable, J: Callable, x0: np.ndarray, *, tol: float = 1e-10, maxit: int = 30,
           damping: bool = True) -> tuple[np.ndarray, int]:
    """Solve F(x) = 0 from x0 (sparse or dense Jacobian J(x)).

    Converged when the relative step ‖δx‖ ≤ tol (1 + ‖x‖), or when the step stagnates below 1e-7
    relative (round-off floor of the stiff filament rows). With ``damping`` a step that raises ‖F‖
    by more than a factor of 10 is halved (up to 8 times). Returns (x, iterations).
    """
    x = np.array(x0, dtype=float, copy=True)
    prev = math.inf
    fx = F(x)
    for it in range(1, maxit + 1):
        dx = _solve(J(x), -fx)
        if not np.all(np.isfinite(dx)):
            raise NewtonError("Newton step is not finite (singular Jacobian?)")
        lam = 1.0
        xn = x + dx
        fn = F(xn)
        if damping:
            f0 = np.linalg.norm(fx)
            for _ in range(8):
                if np.all(np.isfinite(fn)) and np.linalg.norm(fn) <= 10.0 * f0 + 1e-300:
                    break
                lam *= 0.5
                xn = x + lam * dx
                fn = F(xn)
        x, fx = xn, fn
        step = lam * np.linalg.norm(dx)
        scale = 1.0 + np.linalg.norm(x)
        if step <= tol * scale:
            return x, it
        if it >= 3 and step > 0.5 * prev and step <= 1e-7 * scale:
            return x, it
        prev = step
    raise NewtonError(f"Newton did not converge in {maxit} iterations (last step {step:.3g})")


@dataclass
class BranchPoint:
    """A point of a branch: state ``x``, parameter ``p``, unit tangent, monitor output ``info``."""

    x: np.ndarray
    p: float
    tangent: np.ndarray
    info: dict = field(default_factory=dict)
    kind: str = "regular"  # "regular", "fold", "event", "start"


@dataclass
class Branch:
    points: list[BranchPoint]
    special: list[BranchPoint]
    stopped: str = ""

    @property
    def p(self) -> np.ndarray:
        return np.array([pt.p for pt in self.points])


def continue_branch(
    G: Callable[[np.ndarray, float], np.ndarray],
    Gx: Callable[[np.ndarray, float], object],
    Gp: Callable[[np.ndarray, float], np.ndarray],
    x0: np.ndarray,
    p0: float,
    *,
    p_min: float,
    p_max: float,
    ds: float = 0.05,
    ds_min: float = 1e-5,
    ds_max: float = 0.2,
    max_steps: int = 200,
    direction: int = +1,
    scale: np.ndarray | None = None,
    monitor: Callable[[np.ndarray, float], dict] | None = None,
    event: Callable[[dict], float] | None = None,
    newton_tol: float = 1e-9,
    stop: Callable[[BranchPoint], str | None] | None = None,
) -> Branch:
    """Pseudo-arclength continuation of G(x, p) = 0 from a solution (x0, p0).

    ``direction`` is the initial sign of dp/ds. ``scale`` — typical magnitude of each unknown (default:
    max(1, |x0|)). ``monitor(x, p)`` returns a dict stored with each point (e.g. eigenvalues);
    ``event(info)`` a real number whose sign changes are located (e.g. max Re σ). Stops when p leaves
    [p_min, p_max], after ``max_steps``, when ``stop(point)`` returns a reason, or when the step length
    falls below ``ds_min``.
    """
    nx = x0.size
    scale = np.maximum(np.abs(x0), 1.0) if scale is None else np.asarray(scale, float)
    w = np.concatenate([1.0 / (scale**2 * nx), [1.0]])

    def sparse(A):
        return sp.csc_matrix(A) if not sp.issparse(A) else A.tocsc()

    def bordered(x, p, row):
        A = sparse(Gx(x, p))
        return sp.bmat([[A, Gp(x, p)[:, None]], [row[None, :nx], row[nx:][None, :]]], format="csc")

    def tangent(x, p, t_old):
        K = bordered(x, p, t_old * w)
        rhs = np.zeros(nx + 1)
        rhs[-1] = 1.0
        t = spla.splu(K).solve(rhs)
        return t / math.sqrt(np.sum(w * t * t))

    def correct(x_pred, p_pred, t, pt0):
        y = np.concatenate([x_pred, [p_pred]])
        y0 = np.concatenate([pt0.x, [pt0.p]])
        s_target = np.sum(w * t * (y - y0))
        prev = math.inf
        for it in range(1, 16):
            x, p = y[:nx], y[nx]
            r = np.concatenate([G(x, p), [np.sum(w * t * (y - y0)) - s_target]])
            dy = spla.splu(bordered(x, p, t * w)).solve(-r)
            if not np.all(np.isfinite(dy)):
                return None, it
            y = y + dy
            step = math.sqrt(np.sum(w * dy * dy))
            if step < newton_tol:
                return y, it
            if it >= 3 and (step > 0.5 * prev or step > 1.0):
                if step < 1e-6:  # stagnation at the round-off floor (fine grids)
                    return y, it
                return None, it
            prev = step
        return None, 16

    # initial tangent: solve with the guess (0, ..., 0, direction)
    t0 = np.zeros(nx + 1)
    t0[-1] = float(direction)
    t = tangent(x0, p0, t0)
    if t[-1] * direction < 0:
        t = -t
    info0 = monitor(x0, p0) if monitor else {}
    pts = [BranchPoint(np.array(x0, float), float(p0), t, info0, "start")]
    special: list[BranchPoint] = []
    stopped = f"max_steps={max_steps} reached"
    h = ds
    steps = 0

    def step_from(pt, hh):
        yp = np.concatenate([pt.x, [pt.p]]) + hh * pt.tangent
        y, it = correct(yp[:nx], yp[nx], pt.tangent, pt)
        if y is None:
            return None, it
        x, p = y[:nx], float(y[nx])
        tn = tangent(x, p, pt.tangent)
        if np.sum(w * tn * pt.tangent) < 0:
            tn = -tn
        return BranchPoint(x, p, tn), it

    while steps < max_steps:
        cur = pts[-1]
        new, it = step_from(cur, h)
        if new is None:
            h *= 0.5
            if h < ds_min:
                stopped = "step length below ds_min (corrector failed)"
                break
            continue
        steps += 1
        new.info = monitor(new.x, new.p) if monitor else {}
        # fold: dp/ds changes sign
        if cur.tangent[-1] * new.tangent[-1] < 0:
            try:
                hf = brentq(lambda hh, c=cur: step_from(c, hh)[0].tangent[-1], 0.0, h,
                            xtol=1e-10 * max(1, h))
                fp = step_from(cur, hf)[0]
                fp.info = monitor(fp.x, fp.p) if monitor else {}
                fp.kind = "fold"
                special.append(fp)
            except (ValueError, AttributeError):
                pass
        if event is not None and cur.info and new.info:
            ga, gb = event(cur.info), event(new.info)
            if np.isfinite(ga) and np.isfinite(gb) and ga * gb < 0:
                try:
                    he = brentq(lambda hh, c=cur: event(monitor(*_xp(step_from(c, hh)[0]))), 0.0, h,
                                xtol=1e-8 * max(1, h))
                    ep = step_from(cur, he)[0]
                    ep.info = monitor(ep.x, ep.p)
                    ep.kind = "event"
                    special.append(ep)
                except (ValueError, AttributeError):
                    pass
        pts.append(new)
        if not (p_min <= new.p <= p_max):
            stopped = f"parameter left [{p_min:g}, {p_max:g}]"
            break
        if stop is not None:
            why = stop(new)
            if why:
                stopped = why
                break
        if it <= 3:
            h = min(h * 1.5, ds_max)
        elif it >= 6:
            h = max(h * 0.5, ds_min)
    return Branch(pts, special, stopped)


def _xp(pt: BranchPoint):
    return pt.x, pt.p
