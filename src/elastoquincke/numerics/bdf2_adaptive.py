r"""Second-order scheme with error estimate and step-size control: ``scheme="bdf2-adaptive"``.

The equations and their linearisation are those of ``scheme="bdf2"`` (:mod:`.bdf2`: the tension
solved together with the shape, the penalty of eq. fila_T implicit); only the step changes from
step to step, in the manner of ``scipy.integrate.solve_ivp``: ``Numerics(rtol=..., atol=...)``, with
``Numerics.dt`` the first step.

* **Variable-step BDF2.** With h = t_{k+1} − t_k and the step ratio ω = h / (t_k − t_{k−1}),

      a0 X^{k+1} − a1 X^k + a2 X^{k−1} = rhs^{k+1},   a0 = (1 + 2ω) / ((1 + ω) h),
      a1 = (1 + ω) / h,   a2 = ω² / ((1 + ω) h),

  for r, x_p, θ, P_Q, P_3 (eqs. fila_pos, num_bc_s0_1, num_fix_tangent, num_PQ3), and the explicit
  coefficients extrapolated linearly in time, X* = (1 + ω) X^k − ω X^{k−1} (ω = 1: the fixed-step
  scheme exactly). It is zero-stable for ω < 1 + √2; the steps keep ω ≤ 2. The first step is
  backward Euler (no history), as in ``bdf2``.
* **Error estimate (Milne's device).** The predictor is the quadratic through X^{k−2}, X^{k−1}, X^k
  extrapolated to t_{k+1}; its error is −h(h + h_k)(h + h_k + h_{k−1}) X'''/6, that of the corrector
  (1 + ω)² h³ X''' / (6ω(1 + 2ω)), so the local error of the step is
  est = C / (C + P) · (X_corr − X_pred) (2/11 of the difference at ω = 1). It is measured on the
  differential unknowns that feed back into the dynamics: θ, P_Q, P_3 and the filament shape
  r_j − r_0 (not x_p, which nothing depends on; the tension, U and Ω are algebraic). The norm is the
  maximum over θ, P_Q, P_3 and the shape (root mean square over the nodes) of |est| / (atol + rtol·m
  + 1e-9·|X|), m the largest departure of the component
  from its initial value so far in the run (for the shape: max_j |(r_j − r_0) − (r_j − r_0)(t=0)|)
  — relative control of the small growing perturbation of the linear regime, which sets the growth
  rate, without collapsing steps where θ passes through zero.
* **Controller.** Accept when the norm is ≤ 1; the next step is h·min(3, max(0.2, 0.9·err^{−1/3}))
  (0.2 after a rejection at most, and no growth on the step that follows a rejection; a step whose
  solution is not finite is retried at h/4). The first
  two steps (backward Euler, then BDF2 with ω = 1) are taken at ``dt`` without an estimate (the
  predictor needs three levels).
* **Samples on the grid.** The run loop's time grid stays t = k·``dt`` with samples every
  ``save_stride`` grid steps (:class:`~elastoquincke.params.Numerics`); one :meth:`~BDF2AdaptiveStepper.
  step` of this stepper goes from one sample time to the next (``State.step`` jumps by
  ``save_stride``), landing exactly on it: the remaining time is cut into the fewest equal steps no
  longer than SNAP = 0.8 times the controller's proposal (recomputed after every step; the margin
  keeps a proposal that only just reaches a longer step from trying it and failing) and at most
  twice the previous step, so no step is tiny and the step ratio stays 1 inside an interval. The
  saved samples are true states of the scheme, not interpolants; the largest step is the save
  interval, and the steps are save_every / k (k = 1, 2, 3, …).

The state after each sample carries everything the next step needs — the two previous levels, the
last two step sizes, the proposed step, the running magnitudes and the step counts — in
:attr:`State.history` (layout: :data:`HISTORY`), so checkpoint and resume are exact.
"""

from __future__ import annotations

import math

import numpy as np

from ..params import Numerics, Params
from ._bdf2_kernels import bdf_system
from ._jit import njit
from .banded import band_solve
from .bdf2 import BDF2Stepper
from .state import State

__all__ = ["BDF2AdaptiveStepper", "build", "HISTORY", "SAFETY", "FAC_MIN", "FAC_MAX", "OMEGA_MAX", "SNAP"]

#: the controller's safety factor, smallest and largest change of the proposed step per step
SAFETY, FAC_MIN, FAC_MAX = 0.9, 0.2, 3.0
#: largest ratio of two successive steps (variable-step BDF2 is zero-stable for ω < 1 + √2)
OMEGA_MAX = 2.0
#: round-off floor of the tolerance, relative to the magnitude of the unknown itself: the departures
#: that set the scale can be far smaller than the unknown (r_j − r_0 ~ 1 departs from the straight
#: filament only by the small shape perturbation of the linear phase), and an estimate below
#: ~1e-9·|X| measures the round-off of the coupled solve (~1e-10 in r at N = 201), not the
#: truncation error
ROUND_FLOOR = 1e-9
#: a step that lands on a sample time is tried only if it is <= SNAP × the proposal
SNAP = 0.8
#: a step below this fraction of ``dt`` means the controller failed (reported as a blow-up)
H_MIN_FRACTION = 1e-6

#: layout of :attr:`State.history` after the first step (n grid points): (name, offset(n), length(n))
HISTORY = (
    ("r_km1", lambda n: 0, lambda n: 2 * n), ("xp_km1", lambda n: 2 * n, lambda n: 2),
    ("PQ_km1", lambda n: 2 * n + 2, lambda n: 1), ("P3_km1", lambda n: 2 * n + 3, lambda n: 1),
    ("r_km2", lambda n: 2 * n + 4, lambda n: 2 * n), ("xp_km2", lambda n: 4 * n + 4, lambda n: 2),
    ("PQ_km2", lambda n: 4 * n + 6, lambda n: 1), ("P3_km2", lambda n: 4 * n + 7, lambda n: 1),
    ("theta_km2", lambda n: 4 * n + 8, lambda n: 1), ("h_k", lambda n: 4 * n + 9, lambda n: 1),
    ("h_km1", lambda n: 4 * n + 10, lambda n: 1), ("h_next", lambda n: 4 * n + 11, lambda n: 1),
    ("levels", lambda n: 4 * n + 12, lambda n: 1), ("n_accepted", lambda n: 4 * n + 13, lambda n: 1),
    ("n_rejected", lambda n: 4 * n + 14, lambda n: 1), ("maxdev_theta", lambda n: 4 * n + 15, lambda n: 1),
    ("maxdev_PQ", lambda n: 4 * n + 16, lambda n: 1), ("maxdev_P3", lambda n: 4 * n + 17, lambda n: 1),
    ("maxdev_shape", lambda n: 4 * n + 18, lambda n: 1),
)


def history_size(n: int) -> int:
    return 4 * n + 19


# ---------------------------------------------------------------------------------------------------
# compiled kernels
# ---------------------------------------------------------------------------------------------------


@njit
def _var_step(r, r1, T_old, th, th1, pq, pq1, p3, p31, x, x1, order, h, w, co, SS, SW, kl, ext0,
              lastrow, M, ext, b, rows, cols, work):  # pragma: no cover - compiled
    """One variable-step BDF2 step (order 2, ratio ``w``) or backward-Euler start (order 1).

    Returns [U_y, U_z, Ω, P_Q, P_3 | r^{k+1} (2N) | T^{k+1} (N) | x_p^{k+1} (2) | θ^{k+1} | θ*].
    """
    n = r.shape[0]
    nu = 3 * n + 5
    if order == 1:
        a0, a1, a2 = 1.0 / h, 1.0 / h, 0.0
        e1, e0 = 1.0, 0.0
    else:
        a0 = (1.0 + 2.0 * w) / ((1.0 + w) * h)
        a1 = (1.0 + w) / h
        a2 = w * w / ((1.0 + w) * h)
        e1, e0 = 1.0 + w, w
    co[10] = a0
    r_ext = work[: 2 * n].reshape(n, 2)
    r_hist = work[2 * n : 4 * n].reshape(n, 2)
    for j in range(n):
        for a in range(2):
            r_ext[j, a] = e1 * r[j, a] - e0 * r1[j, a]
            r_hist[j, a] = (a1 * r[j, a] - a2 * r1[j, a]) / a0
    th_ext = (1.0 + w) * th - w * th1
    th_hist = (a1 * th - a2 * th1) / a0
    pq_hist = (a1 * pq - a2 * pq1) / a0
    p3_hist = (a1 * p3 - a2 * p31) / a0
    xh = work[4 * n : 4 * n + 2]
    xh[0] = (a1 * x[0] - a2 * x1[0]) / a0
    xh[1] = (a1 * x[1] - a2 * x1[1]) / a0
    bdf_system(r_ext, r_hist, T_old, th_ext, th_hist, pq_hist, p3_hist, xh, co, SS, SW, kl, 1, rows,
               cols, M, b)
    for i in range(nu):
        ext[i] = ext0[i]
    u = work[4 * n + 2 : 4 * n + 2 + nu]
    band_solve(M, b, kl, ext, lastrow, co[12], u)
    out = np.empty(5 + 3 * n + 4)
    for i in range(5):
        out[i] = u[i]
    o_T = 5 + 2 * n
    for j in range(n):
        out[5 + 2 * j] = u[6 + 3 * j]
        out[6 + 2 * j] = u[7 + 3 * j]
        out[o_T + j] = u[5 + 3 * j]
    o = o_T + n
    out[o] = xh[0] + u[0] / a0
    out[o + 1] = xh[1] + u[1] / a0
    out[o + 2] = th_hist + u[2] / a0
    out[o + 3] = th_ext
    return out


@njit
def _adaptive_advance(r, T, x, th, pq, p3, th1, H, t, t_target, ctl, shape0, co, SS, SW, kl, ext0,
                      lastrow, M, ext, b, rows, cols, work):  # pragma: no cover - compiled
    """Steps from t to t_target (landing on it) under error control; ``H`` (history, updated in
    place) as :data:`HISTORY`. ``ctl`` = [rtol, atol, h_max, h_min, safety, fac_min, fac_max, θ(0),
    P_Q(0), P_3(0), round-off floor, snap, ω_max], ``shape0`` = r_j − r_0 at t = 0 (the magnitudes m
    are those of the departures from the initial state).

    Returns (out, θ^k, status): the array of the last accepted step (as :func:`_var_step`), θ before it
    and 0, or 1 if the controller failed (a non-finite solution or a step below h_min: ``out`` is then
    that of the failed attempt).
    """
    n = r.shape[0]
    rtol, atol, h_max, h_min = ctl[0], ctl[1], ctl[2], ctl[3]
    safety, fac_min, fac_max = ctl[4], ctl[5], ctl[6]
    th0, pq0, p30 = ctl[7], ctl[8], ctl[9]
    rf = ctl[10]
    o1 = 0
    o2 = 2 * n + 4
    io = 4 * n + 9
    # current level (copies: the arrays of a step's output are replaced as the run goes)
    rc = r.copy()
    Tc = T.copy()
    xc = x.copy()
    r1 = H[o1 : o1 + 2 * n].copy().reshape(n, 2)
    x1 = H[o1 + 2 * n : o1 + 2 * n + 2].copy()
    r2 = H[o2 : o2 + 2 * n].copy().reshape(n, 2)
    x2 = H[o2 + 2 * n : o2 + 2 * n + 2].copy()
    pq1, p31 = H[o1 + 2 * n + 2], H[o1 + 2 * n + 3]
    pq2, p32, th2 = H[o2 + 2 * n + 2], H[o2 + 2 * n + 3], H[o2 + 2 * n + 4]
    h1, h2, h_prop = H[io], H[io + 1], H[io + 2]
    lev = int(H[io + 3])
    n_acc, n_rej = H[io + 4], H[io + 5]
    g_th, g_pq, g_p3, g_sh = H[io + 6], H[io + 7], H[io + 8], H[io + 9]
    if lev == 0:  # the start: no previous level
        r1[:, :] = rc
        x1[:] = xc
        pq1, p31, th1 = pq, p3, th
    o_T = 5 + 2 * n
    o_x = o_T + n
    status = 0
    rejected = False  # the step being tried follows a rejection: no growth when it is accepted
    out = np.empty(0)
    while True:
        rem = t_target - t
        # equal steps to the sample time: the fewest k with rem / k <= SNAP·h_prop (SNAP < 1: a
        # margin, so that a proposal that only just reaches the next longer step does not try it and
        # fail), and with a step ratio <= OMEGA_MAX (zero-stability)
        snap = ctl[11]
        hp = min(h_prop, h_max / snap)
        k = math.ceil(rem / (snap * hp) * (1.0 - 1e-12))
        if lev >= 1:
            k = max(k, math.ceil(rem / (ctl[12] * h1) * (1.0 - 1e-12)))
        land = k <= 1
        h = rem if land else rem / k
        order = 1 if lev == 0 else 2
        w = h / h1 if lev >= 1 else 1.0
        out = _var_step(rc, r1, Tc, th, th1, pq, pq1, p3, p31, xc, x1, order, h, w, co, SS, SW, kl,
                        ext0, lastrow, M, ext, b, rows, cols, work)
        finite = math.isfinite(out[2])
        for i in range(5, o_T):
            if not math.isfinite(out[i]):
                finite = False
        if not finite:
            n_rej += 1.0
            rejected = True
            h_prop = 0.25 * h
            if h_prop < h_min:
                status = 1
                break
            continue
        th_new = out[o_x + 2]
        fac_next = -1.0
        if lev >= 2:
            # quadratic predictor through levels k-2, k-1, k (Lagrange weights at t_{k+1})
            L0 = (h + h1) * (h + h1 + h2) / (h1 * (h1 + h2))
            L1 = -h * (h + h1 + h2) / (h1 * h2)
            L2 = h * (h + h1) / ((h1 + h2) * h2)
            Cc = (1.0 + w) * (1.0 + w) * h * h * h / (6.0 * w * (1.0 + 2.0 * w))
            Pp = h * (h + h1) * (h + h1 + h2) / 6.0
            ce = Cc / (Cc + Pp)
            err = 0.0
            e = ce * abs(th_new - (L0 * th + L1 * th1 + L2 * th2))
            err = max(err, e / (atol + rtol * max(g_th, abs(th_new - th0)) + rf * abs(th_new)))
            e = ce * abs(out[3] - (L0 * pq + L1 * pq1 + L2 * pq2))
            err = max(err, e / (atol + rtol * max(g_pq, abs(out[3] - pq0)) + rf * abs(out[3])))
            e = ce * abs(out[4] - (L0 * p3 + L1 * p31 + L2 * p32))
            err = max(err, e / (atol + rtol * max(g_p3, abs(out[4] - p30)) + rf * abs(out[4])))
            # shape r_j - r_0: its magnitude first, then the estimate
            sh = g_sh
            ln = 0.0
            for j in range(1, n):
                for a in range(2):
                    d = out[5 + 2 * j + a] - out[5 + a]
                    sh = max(sh, abs(d - shape0[j, a]))
                    ln = max(ln, abs(d))
            sc = atol + rtol * sh + rf * ln
            ss = 0.0  # root mean square over the nodes: the estimate of each node is noisy
            for j in range(1, n):
                for a in range(2):
                    pj = L0 * rc[j, a] + L1 * r1[j, a] + L2 * r2[j, a]
                    p0 = L0 * rc[0, a] + L1 * r1[0, a] + L2 * r2[0, a]
                    e = ce * ((out[5 + 2 * j + a] - out[5 + a]) - (pj - p0))
                    ss += e * e
            err = max(err, math.sqrt(ss / (2 * (n - 1))) / sc)
            if err > 1.0:
                n_rej += 1.0
                rejected = True
                h_prop = h * max(fac_min, safety * err ** (-1.0 / 3.0))
                if h_prop < h_min:
                    status = 1
                    break
                continue
            fac_next = fac_max if err == 0.0 else min(fac_max, safety * err ** (-1.0 / 3.0))
            if rejected:
                fac_next = min(fac_next, 1.0)
                rejected = False
        # accepted: shift the levels
        r2[:, :] = r1
        x2[:] = x1
        pq2, p32, th2 = pq1, p31, th1
        r1[:, :] = rc
        x1[:] = xc
        pq1, p31, th1 = pq, p3, th
        for j in range(n):
            rc[j, 0] = out[5 + 2 * j]
            rc[j, 1] = out[6 + 2 * j]
            Tc[j] = out[o_T + j]
        xc[0] = out[o_x]
        xc[1] = out[o_x + 1]
        pq, p3, th = out[3], out[4], th_new
        h2 = h1
        h1 = h
        lev = min(lev + 1, 2)
        n_acc += 1.0
        g_th = max(g_th, abs(th - th0))
        g_pq = max(g_pq, abs(pq - pq0))
        g_p3 = max(g_p3, abs(p3 - p30))
        for j in range(1, n):
            for a in range(2):
                g_sh = max(g_sh, abs(rc[j, a] - rc[0, a] - shape0[j, a]))
        if fac_next > 0.0:
            h_prop = h * fac_next
        if land:
            t = t_target
            break
        t = t + h
    # write the history back
    H[o1 : o1 + 2 * n] = r1.reshape(2 * n)
    H[o1 + 2 * n : o1 + 2 * n + 2] = x1
    H[o1 + 2 * n + 2] = pq1
    H[o1 + 2 * n + 3] = p31
    H[o2 : o2 + 2 * n] = r2.reshape(2 * n)
    H[o2 + 2 * n : o2 + 2 * n + 2] = x2
    H[o2 + 2 * n + 2] = pq2
    H[o2 + 2 * n + 3] = p32
    H[o2 + 2 * n + 4] = th2
    H[io] = h1
    H[io + 1] = h2
    H[io + 2] = h_prop
    H[io + 3] = lev
    H[io + 4] = n_acc
    H[io + 5] = n_rej
    H[io + 6] = g_th
    H[io + 7] = g_pq
    H[io + 8] = g_p3
    H[io + 9] = g_sh
    return out, th1, status


# ---------------------------------------------------------------------------------------------------
# the stepper
# ---------------------------------------------------------------------------------------------------


class BDF2AdaptiveStepper(BDF2Stepper):
    """Variable-step BDF2 with error control (module docstring); one :meth:`step` = one save interval.

    Attributes after a run: :meth:`step_counts` gives the accepted and rejected steps of a state.
    """

    adaptive = True

    def __init__(self, params: Params, numerics: Numerics):
        self._stride = numerics.save_stride
        # BDF2Stepper's set-up, then two calls of step(): compiles (or loads) the adaptive kernel
        super().__init__(params, numerics)

    def _setup(self) -> None:
        super()._setup()
        nm = self.numerics
        s0 = self.initial_state()
        self._ctl = np.array([nm.rtol, nm.atol, nm.save_stride * nm.dt, H_MIN_FRACTION * nm.dt,
                              SAFETY, FAC_MIN, FAC_MAX, s0.theta, s0.P_Q, s0.P_3, ROUND_FLOOR, SNAP,
                              OMEGA_MAX])
        self._shape0 = s0.r - s0.r[0]

    def _to(self, st: State, target: int) -> State:
        """The state at grid step ``target`` (> st.step), stepping under error control."""
        n = self.grid.n
        if st.history is None:
            H = np.zeros(history_size(n))
            H[4 * n + 11] = self.dt  # the first step
        else:
            H = st.history.copy()
        out, th_prev, status = _adaptive_advance(
            st.r, st.tension, st.x_p, st.theta, st.P_Q, st.P_3, st.theta_prev, H, st.t,
            target * self.dt, self._ctl, self._shape0, self._co, self._SS, self._SW, self._kl, self._ext0,
            self._lastrow, self._M, self._ext, self._b, self._rows, self._cols, self._work,
        )
        o_T = 5 + 2 * n
        o_x = o_T + n
        om = float(out[2]) if status == 0 else math.nan  # a failed controller reads as a blow-up
        return State(
            t=target * self.dt,
            step=target,
            theta=float(out[o_x + 2]),
            theta_prev=float(th_prev),
            P_Q=float(out[3]),
            P_3=float(out[4]),
            omega=om,
            x_p=out[o_x : o_x + 2],
            U=out[:2],
            r=out[5:o_T].reshape(n, 2),
            tension=out[o_T:o_x],
            theta_check=float(out[o_x + 3]),
            history=H,
        )

    def _next_target(self, step: int) -> int:
        target = (step // self._stride + 1) * self._stride
        return min(target, max(self.numerics.n_steps, step + 1))

    def step(self, st: State) -> State:
        """From one sample time to the next: grid step ``st.step`` to the next multiple of
        ``save_stride`` (or to ``n_steps``), in as many controlled steps as the error needs."""
        return self._to(st, self._next_target(st.step))

    def advance(self, st: State, n_steps: int) -> tuple[State, int]:
        """To grid step ``st.step + n_steps``, landing on every sample time on the way (the same
        numbers as calls of :meth:`step`); ``(state, n_done)`` as for the fixed-step schemes, n_done in
        grid steps, short of ``n_steps`` when the solution stopped being finite."""
        n_steps = int(n_steps)
        if n_steps < 1:
            raise ValueError(f"n_steps must be >= 1, got {n_steps}")
        goal = st.step + n_steps
        start = st.step
        while st.step < goal:
            st = self._to(st, min(self._next_target(st.step), goal))
            if not (math.isfinite(st.omega) and np.isfinite(st.r).all()):
                break
        return st, st.step - start

    def step_counts(self, st: State) -> tuple[int, int]:
        """(accepted, rejected) steps from the start of the run to ``st``."""
        if st.history is None:
            return 0, 0
        n = self.grid.n
        return int(st.history[4 * n + 13]), int(st.history[4 * n + 14])


def build(params: Params, numerics: Numerics, backend: str | None = None) -> BDF2AdaptiveStepper:
    """The registry's builder of ``scheme="bdf2-adaptive"`` with the filament (compiled kernels)."""
    if backend == "numpy":
        raise ValueError("scheme 'bdf2-adaptive' has no NumPy implementation; use backend='numba' "
                         "(or None)")
    return BDF2AdaptiveStepper(params, numerics)
