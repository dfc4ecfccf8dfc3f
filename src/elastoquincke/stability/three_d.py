r"""Exact stability of the three-dimensional model from the simulator's own step map.

The 3D paper scheme (:class:`~elastoquincke.numerics.three_d.ThreeDStepper`, or its compiled twin —
same numbers) is linearised about a state exactly as :mod:`.stepmap` and :mod:`.periodic` do for the
planar scheme: an eigenvalue μ of the one-step Jacobian is a growth factor per step, σ = log(μ)/Δt the
simulation's rate. Because Δt is the simulation's, these are the simulation's own eigenvalues (not
their Δt → 0 limit; that differs by O(Δt), :mod:`.stepmap`).

**Reduced coordinates.** One step reads q^k, q^{k−1}, P_b^k (body components), r^k, x_p^k and U^k
(the lagged tension flux). Two exact symmetries of the step are removed:

* translations (r, x_p) → (r + d, x_p + d): the filament is kept as ρ = r − x_p (lab components) and
  the lift puts x_p = 0;
* the *gauge* q → q ⊗ g with g a rotation about body e_3 = e_p and P_b → gᵀP_b: with no twist
  (docs/three_d.md) the spin angle of the sphere about e_p enters nothing but the representation of
  the dipole in body components. The step is exactly invariant (the dipole rows multiplied by R^k,
  eq. num_PQ3 in 3D, involve R^k P_b only; Ř = R^k(R^{k−1})ᵀR^k → Ř g), so the orientation is kept
  as e_p alone: e_p = exp([b]×) e_p,ref with b ⊥ e_p,ref (2 components along the reference body
  axes e_1, e_2), and the dipole in lab components P = R P_b.

The state is then z = (b (2), w (3), P (3), ρ (3N), U (3)), 3N + 11 numbers, with
w = Ω^k the lab rotation vector of q^k ⊗ (q^{k−1})* divided by Δt (what the extrapolation
Ř = R^k(R^{k−1})ᵀR^k of eq. num_torque_free_dis needs).

**Planar states and the mirror.** With the reference in the yz-plane the mirror x → −x is a symmetry
of the step: the *even* coordinates (b_1, w_x, P_y, P_z, ρ_y, ρ_z, U_y, U_z: 2N + 6 of them) are the
planar model exactly, the *odd* ones (b_2, w_y, w_z, P_x, ρ_x, U_x: N + 5) are the out-of-plane
perturbations. About a planar state (stationary, spinning, beating) the Jacobian is block diagonal
(even, odd), and the odd block decides whether the planar motion survives in 3D. Because the
quadratic term of the step in an odd perturbation is even, the odd part of a one-sided difference
F(z + εv) − F(z) is εJv + O(ε³): Floquet blocks along a planar orbit need N + 5 perturbed runs only.

What is computed here (Ē, α, μ̄ as given; default Δt = 5e-3 like the simulations):

* :func:`step_jacobian_3d` — the dense Jacobian of k steps about z (fourth-order central differences,
  the relative step of :func:`.stepmap.step_jacobian`);
* :func:`stationary_modes` — the stationary state for any planar tilt θ₀ (θ₀ = 0: filament along E,
  the O(2)-symmetric case with a double Hopf pair; θ₀ = π/2: filament ⊥ E);
* :func:`axial_spinning` — the end state of the 3D simulations (docs/three_d.md; filament ⊥ E,
  straight, Ω ∥ e_p): a fixed point of the reduced step, found by Newton, with its eigenvalues;
* :func:`odd_monodromy` / :func:`planar_floquet_3d` — the out-of-plane Floquet multipliers of a planar
  periodic state (the beating of :func:`.periodic.shoot`, the planar steady spinning over one turn);
* :func:`whirl_guess` / :func:`solve_whirl` / :func:`whirl_branch` — the rotating wave (whirling about
  E): a fixed point of the step followed by the rotation by −ω_wΔt about E (an exact symmetry of the
  step, the dipole turning too), with ω_w and μ̄ unknowns at a fixed transverse dipole, continued by
  pseudo-arclength, and its co-rotating eigenvalues.

**With hydrodynamic interactions** (``params.hydrodynamics == "rpy"``) the step is that of the
interacting 3D paper scheme (:class:`~elastoquincke.numerics.hydro_stepper_3d.HydroThreeDStepper`),
its grand mobility lagged at r^k, x_p^k and so part of the map: the reduction and the mirror stay exact
(the mobility depends on r − x_p only, is isotropic and ignores the spin about e_p) and the Jacobians
are those of the discrete interacting map. A planar orbit for :func:`planar_floquet_3d` then comes from
the planar interacting stepper (:class:`~elastoquincke.numerics.hydro_stepper.HydroPaperStepper`, e.g.
:func:`.periodic.shoot` with the same ``params``), its 3D embedding from :func:`planar_to_3d` as without
(``benchmarks/hydro_floquet.py``, docs/hydrodynamics.md).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..numerics.state import State
from ..numerics.three_d import State3D
from ..numerics.three_d_fast import make_stepper_3d
from ..params import Numerics, ParameterError, Params
from ..physics import quincke3d as q3

__all__ = ["Reduced3DMap", "step_jacobian_3d", "Modes3D", "stationary_modes", "planar_to_3d",
           "AxialSpinning", "axial_spinning", "odd_monodromy", "planar_floquet_3d", "FloquetOdd",
           "rotate_about_field", "Whirl", "whirl_guess", "solve_whirl", "whirl_branch"]


def planar_to_3d(st: State) -> State3D:
    """A planar stepper state as the 3D state in the yz-plane (x components 0; body P_N = 0)."""
    n = st.r.shape[0]
    r = np.zeros((n, 3))
    r[:, 1:] = st.r
    z3 = lambda v: np.array([0.0, float(v[0]), float(v[1])])  # noqa: E731
    return State3D(t=st.t, step=st.step, q=q3.quat_from_planar(st.theta),
                   q_prev=q3.quat_from_planar(st.theta_prev), P=np.array([0.0, st.P_Q, st.P_3]),
                   omega=np.array([st.omega, 0.0, 0.0]), x_p=z3(st.x_p), U=z3(st.U), r=r,
                   tension=np.zeros(n) if st.tension is None else np.asarray(st.tension, float).copy(),
                   q_check=q3.quat_from_planar(st.theta_check))


def _interacting_stepper_3d(params: Params, nm: Numerics, backend: str | None, filament: str | None,
                            coupling: bool | None):
    """The registry's 3D paper stepper for ``params.hydrodynamics`` (``"full3d-rpy"``), or, with an
    interaction term switched, :class:`~elastoquincke.numerics.hydro_stepper_3d.HydroThreeDStepper`
    built directly (the registry's builder with those switches)."""
    from ..numerics.hydro_stepper_3d import HydroThreeDStepper
    from ..numerics.registry import make_stepper

    p3 = params if params.motion == "3d" else params.replace(motion="3d")
    if filament is None and coupling is None:
        stp = make_stepper(p3, nm, backend=backend)
    else:
        stp = HydroThreeDStepper(p3, nm, filament=filament, coupling=coupling)
    if not isinstance(stp, HydroThreeDStepper):  # a model the reduction was not written for
        raise ParameterError(f"hydrodynamics={params.hydrodynamics!r}: the 3D stability tools need the "
                             f"interacting 3D paper stepper, got {type(stp).__name__}")
    return stp


class Reduced3DMap:
    """The 3D step map in the reduced coordinates z of the module docstring.

    ``q_ref`` fixes the reference orientation (its e_3 is e_p,ref, its e_1, e_2 the axes of b);
    default the planar tilt ``theta_ref`` about e_x. ``backend`` as
    :func:`~elastoquincke.numerics.three_d_fast.make_stepper_3d` (None: compiled when available).

    With ``params.hydrodynamics == "rpy"`` the step is that of the interacting 3D paper scheme
    (:class:`~elastoquincke.numerics.hydro_stepper_3d.HydroThreeDStepper`, the registry's model
    ``"full3d-rpy"``): its grand mobility is lagged at r^k, x_p^k, so it is a function of z and part
    of the map, and the difference Jacobians below are those of the discrete interacting map. The
    reduction stays exact: the mobility depends on r − x_p only, is isotropic (the mirror) and ignores
    the spin about e_p (the gauge). ``filament`` and ``coupling`` switch its interaction terms
    (:class:`~elastoquincke.numerics.hydro_stepper_3d.HydroThreeDStepper`; rpy only; default both on).
    """

    def __init__(self, params: Params, n: int, dt: float = 5e-3, *, theta_ref: float = 0.0,
                 q_ref: np.ndarray | None = None, backend: str | None = None, filament: str | None = None,
                 coupling: bool | None = None):
        if not params.filament:
            raise ParameterError("Reduced3DMap needs the filament (params.filament=True)")
        if params.clamp_pairs != ((0.0, 0.0),):  # an offset clamp, or several filaments (Params.clamps)
            # the reduction drops the spin angle about e_p, a symmetry of the radial clamp only
            raise ParameterError(
                "the 3D stability tools need the radial clamp (clamp_angle = clamp_tangent_angle = 0), got "
                f"clamp_angle={params.clamp_angle:g}, clamp_tangent_angle={params.clamp_tangent_angle:g}, "
                f"clamps={params.clamps!r}")
        self.params = params
        self.n = int(n)
        self.dt = float(dt)
        self.q_ref = (q3.quat_from_planar(theta_ref) if q_ref is None
                      else q3.quat_normalize(np.asarray(q_ref, float)))
        R = q3.rotation_matrix(self.q_ref)
        self.t1, self.t2, self.e_ref = R[:, 0].copy(), R[:, 1].copy(), R[:, 2].copy()
        nm = Numerics(n=self.n, dt=self.dt, t_end=max(self.dt, 1.0), scheme="paper")
        if params.hydrodynamics == "local":
            if filament is not None or coupling is not None:
                raise ParameterError(f"filament and coupling (interaction terms) need hydrodynamics='rpy', "
                                     f"got filament={filament!r}, coupling={coupling!r} with 'local'")
            self.stepper = make_stepper_3d(params, nm, backend=backend)
        else:
            self.stepper = _interacting_stepper_3d(params, nm, backend, filament, coupling)
        n3 = 3 * self.n
        self.size = n3 + 11
        self.sl_b, self.sl_w, self.sl_P = slice(0, 2), slice(2, 5), slice(5, 8)
        self.sl_r, self.sl_U = slice(8, 8 + n3), slice(8 + n3, 11 + n3)
        pmag = max(1.0, params.kappa * params.eta * params.E)
        self.scale = np.concatenate([np.ones(5), np.full(3, pmag), np.ones(n3), np.full(3, 1e-2)])
        # mirror x -> -x (pseudovectors b, w: components along e_x even, others odd)
        odd = np.zeros(self.size, bool)
        odd[1] = True                 # b_2 (rotation about e_2, which lies in the yz-plane)
        odd[3:5] = True               # w_y, w_z
        odd[5] = True                 # P_x
        odd[8:8 + n3:3] = True        # ρ_x
        odd[8 + n3] = True            # U_x
        #: index sets of the even (planar) and odd (out-of-plane) coordinates for a planar reference
        self.even, self.odd = np.flatnonzero(~odd), np.flatnonzero(odd)

    # ---- coordinates --------------------------------------------------------------------------------
    def lift(self, z: np.ndarray) -> State3D:
        b = z[0] * self.t1 + z[1] * self.t2
        q = q3.quat_mul(q3.quat_exp(b), self.q_ref)
        w = np.array(z[self.sl_w], float)
        q_prev = q3.quat_mul(q3.quat_exp(-self.dt * w), q)
        P_b = q3.rotation_matrix(q).T @ z[self.sl_P]
        return State3D(t=0.0, step=0, q=q, q_prev=q_prev, P=P_b, omega=w.copy(), x_p=np.zeros(3),
                       U=np.array(z[self.sl_U], float), r=np.array(z[self.sl_r], float).reshape(self.n, 3),
                       tension=np.zeros(self.n), q_check=q.copy())

    def reduce(self, st: State3D) -> np.ndarray:
        e = q3.orientation(st.q)
        c = np.cross(self.e_ref, e)
        s = float(np.linalg.norm(c))
        ang = math.atan2(s, float(self.e_ref @ e))
        f = ang / s if s > 1e-8 else 1.0 + s * s / 6.0
        b = f * c
        # w: rotation vector of q ⊗ q_prev* over Δt (= Ω of the step that produced st)
        dq = q3.quat_mul(st.q, q3.quat_conj(st.q_prev))
        if dq[0] < 0:
            dq = -dq
        vn = float(np.linalg.norm(dq[1:]))
        w = (2.0 * math.atan2(vn, dq[0]) / vn if vn > 1e-300 else 2.0) * dq[1:] / self.dt
        P = q3.rotation_matrix(st.q) @ st.P
        rho = (st.r - st.x_p[None, :]).ravel()
        return np.concatenate([[b @ self.t1, b @ self.t2], w, P, rho, st.U])

    def from_state(self, st: State3D) -> np.ndarray:
        """z of a 3D stepper state."""
        return self.reduce(st)

    def advance(self, z: np.ndarray, k: int = 1) -> np.ndarray:
        """z after k steps."""
        st = self.lift(z)
        for _ in range(k):
            st = self.stepper.step(st)
        return self.reduce(st)


def step_jacobian_3d(rm: Reduced3DMap, z: np.ndarray, k: int = 1, cols=None,
                     rel_step: float | None = None) -> np.ndarray:
    """∂F^k/∂z at z (columns ``cols``, default all), fourth-order central differences.

    Relative step min(1e-6, 4e-4/N²) as :func:`.stepmap.step_jacobian` (the step's nonlinearity
    sharpens like 1/h²), times the coordinate's scale :attr:`Reduced3DMap.scale`.
    """
    if rel_step is None:
        rel_step = min(1e-6, 4e-4 / rm.n**2)
    cols = np.arange(rm.size) if cols is None else np.asarray(cols)
    J = np.empty((rm.size, cols.size))
    for i, c in enumerate(cols):
        h = rel_step * rm.scale[c]
        e = np.zeros(rm.size)
        e[c] = h
        J[:, i] = (8.0 * (rm.advance(z + e, k) - rm.advance(z - e, k))
                   - (rm.advance(z + 2 * e, k) - rm.advance(z - 2 * e, k))) / (12.0 * h)
    return J


@dataclass
class Modes3D:
    """Eigenvalues μ of a step Jacobian (``mu_even``/``mu_odd``: the planar and out-of-plane blocks
    when the state is planar, else ``mu_all``), σ = log μ/Δt, and the block residual."""

    dt: float
    mu_even: np.ndarray | None = None
    mu_odd: np.ndarray | None = None
    mu_all: np.ndarray | None = None
    coupling: float = math.nan  #: max |J_even,odd|, |J_odd,even| (0 for a planar state, to round-off)
    extra: dict = field(default_factory=dict)

    @staticmethod
    def sigma(mu: np.ndarray, dt: float) -> np.ndarray:
        return np.log(np.asarray(mu, complex)) / dt

    def leading(self, which: str = "odd", n_neutral: int = 1) -> complex:
        """σ of the largest |μ| of a block (``"even"``, ``"odd"``, ``"all"``) after dropping the
        ``n_neutral`` multipliers closest to 1 (the neutral modes: one per block about a stationary
        state — a tilt within the family of rest orientations, or the rotation about E —, one for a
        relative equilibrium — the rotation about E)."""
        mu = np.asarray({"even": self.mu_even, "odd": self.mu_odd, "all": self.mu_all}[which])
        if n_neutral:
            mu = np.delete(mu, np.argsort(np.abs(mu - 1.0))[:n_neutral])
        m = mu[np.argmax(np.abs(mu))]
        m = m.conjugate() if m.imag < 0 else m
        return complex(np.log(m) / self.dt)


def _stationary_z(rm: Reduced3DMap, theta0: float) -> np.ndarray:
    p = rm.params
    st = rm.stepper.initial_state()
    q = q3.quat_from_planar(theta0)
    st = State3D(t=0.0, step=0, q=q, q_prev=q.copy(), P=np.array([0.0, 0.0, 0.0]), omega=np.zeros(3),
                 r=-(p.alpha + rm.stepper.grid.s)[:, None] * q3.orientation(q)[None, :],
                 tension=np.zeros(rm.n), q_check=q.copy())
    z = rm.reduce(st)
    z[rm.sl_P] = -p.kappa * p.eta * q3.field_vector(p)  # P^∞ = −κη̄E (lab)
    return z


def stationary_modes(params: Params, n: int, dt: float = 5e-3, theta0: float = 0.0,
                     backend: str | None = None) -> Modes3D:
    """Eigenvalues of one 3D step about the straight stationary state at planar tilt θ₀, by blocks."""
    rm = Reduced3DMap(params, n, dt, theta_ref=theta0, backend=backend)
    z = _stationary_z(rm, theta0)
    J = step_jacobian_3d(rm, z)
    e, o = rm.even, rm.odd
    cpl = float(max(np.max(np.abs(J[np.ix_(e, o)])), np.max(np.abs(J[np.ix_(o, e)]))))
    res = float(np.max(np.abs(rm.advance(z) - z)))
    return Modes3D(dt, mu_even=np.linalg.eigvals(J[np.ix_(e, e)]), mu_odd=np.linalg.eigvals(J[np.ix_(o, o)]),
                   coupling=cpl, extra={"z": z, "fixed_point_residual": res})


# ---- axial spinning --------------------------------------------------------------------------------------
@dataclass
class AxialSpinning:
    """The fixed point of the reduced step with the filament ⊥ E, straight, Ω = ω e_p (lone-sphere
    Quincke spin about the filament axis), and the eigenvalues of the step there."""

    params: Params
    n: int
    dt: float
    z: np.ndarray
    omega: float            #: Ω·e_p
    residual: float
    mu: np.ndarray          #: eigenvalues of the one-step Jacobian

    @property
    def sigma_leading(self) -> complex:
        """σ of the largest |μ| other than the neutral one (the rotation about E, μ = 1)."""
        return Modes3D(self.dt, mu_all=self.mu).leading("all")

    @property
    def stable(self) -> bool:
        return self.sigma_leading.real < 0.0


def lone_sphere_lab_dipole(params: Params, omega: np.ndarray) -> np.ndarray:
    """Steady lab dipole of a sphere turning at Ω: 0 = Ω × P − κ(P + κη̄E) (lab form of eqs non-PN..P3)."""
    k = params.kappa
    A = q3.skew(omega) - k * np.eye(3)
    return np.linalg.solve(A, k * k * params.eta * q3.field_vector(params))


def axial_spinning(params: Params, n: int, dt: float = 5e-3, *, sign: float = 1.0, tol: float = 1e-11,
                   maxit: int = 12, backend: str | None = None) -> AxialSpinning:
    """Newton for the axial-spinning fixed point of the reduced step (e_p = e_y ⊥ E), then its spectrum.

    Start: straight filament along −e_p, Ω = ±κ√(Ē² − 1) e_p (the lone sphere's rate), the steady lab
    dipole of that Ω. The fixed points form a circle (rotations about E), so each Newton step is the
    minimum-norm least-squares step.
    """
    if params.E <= 1.0:
        raise ParameterError(f"axial spinning needs E > 1 (the Quincke threshold), got E={params.E}")
    rm = Reduced3DMap(params, n, dt, theta_ref=-0.5 * math.pi, backend=backend)  # e_p = e_y
    ep = rm.e_ref
    om = sign * q3.lone_sphere_rate(params) * ep
    st = State3D(t=0.0, step=0, q=rm.q_ref, q_prev=q3.quat_mul(q3.quat_exp(-dt * om), rm.q_ref),
                 P=np.zeros(3), omega=om, r=-(params.alpha + rm.stepper.grid.s)[:, None] * ep[None, :],
                 tension=np.zeros(n), q_check=rm.q_ref.copy())
    z = rm.reduce(st)
    z[rm.sl_P] = lone_sphere_lab_dipole(params, om)
    s = rm.scale
    res = math.inf
    for _ in range(maxit):
        g = rm.advance(z) - z
        res = float(np.max(np.abs(g / s)))
        if res < tol:
            break
        J = step_jacobian_3d(rm, z) - np.eye(rm.size)
        dz = np.linalg.lstsq(J * s[None, :], -g, rcond=1e-10)[0] * s
        z = z + dz
    J = step_jacobian_3d(rm, z)
    return AxialSpinning(params, n, dt, z, float(z[rm.sl_w] @ ep), res, np.linalg.eigvals(J))


# ---- out-of-plane Floquet multipliers of planar periodic states -----------------------------------------
def _check_segments(segments, k: int) -> int:
    segments = int(segments)
    if segments < 1 or segments > k:
        raise ParameterError(f"segments (pieces of the monodromy) must be in 1 … k = {k}, got {segments}")
    return segments


def odd_monodromy(rm: Reduced3DMap, z: np.ndarray, k: int, eps: float = 1e-7,
                  segments: int = 1) -> np.ndarray:
    """The odd (out-of-plane) block of ∂F^k/∂z about a planar z: one-sided differences, exact to O(ε³)
    in the odd block by the mirror symmetry (module docstring). (N + 5) runs of k steps.

    ``segments`` > 1: the product of the odd blocks over that many consecutive pieces of the k steps,
    each about the planar state where it starts (the blocks of a product of mirror-symmetric maps are
    the products of the blocks). A strongly unstable orbit needs it: a single difference of size ε
    grows by the whole multiplier |m| over k steps and leaves the linear range once ε·|m| is not small
    (|m| ≳ 1e6 at ε = 1e-7), while each piece grows only by about |m|^(1/segments).
    """
    segments = _check_segments(segments, k)
    if segments > 1:
        ends = np.linspace(0, k, segments + 1).round().astype(int)
        M, zi = None, z
        for a, b in zip(ends[:-1], ends[1:]):
            J = odd_monodromy(rm, zi, int(b - a), eps)
            M = J if M is None else J @ M
            zi = rm.advance(zi, int(b - a))
        return M
    base = rm.advance(z, k)
    o = rm.odd
    M = np.empty((o.size, o.size))
    for i, c in enumerate(o):
        h = eps * rm.scale[c]
        e = np.zeros(rm.size)
        e[c] = h
        M[:, i] = (rm.advance(z + e, k) - base)[o] / h
    return M


@dataclass
class FloquetOdd:
    """Out-of-plane Floquet multipliers of a planar periodic state over ``K`` steps of ``dt``."""

    multipliers: np.ndarray    #: sorted by decreasing modulus
    K: int
    dt: float
    theta_mean: float          #: mean planar tilt of e_p from E over the period
    closure: float             #: max |F^K(z) − z| / scale over the even block (0 for an exact orbit)
    wall_s: float = 0.0

    @property
    def period(self) -> float:
        return self.K * self.dt

    @property
    def leading(self) -> complex:
        return complex(self.multipliers[0])

    @property
    def exponent(self) -> float:
        """log|m_max| / period: the growth rate of the leading out-of-plane perturbation."""
        return math.log(abs(self.multipliers[0])) / self.period


def planar_floquet_3d(params: Params, st_planar: State, K: int, dt: float, *, theta_mean: float | None = None,
                      eps: float = 1e-7, backend: str | None = None, segments: int = 1) -> FloquetOdd:
    """Out-of-plane multipliers of the planar orbit through ``st_planar`` (a planar stepper state on the
    orbit, step ``dt``, period K·dt) embedded in 3D.

    The planar problem is invariant under rotations about e_x, the 3D one is not: the orbit is rotated
    so that the mean tilt of e_p from E over the period is ``theta_mean`` (None: as given).
    ``eps`` is the difference step of :func:`odd_monodromy`; for multipliers ≳ 1e4 take 1e-10 (N = 51,
    μ̄ = 825: ε = 1e-7 leaves single columns outside the linear range, 0.15 % in log|m|/T without
    interactions, 1.5 % with; docs/hydrodynamics.md, "Two methods"). For multipliers ≳ 1e6 a smaller
    ε is not enough: pass ``segments`` (:func:`odd_monodromy`) so that each piece grows by ≲ 1e2
    (docs/three_d.md, "The branches").
    """
    t0 = time.perf_counter()
    segments = _check_segments(segments, K)  # before the K steps below
    s3 = planar_to_3d(st_planar)
    rm0 = Reduced3DMap(params, st_planar.r.shape[0], dt, theta_ref=st_planar.theta, backend=backend)
    z0 = rm0.reduce(s3)
    # planar tilt over one period (even block: b_1 is the tilt relative to the reference)
    th, st = [], rm0.lift(z0)
    for _ in range(K):
        st = rm0.stepper.step(st)
        th.append(2.0 * math.atan2(st.q[1], st.q[0]))
    tm = float(np.mean(np.unwrap(th)))
    shift = 0.0 if theta_mean is None else theta_mean - tm
    # rotate the mechanical part about e_x with the lab dipole fixed: the planar symmetry (the 3D
    # State3D.rotated turns the dipole too, which is a symmetry only about E)
    g = q3.quat_from_planar(shift)
    G = q3.rotation_matrix(g)
    rm = Reduced3DMap(params, st_planar.r.shape[0], dt, q_ref=q3.quat_mul(g, rm0.q_ref), backend=backend)
    z = z0.copy()
    z[rm.sl_w] = G @ z0[rm.sl_w]
    z[rm.sl_U] = G @ z0[rm.sl_U]
    z[rm.sl_r] = (z0[rm.sl_r].reshape(-1, 3) @ G.T).ravel()
    zK = rm.advance(z, K)
    closure = float(np.max(np.abs((zK - z) / rm.scale)[rm.even]))
    M = odd_monodromy(rm, z, K, eps, segments)
    m = np.linalg.eigvals(M)
    m = m[np.argsort(-np.abs(m))]
    return FloquetOdd(m, K, dt, tm + shift, closure, time.perf_counter() - t0)


# ---- the rotating wave (whirling) -----------------------------------------------------------------------
def rotate_about_field(rm: Reduced3DMap, z: np.ndarray, angle: float) -> np.ndarray:
    """z of the state rotated rigidly by ``angle`` about E = Ē e_z (dipole included: the symmetry)."""
    return rm.reduce(rm.lift(z).rotated([0.0, 0.0, 1.0], angle))


@dataclass
class Whirl:
    """A rotating wave: F(z) = rotation about E by ω_w Δt of z (steady in the frame turning at ω_w).

    ``amp`` = |P_⊥|/|P^∞|, the transverse dipole (0 on every stationary state, whatever its tilt) is
    the continuation parameter; μ̄ and ω_w are solved for; ``tilt`` is the cone half-angle of e_p
    about E. ``mu_rot`` are the eigenvalues of the step followed by the rotation by −ω_wΔt (the
    co-rotating step map): one is 1 (the rotation about E itself)."""

    params: Params
    n: int
    dt: float
    amp: float
    tilt: float
    omega_w: float
    z: np.ndarray
    residual: float
    iterations: int
    mu_rot: np.ndarray | None = None
    extra: dict = field(default_factory=dict)

    @property
    def sigma_leading(self) -> complex:
        """σ of the largest co-rotating multiplier other than the neutral one (rotation about E)."""
        return Modes3D(self.dt, mu_all=self.mu_rot).leading("all")

    @property
    def stable(self) -> bool:
        return self.sigma_leading.real < 0.0


class _MapCache:
    def __init__(self, params: Params, n: int, dt: float, backend):
        self.params, self.n, self.dt, self.backend = params, n, dt, backend
        self._maps: dict[float, Reduced3DMap] = {}

    def __call__(self, mu: float) -> Reduced3DMap:
        key = float(mu)
        if key not in self._maps:
            if len(self._maps) > 6:
                self._maps.clear()
            self._maps[key] = Reduced3DMap(self.params.replace(mu=key), self.n, self.dt, backend=self.backend)
        return self._maps[key]


def _whirl_residual(maps: _MapCache, y: np.ndarray, amp: float) -> np.ndarray:
    rm = maps(math.exp(y[-1]))
    z, om = y[:-2], y[-2]
    g = (rotate_about_field(rm, rm.advance(z), -om * rm.dt) - z) / rm.scale
    pm = rm.scale[5]
    return np.concatenate([g, [z[5] / pm, z[6] / pm - amp]])


def whirl_guess(params: Params, n: int, dt: float = 5e-3, amp: float = 0.01, backend=None):
    """A point on the linear rotating wave of the stationary state with the filament along E:
    v_e + i·(v_e turned by 90° about E), v_e the in-plane Hopf eigenvector, at the phase where the
    transverse dipole lies along e_y (P_x = 0) with P_y = ``amp``·|P^∞|; ω_w, the rotation rate of that
    wave about E (its sign from a short run), and the Hopf σ."""
    rm = Reduced3DMap(params, n, dt, backend=backend)
    z0 = _stationary_z(rm, 0.0)
    J = step_jacobian_3d(rm, z0)
    mu, V = np.linalg.eig(J[np.ix_(rm.even, rm.even)])
    i = int(np.argmax(np.where(np.abs(mu - 1.0) > 1e-6, np.abs(mu), 0.0)))
    ve = np.zeros(rm.size, complex)
    ve[rm.even] = V[:, i]
    eps = 1e-6

    def rot90(v):
        return (rotate_about_field(rm, z0 + eps * v, 0.5 * math.pi)
                - rotate_about_field(rm, z0 - eps * v, 0.5 * math.pi)) / (2 * eps)

    vo = rot90(ve.real) + 1j * rot90(ve.imag)
    u = ve + 1j * vo
    # the wave's phase φ: w(φ) = cos φ Re u + sin φ Im u; choose P_x = 0, P_y > 0 (the transverse
    # dipole along e_y), then scale P_y to amp·|P^∞|
    phase = math.atan2(-u.real[5], u.imag[5])
    w = math.cos(phase) * u.real + math.sin(phase) * u.imag
    if w[6] < 0:
        w = -w
    z = z0 + w * (amp * rm.scale[5] / w[6])
    # rotation rate about E: azimuth of e_p after a short linear run
    k = 50
    e1 = q3.orientation(rm.lift(rm.advance(z, k)).q)
    e0 = q3.orientation(rm.lift(z).q)
    dphi = math.atan2(e1[1], e1[0]) - math.atan2(e0[1], e0[0])
    dphi = (dphi + math.pi) % (2 * math.pi) - math.pi
    return z, dphi / (k * dt), complex(np.log(mu[i]) / dt)


def solve_whirl(params: Params, n: int, amp: float, z0: np.ndarray, omega0: float, *, dt: float = 5e-3,
                tol: float = 1e-10, maxit: int = 25, stability: bool = True, backend=None) -> Whirl:
    """Newton for the rotating wave of transverse dipole ``amp``: unknowns (z, ω_w, log μ̄), equations
    R(−ω_wΔt)F(z) − z = 0 (3N + 11), the phase P_x = 0 and the amplitude P_y = amp·|P^∞|. The dense
    Jacobian by central differences; damped (halving) when the residual grows."""
    maps = _MapCache(params, n, dt, backend)
    y = np.concatenate([z0, [omega0, math.log(params.mu)]])
    ys = np.concatenate([maps(params.mu).scale, [1.0, 1.0]])
    r = _whirl_residual(maps, y, amp)
    rn = float(np.max(np.abs(r)))
    it = 0
    while it < maxit:
        if rn < tol:
            break
        it += 1
        Jy = np.empty((y.size, y.size))
        for c in range(y.size):
            h = 1e-7 * ys[c]
            e = np.zeros(y.size)
            e[c] = h
            Jy[:, c] = (_whirl_residual(maps, y + e, amp) - _whirl_residual(maps, y - e, amp)) / (2 * h)
        dy = np.linalg.solve(Jy, -r)
        lam = 1.0
        while lam > 1e-3:
            yn = y + lam * dy
            rn_new = float(np.max(np.abs(_whirl_residual(maps, yn, amp))))
            if np.isfinite(rn_new) and rn_new < max(rn, 1e-14) * (1.0 + 1e-9) or rn_new < tol:
                break
            lam *= 0.5
        y, rn = yn, rn_new
        r = _whirl_residual(maps, y, amp)
    mu = math.exp(y[-1])
    zz = y[:-2]
    tilt = math.acos(max(-1.0, min(1.0, float(q3.orientation(maps(mu).lift(zz).q)[2]))))
    wh = Whirl(params.replace(mu=mu), n, dt, amp, tilt, float(y[-2]), zz.copy(), rn, it)
    if stability:
        _whirl_stability(wh, maps(mu))
    return wh


def _whirl_stability(wh: Whirl, rm: Reduced3DMap) -> None:
    zs, dt, n = wh.z, wh.dt, wh.n
    J = np.empty((rm.size, rm.size))
    hrel = min(1e-6, 4e-4 / n**2)
    f = lambda x: rotate_about_field(rm, rm.advance(x), -wh.omega_w * dt)  # noqa: E731
    for c in range(rm.size):
        h = hrel * rm.scale[c]
        e = np.zeros(rm.size)
        e[c] = h
        J[:, c] = (8.0 * (f(zs + e) - f(zs - e)) - (f(zs + 2 * e) - f(zs - 2 * e))) / (12.0 * h)
    wh.mu_rot = np.linalg.eigvals(J)
    wh.extra.update(swim_U=np.array(zs[rm.sl_U]), omega_vec=np.array(zs[rm.sl_w]),
                    e_p=q3.orientation(rm.lift(zs).q))


def whirl_branch(first: Whirl, second: Whirl, steps: int = 20, ds: float | None = None, *,
                 mu_range: tuple[float, float] = (100.0, 1e5), stability: bool = True, tol: float = 1e-10,
                 callback=None) -> list[Whirl]:
    """Pseudo-arclength continuation of the rotating wave from two solutions (secant predictor in the
    scaled unknowns (z/scale, ω_w, log μ̄); Newton with the arclength condition; the step halves on
    failure). The amplitude is free, so folds in μ̄ or in the amplitude are passed."""
    params, n, dt = first.params, first.n, first.dt
    maps = _MapCache(params, n, dt, None)
    sc = np.concatenate([maps(params.mu).scale, [1.0, 1.0]])

    def vec(w):
        return np.concatenate([w.z, [w.omega_w, math.log(w.params.mu)]]) / sc

    def G(x):
        y = x * sc
        if not (math.log(mu_range[0]) <= y[-1] <= math.log(mu_range[1])):
            return np.full(x.size - 1, np.nan)  # a wild iterate: let the step halve
        rm = maps(math.exp(y[-1]))
        z, om = y[:-2], y[-2]
        try:
            g = (rotate_about_field(rm, rm.advance(z), -om * dt) - z) / rm.scale
        except (ArithmeticError, ValueError, np.linalg.LinAlgError):
            return np.full(x.size - 1, np.nan)
        return np.concatenate([g, [z[5] / rm.scale[5]]])

    x0, x1 = vec(first), vec(second)
    ds = float(np.linalg.norm(x1 - x0)) if ds is None else ds
    ds_max = 4.0 * ds
    out = []
    for _ in range(steps):
        tau = (x1 - x0) / np.linalg.norm(x1 - x0)
        h = ds
        ok = False
        while h > ds / 64:
            xp = x1 + h * tau
            x = xp.copy()
            for _it in range(12):
                r = np.concatenate([G(x), [np.dot(x - xp, tau)]])
                rn = float(np.max(np.abs(r)))
                if not np.isfinite(rn):
                    break
                if rn < tol:
                    ok = True
                    break
                Jx = np.empty((x.size, x.size))
                for c in range(x.size):
                    e = np.zeros(x.size)
                    e[c] = 1e-7
                    Jx[:-1, c] = (G(x + e) - G(x - e)) / 2e-7
                Jx[-1] = tau
                x = x - np.linalg.solve(Jx, r)
            if ok:
                break
            h *= 0.5
        if not ok:
            break
        y = x * sc
        mu = math.exp(y[-1])
        if not (mu_range[0] <= mu <= mu_range[1]):
            break
        rm = maps(mu)
        z = y[:-2]
        tilt = math.acos(max(-1.0, min(1.0, float(q3.orientation(rm.lift(z).q)[2]))))
        w = Whirl(params.replace(mu=mu), n, dt, float(z[6] / rm.scale[5]), tilt, float(y[-2]), z.copy(), rn,
                  _it)
        if stability:
            _whirl_stability(w, rm)
        out.append(w)
        if callback is not None:
            callback(w)
        x0, x1 = x1, x
        ds = min(1.5 * ds, ds_max) if h == ds else h
    return out
