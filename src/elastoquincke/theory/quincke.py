"""Quincke rotation of a lone dielectric sphere (paper §2.2, §4.1 and Appendix C).

Dimensional formulas take SI floats; dimensionless ones use the paper's scalings (time by the solvent
charge-relaxation time τ_s, field by the Quincke threshold E_cri).

* :func:`critical_field` — the threshold field E_cri (eq. Ecri, re-derived as eq. app_ecri);
* :func:`kappa` and :func:`maxwell_wagner_time` — κ = (R+2)/(S+2) (eq. kappa) and τ_MW = τ_s/κ;
* :func:`quincke_rate` — the steady spin rate Ω_QR = κ√(Ē²−1) of a lone sphere (eq. non_omega_QR);
* :func:`quincke_growth_rates` — the two roots σ₁ = 0, σ₂ = κ(Ē²−1) of the dispersion relation
  eq. linear_qr without filament (Γ = 0);
* :func:`particle_response` — the right-hand side of eq. linear_qr per unit η̄Θe^{σt}.

All functions are pure.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "kappa",
    "charge_relaxation_time",
    "maxwell_wagner_time",
    "critical_field",
    "quincke_rate",
    "quincke_growth_rates",
    "particle_response",
]


def kappa(R: float, S: float) -> float:
    """κ = (R+2)/(S+2), the inverse Maxwell–Wagner time in units of 1/τ_s (eq. kappa)."""
    return (R + 2.0) / (S + 2.0)


def charge_relaxation_time(permittivity: float, conductivity: float) -> float:
    """Charge-relaxation time ε/σ in seconds (τ_s = ε_s/σ_s of the solvent, §2)."""
    return permittivity / conductivity


def maxwell_wagner_time(tau_s: float, R: float, S: float) -> float:
    """Maxwell–Wagner polarisation time τ_MW = τ_s/κ (§2.2, after eq. kappa)."""
    return tau_s / kappa(R, S)


def critical_field(viscosity: float, sigma_s: float, eps_s: float, R: float, S: float) -> float:
    """Quincke threshold field E_cri = √(2σ_sμ(R+2)² / (3ε_s²(S−R))) in V/m (eq. Ecri, eq. app_ecri).

    ``viscosity`` μ in Pa·s, solvent conductivity ``sigma_s`` in S/m, solvent absolute permittivity
    ``eps_s`` in F/m. Quincke rotation needs R < S (particle charge-relaxation time longer than the
    solvent's); for R >= S there is no threshold and ``inf`` is returned.
    """
    if S <= R:
        return math.inf
    return math.sqrt(2.0 * sigma_s * viscosity * (R + 2.0) ** 2 / (3.0 * eps_s**2 * (S - R)))


def quincke_rate(E, kappa_value: float):
    """Dimensionless spin rate of a lone sphere Ω_QR = κ√(Ē²−1) (eq. non_omega_QR); 0 for Ē <= 1.

    Derived from the torque balance eq. omega_tau: Ω²τ_MW² = Ē² − 1, and Ωτ_s = κΩτ_MW.
    Accepts scalars or arrays.
    """
    E = np.asarray(E, dtype=float)
    out = kappa_value * np.sqrt(np.clip(E**2 - 1.0, 0.0, None))
    return float(out) if out.ndim == 0 else out


def quincke_growth_rates(E: float, kappa_value: float) -> tuple[float, float]:
    """The two roots (σ₁, σ₂) = (0, κ(Ē²−1)) of eq. linear_qr with no filament torque (Γ = 0).

    σ₂ > 0 exactly when Ē > 1: the linear threshold coincides with the torque-balance one (§4.1).
    """
    return 0.0, kappa_value * (E**2 - 1.0)


def particle_response(sigma, E: float, kappa_value: float):
    """σ[σ − κ(Ē²−1)]/(σ + κ): the particle side of eq. linear_qr divided by η̄Θe^{σt}.

    Eq. linear_qr reads Γ_N = η̄Θe^{σt} · particle_response(σ). Complex σ allowed.
    """
    sigma = np.asarray(sigma, dtype=complex)
    out = sigma * (sigma - kappa_value * (E**2 - 1.0)) / (sigma + kappa_value)
    return complex(out) if out.ndim == 0 else out
