"""Electrohydrodynamics of the Quincke sphere (paper §2.2), dimensionless and planar.

The retarding dipole has components P_Q (along Q = e_3 × N) and P_3 (along the orientation e_3 = e_p) in
the particle frame; with the motion in the yz-plane N = e_x, E_Q = Ē sin θ and E_3 = Ē cos θ.
"""

from __future__ import annotations

import math

import numpy as np

from ..params import Params

__all__ = [
    "instantaneous_dipole",
    "initial_dipole",
    "equilibrium_dipole",
    "dipole_rhs",
    "electric_torque",
    "orientation",
    "quincke_rate",
]


def orientation(theta: float) -> np.ndarray:
    """Particle orientation e_p = -sin θ e_y + cos θ e_z, so that r_s(0) = -e_p (eq. nonbrs_s0)."""
    return np.array([-math.sin(theta), math.cos(theta)])


def instantaneous_dipole(params: Params, theta: float) -> tuple[float, float]:
    """(P_Q, P_3) of the instantaneous polarisation P^∞ of eq. bp_perturb."""
    k = params.kappa
    mag = params.eta * k**2 * params.E / (k - (params.R - 1.0) / (params.S - 1.0))
    return mag * math.sin(theta), mag * math.cos(theta)


def initial_dipole(params: Params, theta: float, eps_P: float) -> tuple[float, float]:
    """Initial dipole P_ini = P^∞ + ε_P |P^∞| (eq. bp_perturb).

    The paper adds the scalar ε_P|P^∞| to the vector P^∞; we read it as added to each component, so
    that at θ = 0 (P^∞ along e_3) the perturbation lies in P_Q and starts a torque.
    """
    pq, p3 = instantaneous_dipole(params, theta)
    bump = eps_P * math.hypot(pq, p3)
    return pq + bump, p3 + bump


def equilibrium_dipole(params: Params, theta: float) -> tuple[float, float]:
    """Base-state dipole of a non-rotating sphere, eq. base-dipole: P = -κ η̄ Ē (sin θ, cos θ)."""
    a = -params.kappa * params.eta * params.E
    return a * math.sin(theta), a * math.cos(theta)


def dipole_rhs(params: Params, theta: float, P_Q: float, P_3: float) -> tuple[float, float]:
    """dP_Q/dt and dP_3/dt of eqs. non-PQ and non-P3 (planar: the ψ_t P_N term vanishes)."""
    k, eta, E = params.kappa, params.eta, params.E
    return -k * (P_Q + k * eta * E * math.sin(theta)), -k * (P_3 + k * eta * E * math.cos(theta))


def electric_torque(params: Params, theta: float, P_Q: float, P_3: float) -> float:
    """x-component of P × E: Ē (cos θ P_Q − sin θ P_3) (eq. non-theta)."""
    return params.E * (math.cos(theta) * P_Q - math.sin(theta) * P_3)


def quincke_rate(params: Params) -> float:
    """Steady spin rate of a lone sphere, κ√(Ē²−1) (eq. non_omega_QR); 0 for Ē ≤ 1."""
    return params.quincke_rate
