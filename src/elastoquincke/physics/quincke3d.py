"""Electrohydrodynamics and rigid-body kinematics of the Quincke sphere in three dimensions (paper §2.2).

Conventions (the planar model of :mod:`.quincke` is the special case φ = ψ = 0, P_N = 0):

* The field is along the lab z-axis, **E** = Ē e_z. The planar motion is in the yz-plane, with
  rotations about e_x.
* The orientation of the particle is a unit quaternion q = (w, x, y, z), equivalently the rotation
  matrix R(q) whose columns are the body axes (e_1, e_2, e_3); e_3 = e_p is the particle orientation
  (from the filament base towards the centre), so the filament leaves the sphere along −e_p
  (eq. nonbrs_s0). q = 1 (R = I) is the planar θ = 0: e_p = e_z. A planar angle θ is the rotation
  about e_x by θ, q = (cos θ/2, sin θ/2, 0, 0), which gives e_1 = N = e_x, e_2 = Q = e_3 × N =
  cos θ e_y + sin θ e_z, e_3 = −sin θ e_y + cos θ e_z — exactly the planar frame of :mod:`.quincke`.
* The retarding dipole is kept in body components P_b = Rᵀ P. In the body (particle) frame the
  paper's ∂P_i/∂t = −κ(P_i + κη̄E_i) holds (Cēbers 2000); in the lab frame that is
  dP/dt = Ω × P − κ(P + κη̄E). With the Euler-angle frame (N, Q, e_3), which does not follow the spin
  ψ_t about e_3, it becomes eqs. non-PN, non-PQ, non-P3 (:func:`dipole_rhs_euler`).
* The torque balance is eq. torque-free-non, Γ^{f→p} + P × E = η̄Ω, and the force balance eq.
  force-free-non, F^{f→p} = (3αμ̄/4) U, both as 3-vectors.

Euler angles are proper z-x-z angles [θ, φ, ψ] (figure euler-sketch): R = R_z(φ) R_x(θ) R_z(ψ),
N = cos φ e_x + sin φ e_y. They are singular at θ = 0 and are derived output only
(:func:`euler_angles`).
"""

from __future__ import annotations

import math

import numpy as np

from ..params import Params

__all__ = [
    "field_vector",
    "quat_mul",
    "quat_conj",
    "quat_exp",
    "quat_normalize",
    "quat_from_axis_angle",
    "quat_from_planar",
    "rotation_matrix",
    "skew",
    "orientation",
    "euler_frame",
    "euler_angles",
    "angular_velocity_from_euler",
    "instantaneous_dipole",
    "initial_dipole",
    "dipole_rhs_lab",
    "dipole_rhs_body",
    "dipole_rhs_euler",
    "electric_torque",
    "elastic_force",
    "elastic_torque",
    "lone_sphere_rate",
    "axial_drag_coefficient",
    "clamp_geometry",
    "elastic_torque_about_centre",
]


def field_vector(params: Params) -> np.ndarray:
    """The applied field **E** = Ē e_z in the lab frame (dimensionless, eq. Ecri)."""
    return np.array([0.0, 0.0, params.E])


# ---- orientation ----------------------------------------------------------------------------------
def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a ⊗ b of quaternions (w, x, y, z): R(a ⊗ b) = R(a) R(b)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


def quat_conj(q: np.ndarray) -> np.ndarray:
    """Conjugate (inverse of a unit quaternion)."""
    return np.array([q[0], -q[1], -q[2], -q[3]])


def quat_normalize(q: np.ndarray) -> np.ndarray:
    """q / |q| (keeps the orientation a rotation to round-off, step after step)."""
    return np.asarray(q, dtype=float) / math.sqrt(float(np.dot(q, q)))


def quat_exp(v: np.ndarray) -> np.ndarray:
    """Unit quaternion of the rotation by the vector v (angle |v| about v/|v|): exp([v]×) = R(quat_exp(v))."""
    a = math.sqrt(float(np.dot(v, v)))
    if a < 1e-8:
        # sin(a/2)/a = 1/2 − a²/48 + O(a⁴): exact to round-off for a < 1e-8
        f = 0.5 - a * a / 48.0
        return quat_normalize(np.array([1.0 - a * a / 8.0, f * v[0], f * v[1], f * v[2]]))
    f = math.sin(0.5 * a) / a
    return np.array([math.cos(0.5 * a), f * v[0], f * v[1], f * v[2]])


def quat_from_axis_angle(axis, angle: float) -> np.ndarray:
    """Unit quaternion of the rotation by ``angle`` about ``axis`` (any length > 0)."""
    axis = np.asarray(axis, dtype=float)
    return quat_exp(angle * axis / math.sqrt(float(np.dot(axis, axis))))


def quat_from_planar(theta: float) -> np.ndarray:
    """The planar orientation θ (rotation about e_x, :func:`.quincke.orientation`) as a quaternion."""
    return np.array([math.cos(0.5 * theta), math.sin(0.5 * theta), 0.0, 0.0])


def rotation_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix R(q) of a unit quaternion; its columns are the body axes e_1, e_2, e_3 = e_p."""
    w, x, y, z = q
    return np.array(
        [
            [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
            [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
            [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
        ]
    )


def skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrix [v]×, with [v]× u = v × u."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def orientation(q: np.ndarray) -> np.ndarray:
    """Particle orientation e_p = e_3 = R(q) e_z in the lab frame; the filament base tangent is −e_p."""
    return rotation_matrix(q)[:, 2]


def euler_frame(theta: float, phi: float):
    """(N, Q, e_3) of the proper Euler angles (figure euler-sketch): N = cos φ e_x + sin φ e_y,
    e_3 = (sin θ sin φ, −sin θ cos φ, cos θ), Q = e_3 × N. Works for complex arguments (complex-step
    derivatives in the tests)."""
    cf, sf, ct, st = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
    N = np.array([cf, sf, 0.0 * cf])
    e3 = np.array([st * sf, -st * cf, ct])
    Q = np.array([-ct * sf, ct * cf, st])
    return N, Q, e3


def euler_angles(q: np.ndarray) -> tuple[float, float, float]:
    """Proper z-x-z Euler angles (θ, φ, ψ) ∈ [0, π] × (−π, π] × (−π, π] of an orientation.

    Derived output only: φ and ψ are undefined at θ = 0 and θ = π (there φ = 0 is returned and ψ
    carries the whole rotation about e_z).
    """
    R = rotation_matrix(q)
    e1, e3 = R[:, 0], R[:, 2]
    theta = math.acos(max(-1.0, min(1.0, float(e3[2]))))
    if math.hypot(e3[0], e3[1]) < 1e-14:
        return theta, 0.0, math.atan2(float(e1[1]), float(e1[0])) * (1.0 if e3[2] > 0 else -1.0)
    phi = math.atan2(float(e3[0]), float(-e3[1]))
    N, Q, _ = euler_frame(theta, phi)
    psi = math.atan2(float(np.dot(e1, Q)), float(np.dot(e1, N)))
    return theta, phi, psi


def angular_velocity_from_euler(theta, phi, dtheta, dphi, dpsi) -> np.ndarray:
    """Ω = φ_t e_z + θ_t N + ψ_t e_3 of the z-x-z Euler angles (lab components)."""
    N, _, e3 = euler_frame(theta, phi)
    return dphi * np.array([0.0, 0.0, 1.0]) + dtheta * N + dpsi * e3


# ---- dipole ---------------------------------------------------------------------------------------
def _pinf_magnitude(params: Params) -> float:
    k = params.kappa
    return params.eta * k**2 * params.E / (k - (params.R - 1.0) / (params.S - 1.0))


def instantaneous_dipole(params: Params, q: np.ndarray) -> np.ndarray:
    """Body components of P^∞ (eq. bp_perturb): |P^∞| Rᵀ E/Ē, i.e. (0, sin θ, cos θ)|P^∞| in the plane."""
    return _pinf_magnitude(params) * rotation_matrix(q)[2, :]


def initial_dipole(params: Params, q: np.ndarray, eps_P: float, eps_P_out: float = 0.0) -> np.ndarray:
    """Body components of the initial dipole: P^∞ + ε_P|P^∞| (e_2 + e_3) + ε_out |P^∞| e_1.

    The first two terms are the planar reading of eq. bp_perturb (:func:`.quincke.initial_dipole`: the
    scalar bump added to P_Q and P_3); the last is the out-of-plane perturbation, along e_1 = N (= e_x
    for an orientation in the yz-plane).
    """
    pinf = instantaneous_dipole(params, q)
    mag = math.sqrt(float(np.dot(pinf, pinf)))
    return pinf + np.array([eps_P_out * mag, eps_P * mag, eps_P * mag])


def dipole_rhs_lab(params: Params, omega: np.ndarray, P: np.ndarray) -> np.ndarray:
    """dP/dt = Ω × P − κ(P + κη̄E), lab components (the lab form of eqs. PN–P3)."""
    k, eta = params.kappa, params.eta
    return np.cross(omega, P) - k * (np.asarray(P) + k * eta * field_vector(params))


def dipole_rhs_body(params: Params, q: np.ndarray, P_b: np.ndarray) -> np.ndarray:
    """dP_i/dt = −κ(P_i + κη̄E_i) in body components (E_i = Rᵀ E); the form the stepper discretises."""
    k, eta = params.kappa, params.eta
    E_b = rotation_matrix(q).T @ field_vector(params)
    return -k * (np.asarray(P_b) + k * eta * E_b)


def dipole_rhs_euler(params: Params, theta, dpsi, P_N, P_Q, P_3):
    """(dP_N/dt, dP_Q/dt, dP_3/dt) of eqs. non-PN, non-PQ, non-P3 (E_N = 0, E_Q = Ē sin θ,
    E_3 = Ē cos θ)."""
    k, eta, E = params.kappa, params.eta, params.E
    return (
        -k * P_N - dpsi * P_Q,
        -k * (P_Q + k * eta * E * np.sin(theta)) + dpsi * P_N,
        -k * (P_3 + k * eta * E * np.cos(theta)),
    )


def electric_torque(params: Params, P: np.ndarray) -> np.ndarray:
    """P × E with P in lab components (the x-component is :func:`.quincke.electric_torque`)."""
    return np.cross(P, field_vector(params))


# ---- filament on the particle -------------------------------------------------------------------
def elastic_force(r_s0, r_sss0, tension0: float) -> np.ndarray:
    """F^{f→p} = [−r_sss + T r_s] at s = 0 (eq. non_elastic_force), 3-vector."""
    return -np.asarray(r_sss0) + tension0 * np.asarray(r_s0)


def elastic_torque(tangent0, r_ss0, r_sss0, alpha: float) -> np.ndarray:
    """Γ^{f→p} = [r_s × (r_ss − α r_sss)] at s = 0 (eq. non_elastic_torque), 3-vector.

    It is perpendicular to r_s(0) = −e_p: the untwisted filament transmits no torque about e_p.
    """
    return np.cross(np.asarray(tangent0), np.asarray(r_ss0) - alpha * np.asarray(r_sss0))


def lone_sphere_rate(params: Params) -> float:
    """|Ω| of steady Quincke rotation of a lone sphere, κ√(Ē² − 1) (eq. non_omega_QR), about any axis ⊥ E."""
    return params.quincke_rate


def axial_drag_coefficient(params: Params) -> float:
    """γ = μ̄ε²/2: the rotational drag 4πμa² per unit length of the filament about its own axis, over
    its length, in the units of η̄ = α³μ̄ (8πμA³): γ/η̄ = ε²/(2α³) (1.9e-3 for ε = 0.01, α = 0.3)."""
    return 0.5 * params.mu * params.eps**2


def clamp_geometry(params: Params, k: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Body components (b, t, δb) of the clamp of filament ``k`` (``Params.clamp_angle`` β,
    ``clamp_tangent_angle`` χ; with several filaments the k-th pair of ``Params.clamps``,
    :attr:`~elastoquincke.params.Params.clamp_pairs`).

    b = α(sin β e_2 − cos β e_3) is the base point relative to the centre, t = sin χ e_2 − cos χ e_3
    the clamped base tangent, δb = b − α t the part of b that the paper's radial form α r_s(0) misses
    (exactly 0 for the default β = χ = 0, b = −α e_p, t = −e_p: eqs nonbrs_s0, num_bc_s0_1). The
    filament's line passes at the distance |b × t| = α|sin(β − χ)| from the centre.
    """
    be, ch = params.clamp_pairs[k]
    al = params.alpha
    b = np.array([0.0, al * math.sin(be), -al * math.cos(be)])
    t = np.array([0.0, math.sin(ch), -math.cos(ch)])
    return b, t, b - al * t


def elastic_torque_about_centre(tangent0, r_ss0, r_sss0, alpha: float, db, tension0: float) -> np.ndarray:
    """Torque of the filament on the sphere about its centre for a general clamp, 3-vector.

    The bending moment r_s × r_ss plus the moment b × F of the base force F = −r_sss + T r_s
    (eq. non_elastic_force) at the base point b = α r_s + δb: with r_s(0) = t (the clamp),
    Γ = t × (r_ss − α r_sss) + δb × (T t − r_sss). For δb = 0 it is eq. non_elastic_torque
    (:func:`elastic_torque`); otherwise Γ has a component along the filament's axis, and no rotation
    of the sphere is free of the filament.
    """
    t = np.asarray(tangent0)
    return elastic_torque(t, r_ss0, r_sss0, alpha) + np.cross(
        np.asarray(db), tension0 * t - np.asarray(r_sss0))
