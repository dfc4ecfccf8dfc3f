"""Linear stability of the two-rod minimal model (Zhu & Stone, JFM, §5.3 and Appendix D).

Three independent routes to the complex growth rate σ = σ_r + iσ_i of the stationary state
(θ̂ arbitrary, θ̂₁ = Û = 0, dipole of eq. base-dipole):

1. :func:`sigma_closed_form` — the closed form of eq. sigma_linker, **corrected**: as printed,
   σ± is too large by the factor 2μ̆ (see :func:`sigma_printed`). The printed numerator, denominator and
   Σ are otherwise right: divided by 2μ̆ they reproduce the eigenvalues of routes 2 and 3 for every
   (Ē, α, μ̆) tried, to 1e-12–1e-9 relative (the closed form cancels large terms, Σ ~ 1e20 at
   μ̆ = 5e4; ``tests/test_minimal_lsa.py``). Evidence: at (Ē, α) = (1.5, 0.3) the
   printed formula gives σ = −242.19 ± 538.19i at μ̆ = 1000 and 77.69 ± 1019.24i at μ̆ = 3000, whereas
   the 6×6 problem and the Jacobian give −0.121093 ± 0.269093i and 0.0129476 ± 0.169874i — ratios
   2000.0 and 6000.0 = 2μ̆. The zero crossings (μ̆_cri0, μ̆_cri1) are unaffected by the factor.
2. :func:`normal_mode_eigenvalues` — the 6×6 normal-mode problem of eq. linker_normal for
   (Θ, Θ₁, 𝒴, 𝒵, Φ, Π), written as the pencil ``(σB + C) v = 0`` and solved as a generalised
   eigenproblem; B has rank 4 (𝒴, 𝒵 carry no σ), so there are 4 finite eigenvalues.
3. :func:`jacobian_eigenvalues` — central-difference Jacobian of our own right-hand side
   (:func:`elastoquincke.physics.minimal.rhs`, built from eq. non_model_vel) at the base state.

Routes 2 and 3 agree to ~1e-9 (finite-difference error), which also confirms the linearisation of
eq. mini_gov_pert as printed. Of the four eigenvalues two are trivial and are excluded:

* the neutral mode σ = 0: a rigid rotation of the base state (θ̂ is arbitrary), eigenvector
  ``(Θ, Θ₁, 𝒴, 𝒵, Φ, Π) ∝ (1, 0, 0, 0, −κη̄Ē cos θ̂, κη̄Ē sin θ̂)``;
* the decoupled dipole mode σ = −κ: the dipole component along the field relaxes without torque,
  eigenvector ``∝ (0, 0, 0, 0, sin θ̂, cos θ̂)``.

They are identified by their eigenvectors (not by value), so a physical root close to 0 or −κ is
never thrown away by mistake.

Critical values: μ̆_cri0 (Σ = 0: real → complex pair, :func:`critical_mu0`) and μ̆_cri1 (σ_r = 0,
the Hopf point, :func:`critical_mu1`). Paper §5.3 (Ē, α) = (1.5, 0.3): 345 and 2513; here
345.4506 and 2514.2685.

Beyond the paper: the steadily spinning state is a *fixed point* of the θ-free reduced system
(:func:`elastoquincke.physics.minimal.reduced_rhs`): :func:`spinning_state` finds it,
:func:`spinning_branch` traces the branch (parameterised by θ₁, so that it passes the fold) with the
eigenvalues of the reduced Jacobian, and :func:`spinning_fold` locates the saddle-node μ̆_sn below
which no spinning state exists.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.optimize import brentq

from ..params import ParameterError, Params
from ..physics import minimal as phys

__all__ = [
    "sigma_printed",
    "sigma_closed_form",
    "discriminant",
    "normal_mode_pencil",
    "normal_mode_eigenvalues",
    "jacobian",
    "jacobian_eigenvalues",
    "growth_rates",
    "leading_growth_rate",
    "critical_mu0",
    "critical_mu1",
    "MinimalSpinningState",
    "spinning_point",
    "spinning_state",
    "spinning_states",
    "spinning_branch",
    "spinning_fold",
    "reduced_jacobian",
]


# --------------------------------------------------------------------------------------------------
# Route 1: closed form (eq. sigma_linker)
# --------------------------------------------------------------------------------------------------
def _printed_parts(params: Params) -> tuple[float, float, float]:
    """Σ, numerator (without ±√Σ) and denominator of eq. sigma_linker, exactly as printed."""
    a, c, k, E, eta, mu = params.alpha, params.c, params.kappa, params.E, params.eta, params.mu
    q = a * (12 * a * (5 * a + 3) + 7)  # α[12α(5α+3)+7]
    first = (
        2304 * c**2 * eta * (3 * a * c - 4)
        - 48 * c * mu * (6 * a * c * (k * eta + 24 * a * (a + 1) + 8) - 5 * k * eta - 16)
        + k * mu**2 * (3 * q * c - 4)
        + 48 * c * k * E**2 * eta * mu * (6 * a * c - 5)
    )
    second = (
        3072
        * c
        * k
        * mu
        * (48 * c * eta * (6 * a * c - 5) - 3 * q * c * mu + 4 * mu)
        * (
            3 * c * eta * (4 - 3 * a * c)
            + mu * (3 * a * (3 * a * (a + 1) + 1) * c - 1)
            + 3 * c * E**2 * eta * (3 * a * c - 4)
        )
    )
    sigma_big = first**2 - second
    num = (
        -6912 * a * c**3 * eta
        + 288 * c**2 * (a * mu * (k * eta + 24 * a * (a + 1) + 8) - a * k * E**2 * eta * mu + 32 * eta)
        - 3 * c * mu * (q * k * mu - 80 * k * E**2 * eta + 80 * k * eta + 256)
        + 4 * k * mu**2
    )
    den = 48 * c * eta * (5 - 6 * a * c) + mu * (3 * q * c - 4)
    return sigma_big, num, den


def sigma_printed(params: Params) -> tuple[complex, complex]:
    """σ+ and σ− of eq. sigma_linker *as printed* (too large by 2μ̆; kept as evidence)."""
    sig, num, den = _printed_parts(params)
    root = np.sqrt(complex(sig))
    return complex((root + num) / den), complex((-root + num) / den)


def sigma_closed_form(params: Params) -> tuple[complex, complex]:
    """σ+ and σ− of eq. sigma_linker with the typo corrected: σ± = (±√Σ + N) / (2μ̆ D)."""
    sig, num, den = _printed_parts(params)
    root = np.sqrt(complex(sig))
    scale = 2.0 * params.mu * den
    return complex((root + num) / scale), complex((-root + num) / scale)


def discriminant(params: Params) -> float:
    """Σ of eq. sigma_linker divided by (2μ̆D)² — the discriminant in units of σ²:
    positive → two real rates (monotonic decay), negative → a complex pair."""
    sig, _, den = _printed_parts(params)
    return sig / (2.0 * params.mu * den) ** 2


# --------------------------------------------------------------------------------------------------
# Route 2: the 6×6 normal-mode problem (eq. linker_normal)
# --------------------------------------------------------------------------------------------------
def normal_mode_pencil(params: Params, theta_hat: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Matrices ``B, C`` of eq. linker_normal, ``(σB + C)(Θ, Θ₁, 𝒴, 𝒵, Φ, Π)ᵀ = 0``."""
    a, c, k, E, eta, mu = params.alpha, params.c, params.kappa, params.E, params.eta, params.mu
    ct, st = math.cos(theta_hat), math.sin(theta_hat)
    c2, s2 = math.cos(2 * theta_hat), math.sin(2 * theta_hat)
    B = np.zeros((6, 6))
    C = np.zeros((6, 6))
    B[0, :2] = [(8 * a + 4) * ct, ct]
    C[0, 2:4] = [2 * (3 - 3 * a * c + c2), 2 * s2]
    B[1, :2] = [(8 * a + 4) * st, st]
    C[1, 2:4] = [2 * s2, 2 * (3 - 3 * a * c - c2)]
    B[2, :2] = [(3 * a + 2.5) * mu, mu]
    C[2, 1] = -24 * c
    C[2, 2:4] = [3 * mu * ct, 3 * mu * st]
    B[3, :2] = [(24 * a**2 + 21 * a + 5.5) * mu - 24 * c * eta, 3 * (a + 0.5) * mu]
    C[3, 0] = 24 * c * eta * k * E**2
    C[3, 1] = 24 * c
    C[3, 2:4] = [(24 * a + 9) * mu * ct, (24 * a + 9) * mu * st]
    C[3, 4:6] = [24 * c * E * ct, -24 * c * E * st]
    B[4, 4] = 1.0
    C[4, 4] = k
    C[4, 0] = k**2 * eta * E * ct
    B[5, 5] = 1.0
    C[5, 5] = k
    C[5, 0] = -(k**2) * eta * E * st
    return B, C


def _trivial_vectors(params: Params, theta_hat: float, layout: str) -> tuple[np.ndarray, np.ndarray]:
    s = params.kappa * params.eta * params.E
    ct, st = math.cos(theta_hat), math.sin(theta_hat)
    if layout == "pencil":  # (Θ, Θ₁, 𝒴, 𝒵, Φ, Π)
        return np.array([1.0, 0, 0, 0, -s * ct, s * st]), np.array([0.0, 0, 0, 0, st, ct])
    return np.array([1.0, 0, -s * ct, s * st]), np.array([0.0, 0, st, ct])  # (θ, θ₁, P_Q, P_3)


def _split_modes(vals, vecs, neutral, dipole):
    """Remove the neutral and the dipole mode (identified by eigenvector alignment)."""
    vals = np.asarray(vals, dtype=complex)
    vecs = np.asarray(vecs, dtype=complex)
    norms = np.linalg.norm(vecs, axis=0)

    def align(ref):
        return np.abs(ref @ vecs) / (norms * np.linalg.norm(ref))

    i0 = int(np.argmax(align(neutral)))
    ad = align(dipole)
    ad[i0] = -1.0
    i1 = int(np.argmax(ad))
    keep = [i for i in range(vals.size) if i not in (i0, i1)]
    return _order(vals[keep]), complex(vals[i0]), complex(vals[i1])


def _order(v: np.ndarray) -> np.ndarray:
    """The pair in a canonical order: a complex-conjugate pair as (σ_r + i|σ_i|, σ_r − i|σ_i|) with
    the two made exact conjugates; a real pair by decreasing value."""
    v = np.asarray(v, dtype=complex)
    scale = max(float(np.abs(v).max()), 1e-300)
    if v.size == 2 and abs(v[0] - np.conj(v[1])) <= 1e-7 * scale and abs(v[0].imag) > 1e-9 * scale:
        r, i = 0.5 * (v[0].real + v[1].real), 0.5 * (abs(v[0].imag) + abs(v[1].imag))
        return np.array([complex(r, i), complex(r, -i)])
    out = v.real.astype(complex) if np.all(np.abs(v.imag) <= 1e-12 * scale) else v
    return out[np.argsort(-out.real, kind="stable")]


@dataclass(frozen=True)
class Modes:
    """Eigenvalues of one route: the nontrivial pair (largest real part first) and the trivial ones."""

    growth: np.ndarray
    neutral: complex
    dipole: complex
    all: np.ndarray


def normal_mode_eigenvalues(params: Params, theta_hat: float = 0.0) -> Modes:
    """Finite generalised eigenvalues of eq. linker_normal (scipy.linalg.eig of (−C, B))."""
    B, C = normal_mode_pencil(params, theta_hat)
    vals, vecs = scipy.linalg.eig(-C, B)
    finite = np.isfinite(vals) & (np.abs(vals) < 1e8)
    vals, vecs = vals[finite], vecs[:, finite]
    neutral, dipole = _trivial_vectors(params, theta_hat, "pencil")
    growth, n0, d0 = _split_modes(vals, vecs, neutral, dipole)
    return Modes(growth, n0, d0, vals)


def jacobian(params: Params, theta_hat: float = 0.0, rel_step: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian of :func:`elastoquincke.physics.minimal.rhs` in (θ, θ₁, P_Q, P_3)
    at the stationary state θ = θ̂, θ₁ = 0, P = P̂ (eq. base-dipole)."""
    pq, p3 = phys.steady_dipole(theta_hat, params)
    y0 = np.array([theta_hat, 0.0, pq, p3, 0.0, 0.0])
    J = np.empty((4, 4))
    for j in range(4):
        h = rel_step * max(1.0, abs(y0[j]))
        yp, ym = y0.copy(), y0.copy()
        yp[j] += h
        ym[j] -= h
        J[:, j] = (phys.rhs(0.0, yp, params)[:4] - phys.rhs(0.0, ym, params)[:4]) / (2 * h)
    return J


def jacobian_eigenvalues(params: Params, theta_hat: float = 0.0) -> Modes:
    """Eigenvalues of :func:`jacobian`, trivial modes identified by eigenvector."""
    vals, vecs = np.linalg.eig(jacobian(params, theta_hat))
    neutral, dipole = _trivial_vectors(params, theta_hat, "state")
    growth, n0, d0 = _split_modes(vals, vecs, neutral, dipole)
    return Modes(growth, n0, d0, vals)


def growth_rates(params: Params, method: str = "closed") -> np.ndarray:
    """The nontrivial pair (σ₁, σ₂), largest real part first (then positive imaginary part first).

    ``method``: ``"closed"`` (corrected eq. sigma_linker), ``"pencil"`` (eq. linker_normal) or
    ``"jacobian"`` (numerical Jacobian of our right-hand side).
    """
    if method == "closed":
        return _order(np.array(sigma_closed_form(params)))
    if method == "pencil":
        return normal_mode_eigenvalues(params).growth
    if method == "jacobian":
        return jacobian_eigenvalues(params).growth
    raise ParameterError(f"method must be one of closed, pencil, jacobian; got {method!r}")


def leading_growth_rate(params: Params, method: str = "closed") -> complex:
    """σ with the largest real part, σ_i ≥ 0."""
    s = growth_rates(params, method)[0]
    return complex(s.real, abs(s.imag))


# --------------------------------------------------------------------------------------------------
# Critical EEV numbers
# --------------------------------------------------------------------------------------------------
def _scan_root(f, lo, hi, n, sign_from, xtol):
    grid = np.geomspace(lo, hi, n)
    vals = np.array([f(m) for m in grid])
    for i in range(n - 1):
        if np.sign(vals[i]) == sign_from and np.sign(vals[i + 1]) == -sign_from:
            return brentq(f, grid[i], grid[i + 1], xtol=xtol, rtol=1e-14)
    return math.nan


def _check_range(mu_min, mu_max):
    for name, v in (("mu_min", mu_min), ("mu_max", mu_max)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ParameterError(f"{name} (search range of the EEV number) must be finite and > 0, got {v!r}")
    if mu_max <= mu_min:
        raise ParameterError(f"mu_max ({mu_max:g}) must be > mu_min ({mu_min:g})")


def critical_mu0(
    E: float,
    alpha: float,
    *,
    mu_min: float = 1.0,
    mu_max: float = 1e5,
    n: int = 400,
    xtol: float = 1e-9,
    **kw,
) -> float:
    """μ̆_cri0: first μ̆ where Σ of eq. sigma_linker turns from positive (two real σ) to negative (a
    complex pair). NaN if there is no such crossing in [mu_min, mu_max]."""
    _check_range(mu_min, mu_max)
    Params(E=E, mu=1.0, alpha=alpha, **kw)  # validate
    f = lambda m: discriminant(Params(E=E, mu=m, alpha=alpha, **kw))
    return _scan_root(f, mu_min, mu_max, n, 1.0, xtol)


def critical_mu1(
    E: float,
    alpha: float,
    *,
    mu_min: float = 1.0,
    mu_max: float = 1e5,
    n: int = 400,
    xtol: float = 1e-9,
    **kw,
) -> float:
    """μ̆_cri1: first μ̆ where max σ_r of the nontrivial pair turns from negative to positive (Hopf point
    when σ_i ≠ 0 there). NaN if there is no crossing in [mu_min, mu_max]."""
    _check_range(mu_min, mu_max)
    Params(E=E, mu=1.0, alpha=alpha, **kw)
    f = lambda m: leading_growth_rate(Params(E=E, mu=m, alpha=alpha, **kw)).real
    return _scan_root(f, mu_min, mu_max, n, -1.0, xtol)


# --------------------------------------------------------------------------------------------------
# Steady spinning: fixed points of the reduced system
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MinimalSpinningState:
    """A steadily spinning state of the two-rod minimal model: constant Ω and θ₁, lab-frame dipole
    (P_y, P_z) fixed (the full model's is :class:`elastoquincke.stability.spinning.SpinningState`).

    ``eigenvalues``: of the Jacobian of the reduced system (θ₁, P_y, P_z); ``stable`` if all have
    negative real part.
    """

    mu: float
    Omega: float
    theta1: float
    P_y: float
    P_z: float
    eigenvalues: np.ndarray

    @property
    def stable(self) -> bool:
        return bool(np.all(self.eigenvalues.real < 0))

    def body_state(self, theta: float = 0.0) -> dict[str, float]:
        """(θ, θ₁, P_Q, P_3) of this state at orientation θ, for :func:`simulate_minimal`."""
        pq, p3 = phys.lab_to_body(theta, self.P_y, self.P_z)
        return {"theta": theta, "theta1": self.theta1, "P_Q": float(pq), "P_3": float(p3)}


def _lab_dipole_spinning(params: Params, Omega: float) -> tuple[float, float]:
    """Steady lab-frame dipole at spin rate Ω: ``0 = Ω e_x × P − κ(P + κη̄Ē e_z)``."""
    k, eta, E = params.kappa, params.eta, params.E
    den = k**2 + Omega**2
    return k**2 * eta * E * Omega / den, -(k**3) * eta * E / den


def reduced_jacobian(params: Params, z: np.ndarray, rel_step: float = 1e-7) -> np.ndarray:
    """Central-difference Jacobian of :func:`elastoquincke.physics.minimal.reduced_rhs` at ``z``."""
    z = np.asarray(z, dtype=float)
    J = np.empty((3, 3))
    for j in range(3):
        h = rel_step * max(1.0, abs(z[j]))
        zp, zm = z.copy(), z.copy()
        zp[j] += h
        zm[j] -= h
        J[:, j] = (phys.reduced_rhs(0.0, zp, params) - phys.reduced_rhs(0.0, zm, params)) / (2 * h)
    return J


def _make_state(params, Omega, theta1):
    Py, Pz = _lab_dipole_spinning(params, Omega)
    ev = np.linalg.eigvals(reduced_jacobian(params, np.array([theta1, Py, Pz])))
    return MinimalSpinningState(params.mu, float(Omega), float(theta1), float(Py), float(Pz), ev)


def _branch_mu(E: float, alpha: float, theta1: float, **kw) -> tuple[float, float]:
    """(μ̆, Ω) of the spinning state with rod angle θ₁, in closed form; (nan, nan) if none.

    Divide rows 3–4 of eq. non_model_vel by μ̆: the matrix no longer depends on μ̆ and the right-hand
    side is linear in g = θ₁/μ̆ and γ = Γ_el/μ̆, so ``Ω = A g + B γ``, ``Ω₁ = C g + D γ``. Steady
    spinning needs Ω₁ = 0 (g = −Dγ/C), hence ``Ω = K γ`` with ``K = B − AD/C``, while the steady
    lab-frame dipole gives ``γ = κ²α³Ē² Ω/(κ² + Ω²)``. So ``Ω² = κ²(Kα³Ē² − 1)`` and
    ``μ̆ = θ₁/g = −θ₁ C/(D γ)``. (For a lone sphere K = 1/α³ and Ω is the Quincke rate.)
    """
    p1 = Params(E=E, mu=1.0, alpha=alpha, **kw)
    M, _ = phys.velocity_system(0.0, theta1, 0.0, 0.0, p1)  # rows 3-4 already carry μ̆ = 1
    c = p1.c
    A, C = np.linalg.solve(M, [0.0, 0.0, c, -c])[:2]
    B, D = np.linalg.solve(M, [0.0, 0.0, 0.0, -c])[:2]
    if C == 0.0 or D == 0.0:
        return math.nan, math.nan
    K = B - A * D / C
    k = p1.kappa
    arg = K * alpha**3 * E**2 - 1.0
    if arg <= 0:
        return math.nan, math.nan
    Om = k * math.sqrt(arg)
    gamma = k**2 * alpha**3 * E**2 * Om / (k**2 + Om**2)
    mu = -theta1 * C / (D * gamma)
    if not (mu > 0 and math.isfinite(mu)):
        return math.nan, math.nan
    return mu, Om


def spinning_point(E: float, alpha: float, theta1: float, **kw) -> MinimalSpinningState | None:
    """The spinning state (Ω > 0) whose rods make the angle θ₁ (< 0), or None if there is none."""
    mu, Om = _branch_mu(E, alpha, theta1, **kw)
    if not math.isfinite(mu):
        return None
    return _make_state(Params(E=E, mu=mu, alpha=alpha, **kw), Om, theta1)


def spinning_branch(E: float, alpha: float, theta1_values=None, **kw) -> list[MinimalSpinningState]:
    """The spinning branch (Ω > 0) traced in θ₁ (closed form, see :func:`_branch_mu`).

    Parameterising by θ₁ passes the fold smoothly. Default grid: θ₁ from −0.05 to −3.1.
    The mirror branch (Ω < 0, θ₁ > 0) follows from the reflection y → −y.
    """
    if theta1_values is None:
        theta1_values = -np.linspace(0.05, 3.1, 123)
    out = [spinning_point(E, alpha, float(t), **kw) for t in theta1_values]
    return [s for s in out if s is not None]


def spinning_fold(E: float, alpha: float, **kw) -> MinimalSpinningState | None:
    """The saddle-node of the spinning branch: the smallest μ̆ at which a spinning state exists."""
    from scipy.optimize import minimize_scalar

    grid = -np.linspace(0.05, 3.1, 123)
    mus = np.array([_branch_mu(E, alpha, float(t), **kw)[0] for t in grid])
    if not np.any(np.isfinite(mus)):
        return None
    i = int(np.nanargmin(mus))
    lo, hi = grid[min(i + 1, grid.size - 1)], grid[max(i - 1, 0)]

    def f(t):
        m = _branch_mu(E, alpha, t, **kw)[0]
        return m if math.isfinite(m) else 1e300

    r = minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
    return spinning_point(E, alpha, float(r.x), **kw)


def spinning_states(params: Params) -> list[MinimalSpinningState]:
    """All spinning states with Ω > 0 at this μ̆ (stable first); empty below the fold."""
    E, alpha, kw = params.E, params.alpha, _extra(params)
    grid = -np.linspace(0.05, 3.1, 246)
    g = np.array([_branch_mu(E, alpha, float(t), **kw)[0] for t in grid]) - params.mu
    out = []
    for i in range(grid.size - 1):
        if np.isfinite(g[i]) and np.isfinite(g[i + 1]) and g[i] * g[i + 1] < 0:
            t = brentq(
                lambda x: _branch_mu(E, alpha, x, **kw)[0] - params.mu, grid[i], grid[i + 1], xtol=1e-14
            )
            _, Om = _branch_mu(E, alpha, t, **kw)
            out.append(_make_state(params, Om, t))
    out.sort(key=lambda s: (not s.stable, s.theta1))
    return out


def spinning_state(params: Params) -> MinimalSpinningState | None:
    """The stable spinning state (Ω > 0) at this μ̆, or None."""
    st = [s for s in spinning_states(params) if s.stable]
    return st[0] if st else None


def _extra(params: Params) -> dict:
    return {k: v for k, v in params.to_dict().items() if k not in ("E", "mu", "alpha")}
