"""Time stepping of the unconstrained, three-dimensional sphere–filament system (Appendix A in 3D).

The scheme is the paper's (``scheme="paper"`` of :mod:`.stepper`) with every planar quantity replaced
by its 3D counterpart; started in the yz-plane it is the planar scheme, term by term. One step k → k+1:

1. **Tension first.** T^{k+1}(s) solves eq. fila_T discretised with r^k (the planar tension solve, the
   dot products now over x, y, z), with T = 0 at s = 1 and the base flux
   2c T_s + 6c r_ss·r_sss = −μ̄ r_s·U^k (U lagged, as in the planar scheme).
2. **One coupled linear solve** for [U (3), Ω (3), P_b (3), r^{k+1}(s) (3N)], 3N + 9 unknowns:

   * eq. fila_pos, backward Euler, tension terms implicit in r^{k+1}, projection c(r_s^k r_s^k)·r^{k+1}_ssss;
   * the dipole in body components P_b = Rᵀ P, backward Euler of ∂P_i/∂t = −κ(P_i + κη̄E_i) with the
     body-frame field linearised in Ω like eq. theta_small:
     (R^{k+1})ᵀE ≈ (R^k)ᵀ(E − Δt Ω^{k+1} × E), which in the plane is eq. num_PQ3;
   * the torque balance eq. torque-free-non,
     η̄Ω^{k+1} = (Ř P_b^{k+1}) × E + ť × (r^{k+1}_ss − α r^{k+1}_sss)|₀, with the extrapolated orientation
     Ř = R^k (R^{k−1})ᵀ R^k and ť = −Ř e_z (in the plane: θ̌ = 2θ^k − θ^{k−1}, eq. num_torque_free_dis);
   * the force balance eq. num_force_free, −r_sss + T r_s − (3αμ̄/4) U = 0 at s = 0;
   * the clamp: base position eq. num_bc_s0_1 and base tangent r_s^{k+1}(0) = −e_p^k + Δt e_p^k × Ω^{k+1}
     (eq. num_fix_tangent: −e_p^{k+1} linearised);
   * the free end r_ss = r_sss = 0 (eq. BC_s1_r).
3. x_p^{k+1} = x_p^k + Δt U^{k+1}, q^{k+1} = exp(Δt Ω^{k+1}/2) ⊗ q^k (the rotation by Δt Ω^{k+1} about the lab
   axis Ω: in the plane θ^{k+1} = θ^k + Δt Ω^{k+1}), normalised.

No twist: the filament is isotropic and its rotational drag about its own axis is O(ε²) smaller than
its bending torques, so it carries no torque about its centreline; the clamp transmits only
Γ^{f→p} = r_s × (r_ss − α r_sss), which is perpendicular to e_p, and the spin Ω·e_p of the sphere is
set by the electric torque alone.

Rows are scaled as in the planar scheme (PDE rows by h⁴/|c|, k-th derivative rows by h^k). Unknown
ordering [U_x, U_y, U_z, Ω_x, Ω_y, Ω_z, P_1, P_2, P_3, x_0, y_0, z_0, x_1, …]; the matrix is banded and
solved with :func:`scipy.linalg.solve_banded` (the reference implementation: correctness first).

The builder that picks the compiled or the reference stepper (:func:`~.three_d_fast.make_stepper_3d`,
the registry's :func:`~.three_d_fast.build`) lives in :mod:`.three_d_fast`, above this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.linalg import solve, solve_banded

from ..params import Numerics, ParameterError, Params
from ..physics import filament as fil
from ..physics import quincke3d as q3
from .fd import Grid
from .paper_numpy import pde_row_blocks

__all__ = ["State3D", "ThreeDStepper", "ParticleStepper3D", "record_3d", "N_PARTICLE_3D", "N_BASE_ROWS"]

#: Particle unknowns ahead of the filament in the 3D coupled solve: U (3), Ω (3), P_b (3).
N_PARTICLE_3D = 9
#: Rows ahead of the interior PDE rows: dipole (3), torque (3), force (3), base position (3), tangent (3).
N_BASE_ROWS = 15


def _quat_identity() -> np.ndarray:
    return np.array([1.0, 0.0, 0.0, 0.0])


@dataclass
class State3D:
    """Everything needed to continue a 3D run exactly.

    ``q`` is the orientation (unit quaternion, :mod:`..physics.quincke3d`), ``q_prev`` the one of step
    k−1 (for the extrapolation Ř of the torque balance), ``P`` the dipole in **body** components
    (:attr:`P_lab` gives lab components); ``omega``, ``U``, ``x_p`` are lab 3-vectors; ``r`` has shape
    (N, 3) (x, y, z). ``q_check`` is the extrapolated orientation used by the step that produced this
    state.
    """

    t: float
    step: int
    q: np.ndarray
    q_prev: np.ndarray
    P: np.ndarray
    omega: np.ndarray = field(default_factory=lambda: np.zeros(3))
    x_p: np.ndarray = field(default_factory=lambda: np.zeros(3))
    U: np.ndarray = field(default_factory=lambda: np.zeros(3))
    r: np.ndarray | None = None
    tension: np.ndarray | None = None
    q_check: np.ndarray = field(default_factory=_quat_identity)
    #: what a multistep scheme needs of step k−1 besides ``q_prev`` (``scheme="bdf2"``,
    #: :mod:`.three_d_bdf2`: [r^{k−1} (3N, x/y/z interleaved), x_p^{k−1} (3), P_b^{k−1} (3)] with the
    #: filament, [P_b^{k−1}] for the lone sphere); None for one-step schemes and at the start
    history: np.ndarray | None = None

    def copy(self) -> State3D:
        return replace(
            self,
            q=self.q.copy(),
            q_prev=self.q_prev.copy(),
            P=self.P.copy(),
            omega=self.omega.copy(),
            x_p=self.x_p.copy(),
            U=self.U.copy(),
            r=None if self.r is None else self.r.copy(),
            tension=None if self.tension is None else self.tension.copy(),
            q_check=self.q_check.copy(),
            history=None if self.history is None else self.history.copy(),
        )

    @property
    def R(self) -> np.ndarray:
        """Rotation matrix of the orientation (columns: body axes e_1, e_2, e_3 = e_p)."""
        return q3.rotation_matrix(self.q)

    @property
    def e_p(self) -> np.ndarray:
        """Particle orientation e_p (lab)."""
        return q3.orientation(self.q)

    @property
    def P_lab(self) -> np.ndarray:
        """The dipole in lab components, R P_b."""
        return self.R @ self.P

    def euler_angles(self) -> tuple[float, float, float]:
        """Derived proper Euler angles (θ, φ, ψ) of the orientation (singular at θ = 0)."""
        return q3.euler_angles(self.q)

    def rotated(self, axis, angle: float) -> State3D:
        """The state rotated rigidly by ``angle`` about the lab ``axis`` through the origin.

        Body components (P) are unchanged; lab vectors and r rotate. With the axis along E the rotated
        state is again a solution (the symmetry of the problem about the field axis).
        """
        g = q3.quat_from_axis_angle(axis, angle)
        G = q3.rotation_matrix(g)
        hist = None if self.history is None else self.history.copy()
        if hist is not None and hist.size > 3:  # r^{k−1} and x_p^{k−1} are lab vectors; P_b^{k−1} is not
            hist[:-3] = (hist[:-3].reshape(-1, 3) @ G.T).ravel()
        return replace(
            self.copy(),
            q=q3.quat_mul(g, self.q),
            q_prev=q3.quat_mul(g, self.q_prev),
            q_check=q3.quat_mul(g, self.q_check),
            omega=G @ self.omega,
            x_p=G @ self.x_p,
            U=G @ self.U,
            r=None if self.r is None else self.r @ G.T,
            history=hist,
        )


def _check_numerics(numerics: Numerics) -> None:
    if numerics.scheme != "paper":
        raise ParameterError(
            f"motion='3d' is implemented for scheme='paper' only; pass scheme='paper' (got scheme="
            f"{numerics.scheme!r})"
        )


def _initial_orientation(theta0: float, phi0: float) -> np.ndarray:
    """Tilt θ₀ about e_x (the planar θ₀), then rotation by φ₀ about the field axis e_z."""
    return q3.quat_mul(q3.quat_from_axis_angle([0.0, 0.0, 1.0], phi0), q3.quat_from_planar(theta0))


def init_filament_3d(stepper, params: Params, numerics: Numerics, eps_P_out: float, phi0: float,
                     axial_drag: bool) -> None:
    """The set-up every one-filament 3D stepper shares (the paper scheme's :class:`ThreeDStepper` and
    the bdf2 one): parameters, grid, checked 3D initial conditions, the optional axial drag γ of the
    torque −γ (e_p·Ω) e_p (0 when off), and the clamp in body components — base point b, base tangent
    t, δb = b − α t (:func:`~..physics.quincke3d.clamp_geometry`; the paper's radial clamp:
    b = −α e_3, t = −e_3) — with ``clamp_offset`` True when the filament's line misses the centre
    (δb ≠ 0: the extra base terms are assembled)."""
    stepper.params = params
    stepper.numerics = numerics
    stepper.dt = numerics.dt
    stepper.grid = Grid(numerics.n)
    stepper.eps_P_out, stepper.phi0 = _check_ic(eps_P_out, phi0)
    if not isinstance(axial_drag, bool):
        raise ParameterError(f"axial_drag must be True or False, got {axial_drag!r}")
    stepper.axial_drag = axial_drag
    stepper.gamma_axial = q3.axial_drag_coefficient(params) if axial_drag else 0.0
    stepper.clamp_b, stepper.clamp_t, stepper.clamp_db = q3.clamp_geometry(params)
    stepper.clamp_offset = bool(np.any(stepper.clamp_db != 0.0))


def state_after_step(st: State3D, u: np.ndarray, tension: np.ndarray, q_check, dt: float) -> State3D:
    """The state after one step of the paper scheme in 3D from the solution ``u`` = [U, Ω, P_b, r] of
    the coupled solve: the orientation advanced by exp(ΔtΩ^{k+1}) (implicit, as in eq.
    num_torque_free_dis), x_p by ΔtU^{k+1} (eq. num_force_free), the filament rows reshaped."""
    U, om = u[0:3].copy(), u[3:6].copy()
    return State3D(
        t=(st.step + 1) * dt,
        step=st.step + 1,
        q=q3.quat_normalize(q3.quat_mul(q3.quat_exp(dt * om), st.q)),
        q_prev=st.q.copy(),
        P=u[6:9].copy(),
        omega=om,
        x_p=st.x_p + dt * U,
        U=U,
        r=u[N_PARTICLE_3D:].reshape(-1, 3).copy(),
        tension=tension,
        q_check=q_check,
    )


def _check_ic(eps_P_out: float, phi0: float) -> tuple[float, float]:
    out = []
    for name, v, meaning in (("eps_P_out", eps_P_out, "out-of-plane dipole perturbation"),
                             ("phi0", phi0, "initial rotation about the field axis")):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise ParameterError(f"{name} ({meaning}) must be a real number, got {v!r} ({type(v).__name__})")
        v = float(v)
        if not math.isfinite(v):
            raise ParameterError(f"{name} ({meaning}) must be finite, got {v}")
        out.append(v)
    return out[0], out[1]


def record_3d(stepper, st: State3D) -> dict:
    """The saved sample of a 3D state (one value per time-series variable of the file).

    Lab vectors by component: ``omega`` (= Ω_x, which is dθ/dt in the yz-plane), ``omega_y``,
    ``omega_z``, ``omega_magnitude`` |Ω|; ``x_p``, ``y_p``, ``z_p``; ``U_x``, ``U_y``, ``U_z``; the lab
    dipole ``P_x``, ``P_y``, ``P_z`` and its body components ``P_N``, ``P_Q``, ``P_3`` (eqs non-PN, non-PQ,
    non-P3); the orientation ``e_p_x``, ``e_p_y``, ``e_p_z`` and the derived Euler angles ``theta``,
    ``phi``, ``psi``; the torques' x components under their planar names (``torque_elastic`` …) and
    their y, z components (``torque_elastic_y`` …); with the filament ``tension_base``,
    ``inextensibility_error`` and ``clamp_error``. The names are :func:`elastoquincke.io.series_names`
    of the model.
    """
    d = stepper.diagnostics(st)
    out = {"t": st.t}
    om = np.asarray(st.omega, dtype=float)
    out.update(omega=float(om[0]), omega_y=float(om[1]), omega_z=float(om[2]),
               omega_magnitude=float(np.linalg.norm(om)))
    out.update(x_p=float(st.x_p[0]), y_p=float(st.x_p[1]), z_p=float(st.x_p[2]))
    out.update(U_x=float(st.U[0]), U_y=float(st.U[1]), U_z=float(st.U[2]))
    P_lab = st.P_lab
    out.update(P_x=float(P_lab[0]), P_y=float(P_lab[1]), P_z=float(P_lab[2]))
    out.update(P_N=float(st.P[0]), P_Q=float(st.P[1]), P_3=float(st.P[2]))
    ep = st.e_p
    out.update(e_p_x=float(ep[0]), e_p_y=float(ep[1]), e_p_z=float(ep[2]))
    th, ph, ps = st.euler_angles()
    out.update(theta=float(th), phi=float(ph), psi=float(ps))
    for name in ("torque_elastic", "torque_electric", "torque_hydro"):
        v = np.asarray(d[name], dtype=float)
        out[name], out[f"{name}_y"], out[f"{name}_z"] = float(v[0]), float(v[1]), float(v[2])
    for name in ("tension_base", "inextensibility_error", "clamp_error"):
        if name in d:
            out[name] = float(d[name])
    return out


class ParticleStepper3D:
    """A lone Quincke sphere in 3D (no filament): the torque balance and body-frame dipole equations of
    :class:`ThreeDStepper`, 6 unknowns [Ω (3), P_b (3)] per step."""

    model = "particle3d"
    motion = "3d"

    def __init__(self, params: Params, numerics: Numerics, *, eps_P_out: float = 0.0, phi0: float = 0.0):
        _check_numerics(numerics)
        self.params = params
        self.numerics = numerics
        self.dt = numerics.dt
        self.eps_P_out, self.phi0 = _check_ic(eps_P_out, phi0)

    def initial_state(self) -> State3D:
        p, nm = self.params, self.numerics
        qq = _initial_orientation(nm.theta0, self.phi0)
        P = q3.initial_dipole(p, qq, nm.eps_P, self.eps_P_out)
        om = q3.electric_torque(p, q3.rotation_matrix(qq) @ P) / p.eta
        return State3D(t=0.0, step=0, q=qq, q_prev=qq.copy(), P=P, omega=om, q_check=qq.copy())

    def step(self, st: State3D) -> State3D:
        p, dt = self.params, self.dt
        k, eta = p.kappa, p.eta
        E = q3.field_vector(p)
        qc = q3.quat_normalize(q3.quat_mul(q3.quat_mul(st.q, q3.quat_conj(st.q_prev)), st.q))
        Rk, Rc = q3.rotation_matrix(st.q), q3.rotation_matrix(qc)
        SE = q3.skew(E)
        A = np.zeros((6, 6))
        b = np.zeros(6)
        # dipole rows (0..2): (1 + κΔt) P_b + κ²η̄Δt² (R^k)ᵀ [E]× Ω = P_b^k − κ²η̄Δt (R^k)ᵀ E
        A[0:3, 0:3] = k * k * eta * dt * dt * (Rk.T @ SE)
        A[0:3, 3:6] = (1.0 + k * dt) * np.eye(3)
        b[0:3] = st.P - k * k * eta * dt * (Rk.T @ E)
        # torque rows (3..5): η̄Ω − (Ř P_b) × E = 0
        A[3:6, 0:3] = eta * np.eye(3)
        A[3:6, 3:6] = SE @ Rc
        u = solve(A, b)
        om, P = u[0:3], u[3:6]
        return State3D(
            t=(st.step + 1) * dt,
            step=st.step + 1,
            q=q3.quat_normalize(q3.quat_mul(q3.quat_exp(dt * om), st.q)),
            q_prev=st.q.copy(),
            P=P,
            omega=om,
            x_p=st.x_p.copy(),
            U=np.zeros(3),
            q_check=qc,
        )

    def record(self, st: State3D) -> dict:
        """The saved sample of ``st`` (:func:`record_3d`)."""
        return record_3d(self, st)

    def diagnostics(self, st: State3D) -> dict:
        """Torques on the sphere (3-vectors, at Ř as in the step's torque balance) and their residual."""
        p = self.params
        el = q3.electric_torque(p, q3.rotation_matrix(st.q_check) @ st.P)
        hyd = -p.eta * st.omega
        return {"torque_elastic": np.zeros(3), "torque_electric": el, "torque_hydro": hyd,
                "torque_residual": float(np.max(np.abs(el + hyd)))}


class ThreeDStepper:
    """The Appendix A scheme in three dimensions for the sphere with its filament (3N + 9 unknowns).

    NumPy/SciPy reference implementation (banded matrix assembled with NumPy, solved by
    :func:`scipy.linalg.solve_banded`). Interface as the planar steppers: ``initial_state()``,
    ``step(state)``, ``diagnostics(state)``, attributes ``params``, ``numerics``, ``dt``, ``grid``,
    ``model = "full3d"`` (the registry's model variant, :func:`~.registry.model_of`), ``motion = "3d"``,
    and :meth:`record` (the saved sample of a state, :func:`record_3d`).

    ``axial_drag=True`` adds the filament's rotational drag about its own centreline, transmitted to
    the sphere by a twist-rigid filament, in its straight-filament form −γ (ť·Ω) ť (ť the clamped
    tangent, −ě_p for the radial clamp) with γ = μ̄ε²/2
    (:func:`~..physics.quincke3d.axial_drag_coefficient`), to the torque balance; off by default (the
    no-twist model).

    Clamp geometry (``params.clamp_angle``, ``params.clamp_tangent_angle``,
    :func:`~..physics.quincke3d.clamp_geometry`): base point b and tangent t fixed in the body frame.
    The base rows read r(0) = x_p^{k+1} + α r_s^{k+1}(0) + δb^k + Δt Ω^{k+1} × δb^k and
    r_s^{k+1}(0) = t^k + Δt Ω^{k+1} × t^k (together r(0) = x_p + b linearised, r_t(0) = U + Ω × b);
    the torque balance takes the moment of the base force about the centre at the actual base,
    Γ = ť × (r_ss − α r_sss) + δb̌ × (T₀ ť − r_sss); the tension flux uses the base velocity
    U^k + Ω^k × δb^k. With δb = 0 (radial clamp, the default) these terms are not assembled and the
    scheme is the one above, number for number.

    Initial condition: straight filament along t from the base b (along −e_p from −α e_p by default),
    the orientation the planar θ₀ (``numerics.theta0``, tilt about e_x) followed by a rotation ``phi0``
    about the field axis; dipole
    :func:`~..physics.quincke3d.initial_dipole` with ``numerics.eps_P`` and ``eps_P_out``.
    """

    model = "full3d"
    motion = "3d"

    def __init__(self, params: Params, numerics: Numerics, *, eps_P_out: float = 0.0, phi0: float = 0.0,
                 axial_drag: bool = False):
        _check_numerics(numerics)
        if params.n_filaments > 1:
            raise ParameterError(f"ThreeDStepper has one filament, got clamps for {params.n_filaments}: "
                                 "several filaments are the model 'multi3d' (make_stepper, "
                                 "numerics.three_d_multi.MultiFilamentStepper3D)")
        init_filament_3d(self, params, numerics, eps_P_out, phi0, axial_drag)
        self._setup()

    # ---- set-up -----------------------------------------------------------------------------------
    def _setup(self) -> None:
        g = self.grid
        n, h, c = g.n, g.h, self.params.c
        self.n_unknowns = 3 * n + N_PARTICLE_3D
        self._w1c = np.array([0.0, -0.5, 0.0, 0.5, 0.0]) / h
        self._w2c = np.array([0.0, 1.0, -2.0, 1.0, 0.0]) / h**2
        self._w4c = np.array([1.0, -4.0, 6.0, -4.0, 1.0]) / h**4
        self.scale_pde = h**4 / abs(c)
        j = np.arange(2, n - 2)
        self._interior = j
        o = np.arange(-2, 3)
        a = np.arange(3)
        J, O, A, B = np.meshgrid(j, o, a, a, indexing="ij")
        self._pde_rows = (N_BASE_ROWS + 3 * (J - 2) + A).ravel()
        self._pde_cols = (N_PARTICLE_3D + 3 * (J + O) + B).ravel()
        # base stencils (dense over the first nb nodes) and free-end stencils (last ne nodes)
        self._d1_0 = g.row(g.d1, 0)
        self._d2_0 = g.row(g.d2, 0)
        self._d3_0 = g.row(g.d3, 0)
        self._d2_1 = g.row(g.d2, n - 1)
        self._d3_1 = g.row(g.d3, n - 1)
        self._nb = int(max(self._d1_0[0].max(), self._d2_0[0].max(), self._d3_0[0].max())) + 1
        self._ne0 = int(min(self._d2_1[0].min(), self._d3_1[0].min()))
        self._base_cols = N_PARTICLE_3D + 3 * self._nb
        self._end_row = N_BASE_ROWS + 3 * (n - 4)
        self._end_col = N_PARTICLE_3D + 3 * self._ne0
        kl_pde = int(np.max(self._pde_rows - self._pde_cols))
        ku_pde = int(np.max(self._pde_cols - self._pde_rows))
        kl_base, ku_base = N_BASE_ROWS - 1, self._base_cols - 1
        kl_end = (self._end_row + 5) - self._end_col
        ku_end = (self.n_unknowns - 1) - self._end_row
        self.kl = max(kl_pde, kl_base, kl_end)
        self.ku = max(ku_pde, ku_base, ku_end)
        self._t_int = np.arange(1, n - 1)

    def _dense_row(self, stencil) -> np.ndarray:
        """Weights of a base stencil on the first nb nodes."""
        w = np.zeros(self._nb)
        w[stencil[0]] = stencil[1]
        return w

    # ---- the two solves ---------------------------------------------------------------------------
    def solve_tension(self, st: State3D) -> np.ndarray:
        """T^{k+1} from r^k (eq. fila_T with the penalty term and its two boundary conditions)."""
        p, g = self.params, self.grid
        n, h = g.n, g.h
        r_s, r_ss, r_sss, r_ssss = g.derivatives(st.r)
        rhs = fil.tension_rhs(r_s, r_ss, r_sss, r_ssss, p.mu, p.beta_p, p.c)
        ab = np.zeros((4, n))
        i = self._t_int
        ab[2, i] = -2.0 / h**2 - 0.5 * np.einsum("ij,ij->i", r_ss[i], r_ss[i])
        ab[1, i + 1] = 1.0 / h**2
        ab[3, i - 1] = 1.0 / h**2
        b = np.empty(n)
        b[i] = rhs[i]
        cols, w = g.row(g.d1, 0)
        for cc, ww in zip(cols, w):
            ab[2 - cc, cc] = ww * h
        b[0] = h * fil.tension_base_flux(r_s[0], r_ss[0], r_sss[0], self._base_velocity(st), p.mu, p.c)
        ab[2, n - 1] = 1.0
        b[n - 1] = 0.0
        return solve_banded((1, 2), ab, b, check_finite=False)

    def _base_velocity(self, st: State3D) -> np.ndarray:
        """The base velocity of the tension flux condition, lagged: U^k, plus Ω^k × δb^k for an
        off-centre clamp (r_t(0) = U + Ω × b, whose part Ω × α r_s has no component along r_s(0))."""
        if not self.clamp_offset:
            return st.U
        return st.U + np.cross(st.omega, st.R @ self.clamp_db)

    def _extrapolated(self, st: State3D) -> np.ndarray:
        """Ř as a quaternion: q^k ⊗ (q^{k−1})* ⊗ q^k (in the plane θ̌ = 2θ^k − θ^{k−1})."""
        return q3.quat_normalize(q3.quat_mul(q3.quat_mul(st.q, q3.quat_conj(st.q_prev)), st.q))

    def _base_block(self, st: State3D, T0: float, qc: np.ndarray):
        """Rows 0..14 (dense over the first 9 + 3 nb columns) and their right-hand side."""
        p, dt, h = self.params, self.dt, self.grid.h
        k, eta, al = p.kappa, p.eta, p.alpha
        E = q3.field_vector(p)
        SE = q3.skew(E)
        Rk, Rc = q3.rotation_matrix(st.q), q3.rotation_matrix(qc)
        ep = -(Rk @ self.clamp_t)  # minus the clamped tangent at step k (e_p^k for the radial clamp)
        tc = Rc @ self.clamp_t  # ť (−Ř e_z for the radial clamp)
        M = np.zeros((N_BASE_ROWS, self._base_cols))
        rhs = np.zeros(N_BASE_ROWS)
        I3 = np.eye(3)
        node = lambda w: np.kron(w, I3)  # noqa: E731 (3 x 3nb: the stencil on each component)
        # rows 0..2: dipole (eq. num_PQ3 in body components), times Δt
        M[0:3, 3:6] = k * k * eta * dt * dt * (Rk.T @ SE)
        M[0:3, 6:9] = (1.0 + k * dt) * I3
        rhs[0:3] = st.P - k * k * eta * dt * (Rk.T @ E)
        # rows 3..5: torque balance (eq. num_torque_free_dis), times h³
        s3 = h**3
        M[3:6, 3:6] = s3 * (eta * I3 + self.gamma_axial * np.outer(tc, tc))
        M[3:6, 6:9] = s3 * (SE @ Rc)
        wt = (self._dense_row(self._d2_0) - al * self._dense_row(self._d3_0)) * s3
        M[3:6, 9:] = -q3.skew(tc) @ node(wt)
        # rows 6..8: force balance (eq. num_force_free), times h³
        wf = (-self._dense_row(self._d3_0) + T0 * self._dense_row(self._d1_0)) * s3
        M[6:9, 0:3] = -p.translational_drag * s3 * I3
        M[6:9, 9:] = node(wf)
        # rows 9..11: base position (eq. num_bc_s0_1), times h/max(α, h)
        sb = h / max(al, h)
        wpos = -al * self._dense_row(self._d1_0) * sb
        wpos[0] += sb
        M[9:12, 0:3] = -dt * sb * I3
        M[9:12, 9:] = node(wpos)
        rhs[9:12] = st.x_p * sb
        # rows 12..14: base tangent (eq. num_fix_tangent), times h
        M[12:15, 3:6] = -dt * h * q3.skew(ep)
        M[12:15, 9:] = node(self._dense_row(self._d1_0) * h)
        rhs[12:15] = -ep * h
        if self.clamp_offset:
            # off-centre clamp, b = α r_s(0) + δb: the torque gains δb̌ × (T₀ ť − r_sss) (the moment of
            # the base force about the centre), the base position r(0) = x_p + b^{k+1} gains
            # δb^k + Δt Ω × δb^k
            dbk, dbc = Rk @ self.clamp_db, Rc @ self.clamp_db
            M[3:6, 9:] += q3.skew(dbc) @ node(self._dense_row(self._d3_0) * s3)
            rhs[3:6] += s3 * T0 * np.cross(dbc, tc)
            M[9:12, 3:6] += dt * sb * q3.skew(dbk)
            rhs[9:12] += dbk * sb
        return M, rhs

    def _end_block(self) -> np.ndarray:
        """The 6 free-end rows (eq. BC_s1_r: D2 r = 0 times h², D3 r = 0 times h³) over the last nodes."""
        h = self.grid.h
        ne = self.grid.n - self._ne0
        F = np.zeros((6, 3 * ne))
        for stc, sc, r0 in ((self._d2_1, h**2, 0), (self._d3_1, h**3, 3)):
            w = np.zeros(ne)
            w[stc[0] - self._ne0] = stc[1] * sc
            F[r0 : r0 + 3] = np.kron(w, np.eye(3))
        return F

    def assemble(self, st: State3D, tension: np.ndarray):
        """Banded matrix (LAPACK storage, (kl+ku+1, 3N+9)), right-hand side and Ř of step 2."""
        p, g, dt = self.params, self.grid, self.dt
        n, c, mu = g.n, p.c, p.mu
        j = self._interior
        sc = self.scale_pde
        vals = pde_row_blocks(self, st.r, tension, mu, c, dt, sc)
        ab = np.zeros((self.kl + self.ku + 1, self.n_unknowns))
        ab[self.ku + self._pde_rows - self._pde_cols, self._pde_cols] = vals.ravel()
        qc = self._extrapolated(st)
        M, rb = self._base_block(st, float(tension[0]), qc)
        rr, cc = np.meshgrid(np.arange(N_BASE_ROWS), np.arange(self._base_cols), indexing="ij")
        ab[self.ku + rr - cc, cc] += M
        F = self._end_block()
        rr, cc = np.meshgrid(self._end_row + np.arange(6), self._end_col + np.arange(F.shape[1]),
                             indexing="ij")
        ab[self.ku + rr - cc, cc] += F
        rhs = np.zeros(self.n_unknowns)
        rhs[:N_BASE_ROWS] = rb
        rhs[N_BASE_ROWS : N_BASE_ROWS + 3 * (n - 4)] = ((mu / dt) * sc) * st.r[j].ravel()
        return ab, rhs, qc

    def step(self, st: State3D) -> State3D:
        """Advance one time step (steps 1–3 of the module docstring)."""
        tension = self.solve_tension(st)
        ab, rhs, qc = self.assemble(st, tension)
        u = solve_banded((self.kl, self.ku), ab, rhs, check_finite=False)
        return state_after_step(st, u, tension, qc, self.dt)

    # ---- initial state and diagnostics ------------------------------------------------------------
    def initial_state(self) -> State3D:
        """Straight filament r(s) = b + s t clamped at the sphere surface (−(α + s) e_p for the radial
        clamp); dipole of eq. bp_perturb (+ ε_out)."""
        p, nm = self.params, self.numerics
        qq = _initial_orientation(nm.theta0, self.phi0)
        P = q3.initial_dipole(p, qq, nm.eps_P, self.eps_P_out)
        Rq = q3.rotation_matrix(qq)
        r = (p.alpha + self.grid.s)[:, None] * (Rq @ self.clamp_t)[None, :]  # −(α + s) e_p: radial clamp
        if self.clamp_offset:
            r = r + (Rq @ self.clamp_db)[None, :]  # r(s) = b + s t
        om = q3.electric_torque(p, Rq @ P) / p.eta  # reported only
        return State3D(
            t=0.0, step=0, q=qq, q_prev=qq.copy(), P=P, omega=om,
            r=r, tension=np.zeros(self.grid.n), q_check=qq.copy(),
        )

    def record(self, st: State3D) -> dict:
        """The saved sample of ``st`` (:func:`record_3d`)."""
        return record_3d(self, st)

    def diagnostics(self, st: State3D) -> dict:
        """Torques (3-vectors, evaluated as in the discrete torque balance of the step that produced
        ``st``: orientation Ř), their sum (the residual, ~0), base tension, inextensibility error and the
        clamp error |r_s(0) + e_p| (O(Δt²) per step: the tangent condition is linearised in Ω)."""
        p, g = self.params, self.grid
        r = st.r
        Rc = q3.rotation_matrix(st.q_check)
        r_s = g.d1.apply(r)
        r_ss0 = g.d2.weights[0] @ r[g.d2.start[0] : g.d2.start[0] + g.d2.width]
        r_sss0 = g.d3.weights[0] @ r[g.d3.start[0] : g.d3.start[0] + g.d3.width]
        tc = Rc @ self.clamp_t
        if self.clamp_offset:
            el = q3.elastic_torque_about_centre(tc, r_ss0, r_sss0, p.alpha, Rc @ self.clamp_db,
                                                float(st.tension[0]))
        else:
            el = q3.elastic_torque(tc, r_ss0, r_sss0, p.alpha)
        ele = q3.electric_torque(p, Rc @ st.P)
        hyd = -p.eta * st.omega - self.gamma_axial * (tc @ st.omega) * tc
        return {
            "torque_elastic": el,
            "torque_electric": ele,
            "torque_hydro": hyd,
            "torque_residual": float(np.max(np.abs(el + ele + hyd))),
            "tension_base": float(st.tension[0]),
            "inextensibility_error": float(np.max(np.abs(np.linalg.norm(r_s, axis=1) - 1.0))),
            "clamp_error": float(np.linalg.norm(r_s[0] - st.R @ self.clamp_t)),
        }
