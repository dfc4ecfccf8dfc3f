r"""Quincke rotation of a sphere carrying a rigid rod (paper Appendix C).

A sphere of radius A = αL with a rigid rod of length L and slenderness ε rotates steadily at Ω e_x about
a pivot V on the rod axis, a distance b from the sphere centre P (figure sketch-rigid-rod). Lengths are
in units of L; b/L is returned by :func:`pivot_distance`.

Force-free condition (eq. b_rod). The local slender-body drag per unit length on the rod element at
arclength s (distance A+s from P, A−b+s from V) is −ξ_⊥Ω(A−b+s)e_z with ξ_⊥ = −8πμ/c > 0 and
c = 1 + 2 log ε (eq. c); the translating sphere feels 6πμAbΩe_z. Their sum vanishes for

    b = ξ_⊥L(1+2α) / [2(6πμα + ξ_⊥)],     i.e.  b/L = 2(1+2α)/(4 − 3αc).

Torque balance. The rod's drag torque about P is −ξ_⊥Ω∫₀^L (A+s)(A−b+s) ds e_x (the printed
derivation ends with "e_z" on its last line — a typo, the torque is along e_x), so that
electric + sphere-drag + rod-drag torques give (Appendix C)

    T_elec/(2πA³Ω) − 4μ[1 + F(α, β̂, ε)] = 0,
    F = [6α⁻¹(1−β̂⁻¹) + 3α⁻²(2−β̂⁻¹) + 2α⁻³] / [6(−1−2 log ε)],
    β̂ = A/b = 2α[4 − 3α(1+2 log ε)] / [4(2α+1)].

The printed β̂ is correct (it agrees with b from eq. b_rod and with the quadrature cross-check of
:func:`drag_factor_quadrature` to round-off); only its prefactor 2α/4 is unsimplified.

Critical field and spin rate (derivation). With the sphere's electric torque (eq. torque_qr_sphere)

    T_elec = 6πε_sA³E²(1−R/S)τ_MW Ω / [(1+2/S)(1+R/2)(1+Ω²τ_MW²)],

the balance T_elec = 8πμA³(1+F)Ω is the lone-sphere balance (eq. omega_tau) with the rotational drag
enlarged by the factor 1+F:

    Ω²τ_MW² = 3ε_sE²(1−R/S)τ_MW / [4μ(1+2/S)(1+R/2)(1+F)] − 1 = Ē²/(1+F) − 1,

because the lone-sphere threshold (eq. app_ecri) is E_cri² = 4μ(1+2/S)(1+R/2)/[3ε_s(1−R/S)τ_MW].
Hence the composite object spins only for Ē ≥ Ē_cri^rod = √(1+F), and then, in units of 1/τ_s
(Ωτ_s = κΩτ_MW),

    Ω̄_rod = κ √(Ē²/(1+F) − 1) = κ √(Ē²/(Ē_cri^rod)² − 1),

which reduces to Ω_QR = κ√(Ē²−1) (eq. non_omega_QR) for F = 0. The electric torque on the rod itself
is neglected, as in the paper.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

__all__ = [
    "slender_drag_factor",
    "pivot_distance",
    "beta_hat",
    "drag_factor",
    "drag_factor_quadrature",
    "critical_field",
    "spin_rate",
]


def slender_drag_factor(eps: float) -> float:
    """c = 1 + 2 log ε (eq. c); negative for ε < e^{-1/2}."""
    return 1.0 + 2.0 * math.log(eps)


def pivot_distance(alpha: float, eps: float) -> float:
    """b/L, the distance from the sphere centre P to the pivot V, from the force-free eq. b_rod.

    b/L = ξ_⊥(1+2α)/[2(6πμα + ξ_⊥)] with ξ_⊥ = −8πμ/c, i.e. 2(1+2α)/(4 − 3αc).
    """
    c = slender_drag_factor(eps)
    return 2.0 * (1.0 + 2.0 * alpha) / (4.0 - 3.0 * alpha * c)


def beta_hat(alpha: float, eps: float) -> float:
    """β̂ = A/b as printed in Appendix C: 2α[4 − 3α(1 + 2 log ε)] / [4(2α+1)]."""
    c = slender_drag_factor(eps)
    return 2.0 * alpha / (4.0 * (2.0 * alpha + 1.0)) * (4.0 - 3.0 * alpha * c)


def drag_factor(alpha: float, eps: float) -> float:
    """F(α, β̂, ε) of Appendix C: the rod's drag torque about P over the sphere's 8πμA³Ω."""
    c = slender_drag_factor(eps)
    bh = beta_hat(alpha, eps)
    num = 6.0 / alpha * (1.0 - 1.0 / bh) + 3.0 / alpha**2 * (2.0 - 1.0 / bh) + 2.0 / alpha**3
    return num / (6.0 * (-c))


def drag_factor_quadrature(alpha: float, eps: float) -> float:
    """F computed independently by integrating the local slender-body drag on the rod (scipy quad).

    Units μ = L = Ω = 1. The pivot offset b is the root of the total force (rod + sphere) found by
    brentq — not taken from eq. b_rod — and F = −(rod torque about P)/(8πA³).
    """
    c = slender_drag_factor(eps)
    xi_perp = -8.0 * math.pi / c  # perpendicular drag coefficient per unit length (> 0)
    A = alpha

    def total_force(b: float) -> float:
        rod = quad(lambda s: -xi_perp * (A - b + s), 0.0, 1.0)[0]
        sphere = 6.0 * math.pi * A * b  # drag on the sphere moving at -bΩ e_z
        return rod + sphere

    # The force is linear and increasing in b; bracket generously.
    lo, hi = -1.0, 1.0
    while total_force(lo) > 0:
        lo *= 2.0
    while total_force(hi) < 0:
        hi *= 2.0
    b = brentq(total_force, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    rod_torque = quad(lambda s: -xi_perp * (A + s) * (A - b + s), 0.0, 1.0)[0]
    return -rod_torque / (8.0 * math.pi * A**3)


def critical_field(alpha: float, eps: float = 0.01) -> float:
    """Ē_cri^rod = √(1 + F) (Appendix C, table Ecri_rod): the sphere + rigid rod spins above it."""
    return math.sqrt(1.0 + drag_factor(alpha, eps))


def spin_rate(E: float, alpha: float, kappa_value: float, eps: float = 0.01) -> float:
    """Steady dimensionless spin rate Ω̄ = κ√(Ē²/(1+F) − 1) of sphere + rigid rod; 0 below threshold.

    See the module docstring for the derivation from the torque balance of Appendix C.
    """
    ratio = E**2 / (1.0 + drag_factor(alpha, eps))
    return kappa_value * math.sqrt(ratio - 1.0) if ratio > 1.0 else 0.0
