"""Elastohydrodynamics of the inextensible filament (paper §2.3–2.4), dimensionless and planar.

Local slender-body theory with the Euler–Bernoulli law gives eq. fila_pos for r(s, t) and eq. fila_T for
the line tension T(s, t); the filament is clamped to the sphere at s = 0 (eq. BC_s0) and free at s = 1
(eq. BC_s1). These functions evaluate the pieces of those equations from derivatives of r; the
discretisation and time stepping are in :mod:`elastoquincke.numerics`.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "tension_rhs",
    "tension_base_flux",
    "elastic_force",
    "elastic_torque",
    "cross",
]


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x-component of a × b for vectors in the yz-plane (last axis = (y, z))."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def tension_rhs(r_s, r_ss, r_sss, r_ssss, mu: float, beta_p: float, c: float) -> np.ndarray:
    """Right-hand side of eq. fila_T divided by 2c:

    T_ss − ½|r_ss|² T = [−7 r_ss·r_ssss − 6 |r_sss|² − (μ̄ β_p / c)(1 − |r_s|²)] / 2.
    """
    dot = lambda a, b: np.einsum("...i,...i->...", a, b)  # noqa: E731
    penalty = (mu * beta_p / c) * (1.0 - dot(r_s, r_s))
    return 0.5 * (-7.0 * dot(r_ss, r_ssss) - 6.0 * dot(r_sss, r_sss) - penalty)


def tension_base_flux(r_s0, r_ss0, r_sss0, base_velocity, mu: float, c: float) -> float:
    """T_s at s = 0 from the tension boundary condition of §2.4:

    2c T_s + 6c r_ss·r_sss = −μ̄ r_s·r_t  ⇒  T_s = −3 r_ss·r_sss − μ̄ r_s·r_t / (2c).

    With the clamp, r_t(0) = U + α ∂_t r_s(0) and r_s·∂_t r_s = 0, so r_s·r_t = r_s·U.
    """
    return float(-3.0 * np.dot(r_ss0, r_sss0) - mu * np.dot(r_s0, base_velocity) / (2.0 * c))


def elastic_force(r_s0, r_sss0, tension0: float) -> np.ndarray:
    """Force of the filament on the particle, [−r_sss + T r_s] at s = 0 (eq. non_elastic_force)."""
    return -np.asarray(r_sss0) + tension0 * np.asarray(r_s0)


def elastic_torque(tangent0, r_ss0, r_sss0, alpha: float) -> float:
    """Torque of the filament on the particle about its centre, [r_s × (r_ss − α r_sss)]_x at s = 0
    (eq. non_elastic_torque), with r_s(0) given as ``tangent0``."""
    return float(cross(np.asarray(tangent0), np.asarray(r_ss0) - alpha * np.asarray(r_sss0)))
