r"""Elastohydrodynamic model of the filament under a prescribed rotational oscillation (paper §4.2).

Setting and sign conventions
----------------------------
At rest (θ̄ = π/2) the particle centre P is at the origin and the filament lies along +e_y:
r(s) = (α+s)e_y + z(s,t)e_z, with tangent r_s = −p (p = −e_y). The perturbation θ' = Θ_t e^{iσ_i t}
(Θ_t = Θe^{σ_r t_p}, quasi-steady amplitude) is a rotation about +e_x around a pivot V on the y axis at
distance β from P, so the joint J (distance δ = α − β from V, eq. delta) moves by δθ' e_z
(eq. z_s0) and the tangent tilts by θ' (eq. bc_zs); P moves by −βθ' e_z.

Linearising eq. fila_pos with T ≡ 0 gives μ̄ z_t = c z_ssss, and with z = δΘ_t e^{iσ_i t} h(s)
(eq. z_s)

    h_ssss = −i 𝓛⁴ h,        𝓛⁴ = μ̄σ_i / (−1 − 2 log ε)        (eq. mL),

whose four exponents are the fourth roots of −i𝓛⁴, λ = z₀𝓛·{i, −1, −i, 1} with z₀ = e^{−iπ/8}
(eq. z0): h = c₁ξ^{is} + c₂ξ^{−s} + c₃ξ^{−is} + c₄ξ^{s} with log ξ = z₀𝓛 (eq. xi). Powers of ξ are
always evaluated as ξ^q = exp(q z₀ 𝓛), never as principal complex powers. The root set z₀{1, i, −1, −i}
is tied to the time dependence e^{+iσ_i t} and to c < 0: with e^{−iσ_i t} it would be e^{+iπ/8}{…}.

Boundary conditions: h(0) = 1, h_s(0) = 1/δ, h_ss(1) = h_sss(1) = 0.

Force and torque exerted by the filament on the particle, from eq. non_elastic_force and
eq. non_elastic_torque with T = 0, r_s = e_y, r_ss = z_ss e_z (e_y × e_z = e_x):

    F_z = −z_sss(0),      Γ_x = z_ss(0) − α z_sss(0) = z_ss(0) + αF_z   (about P),
    Γ_x|_V = z_ss(0) + δF_z,  so Γ_x = Γ_x|_V + (α−δ)F_z              (eq. force-torque-full).

F_z equals the total fluid force on the filament, ∫₀¹ μ̄z_t/c ds, so it opposes the filament's motion
(dissipative: in the rigid limit 𝓛 → 0, Γ_x|_V → −i𝓛⁴[(1+δ)³ − δ³]/3 per Θ_t e^{iσ_i t}).

Every force/torque below is returned *per unit Θ_t e^{iσ_i t}* (the common prefactor of
eqs. force-torque-full and force-torque-simple).

Evidence on the printed formulas (tested in tests/test_theory_ehd.py): the four printed c_i and the
full F_z, Γ_x|_V, Γ_x with Λ, Λ₁, Λ₂, Λ₃ (with their factors (1+i)) agree with the numerical 4×4 solve,
with an independent scipy ``solve_bvp`` solution and with finite differences of h to round-off; the
leading-order forms with (1−i) (eq. force-torque-simple) are their 𝓛 → ∞ limit, because
Λ → ξ^{2+2i}, Λ₁/Λ → −i, so (1+i)Λ₁/Λ → 1−i, and Λ₂/Λ, Λ₃/Λ → 1. Both sets use the same
convention; no conjugation is needed.

Robust evaluation
-----------------
z/Θ_t is linear in δ: z = δ h_A + h_B with h_A (h=1, h_s=0) and h_B (h=0, h_s=1), both with free-end
conditions, so only four numbers (A₂, A₃, B₂, B₃) = (h_A'', h_A''', h_B'', h_B''') at s = 0 are needed
(:func:`end_response`); this avoids the division by δ log ξ of the printed forms. They are computed
from a power series for 𝓛 < 1.5 (the exponentials are nearly degenerate there) and from a 4×4 solve
in a scaled exponential basis (growing modes normalised at s = 1) for larger 𝓛, which never overflows.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "Z0",
    "XI_EXPONENTS",
    "MODELS",
    "length_scale",
    "log_xi",
    "xi_power",
    "printed_coefficients",
    "solve_coefficients",
    "h_profile",
    "end_response",
    "force_torque",
    "force_torque_printed_full",
    "force_torque_leading_order",
    "force_torque_bvp",
    "pivot_beta",
    "pivot_beta_printed",
    "particle_torque",
]

#: z₀ = exp(−iπ/8) (eq. z0).
Z0 = complex(math.cos(math.pi / 8), -math.sin(math.pi / 8))

#: Exponents q of ξ^{q s} in h = c₁ξ^{is} + c₂ξ^{−s} + c₃ξ^{−is} + c₄ξ^{s}, in the paper's order.
XI_EXPONENTS = (1j, -1.0 + 0j, -1j, 1.0 + 0j)

#: Filament force/torque models: the exact finite filament (eq. force-torque-full) and its
#: 𝓛 → ∞ form (eq. force-torque-simple).
MODELS = ("leading-order", "full")

_SERIES_BELOW = 1.5  # 𝓛 below which the power series is used in end_response
_SERIES_TERMS = 30


def _c_of(eps: float) -> float:
    return 1.0 + 2.0 * math.log(eps)


def length_scale(mu, sigma_i, eps: float = 0.01):
    """𝓛 = [μ̄σ_i/(−1 − 2 log ε)]^{1/4} (eq. mL); σ_i > 0."""
    return (np.asarray(mu, float) * np.asarray(sigma_i, float) / (-_c_of(eps))) ** 0.25


def log_xi(L):
    """log ξ = z₀𝓛 (eqs. xi, log_xi)."""
    return Z0 * np.asarray(L, dtype=float)


def xi_power(q, L):
    """ξ^q = exp(q z₀ 𝓛) for complex q (never a principal power of ξ)."""
    return np.exp(np.asarray(q, dtype=complex) * Z0 * np.asarray(L, dtype=float))


# ---- the four coefficients ---------------------------------------------------------------------------
def printed_coefficients(L: float, delta: float) -> np.ndarray:
    """c₁…c₄ exactly as printed in §4.2 (with Λ = ξ^{2i} + 4ξ^{1+i} + ξ^{2+2i} + ξ² + 1).

    Evaluated with unscaled exponentials: fine for 𝓛 up to ~250 (overflow beyond), inaccurate for
    𝓛 ≲ 0.05 (cancellation). Use :func:`solve_coefficients` in production.
    """
    X = lambda q: xi_power(q, L)  # noqa: E731
    lx = log_xi(L)
    i = 1j
    d = delta
    lam = X(2 * i) + 4 * X(1 + i) + X(2 + 2 * i) + X(2) + 1
    den = 2 * lam * d * lx
    c1 = (1 + i) * (((1 - i) * X(1 + i) - i * X(2) + 1) * d * lx - (1 + i) * X(1 + i) - i * X(2) - 1) / den
    c2 = (1 + i) * X(1) * ((-i * X(1 + 2 * i) + (1 - i) * X(i) + X(1)) * d * lx
                           - X(1 + 2 * i) + (-1 + i) * X(i) + i * X(1)) / den
    c3 = (1 + i) * X(i) * ((X(2 + i) - i * X(i) + (1 - i) * X(1)) * d * lx
                           + X(2 + i) + i * X(i) + (1 + i) * X(1)) / den
    c4 = ((1 + i) * (X(2 * i) + (1 - i) * X(1 + i) - i) * d * lx
          + (1 - i) * X(2 * i) + 2 * X(1 + i) + 1 + i) / den
    return np.array([c1, c2, c3, c4], dtype=complex)


def _exponents(L) -> np.ndarray:
    """λ_j = q_j z₀ 𝓛 (shape (..., 4))."""
    return np.asarray(L, dtype=float)[..., None] * Z0 * np.asarray(XI_EXPONENTS)


def _scaled_solve(L):
    """Solve the BVP in the basis e_j(s) = exp(λ_j(s − s_j)), s_j = 1 for growing modes, else 0.

    Returns (lam, shift, C) with C[..., :, 0] for h_A (h=1, h_s=0) and C[..., :, 1] for h_B (h=0, h_s=1).
    """
    L = np.asarray(L, dtype=float)
    lam = _exponents(L)
    shift = (lam.real > 0).astype(float)  # s_j
    e0 = np.exp(-lam * shift)  # e_j(0)
    e1 = np.exp(lam * (1.0 - shift))  # e_j(1)
    M = np.stack([e0, lam * e0, lam**2 * e1, lam**3 * e1], axis=-2)  # rows: h(0), h'(0), h''(1), h'''(1)
    rhs = np.zeros(L.shape + (4, 2), dtype=complex)
    rhs[..., 0, 0] = 1.0
    rhs[..., 1, 1] = 1.0
    C = np.linalg.solve(M, rhs)
    return lam, shift, C


def solve_coefficients(L: float, delta: float) -> np.ndarray:
    """c₁…c₄ from a numerical solve of the 4×4 boundary-value system (scaled basis, no overflow).

    Returned in the paper's unscaled normalisation h = Σ c_j exp(λ_j s).
    """
    lam, shift, C = _scaled_solve(np.asarray(L, float))
    coef = C[..., :, 0] + C[..., :, 1] / delta  # h_s(0) = 1/δ
    return coef * np.exp(-lam * shift)


def h_profile(s, L: float, delta: float, derivative: int = 0) -> np.ndarray:
    """h(s) or its ``derivative``-th s-derivative, evaluated stably in the scaled basis."""
    lam, shift, C = _scaled_solve(np.asarray(L, float))
    coef = C[:, 0] + C[:, 1] / delta
    s = np.asarray(s, dtype=float)[..., None]
    return np.sum(coef * lam**derivative * np.exp(lam * (s - shift)), axis=-1)


# ---- clamped-end response ------------------------------------------------------------------------------
def _series_response(L):
    """(A2, A3, B2, B3) from the power series φ_k(s) = Σ_n λⁿ s^{4n+k}/(4n+k)!, λ = −i𝓛⁴."""
    L = np.asarray(L, dtype=float)
    lam = -1j * L**4
    n = np.arange(_SERIES_TERMS)
    powers = lam[..., None] ** n  # (..., N)

    def phi1(k: int, j: int):
        """φ_k^{(j)}(1)."""
        m = 4 * n + k - j
        ok = m >= 0
        fact = np.array([math.factorial(int(v)) if v >= 0 else 1 for v in m], dtype=float)
        return np.sum(np.where(ok, powers / fact, 0.0), axis=-1)

    a22, a23 = phi1(2, 2), phi1(3, 2)
    a32, a33 = phi1(2, 3), phi1(3, 3)
    det = a22 * a33 - a23 * a32
    out = []
    for k in (0, 1):  # h_A = φ0 + aφ2 + bφ3, h_B = φ1 + aφ2 + bφ3
        r2, r3 = -phi1(k, 2), -phi1(k, 3)
        a = (r2 * a33 - a23 * r3) / det
        b = (a22 * r3 - r2 * a32) / det
        out.append((a, b))  # (h''(0), h'''(0))
    (A2, A3), (B2, B3) = out
    return A2, A3, B2, B3


def _exponential_response(L):
    lam, shift, C = _scaled_solve(L)
    e0 = np.exp(-lam * shift)
    A2 = np.sum(C[..., :, 0] * lam**2 * e0, axis=-1)
    A3 = np.sum(C[..., :, 0] * lam**3 * e0, axis=-1)
    B2 = np.sum(C[..., :, 1] * lam**2 * e0, axis=-1)
    B3 = np.sum(C[..., :, 1] * lam**3 * e0, axis=-1)
    return A2, A3, B2, B3


def end_response(L, model: str = "full"):
    """(A₂, A₃, B₂, B₃) = (h_A'', h_A''', h_B'', h_B''') at s = 0, so that z/Θ_t = δh_A + h_B.

    ``model="full"``: finite filament with free end (the exact h of §4.2). ``model="leading-order"``:
    semi-infinite filament (only the decaying modes ξ^{−s}, ξ^{−is}), which gives eq. force-torque-simple:
    A₂ = −i ℓ², A₃ = (i−1) ℓ³, B₂ = −(1+i) ℓ, B₃ = i ℓ² with ℓ = log ξ.
    Scalars or arrays of 𝓛 (> 0).
    """
    _check_model(model)
    L = np.asarray(L, dtype=float)
    if model == "leading-order":
        lx = Z0 * L
        out = (-1j * lx**2, (-1 + 1j) * lx**3, -(1 + 1j) * lx, 1j * lx**2)
    else:
        flat = np.atleast_1d(L).ravel()
        res = [np.empty(flat.shape, complex) for _ in range(4)]
        small = flat < _SERIES_BELOW
        if np.any(small):
            for r, v in zip(res, _series_response(flat[small])):
                r[small] = v
        if np.any(~small):
            for r, v in zip(res, _exponential_response(flat[~small])):
                r[~small] = v
        out = tuple(r.reshape(L.shape) for r in res)
    if np.ndim(L) == 0:
        return tuple(complex(v) for v in out)
    return out


def force_torque(L, delta, alpha, model: str = "full"):
    """(F_z, Γ_x|_V, Γ_x) exerted by the filament on the particle, per Θ_t e^{iσ_i t}.

    F_z = −z_sss(0), Γ_x|_V = z_ss(0) + δF_z, Γ_x = z_ss(0) + αF_z (eq. force-torque-full for
    ``model="full"``, eq. force-torque-simple for ``model="leading-order"``).
    """
    A2, A3, B2, B3 = end_response(L, model)
    z2 = delta * A2 + B2
    z3 = delta * A3 + B3
    F = -z3
    return F, z2 + delta * F, z2 + alpha * F


def force_torque_printed_full(L, delta, alpha):
    """(F_z, Γ_x|_V, Γ_x) exactly as printed in eq. force-torque-full, per Θ_t e^{iσ_i t}.

    Numerator and denominator are divided by ξ^{2+2i} (the dominant term of Λ) so that nothing
    overflows; accurate for 𝓛 ≳ 0.05 (Λ₁, Λ₂, Λ₃ cancel at small 𝓛).
    """
    L = np.asarray(L, dtype=float)
    i = 1j
    X = lambda q: xi_power(q - (2 + 2 * i), L)  # noqa: E731  ξ^{q}/ξ^{2+2i}
    lx = log_xi(L)
    lam = X(2 * i) + 4 * X(1 + i) + X(2 + 2 * i) + X(2) + X(0)
    lam1 = -X(2 * i) - i * X(2 + 2 * i) + X(2) + i * X(0)
    lam2 = X(2 + 2 * i) - X(2 * i) - X(2) + X(0)  # (ξ^{2i} − 1)(ξ² − 1)
    lam3 = i * X(2 * i) + X(2 + 2 * i) - i * X(2) - X(0)
    F = lx**2 * ((1 + i) * lam1 * delta * lx - i * lam2) / lam
    GV = lx * ((1 + i) * delta**2 * lam1 * lx**2 - 2 * i * delta * lam2 * lx + (-1 - i) * lam3) / lam
    G = lx * ((1 + i) * alpha * delta * lam1 * lx**2 - i * (alpha + delta) * lam2 * lx
              + (-1 - i) * lam3) / lam
    return F, GV, G


def force_torque_leading_order(L, delta, alpha):
    """(F̃_z, Γ̃_x|_V, Γ̃_x) as printed in eq. force-torque-simple, per Θ_t e^{iσ_i t}."""
    lx = log_xi(L)
    i = 1j
    F = lx**2 * ((1 - i) * delta * lx - i)
    GV = lx * ((1 - i) * delta**2 * lx**2 - 2 * i * delta * lx - 1 - i)
    G = lx * ((1 - i) * alpha * delta * lx**2 - i * (alpha + delta) * lx - 1 - i)
    return F, GV, G


def force_torque_bvp(L: float, delta: float, alpha: float, tol: float = 1e-10):
    """(F_z, Γ_x|_V, Γ_x) from scipy ``solve_bvp`` on g = δh, independent of the exponential ansatz.

    Solves g'''' = −i𝓛⁴g as a real 8-dimensional system with g(0) = δ, g'(0) = 1, g''(1) = g'''(1) = 0.
    For testing; slow compared with :func:`force_torque`.
    """
    from scipy.integrate import solve_bvp

    L4 = float(L) ** 4

    def rhs(s, y):
        u, v = y[:4], y[4:]
        # (u + iv)'''' = −i𝓛⁴(u + iv)  ⇒  u'''' = 𝓛⁴v, v'''' = −𝓛⁴u
        return np.vstack([u[1], u[2], u[3], L4 * v[0], v[1], v[2], v[3], -L4 * u[0]])

    def bc(ya, yb):
        return np.array([ya[0] - delta, ya[1] - 1.0, yb[2], yb[3], ya[4], ya[5], yb[6], yb[7]])

    s = np.linspace(0.0, 1.0, 201)
    y0 = np.zeros((8, s.size))
    y0[0] = delta + s
    sol = solve_bvp(rhs, bc, s, y0, tol=tol, max_nodes=100000)
    if not sol.success:
        raise RuntimeError(f"solve_bvp failed: {sol.message}")
    y = sol.sol(0.0)
    z2 = y[2] + 1j * y[6]
    z3 = y[3] + 1j * y[7]
    F = -z3
    return complex(F), complex(z2 + delta * F), complex(z2 + alpha * F)


# ---- force-free pivot and particle torque ------------------------------------------------------------
def pivot_beta(L, alpha: float, eps: float = 0.01, model: str = "full"):
    """β = b/L from the force-free condition F_z + F_z^{h→p} = 0 (eqs. force_par, beta).

    F_z^{h→p} = (3i/4) α β σ̂_i (eq. force_par, σ̂_i = μ̄σ_i = (−1−2 log ε)𝓛⁴) is the Stokes drag on
    the particle, which moves by −βθ' e_z. With F_z = −[(α−β)A₃ + B₃] this is linear in β:
    β = (αA₃ + B₃)/(A₃ + (3i/4)ασ̂_i). For ``model="leading-order"`` it reduces to the printed
    eq. beta (see :func:`pivot_beta_printed`); ``model="full"`` uses the full force eq. force-full.
    """
    A2, A3, B2, B3 = end_response(L, model)
    sigma_hat_i = -_c_of(eps) * np.asarray(L, float) ** 4
    return (alpha * A3 + B3) / (A3 + 0.75j * alpha * sigma_hat_i)


def pivot_beta_printed(L, alpha: float, eps: float = 0.01):
    """β as printed in eq. beta: 4 log²ξ [1 + α(1+i) log ξ] / [3ασ̂_i + 4(1+i) log³ξ]."""
    lx = log_xi(L)
    sigma_hat_i = -_c_of(eps) * np.asarray(L, float) ** 4
    return 4 * lx**2 * (1 + alpha * (1 + 1j) * lx) / (3 * alpha * sigma_hat_i + 4 * (1 + 1j) * lx**3)


def particle_torque(L, alpha: float, eps: float = 0.01, model: str = "full"):
    """Γ_x about the particle centre per Θ_t e^{iσ_i t}, with β from the force-free condition.

    The left-hand side torque of eq. linear_qr; for ``model="leading-order"`` this is eq. torque_simple,
    i.e. minus the filament term of eq. hsig: log ξ[(1−i)αδ log²ξ − i(α+δ) log ξ − 1 − i], δ = α − β.
    """
    A2, A3, B2, B3 = end_response(L, model)
    sigma_hat_i = -_c_of(eps) * np.asarray(L, float) ** 4
    beta = (alpha * A3 + B3) / (A3 + 0.75j * alpha * sigma_hat_i)
    delta = alpha - beta
    return delta * A2 + B2 - alpha * (delta * A3 + B3)


def _check_model(model: str) -> None:
    if model not in MODELS:
        from ..params import ParameterError

        raise ParameterError(f"model must be one of {', '.join(MODELS)}, got {model!r}")
