"""Equations of the two-rod minimal model (Zhu & Stone, JFM, §5 and Appendix D).

The elastic filament is replaced by two rigid rods of length ℓ = L/2 joined at J₁ by a torsional
spring of modulus K (figure "sketch-linker"). Rod #1 is clamped to the sphere (it always points
through the particle centre P); rod #2 makes the angle θ₁ with rod #1. Everything here is
dimensionless with the scales of §2 with D replaced by KL: lengths by L, time by τ_s, forces by K/L,
torques by K, dipoles by K/E_cri, and

    μ̆ = 8πμL³/(Kτ_s),     η̄ = α³μ̆,     c = 1 + 2 log ε_sl < 0.

Geometry and sign conventions (they reproduce every printed force/torque expression of §5):

* orientation ``e_p = -sin θ e_y + cos θ e_z`` (θ measured from e_z, positive about +e_x), so that
  ``dθ/dt = Ω`` with ``Ω = Ω e_x`` and ``de_p/dt = Ω × e_p``;
* the body-frame vector ``Q = e_p × e_x = cos θ e_y + sin θ e_z`` (so ``E_Q = Ē sin θ``,
  ``E_3 = Ē cos θ``) and the electric torque ``(P × E)·e_x = Ē (P_Q cos θ − P_3 sin θ)``;
* rod #1 occupies ``x = x_p − (α + s) e_p``, ``0 ≤ s ≤ 1/2``; rod #2 occupies
  ``x = x_J1 − s e_2`` with ``e_2 = −sin(θ+θ₁) e_y + cos(θ+θ₁) e_z``;
* the spring moment on rod #2 is ``M₂ = −θ₁ e_x`` (eq. torque_rod2).

The state is ``(θ, θ₁, P_Q, P_3)`` plus the particle centre ``(y_p, z_p)``. At each instant the four
velocity equations (eq. non_model_vel) are *linear* in ``(Ω, Ω₁, U_y, U_z)``; :func:`velocity_system`
builds the 4×4 matrix and right-hand side, :func:`velocities` solves it, and :func:`rhs` adds the
dipole equations (eq. non_P_model) and ``dx_p/dt = U``. Because Ω and Ω₁ depend on θ only through
the electric torque Ē P_y (lab-frame dipole), θ is cyclic: :func:`reduced_rhs` is the autonomous
3-d system for (θ₁, P_y, P_z), whose fixed points are the stationary and the steadily spinning states.

Check of the printed equations. :func:`resistive_force_system` builds the same 4×4 system
*independently*, straight from the dimensional model: local resistive-force theory (eq. local,
``f = (8πμ/c)(I − t t/2)·u`` per unit length) integrated along both rods with Gauss–Legendre
quadrature, the torque balance on rod #2 about J₁ (eq. torque_rod2), the torque balance on the whole
object about P (eq. torque_linker) and the force balance (eq. linker_force), with the sphere drags
6πμA and 8πμA³. The two agree to round-off for arbitrary states (``tests/test_minimal_physics.py``),
so eq. non_model_vel as printed is correct: its fourth row is eq. torque_linker multiplied by c with
the hydrodynamic torque on rod #2 about J₁ replaced by the spring moment θ₁ (eq. torque_rod2), which
is why that row contains ``+cθ₁`` and not the rod-#2 torque terms. The printed force and torque
expressions F₁, Γ₁|P, F₂, Γ₂|J₁ of §5 also agree with the quadrature.
"""

from __future__ import annotations

import math

import numpy as np

from ..params import Params
from . import quincke

__all__ = [
    "STATE_NAMES",
    "velocity_system",
    "velocities",
    "velocities_batch",
    "dipole_rates",
    "rhs",
    "rhs_jacobian",
    "steady_dipole",
    "initial_dipole",
    "body_to_lab",
    "lab_to_body",
    "reduced_rhs",
    "torques",
    "resistive_force_system",
    "rod_forces_torques",
    "ROD_LENGTH",
]

#: Order of the variables in the ODE state vector.
STATE_NAMES = ("theta", "theta1", "P_Q", "P_3", "y_p", "z_p")

#: Dimensionless length ℓ/L of each rod.
ROD_LENGTH = 0.5


def _coefficients(params: Params) -> tuple[float, float, float, float, float, float, float]:
    """Constant coefficients of eq. non_model_vel: (a, b, d, m24, c, eta, E)."""
    alpha = params.alpha
    a = alpha + 0.5  # α + 1/2: distance P→J₁ (in L)
    b = 7.0 * alpha + 2.5  # 7α + 5/2
    d = 21.0 * alpha**2 + 15.0 * alpha + 13.0 / 4.0
    return a, b, d, params.mu / 24.0, params.c, params.eta, params.E


def velocity_system(theta: float, theta1: float, P_Q: float, P_3: float, params: Params):
    """Matrix ``M`` and vector ``r`` with ``M @ (Ω, Ω₁, U_y, U_z) = r`` — eq. non_model_vel.

    Rows: force balance along e_y and e_z (eq. linker_force × 8c/μ̆), torque balance on rod #2 about
    J₁ (eq. torque_rod2 × c), torque balance on the whole object about P (eq. torque_linker × c).
    """
    a, b, d, m24, c, eta, E = _coefficients(params)
    alpha = params.alpha
    phi = theta + theta1
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(phi), math.sin(phi)
    c2t, s2t = math.cos(2 * theta), math.sin(2 * theta)
    c2p, s2p = math.cos(2 * phi), math.sin(2 * phi)
    c1 = math.cos(theta1)
    c21, s21 = math.cos(2 * theta1), math.sin(2 * theta1)
    ctt, stt = math.cos(theta + 2 * theta1), math.sin(theta + 2 * theta1)
    drag = 6.0 - 6.0 * alpha * c
    M = np.array(
        [
            [b * ct + a * ctt + cp, cp, c2t + c2p + drag, s2t + s2p],
            [b * st + a * stt + sp, sp, s2t + s2p, -c2t - c2p + drag],
            [m24 * (3 * a * c1 + 1.0), m24, m24 * 3 * cp, m24 * 3 * sp],
            [
                m24 * (d + 3 * a * c1 + 3 * a * a * c21) - c * eta,
                m24 * 3 * a * c1,
                m24 * (3 * b * ct + 3 * a * (c21 * ct - s21 * st)),
                m24 * (3 * b * st + 3 * a * (c21 * st + s21 * ct)),
            ],
        ]
    )
    r = np.array([0.0, 0.0, c * theta1, -c * theta1 - c * E * (P_Q * ct - P_3 * st)])
    return M, r


def velocities(theta: float, theta1: float, P_Q: float, P_3: float, params: Params) -> np.ndarray:
    """``(Ω, Ω₁, U_y, U_z)`` from eq. non_model_vel at one instant."""
    M, r = velocity_system(theta, theta1, P_Q, P_3, params)
    return np.linalg.solve(M, r)


def velocities_batch(theta, theta1, P_Q, P_3, params: Params) -> np.ndarray:
    """Vectorised :func:`velocities` for arrays of states; returns shape ``(n, 4)``."""
    theta, theta1, P_Q, P_3 = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (theta, theta1, P_Q, P_3))
    a, b, d, m24, c, eta, E = _coefficients(params)
    alpha = params.alpha
    phi = theta + theta1
    ct, st, cp, sp = np.cos(theta), np.sin(theta), np.cos(phi), np.sin(phi)
    c2t, s2t, c2p, s2p = np.cos(2 * theta), np.sin(2 * theta), np.cos(2 * phi), np.sin(2 * phi)
    c1, c21, s21 = np.cos(theta1), np.cos(2 * theta1), np.sin(2 * theta1)
    ctt, stt = np.cos(theta + 2 * theta1), np.sin(theta + 2 * theta1)
    drag = 6.0 - 6.0 * alpha * c
    n = theta.size
    M = np.empty((n, 4, 4))
    M[:, 0] = np.stack([b * ct + a * ctt + cp, cp, c2t + c2p + drag, s2t + s2p], axis=-1)
    M[:, 1] = np.stack([b * st + a * stt + sp, sp, s2t + s2p, -c2t - c2p + drag], axis=-1)
    M[:, 2] = np.stack([m24 * (3 * a * c1 + 1.0), np.full(n, m24), m24 * 3 * cp, m24 * 3 * sp], axis=-1)
    M[:, 3] = np.stack(
        [
            m24 * (d + 3 * a * c1 + 3 * a * a * c21) - c * eta,
            m24 * 3 * a * c1,
            m24 * (3 * b * ct + 3 * a * (c21 * ct - s21 * st)),
            m24 * (3 * b * st + 3 * a * (c21 * st + s21 * ct)),
        ],
        axis=-1,
    )
    r = np.stack([np.zeros(n), np.zeros(n), c * theta1, -c * theta1 - c * E * (P_Q * ct - P_3 * st)], axis=-1)
    return np.linalg.solve(M, r[..., None])[..., 0]


def dipole_rates(theta, P_Q, P_3, params: Params):
    """``(dP_Q/dt, dP_3/dt)`` — eq. non_P_model (eqs. non-PQ-model, non-P3-model)."""
    k, eta, E = params.kappa, params.eta, params.E
    return (-k * (P_Q + k * eta * E * np.sin(theta)), -k * (P_3 + k * eta * E * np.cos(theta)))


def rhs(t: float, y: np.ndarray, params: Params) -> np.ndarray:
    """Right-hand side for ``y = (θ, θ₁, P_Q, P_3, y_p, z_p)``: eqs. non_model_vel + non_P_model."""
    theta, theta1, P_Q, P_3 = y[0], y[1], y[2], y[3]
    Om, Om1, Uy, Uz = velocities(theta, theta1, P_Q, P_3, params)
    k, eta, E = params.kappa, params.eta, params.E
    return np.array(
        [
            Om,
            Om1,
            -k * (P_Q + k * eta * E * math.sin(theta)),
            -k * (P_3 + k * eta * E * math.cos(theta)),
            Uy,
            Uz,
        ]
    )


def rhs_jacobian(t: float, y: np.ndarray, params: Params) -> np.ndarray:
    """Jacobian of :func:`rhs` for the implicit solvers: forward differences in (θ, θ₁, P_Q, P_3)
    (5 evaluations); the columns of (y_p, z_p) are exactly zero (nothing depends on the position),
    which also spares SciPy's own estimate from blowing up its step on those columns."""
    y = np.asarray(y, dtype=float)
    f0 = rhs(t, y, params)
    J = np.zeros((6, 6))
    for j in range(4):
        h = 1.5e-8 * max(1.0, abs(y[j]))
        yp = y.copy()
        yp[j] += h
        J[:, j] = (rhs(t, yp, params) - f0) / h
    return J


def steady_dipole(theta: float, params: Params) -> tuple[float, float]:
    """Equilibrium dipole at fixed θ, eq. base-dipole: ``P̂ = −κη̄Ē (sin θ, cos θ)``."""
    return quincke.equilibrium_dipole(params, theta)


def initial_dipole(params: Params, theta: float = 0.0, eps_P: float = 0.0) -> tuple[float, float]:
    """Initial ``(P_Q, P_3)`` of §5.1 (identical to P^∞ of eq. bp_perturb), plus ε_P |P^∞|.

    ``P^∞ = η̄κ²Ē/(κ − (R−1)/(S−1)) (sin θ, cos θ)``. As in the full model (eq. bp_perturb,
    ``P_ini = P^∞ + ε_P |P^∞|``, :func:`elastoquincke.physics.quincke.initial_dipole`, which this
    calls) the scalar ``ε_P |P^∞|`` is added to *each* component; with θ = 0 the kick in P_Q is what
    starts the instability (without it θ = θ₁ = 0, P_Q = 0 is an exact equilibrium).
    """
    return quincke.initial_dipole(params, theta, eps_P)


def body_to_lab(theta, P_Q, P_3):
    """Lab-frame dipole ``(P_y, P_z)`` from the body-frame components: ``P = P_Q Q + P_3 e_p``."""
    ct, st = np.cos(theta), np.sin(theta)
    return P_Q * ct - P_3 * st, P_Q * st + P_3 * ct


def lab_to_body(theta, P_y, P_z):
    """Inverse of :func:`body_to_lab`."""
    ct, st = np.cos(theta), np.sin(theta)
    return P_y * ct + P_z * st, -P_y * st + P_z * ct


def reduced_rhs(t: float, z: np.ndarray, params: Params) -> np.ndarray:
    """The θ-free reduced system for ``z = (θ₁, P_y, P_z)`` (lab-frame dipole).

    The electric torque is ``Ē P_y`` and the 4×4 mobility problem gives (Ω, Ω₁) independently of θ
    (rotational invariance of the rods' hydrodynamics), while in the lab frame eq. non_P_model reads
    ``dP/dt = Ω e_x × P − κ(P + κη̄Ē e_z)``. So θ is a cyclic variable: the stationary state is the
    fixed point ``(0, 0, −κη̄Ē)``, steady spinning is a fixed point with Ω ≠ 0, and wiggling is a
    limit cycle of this three-dimensional system.
    """
    th1, Py, Pz = z[0], z[1], z[2]
    Om, Om1, _, _ = velocities(0.0, th1, Py, Pz, params)
    k = params.kappa
    return np.array([Om1, -Om * Pz - k * Py, Om * Py - k * (Pz + k * params.eta * params.E)])


def torques(theta, Omega, P_Q, P_3, params: Params) -> dict[str, np.ndarray]:
    """Torques on the particle about P (all along e_x, in units of K).

    ``torque_electric = Ē (P_Q cos θ − P_3 sin θ)`` (eq. torque_linker), ``torque_hydro = −η̄Ω`` (the
    sphere's own rotational drag) and ``torque_elastic`` — the torque rod #1 exerts on the sphere,
    equal to the hydrodynamic torque on both (torque-free) rods about P. The three sum to zero.
    """
    theta, Omega, P_Q, P_3 = (np.asarray(x, dtype=float) for x in (theta, Omega, P_Q, P_3))
    te = params.E * (P_Q * np.cos(theta) - P_3 * np.sin(theta))
    th = -params.eta * Omega
    return {"torque_electric": te, "torque_hydro": th, "torque_elastic": -(te + th)}


# --------------------------------------------------------------------------------------------------
# Independent construction from the dimensional hydrodynamics (used by the tests as evidence).
# --------------------------------------------------------------------------------------------------
def _rft_rod(origin_vel, omega_origin, rot_rate, base_offset, direction, normal, length, nodes, weights):
    """Hydrodynamic force and torque (about the rod start) of a rigid rod, with 8πμ/c = 1.

    The rod is ``x(s) = x_0 − s·direction``; its start moves with ``origin_vel`` and the rod turns at
    ``rot_rate``. Local RFT: ``f = (I − t t/2)·u`` (eq. local, divided by 8πμ/c).
    """
    s = 0.5 * length * (nodes + 1.0)
    w = 0.5 * length * weights
    # velocity of points: u = u0 + s * rot_rate * normal  (since −s e_x × direction = s·normal)
    u = origin_vel[None, :] + (s * rot_rate)[:, None] * normal[None, :]
    t = direction
    f = u - 0.5 * (u @ t)[:, None] * t[None, :]
    F = (w[:, None] * f).sum(axis=0)
    arm = -(s[:, None]) * t[None, :]  # x(s) − x_0
    G = (w * (arm[:, 0] * f[:, 1] - arm[:, 1] * f[:, 0])).sum()
    return F, G


def rod_forces_torques(theta, theta1, Omega, Omega1, U_y, U_z, alpha, *, quad=8):
    """RFT forces and torques on the rods, in units of μ̆ × (K/L) and μ̆ × K, divided by 1/c.

    Returns ``F1, G1_P, F2, G2_J1`` computed by Gauss–Legendre quadrature (exact for these
    polynomial integrands) so that ``(μ̆/c) × value`` is the dimensionless force/torque — the
    dimensional expressions F₁^hydro, Γ₁^hydro|_P, F₂^hydro, Γ₂^hydro|_J₁ of §5.
    """
    nodes, weights = np.polynomial.legendre.leggauss(quad)
    ell = ROD_LENGTH
    ep = np.array([-math.sin(theta), math.cos(theta)])
    n = np.array([math.cos(theta), math.sin(theta)])
    e2 = np.array([-math.sin(theta + theta1), math.cos(theta + theta1)])
    n2 = np.array([math.cos(theta + theta1), math.sin(theta + theta1)])
    U = np.array([U_y, U_z])
    # rod 1: x = x_p − (α + s) e_p; start J moves with U + α Ω n; lever arm from P adds α e_p term.
    uJ = U + alpha * Omega * n
    F1, G1_J = _rft_rod(uJ, None, Omega, None, ep, n, ell, nodes, weights)
    # torque about P = torque about J + (J − P) × F1, J − P = −α e_p
    rJ = -alpha * ep
    G1_P = G1_J + (rJ[0] * F1[1] - rJ[1] * F1[0])
    # rod 2: x = x_J1 − s e_2; J1 moves with U + (α+ℓ)Ω n; rod turns at Ω + Ω₁.
    uJ1 = U + (alpha + ell) * Omega * n
    F2, G2_J1 = _rft_rod(uJ1, None, Omega + Omega1, None, e2, n2, ell, nodes, weights)
    return F1, G1_P, F2, G2_J1


def resistive_force_system(theta, theta1, P_Q, P_3, params: Params, *, quad=8):
    """The 4×4 velocity system built directly from the dimensional model (not from eq. non_model_vel).

    Each column is the response to a unit (Ω, Ω₁, U_y, U_z) (the balances are linear in them):

    * force balance (eq. linker_force): ``(μ̆/c)(F₁+F₂) − (3α μ̆/4) U = 0``;
    * rod #2 about J₁ (eq. torque_rod2): ``−θ₁ + (μ̆/c) G₂|J₁ = 0``;
    * whole object about P (eq. torque_linker):
      ``(μ̆/c)[G₁|P + G₂|J₁ + (x_J1 − x_p) × F₂] − η̄Ω + Ē(P_Q cos θ − P_3 sin θ) = 0``.

    Returns ``(M, r)`` with ``M @ (Ω, Ω₁, U_y, U_z) = r`` (rows not rescaled: compare solutions).
    """
    mu, alpha, eta, c, E = params.mu, params.alpha, params.eta, params.c, params.E
    ell = ROD_LENGTH
    ep = np.array([-math.sin(theta), math.cos(theta)])
    rJ1 = -(alpha + ell) * ep
    M = np.zeros((4, 4))
    for j in range(4):
        v = np.zeros(4)
        v[j] = 1.0
        F1, G1, F2, G2 = rod_forces_torques(theta, theta1, *v, alpha, quad=quad)
        force = (mu / c) * (F1 + F2) - 0.75 * alpha * mu * v[2:]
        torque2 = (mu / c) * G2
        total = (mu / c) * (G1 + G2 + (rJ1[0] * F2[1] - rJ1[1] * F2[0])) - eta * v[0]
        M[:, j] = [force[0], force[1], torque2, total]
    r = np.array([0.0, 0.0, theta1, -E * (P_Q * math.cos(theta) - P_3 * math.sin(theta))])
    return M, r
