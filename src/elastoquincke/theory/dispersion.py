r"""Dispersion relation of the sphere–filament system and the onset μ̄_cri1 (paper §4.2–4.3).

The relation (eq. hsig, from eq. linear_qr with η̄ = α³μ̄ and σ̂ = μ̄σ) is

    α³ σ̂[σ̂ − (Ē²−1)κμ̄]/(σ̂ + κμ̄) = Γ_x(𝓛),

where Γ_x is the filament torque about the particle centre per Θ_t e^{iσ_i t}
(:func:`elastoquincke.theory.ehd.particle_torque`) with β from the force-free condition:

* ``model="leading-order"`` — the paper's LSA: eq. torque_simple with eq. beta, i.e. exactly eq. hsig;
* ``model="full"`` — the full finite-filament expressions of eq. force-torque-full (torque *and*, for β,
  the full force eq. force-full in the force-free condition).

The filament torque depends on σ̂ only through σ̂_i = W⁴ (eq. log_xi: log ξ = z₀𝓛, 𝓛 = W/(−1−2 log ε)^{1/4}).

Root finding
------------
For fixed W the relation is a *quadratic* in σ̂, α³σ̂² − (α³κμ̄e + Γ)σ̂ − Γκμ̄ = 0 (e = Ē²−1), with
roots s₁(W), s₂(W); a solution of the 2-D real system in (σ̂_r, W) is a W at which Im s_k(W) = W⁴ for
one k. The symmetric (hence branch-independent, continuous) function

    f(W) = Π_k (Im s_k − W⁴) / Π_k (|Im s_k| + W⁴)   ∈ [−1, 1]

is scanned on a fine logarithmic grid in 𝓛 ∈ [10⁻³, 𝓛_max] for sign changes; each bracket is refined
with ``brentq`` and polished with a 2-D Newton (``scipy.optimize.root``) on the complex residual.
𝓛_max is chosen from the Fujiwara bound of the quadratic's roots, beyond which |s_k| < W⁴, so no root
with larger W exists. This finds every simple root with W > 0 in that range.

Which root is physical (evidence in docs/theory.md)
---------------------------------------------------
* (σ̂, W) = (κμ̄(Ē²−1), 0) is an exact solution for both models: the quasi-steady torque vanishes as
  σ_i → 0 (the filament model responds only to iσ_i), so the lone-sphere QR root σ = κ(Ē²−1) survives
  unchanged with σ_i = 0. It is spurious (a real growth rate is outside the model, which assumes
  σ_r ≪ σ_i) and is excluded: roots with 𝓛 < 10⁻³ are never reported.
* Over the whole range we surveyed (α ∈ [0.1, 0.9], Ē ∈ (1, 5], μ̄ ∈ [10⁻², 10⁶]) the leading-order
  model has exactly one root with W > 0; the full model has one for Ē < Ē_cri^rod and none above
  (its 𝓛 → 0 limit is the rigid rod of Appendix C). As μ̄ → ∞ the particle terms dominate and the root
  tends to the *neutral* lone-sphere root σ₁ = 0, σ ≈ −Γ(W∞)/(α³(Ē²−1)μ̄), from the unstable side
  (σ_r, σ_i → 0⁺ because Re Γ < 0 and Im Γ < 0), not to σ₂ = κ(Ē²−1): near σ₂ the perturbation
  δσ ∝ Γ would have Im δσ < 0, whereas σ_i = W⁴/μ̄ > 0 (Im Γ < 0 is dissipation: the filament and the
  Stokes drag absorb the work of the oscillating particle). This is the oscillatory (Hopf) mode of
  Fig. 13. Should several roots appear, :func:`physical_root` takes the one with the largest σ_r.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, root

from ..params import Params
from . import ehd

__all__ = [
    "MODELS",
    "Root",
    "particle_side",
    "dispersion_residual",
    "hsig_printed_residual",
    "find_roots",
    "physical_root",
    "lsa_sigma",
    "lsa_sigma_curve",
    "critical_mu1",
    "cleared_relation",
    "appendix_b_polynomials",
]

MODELS = ehd.MODELS
L_MIN = 1e-3  # smallest 𝓛 scanned; below it lies only the spurious σ_i → 0 root
POINTS_PER_DECADE = 120


@dataclass(frozen=True)
class Root:
    """One root of the dispersion relation.

    ``sigma`` = σ = σ̂/μ̄ (eq. hsig), ``sigma_hat`` = σ̂, ``W`` with σ̂_i = W⁴, ``L`` = 𝓛 (eq. mL),
    ``beta`` = β (eq. beta, complex), ``residual`` = |relation| / scale after polishing.
    """

    sigma: complex
    sigma_hat: complex
    W: float
    L: float
    beta: complex
    residual: float

    @property
    def sigma_r(self) -> float:
        return self.sigma.real

    @property
    def sigma_i(self) -> float:
        return self.sigma.imag


def _upsilon(eps: float) -> float:
    """υ = (−1 − 2 log ε)^{-1/4}, so that 𝓛 = υW (Appendix B)."""
    return (-(1.0 + 2.0 * math.log(eps))) ** -0.25


def particle_side(sigma_hat, params: Params):
    """α³σ̂[σ̂ − (Ē²−1)κμ̄]/(σ̂ + κμ̄): the particle term of eq. hsig (eq. linear_qr × μ̄)."""
    K = params.kappa * params.mu
    s = np.asarray(sigma_hat, dtype=complex)
    return params.alpha**3 * s * (s - (params.E**2 - 1.0) * K) / (s + K)


def dispersion_residual(sigma_hat_r, W, params: Params, model: str = "leading-order"):
    """Particle side minus filament torque, eq. hsig generalised to ``model``; zero at a root.

    σ̂ = σ̂_r + iW⁴; arrays broadcast.
    """
    W = np.asarray(W, dtype=float)
    sigma_hat = np.asarray(sigma_hat_r, dtype=float) + 1j * W**4
    L = _upsilon(params.eps) * W
    return particle_side(sigma_hat, params) - ehd.particle_torque(L, params.alpha, params.eps, model)


def hsig_printed_residual(sigma_hat_r: float, W: float, params: Params) -> complex:
    """Left-hand side of eq. hsig exactly as printed, with eq. beta and eq. log_xi."""
    a = params.alpha
    sigma_hat = sigma_hat_r + 1j * W**4
    lx = ehd.Z0 * _upsilon(params.eps) * W
    beta = 4 * lx**2 * (1 + a * (1 + 1j) * lx) / (3 * a * W**4 + 4 * (1 + 1j) * lx**3)
    K = params.kappa * params.mu
    term1 = a**3 * sigma_hat * (sigma_hat - (params.E**2 - 1) * K) / (sigma_hat + K)
    term2 = lx * ((1j - 1) * a * (a - beta) * lx**2 + 1j * (2 * a - beta) * lx + 1 + 1j)
    return complex(term1 + term2)


# ---- Appendix B ----------------------------------------------------------------------------------------
def cleared_relation(sigma_hat_r, W, params: Params) -> complex:
    """−(σ̂ + κμ̄)·D²·(LHS of eq. hsig), D = 3ασ̂_i + 4(1+i) log³ξ: a polynomial in (σ̂_r, W).

    Multiplying eq. hsig by (σ̂+κμ̄)D clears both denominators (D is that of eq. beta); Appendix B's
    two equations are the real and imaginary parts of this expression, which carries one more factor D
    (this is how the printed equations reach degree W¹⁶).
    """
    a = params.alpha
    lx = ehd.Z0 * _upsilon(params.eps) * W
    D = 3 * a * W**4 + 4 * (1 + 1j) * lx**3
    K = params.kappa * params.mu
    return complex(-(sigma_hat_r + 1j * W**4 + K) * D**2 * hsig_printed_residual(sigma_hat_r, W, params))


def appendix_b_polynomials(sigma_hat_r: float, W: float, params: Params, *,
                           printed: bool = False) -> tuple[float, float]:
    """The two real polynomial equations of Appendix B in (σ̂_r, W), υ = (−1−2 log ε)^{-1/4}, Ē² − 1.

    Transcribed term by term. Every "σ̂" / "σ̂²" of the printed equations is read as σ̂_r / σ̂_r².
    With ``printed=False`` (default) the one wrong coefficient is corrected: the second term of the
    first equation, printed −24σ̂²W⁷α³υ³(cos 3π/8 + sin 3π/8), must carry α⁴ (compare the matching term
    −24σ̂²W⁷α⁴υ³(cos 3π/8 − sin 3π/8) of the second equation). Corrected, the pair equals
    (Re, Im) of :func:`cleared_relation`; as printed, the first equation does not vanish at the roots.
    """
    a, X, u = params.alpha, sigma_hat_r, _upsilon(params.eps)
    Km, Ep = params.kappa * params.mu, params.E**2 - 1.0
    pi = math.pi
    c8, s8 = math.cos(pi / 8), math.sin(pi / 8)
    c38, s38 = math.cos(3 * pi / 8), math.sin(3 * pi / 8)
    c58, s58 = math.cos(5 * pi / 8), math.sin(5 * pi / 8)
    c78, s78 = math.cos(7 * pi / 8), math.sin(7 * pi / 8)
    c4, s4 = math.cos(pi / 4), math.sin(pi / 4)
    c34, s34 = math.cos(3 * pi / 4), math.sin(3 * pi / 4)
    a_typo = a**3 if printed else a**4
    first = (
        -9 * X**2 * W**8 * a**5
        - 24 * X**2 * W**7 * a_typo * u**3 * (c38 + s38)
        - 32 * X**2 * W**6 * a**3 * u**6 * s34
        - 57 * X * W**11 * a**4 * u**3 * (-c38 + s38)
        - 2 * X * W**10 * a**3 * u**2 * (-44 * u**4 * c34 + 9 * s4)
        - 3 * X * W**9 * a**2 * u * (3 * c8 + 3 * s8 + 8 * u**4 * (-c58 + s58))
        + 9 * X * W**8 * a * (-4 * u**4 + Km * a**4 * Ep)
        + 8 * X * W**7 * u**3 * (2 * u**4 * (c78 - s78) + 3 * Km * a**4 * Ep * (c38 + s38))
        + 32 * Km * X * W**6 * a**3 * u**6 * s34 * Ep
        + 9 * W**16 * a**5
        + 33 * W**15 * a**4 * u**3 * (c38 + s38)
        + 2 * W**14 * a**3 * u**2 * (9 * c4 + 28 * u**4 * s34)
        + 3 * W**13 * a**2 * u * (3 * c8 - 3 * s8 + 8 * u**4 * (c58 + s58))
        + W**11 * u**3 * (9 * Km * a**4 * (c38 - s38) + 16 * u**4 * (c78 + s78)
                          - 24 * Km * a**4 * Ep * (c38 - s38))
        - 2 * Km * W**10 * a**3 * u**2 * (-12 * u**4 * c34 + 9 * s4 + 16 * u**4 * Ep * c34)
        + 3 * Km * W**9 * a**2 * u * (-3 * (c8 + s8) + 8 * u**4 * (c58 - s58))
        - 36 * Km * W**8 * a * u**4
        + 16 * Km * W**7 * u**7 * (c78 - s78)
    )
    second = (
        -24 * X**2 * W**7 * a**4 * u**3 * (c38 - s38)
        - 32 * X**2 * W**6 * a**3 * u**6 * c34
        - 18 * X * W**12 * a**5
        - 57 * X * W**11 * a**4 * u**3 * (c38 + s38)
        - 2 * X * W**10 * a**3 * u**2 * (9 * c4 + 44 * u**4 * s34)
        - 3 * X * W**9 * a**2 * u * (3 * (c8 - s8) + 8 * u**4 * (c58 + s58))
        - 8 * X * W**7 * u**3 * (2 * u**4 * (c78 + s78) - 3 * Km * a**4 * Ep * (c38 - s38))
        + 32 * Km * X * W**6 * a**3 * u**6 * Ep * c34
        + 33 * W**15 * a**4 * u**3 * (c38 - s38)
        + 2 * W**14 * a**3 * u**2 * (28 * u**4 * c34 - 9 * s4)
        + 3 * W**13 * a**2 * u * (-3 * (c8 + s8) + 8 * u**4 * (c58 - s58))
        + 9 * W**12 * a * (-4 * u**4 + Km * a**4 * Ep)
        + W**11 * u**3 * (-9 * Km * a**4 * (c38 + s38) + 16 * u**4 * (c78 - s78)
                          + 24 * Km * a**4 * Ep * (c38 + s38))
        + 2 * Km * W**10 * a**3 * u**2 * (-9 * c4 - 12 * u**4 * s34 + 16 * u**4 * Ep * s34)
        - 3 * Km * W**9 * a**2 * u * (3 * (c8 - s8) + 8 * u**4 * (c58 + s58))
        - 16 * Km * W**7 * u**7 * (c78 + s78)
    )
    return float(first), float(second)


# ---- root finding ----------------------------------------------------------------------------------------
def _quadratic_roots(L, params: Params, model: str):
    """Both σ̂ roots of α³σ̂² − (α³Ke + Γ)σ̂ − ΓK = 0 at fixed 𝓛 (Γ = filament torque)."""
    a3 = params.alpha**3
    K = params.kappa * params.mu
    G = ehd.particle_torque(L, params.alpha, params.eps, model)
    B = a3 * K * (params.E**2 - 1.0) + G
    C = G * K
    disc = np.sqrt(B * B + 4.0 * a3 * C)
    return (B + disc) / (2 * a3), (B - disc) / (2 * a3), B, C


def _indicator(L, params: Params, model: str):
    s1, s2, _, _ = _quadratic_roots(L, params, model)
    y = (np.asarray(L, float) / _upsilon(params.eps)) ** 4  # σ̂_i = W⁴
    return (s1.imag - y) * (s2.imag - y) / ((np.abs(s1.imag) + y) * (np.abs(s2.imag) + y))


def _L_max(params: Params, model: str) -> float:
    """An 𝓛 beyond which both quadratic roots satisfy |s| < W⁴ (Fujiwara bound), so no roots."""
    a3 = params.alpha**3
    ups = _upsilon(params.eps)
    L = 1.0
    for _ in range(60):
        probe = L * np.array([1.0, 1.5, 2.0, 4.0, 8.0])
        _, _, B, C = _quadratic_roots(probe, params, model)
        bound = 2.0 * np.maximum(np.abs(B) / a3, np.sqrt(np.abs(C) / a3))
        if np.all(bound < 0.5 * (probe / ups) ** 4):
            return float(L)
        L *= 1.5
    raise RuntimeError("could not bound the roots of the dispersion relation")  # pragma: no cover


def _polish(L0: float, params: Params, model: str) -> Root:
    ups = _upsilon(params.eps)
    W0 = L0 / ups
    s1, s2, _, _ = _quadratic_roots(L0, params, model)
    s = s1 if abs(s1.imag - W0**4) <= abs(s2.imag - W0**4) else s2
    scale = max(abs(s), W0**4, 1e-300)

    def fun(x):
        r = dispersion_residual(x[0] * scale, math.exp(x[1]), params, model) / (params.alpha**3 * scale)
        return [r.real, r.imag]

    sol = root(fun, [s.real / scale, math.log(W0)], method="hybr", options={"xtol": 1e-14})
    x = sol.x if sol.success and abs(math.exp(sol.x[1]) / W0 - 1) < 1e-3 else [s.real / scale, math.log(W0)]
    W = math.exp(x[1])
    sigma_hat = complex(x[0] * scale, W**4)
    L = ups * W
    res = dispersion_residual(sigma_hat.real, W, params, model)
    return Root(
        sigma=sigma_hat / params.mu,
        sigma_hat=sigma_hat,
        W=W,
        L=L,
        beta=complex(ehd.pivot_beta(L, params.alpha, params.eps, model)),
        residual=float(abs(res) / (params.alpha**3 * scale)),
    )


def find_roots(params: Params, model: str = "leading-order", *,
               points_per_decade: int = POINTS_PER_DECADE) -> list[Root]:
    """Every root of the dispersion relation with W > 0 (𝓛 ≥ 10⁻³), sorted by decreasing σ_r.

    ``params`` gives Ē, μ̄, α, ε and κ (from R, S). See the module docstring for the method.
    """
    ehd._check_model(model)
    L_hi = _L_max(params, model)
    n = max(32, int(points_per_decade * math.log10(L_hi / L_MIN)) + 1)
    grid = np.geomspace(L_MIN, L_hi, n)
    with np.errstate(over="ignore", invalid="ignore"):
        f = _indicator(grid, params, model)
    roots: list[Root] = []
    sign = np.sign(f)
    for k in np.nonzero(sign[:-1] * sign[1:] < 0)[0]:
        g = lambda L: float(_indicator(np.array([L]), params, model)[0])  # noqa: E731
        Lr = brentq(g, grid[k], grid[k + 1], xtol=1e-14 * grid[k], rtol=1e-14)
        r = _polish(Lr, params, model)
        if all(abs(r.sigma_hat - q.sigma_hat) > 1e-9 * abs(q.sigma_hat) for q in roots):
            roots.append(r)
    for k in np.nonzero(sign == 0)[0]:  # exact grid hit (rare)
        roots.append(_polish(float(grid[k]), params, model))
    roots.sort(key=lambda r: -r.sigma.real)
    return roots


def physical_root(params: Params, model: str = "leading-order") -> Root | None:
    """The oscillatory (Hopf) root: the non-spurious root with the largest σ_r, or ``None`` if none."""
    roots = find_roots(params, model)
    return roots[0] if roots else None


def _params(E, mu, alpha, eps, R, S) -> Params:
    kwargs = {"E": E, "mu": mu, "alpha": alpha, "eps": eps}
    if R is not None:
        kwargs["R"] = R
    if S is not None:
        kwargs["S"] = S
    return Params(**kwargs)


def lsa_sigma(E: float, alpha: float, mu: float, model: str = "leading-order", *,
              eps: float = 0.01, R: float | None = None, S: float | None = None) -> complex:
    """Complex growth rate σ = σ̂/μ̄ of the physical root (eq. hsig); ``nan+nanj`` if there is none.

    (Named ``growth_rate`` before; "growth rate" of a run is its fit,
    :func:`elastoquincke.analysis.fit_growth_rate`, and the ``growth_rate`` of a run's summary.)"""
    r = physical_root(_params(E, mu, alpha, eps, R, S), model)
    return complex("nan+nanj") if r is None else r.sigma


def lsa_sigma_curve(E: float, alpha: float, mus: Iterable[float], model: str = "leading-order", *,
                    eps: float = 0.01, R: float | None = None, S: float | None = None) -> np.ndarray:
    """σ(μ̄) of the physical root for each μ̄ in ``mus`` (complex array; nan where no root)."""
    return np.array([lsa_sigma(E, alpha, float(m), model, eps=eps, R=R, S=S) for m in mus], dtype=complex)


def critical_mu1(E: float, alpha: float, model: str = "leading-order", *, eps: float = 0.01,
                 R: float | None = None, S: float | None = None,
                 mu_range: tuple[float, float] = (1.0, 1e8), xtol: float = 1e-10) -> float:
    """μ̄_cri1(Ē, α): the smallest μ̄ where σ_r of the physical root crosses 0 from below.

    Scans μ̄ on a logarithmic grid (8 per decade) over ``mu_range`` for the first bracket where σ_r
    goes from negative to positive, then refines with ``brentq`` (relative tolerance ``xtol``).
    Returns ``nan`` if σ_r never crosses (e.g. Ē <= 1, or Ē above the rigid-rod threshold where no
    oscillatory root exists).
    """
    _params(E, 1.0, alpha, eps, R, S)  # validate

    def sr(mu: float) -> float:
        g = lsa_sigma(E, alpha, mu, model, eps=eps, R=R, S=S)
        return g.real

    lo, hi = mu_range
    mus = np.geomspace(lo, hi, int(8 * math.log10(hi / lo)) + 1)
    prev_mu, prev = None, math.nan
    for mu in mus:
        val = sr(float(mu))
        if prev_mu is not None and prev < 0 < val:
            return float(brentq(sr, prev_mu, float(mu), rtol=xtol, xtol=1e-12))
        if val == 0.0:
            return float(mu)
        prev_mu, prev = float(mu), val
    return math.nan


critical_mu = critical_mu1  # former name


#: Old names of :func:`lsa_sigma` and :func:`lsa_sigma_curve`, kept for existing scripts; use the new ones.
growth_rate = lsa_sigma
growth_rate_curve = lsa_sigma_curve
