r"""Prescribed-oscillation mode of the simulator: a filament clamped to a base that rocks on an arc (§4.2).

This is the numerical experiment behind Table 1 and Figs. 11–12 of the paper: no sphere, no dipole, no
force or torque balance. The filament base J is driven on a circular arc of radius δ about a pivot V,

    θ'(t) = Θ̃ sin(σ_i t),      r(0, t) = V + δ (cos θ', sin θ'),      r_s(0, t) = (cos θ', sin θ'),

i.e. the tangent at J stays along the radius V→J (orthogonal to the arc), and the filament obeys the
same eqs. fila_pos / fila_T with the same free end (eqs. BC_s1) as in the full simulator.

Frame
-----
The paper's §4.2 frame shifted along e_y so that the **pivot V is at the origin**: components (y, z),
rest filament along +e_y from (δ, 0) to (δ + 1, 0); θ' rotates about +e_x. (The paper puts the particle
centre P at the origin and V at (β, 0); forces and the torque about V do not depend on that shift.)
In the simulator's own variables this is θ = π/2 + θ' (its r_s(0) = (sin θ, −cos θ)).

Discretisation
--------------
:class:`PrescribedBaseStepper` subclasses :class:`~elastoquincke.numerics.paper_numpy.PaperStepper` and
keeps its Appendix A scheme — tension T^{k+1} from r^k (eq. fila_T with the penalty), then one backward-Euler
solve for r^{k+1} with the tension terms implicit, the same interior PDE rows, row scaling, unknown
ordering [U_y, U_z, Ω, P_Q, P_3, y_0, z_0, …] and free-end rows — and replaces only the nine base rows:

* rows 0–4 (particle unknowns) become trivial identity rows: U = ṙ_J(t^{k+1}), Ω = θ'_t(t^{k+1}),
  P_Q = P_3 = 0. Nothing else refers to those columns, so they are reported values only;
* rows 5, 6: r^{k+1}_0 = V + δ e_r(θ'(t^{k+1}))   (Dirichlet, replaces eq. num_bc_s0_1);
* rows 7, 8: D1 r^{k+1}|_0 = e_r(θ'(t^{k+1}))  (times h, like eq. num_fix_tangent), with the exact
  prescribed angle at the new time level (no small-angle linearisation is needed: it is known).

Tension base condition (§2.4): 2cT_s + 6c r_ss·r_sss = −μ̄ r_s·r_t at s = 0. Here r_s·r_t at s = 0 is
**known** from the prescribed motion, at the new time level t^{k+1}: r_t(0) = δθ'_t e_θ and
r_s(0) = e_r, so r_s·r_t = δθ'_t e_r·e_θ = 0 exactly (a radial tangent on a circular path). The rest of
the condition (r_ss·r_sss from r^k) is lagged as in the paper's scheme.

:class:`FastPrescribedStepper` is the same step compiled (``prescribed_step`` of
:mod:`~elastoquincke.numerics._paper_kernels`, which reuses the paper kernel's tension solve and
interior and free-end rows); :func:`run_prescribed` uses it unless ``backend="numpy"``.

Outputs (:func:`run_prescribed`): the force of the filament on the base F = [−r_sss + T r_s]|_{s=0}
(eq. non_elastic_force) and its torque about the pivot,
Γ_x|_V = [(r_0 − V) × F + r_s × r_ss]_x|_{s=0} (eq. non_elastic_torque moved from P to V), both from the
discrete solution (one-sided second-order stencils at s = 0, T the tension of the step). Linearised, with
r_s ≈ e_y and T ≈ 0, these are F_z = −z_sss(0) and Γ_x|_V = z_ss(0) + δF_z, the sign conventions of
:mod:`elastoquincke.theory.ehd`.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..params import Numerics, ParameterError, Params, _check, _number
from ..physics import filament as fil
from ._jit import warn_once
from .fast import FastPaperStepper, load_kernels
from .paper_numpy import PaperStepper
from .state import N_PARTICLE, State

__all__ = ["PrescribedBaseStepper", "FastPrescribedStepper", "make_prescribed_stepper", "run_prescribed",
           "PRESCRIBED_VARIABLES"]

#: Time series of :func:`run_prescribed`: name → (long_name).
PRESCRIBED_VARIABLES = {
    "theta": "prescribed base angle theta' = amplitude*sin(sigma_i*t) (rad)",
    "F_z": "z force of the filament on the base, [-r_sss + T r_s]_z at s=0",
    "F_y": "y force of the filament on the base, [-r_sss + T r_s]_y at s=0",
    "torque_V": "x torque of the filament on the base about the pivot V, Gamma_x|_V",
    "tension_base": "line tension T at s=0",
    "inextensibility_error": "max_s | |r_s| - 1 |",
}


class PrescribedBaseStepper(PaperStepper):
    """Appendix A scheme with the base J driven on an arc about the pivot V (module docstring).

    Parameters
    ----------
    params
        Only ``mu``, ``eps`` (through c) and ``beta_p`` are used (no sphere, no field).
    numerics
        ``n`` and ``dt`` are used.
    delta
        Arc radius δ = |VJ| (signed: δ < 0 puts J on the other side of V, as δ = α − β of eq. delta).
    amplitude, sigma_i
        θ'(t) = amplitude · sin(sigma_i · t).
    """

    model = "prescribed"

    def __init__(self, params: Params, numerics: Numerics, *, delta: float, amplitude: float,
                 sigma_i: float):
        # set before PaperStepper.__init__, whose _setup() calls _boundary_entries(dummy=True)
        self.delta = float(delta)
        self.amplitude = float(amplitude)
        self.sigma_i = float(sigma_i)
        self.pivot = np.zeros(2)
        super().__init__(params, numerics)

    # ---- the prescribed motion --------------------------------------------------------------------
    def angle(self, t: float) -> float:
        """θ'(t) = Θ̃ sin(σ_i t)."""
        return self.amplitude * math.sin(self.sigma_i * t)

    def angle_rate(self, t: float) -> float:
        """θ'_t(t) = Θ̃ σ_i cos(σ_i t)."""
        return self.amplitude * self.sigma_i * math.cos(self.sigma_i * t)

    def base_position(self, t: float) -> np.ndarray:
        """r(0, t) = V + δ e_r(θ')."""
        a = self.angle(t)
        return self.pivot + self.delta * np.array([math.cos(a), math.sin(a)])

    def base_tangent(self, t: float) -> np.ndarray:
        """r_s(0, t) = e_r(θ') = (cos θ', sin θ')."""
        a = self.angle(t)
        return np.array([math.cos(a), math.sin(a)])

    def base_velocity(self, t: float) -> np.ndarray:
        """r_t(0, t) = δ θ'_t e_θ, e_θ = (−sin θ', cos θ')."""
        a = self.angle(t)
        return self.delta * self.angle_rate(t) * np.array([-math.sin(a), math.cos(a)])

    def base_rs_dot_rt(self, t: float) -> float:
        """r_s·r_t at s = 0 from the prescribed motion (zero up to round-off: radial tangent)."""
        return float(self.base_tangent(t) @ self.base_velocity(t))

    # ---- boundary rows ----------------------------------------------------------------------------
    def _boundary_entries(self, dummy=False, st: State | None = None, T0: float = 0.0):
        """Rows 0–8 (trivial particle rows, Dirichlet base position and tangent) + PaperStepper's
        four free-end rows, in a fixed order. Nothing here depends on the state, so it is built once."""
        cached = getattr(self, "_entries_cache", None)
        if cached is not None:
            return cached
        h = self.grid.h
        out = [(i, i, 1.0) for i in range(N_PARTICLE)]  # rows 0..4: identity on U_y, U_z, Ω, P_Q, P_3
        out += [(5, int(self.cy(0)), 1.0), (6, int(self.cz(0)), 1.0)]  # r_0 = J(t^{k+1})
        n1, w1 = self._d1_0
        out += [(7, int(self.cy(jj)), w * h) for jj, w in zip(n1, w1)]  # h D1 y|_0 = h cos θ'
        out += [(8, int(self.cz(jj)), w * h) for jj, w in zip(n1, w1)]  # h D1 z|_0 = h sin θ'
        # free end (eq. BC_s1_r) exactly as in PaperStepper: rows from 9 + 2(N−4) on
        last = 9 + 2 * (self.grid.n - 4)
        out += [e for e in super()._boundary_entries(dummy=True) if e[0] >= last]
        self._entries_cache = out
        return out

    def _boundary_rhs(self, st: State) -> np.ndarray:
        t1 = (st.step + 1) * self.dt
        h = self.grid.h
        U = self.base_velocity(t1)
        J = self.base_position(t1)
        tan = self.base_tangent(t1)
        return np.array([U[0], U[1], self.angle_rate(t1), 0.0, 0.0, J[0], J[1], tan[0] * h, tan[1] * h])

    # ---- tension ----------------------------------------------------------------------------------
    def solve_tension(self, st: State) -> np.ndarray:
        """T^{k+1} from r^k, PaperStepper's discretisation, with r_s·r_t|_0 from the prescribed motion.

        PaperStepper evaluates r_s·r_t at s = 0 as r_s^k(0)·U; we hand it the velocity along r_s^k(0)
        whose projection equals the known value at t^{k+1} (zero for this motion).
        """
        t1 = (st.step + 1) * self.dt
        cols, w = self.grid.row(self.grid.d1, 0)
        rs0 = w @ st.r[cols]
        u_eff = self.base_rs_dot_rt(t1) * rs0 / float(rs0 @ rs0)
        return super().solve_tension(replace(st, U=u_eff))

    def _unpack(self, st: State, u: np.ndarray, tension: np.ndarray) -> State:
        new = super()._unpack(st, u, tension)
        t1 = new.t
        new.theta = self.angle(t1)
        new.theta_prev = st.theta
        new.theta_check = new.theta
        new.omega = self.angle_rate(t1)
        new.x_p = self.base_position(t1)
        new.U = self.base_velocity(t1)
        return new

    # ---- initial state and diagnostics ------------------------------------------------------------
    def initial_state(self) -> State:
        """Straight filament along the radius at θ'(0) = 0, tension zero."""
        th = self.angle(0.0)
        r = self.base_position(0.0)[None, :] + self.grid.s[:, None] * self.base_tangent(0.0)[None, :]
        return State(
            t=0.0, step=0, theta=th, theta_prev=th, P_Q=0.0, P_3=0.0, omega=self.angle_rate(0.0),
            x_p=self.base_position(0.0), U=self.base_velocity(0.0), r=r,
            tension=np.zeros(self.grid.n), theta_check=th,
        )

    def base_stencil_values(self, st: State) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(r_s, r_ss, r_sss) at s = 0 from the one-sided second-order stencils."""
        g = self.grid
        out = []
        for d in (g.d1, g.d2, g.d3):
            cols, w = g.row(d, 0)
            out.append(w @ st.r[cols])
        return tuple(out)

    def diagnostics(self, st: State) -> dict[str, float]:
        r_s0, r_ss0, r_sss0 = self.base_stencil_values(st)
        T0 = float(st.tension[0])
        F = fil.elastic_force(r_s0, r_sss0, T0)
        arm = st.r[0] - self.pivot
        torque_V = float(fil.cross(arm, F) + fil.cross(r_s0, r_ss0))
        r_s = self.grid.d1.apply(st.r)
        return {
            "theta": st.theta,
            "F_z": float(F[1]),
            "F_y": float(F[0]),
            "torque_V": torque_V,
            "tension_base": T0,
            "inextensibility_error": float(np.max(np.abs(np.hypot(r_s[:, 0], r_s[:, 1]) - 1.0))),
        }


class FastPrescribedStepper(PrescribedBaseStepper):
    """:class:`PrescribedBaseStepper` with the step in one compiled kernel (``prescribed_step`` of
    :mod:`._paper_kernels`): the same equations and rows, the tension by the tridiagonal sweep and the
    coupled solve by the banded elimination of :class:`~.fast.FastPaperStepper`. Same trajectory to
    round-off (``tests/test_prescribed.py``)."""

    backend = "numba"

    def __init__(self, params: Params, numerics: Numerics, *, delta: float, amplitude: float,
                 sigma_i: float, _kernels=None):
        self._k = _kernels if _kernels is not None else load_kernels()
        if self._k is None:
            raise RuntimeError("the numba kernels are unavailable; use PrescribedBaseStepper")
        super().__init__(params, numerics, delta=delta, amplitude=amplitude, sigma_i=sigma_i)
        # the set-up of the compiled paper step, on this stepper's sparsity pattern (base rows above)
        FastPaperStepper._setup_fast(self, row_of=tuple(range(9)))
        g = self.grid
        self._base_rows = tuple(g.row(d, 0) for d in (g.d1, g.d2, g.d3))
        self._base_rhs = np.empty(9)
        self._u_eff = np.empty(2)

    def _motion(self, t: float):
        """(θ', θ'_t, r(0, t), r_s(0, t), r_t(0, t)) of the prescribed motion, with the arithmetic of
        :meth:`angle`, :meth:`base_position`, :meth:`base_tangent` and :meth:`base_velocity`."""
        a = self.amplitude * math.sin(self.sigma_i * t)
        rate = self.amplitude * self.sigma_i * math.cos(self.sigma_i * t)
        ca, sa = math.cos(a), math.sin(a)
        J = self.pivot + self.delta * np.array([ca, sa])
        tan = np.array([ca, sa])
        U = self.delta * rate * np.array([-sa, ca])
        return a, rate, J, tan, U

    def step(self, st: State) -> State:
        """Advance one time step (the scheme of :class:`PrescribedBaseStepper`, compiled)."""
        dt, h = self.dt, self.grid.h
        t1 = (st.step + 1) * dt
        a, rate, J, tan, U = self._motion(t1)
        cols, w = self._base_rows[0]
        rs0 = w @ st.r[cols]
        self._u_eff[:] = float(tan @ U) * rs0 / float(rs0 @ rs0)  # as solve_tension does
        b = self._base_rhs
        b[0], b[1], b[2], b[3], b[4] = U[0], U[1], rate, 0.0, 0.0
        b[5], b[6], b[7], b[8] = J[0], J[1], tan[0] * h, tan[1] * h
        out = self._k.prescribed_step(
            st.r, self._u_eff, b, self._prm, self._SS, self._SW, self._bw, self._ext0,
            self._lastrow, self._kl_fast, self._M, self._ext, self._work,
        )
        nu = self.n_unknowns
        return State(
            t=t1, step=st.step + 1, theta=a, theta_prev=st.theta, P_Q=float(out[3]), P_3=float(out[4]),
            omega=rate, x_p=J, U=U, r=out[N_PARTICLE:nu].reshape(-1, 2), tension=out[nu:],
            theta_check=a,
        )

    def advance(self, st: State, n_steps: int) -> tuple[State, int]:
        """Up to ``n_steps`` steps in one compiled call (``prescribed_advance`` of
        :mod:`._prescribed_kernels`: the motion and base rows of :meth:`step` evaluated in compiled
        code, no Python objects per step).

        Returns ``(state, n_done)``: the state after the last step taken and ``n_done``, which is
        ``n_steps`` unless a step gave a non-finite r (the loop stops after that step and returns
        its state). The numbers are those of ``n_done`` calls of :meth:`step` to round-off
        (``tests/test_prescribed_result.py``).
        """
        from ._prescribed_kernels import prescribed_advance

        n_steps = int(n_steps)
        if n_steps < 1:
            raise ValueError(f"n_steps must be >= 1, got {n_steps}")
        cols, w = self._base_rows[0]
        out, done = prescribed_advance(
            st.r, st.step, n_steps, self.dt, self.delta, self.amplitude, self.sigma_i,
            np.ascontiguousarray(cols, dtype=np.int64), np.ascontiguousarray(w, dtype=np.float64),
            self._prm, self._SS, self._SW, self._bw, self._ext0, self._lastrow, self._kl_fast, self._M,
            self._ext, self._work,
        )
        step = st.step + int(done)
        t1 = step * self.dt
        a, rate, J, _, U = self._motion(t1)
        nu = self.n_unknowns
        prev = st.theta if done == 1 else self.angle((step - 1) * self.dt)
        return State(
            t=t1, step=step, theta=a, theta_prev=prev, P_Q=float(out[3]), P_3=float(out[4]),
            omega=rate, x_p=J, U=U, r=out[N_PARTICLE:nu].reshape(-1, 2), tension=out[nu:],
            theta_check=a,
        ), int(done)

    def base_stencil_values(self, st: State) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(r_s, r_ss, r_sss) at s = 0 from the one-sided second-order stencils."""
        return tuple(w @ st.r[cols] for cols, w in self._base_rows)

    def diagnostics(self, st: State) -> dict[str, float]:
        """As :meth:`PrescribedBaseStepper.diagnostics`; max_s | |r_s| − 1 | by the compiled kernel."""
        r_s0, r_ss0, r_sss0 = self.base_stencil_values(st)
        T0 = float(st.tension[0])
        F = fil.elastic_force(r_s0, r_sss0, T0)
        torque_V = float(fil.cross(st.r[0] - self.pivot, F) + fil.cross(r_s0, r_ss0))
        _, err = self._k.paper_diagnostics(st.r, self._SS, self._SW, st.theta_check, 0.0)
        return {
            "theta": st.theta,
            "F_z": float(F[1]),
            "F_y": float(F[0]),
            "torque_V": torque_V,
            "tension_base": T0,
            "inextensibility_error": float(err),
        }


def make_prescribed_stepper(params: Params, numerics: Numerics, *, delta: float, amplitude: float,
                            sigma_i: float, backend: str | None = None) -> PrescribedBaseStepper:
    """The prescribed-oscillation stepper: compiled (``backend`` None or ``"numba"``) or the NumPy
    :class:`PrescribedBaseStepper` (``"numpy"``, or with a one-time warning when the kernels cannot
    be compiled)."""
    if backend not in (None, "numba", "numpy"):
        raise ValueError(f"backend must be one of numba, numpy or None, got {backend!r}")
    motion = {"delta": delta, "amplitude": amplitude, "sigma_i": sigma_i}
    if backend != "numpy" and load_kernels() is not None:
        try:
            return FastPrescribedStepper(params, numerics, **motion)
        except Exception as exc:  # set-up failure for this grid: keep running, say why once
            warn_once(
                "fast-prescribed-setup",
                f"elastoquincke: the compiled prescribed-oscillation stepper could not be set up "
                f"({type(exc).__name__}: {exc}); using the NumPy/SciPy reference stepper.",
            )
    return PrescribedBaseStepper(params, numerics, **motion)


def _validate(delta, amplitude, sigma_i, mu, n, dt, t_end, eps, beta_p, save_every):
    delta = _number("delta", delta, "arc radius |VJ| of the base")
    if abs(delta) > 10.0:
        raise ParameterError(
            "delta (arc radius |VJ| of the base, in filament lengths) must be within [-10, 10], "
            f"got {delta:g}"
        )
    amplitude = _number("amplitude", amplitude, "oscillation amplitude Theta of theta' (rad)")
    _check("amplitude", amplitude, "oscillation amplitude Theta of theta' (rad)", gt=0, le=1.5)
    sigma_i = _number("sigma_i", sigma_i, "angular frequency of the base oscillation")
    _check("sigma_i", sigma_i, "angular frequency of the base oscillation", gt=0)
    params = Params(E=0.0, mu=mu, alpha=1.0, eps=eps, beta_p=beta_p)
    dt = _number("dt", dt, "time step")  # before save_every, which defaults to dt
    _check("dt", dt, "time step", gt=0)
    save = dt if save_every is None else save_every
    numerics = Numerics(n=n, dt=dt, t_end=t_end, save_every=save, shape_every=max(save, t_end),
                        scheme="paper")
    period = 2.0 * math.pi / sigma_i
    if numerics.dt > period / 8.0:
        raise ParameterError(
            f"dt (time step) must resolve the forcing period 2*pi/sigma_i = {period:.4g} with at least 8 "
            f"steps, i.e. dt <= {period / 8.0:.4g}; got {numerics.dt:g}"
        )
    return delta, amplitude, sigma_i, params, numerics


def run_prescribed(
    delta: float,
    amplitude: float,
    sigma_i: float,
    mu: float,
    *,
    n: int = 201,
    dt: float = 5e-3,
    t_end: float = 100.0,
    eps: float = 0.01,
    beta_p: float = 100.0,
    save_every: float | None = None,
    max_inextensibility_error: float = 0.05,
    backend: str | None = None,
    callback=None,
):
    """Simulate the filament with its base rocked on an arc about V (Table 1 set-up of §4.2).

    Parameters
    ----------
    delta, amplitude, sigma_i
        Arc radius δ, amplitude Θ̃ and frequency σ_i of θ'(t) = Θ̃ sin(σ_i t).
    mu, eps, beta_p
        μ̄ (eq. barmu), slenderness ε (c = 1 + 2 log ε) and the inextensibility penalty β_p.
    n, dt, t_end
        Grid points, time step (the lagged-tension scheme needs roughly β_p·dt ≲ 0.5) and final time.
    save_every
        Interval of the saved samples (default: every step).
    backend
        None or ``"numba"``: the compiled :class:`FastPrescribedStepper`; ``"numpy"``: the NumPy/SciPy
        :class:`PrescribedBaseStepper`. The same trajectory to round-off.
    callback
        Called with the state after every saved sample (as in :func:`~elastoquincke.simulation.simulate`).

    Returns
    -------
    elastoquincke.result.Result
        The result type of every front door: ``status`` ("completed"/"blown_up"/"interrupted"), ``message``,
        ``state`` (the final :class:`~elastoquincke.numerics.state.State`), ``wall_time`` (seconds
        stepping) and ``dataset``; :meth:`~elastoquincke.result.Result.summary` gives the amplitudes
        and means over the last forcing period
        (:func:`~elastoquincke.analysis.summary.summarize_prescribed`). The dataset has dimension
        ``t``, variables :data:`PRESCRIBED_VARIABLES` (``F_z``, ``torque_V``, …), the final shape
        ``r(s, component)`` and attributes ``delta``, ``amplitude``, ``sigma_i``, ``mu``, ``eps``,
        ``beta_p``, ``c``, ``n``, ``dt``, ``t_end``, ``model="prescribed"``, ``frame``, ``status``,
        ``message`` and ``wall_time_s``. (Before it returned that Dataset alone: use
        ``run_prescribed(...).dataset``.)
    """
    from .. import simulation
    from .._version import __version__

    delta, amplitude, sigma_i, params, numerics = _validate(
        delta, amplitude, sigma_i, mu, n, dt, t_end, eps, beta_p, save_every)
    numerics = numerics.replace(max_inextensibility_error=max_inextensibility_error)
    stepper = make_prescribed_stepper(params, numerics, delta=delta, amplitude=amplitude, sigma_i=sigma_i,
                                      backend=backend)
    attrs = {
        "model": "prescribed",
        "scheme": f"paper (Appendix A, {type(stepper).__name__})",
        "delta": delta,
        "amplitude": amplitude,
        "sigma_i": sigma_i,
        "mu": params.mu,
        "eps": params.eps,
        "beta_p": params.beta_p,
        "c": params.c,
        "n": numerics.n,
        "dt": numerics.dt,
        "t_end": numerics.t_end,
        "frame": "pivot V at the origin, rest filament along +e_y from (delta, 0); theta' about +e_x",
        "tension_base_condition": "r_s.r_t at s=0 from the prescribed motion at t^{k+1} (= 0)",
        "elastoquincke_version": __version__,
    }
    # the run loop of simulate: blow-up checks, steps per call, Ctrl-C, Result
    return simulation._run_prebuilt(stepper, numerics, _PrescribedWriter(stepper.grid.s, attrs),
                                    callback=callback)


class _PrescribedWriter:
    """The samples of :data:`PRESCRIBED_VARIABLES` and the final shape, kept in memory; the writer
    interface of :func:`elastoquincke.simulation._run_prebuilt` (no shapes are saved along the way)."""

    def __init__(self, s: np.ndarray, attrs: dict):
        self.s, self.attrs = s, attrs
        self.rows: list[list[float]] = []
        self.times: list[float] = []
        self.state: State | None = None

    def append(self, rec: dict) -> None:
        self.rows.append([rec[k] for k in PRESCRIBED_VARIABLES])
        self.times.append(rec["t"])

    def append_shape(self, t: float, r: np.ndarray) -> None:  # the model has no saved shapes
        raise RuntimeError("the prescribed-oscillation run saves only its final shape")

    def checkpoint(self, state: State, *, force: bool = False) -> None:
        self.state = state

    def finish(self, status: str, message: str):
        import xarray as xr

        data = np.array(self.rows)
        vars_ = {
            k: ("t", data[:, i], {"units": "1", "long_name": long_name})
            for i, (k, long_name) in enumerate(PRESCRIBED_VARIABLES.items())
        }
        vars_["r"] = (("s", "component"), self.state.r,
                      {"units": "1", "long_name": "final filament shape r(s)"})
        wall = self.attrs.pop("wall_time_s", None)
        self.attrs.update(status=status, message=message, wall_time_s=wall)
        coords = {
            "t": ("t", np.array(self.times), {"units": "1", "long_name": "time / tau_s"}),
            "s": ("s", self.s, {"units": "1", "long_name": "arc length / L"}),
            "component": ("component", ["y", "z"]),
        }
        return xr.Dataset(vars_, coords=coords, attrs=self.attrs)
