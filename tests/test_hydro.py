"""Validation of the RPY blob model of hydrodynamic interactions (:mod:`elastoquincke.physics.hydro`).

Sources and tolerances are written beside each check. Units: lengths by L, μ = μ̄/(8π) (eq. barmu).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from elastoquincke.params import ParameterError
from elastoquincke.physics import hydro
from elastoquincke.theory import rigid_rod

ROUND_OFF = 1e-12


# ---------------------------------------------------------------- one sphere ---------------------------


@pytest.mark.parametrize("radius, mu_bar", [(0.3, 635.0), (1.0, 1.0), (0.05, 2000.0)])
def test_single_sphere_drag_is_stokes(radius, mu_bar):
    # Exact: Stokes drag 6πμa and rotational drag 8πμa³ (paper eq. force_torque, §2.2). In the paper's
    # units μ = μ̄/(8π): translational mobility 4/(3μ̄a), rotational 1/(μ̄a³); the resistances are the
    # 3αμ̄/4 of eq. force-free-non and η̄ = α³μ̄ of eq. bareta. Tolerance: round-off.
    mu = hydro.viscosity(mu_bar)
    m = hydro.grand_mobility(np.zeros((1, 3)), np.array([radius]), mu)
    np.testing.assert_allclose(m, np.diag([4.0 / (3.0 * mu_bar * radius)] * 3
                                          + [1.0 / (mu_bar * radius**3)] * 3), rtol=ROUND_OFF)
    body = hydro.BlobBody(np.zeros((1, 3)), np.array([radius]), np.zeros((0, 3)), np.zeros(0), True)
    r = hydro.rigid_resistance(m, body)
    np.testing.assert_allclose(np.diag(r), [0.75 * radius * mu_bar] * 3 + [radius**3 * mu_bar] * 3,
                               rtol=ROUND_OFF)
    assert np.abs(r - np.diag(np.diag(r))).max() == 0.0


# ---------------------------------------------------------------- two spheres --------------------------


def _pair(lam: float, s: float, mu: float = 1.0):
    """Spheres a1 = 1 at the origin and a2 = λ at distance r = s(1+λ)/2 along e_z (Jeffrey & Onishi
    1984 variables): the normalised mobility functions from the RPY grand mobility."""
    a1, a2 = 1.0, lam
    r = s * (a1 + a2) / 2.0
    m = hydro.grand_mobility(np.array([[0, 0, 0], [0, 0, r]], float), np.array([a1, a2]), mu)
    tt = lambda i, j: m[3 * i:3 * i + 3, 3 * j:3 * j + 3]  # noqa: E731
    rr = lambda i, j: m[6 + 3 * i:9 + 3 * i, 6 + 3 * j:9 + 3 * j]  # noqa: E731
    rt = lambda i, j: m[6 + 3 * i:9 + 3 * i, 3 * j:3 * j + 3]  # noqa: E731
    return {
        "xa11": 6 * math.pi * mu * a1 * tt(0, 0)[2, 2], "ya11": 6 * math.pi * mu * a1 * tt(0, 0)[0, 0],
        "xa12": 3 * math.pi * mu * (a1 + a2) * tt(0, 1)[2, 2],
        "ya12": 3 * math.pi * mu * (a1 + a2) * tt(0, 1)[0, 0],
        "xc12": math.pi * mu * (a1 + a2) ** 3 * rr(0, 1)[2, 2],
        "yc12": math.pi * mu * (a1 + a2) ** 3 * rr(0, 1)[0, 0],
        "rt12": rt(0, 1), "tr12": m[0:3, 9:12], "r": r,
    }


@pytest.mark.parametrize("lam", [0.04, 0.25, 1.0, 4.0])
@pytest.mark.parametrize("s", [2.05, 2.5, 4.0, 10.0])
def test_pair_far_field_matches_batchelor(lam, s):
    # Batchelor (1976) / Jeffrey & Onishi (1984) far-field mobility functions, s = 2r/(a1+a2),
    # λ = a2/a1: x12a = 3/(2s) − 2(1+λ²)/((1+λ)²s³) + …, y12a = 3/(4s) + (1+λ²)/((1+λ)²s³) + … (higher orders
    # come from reflections, which RPY omits)
    # (equal spheres: 3/(2ρ) − 1/ρ³ and 3/(4ρ) + 1/(2ρ³)); x12c = 1/s³, y12c = −1/(2s³) (rotlet); the
    # rotation of sphere 1 by a force on sphere 2 is half the Stokeslet's vorticity, F × r̂/(8πμr²)
    # (Faxén). RPY contains these orders exactly for non-overlapping spheres: tolerance round-off.
    f = _pair(lam, s)
    q = (1 + lam**2) / (1 + lam) ** 2
    assert f["xa12"] == pytest.approx(1.5 / s - 2 * q / s**3, rel=ROUND_OFF)
    assert f["ya12"] == pytest.approx(0.75 / s + q / s**3, rel=ROUND_OFF)
    assert f["xc12"] == pytest.approx(1 / s**3, rel=ROUND_OFF)
    assert f["yc12"] == pytest.approx(-0.5 / s**3, rel=ROUND_OFF)
    force = np.array([1.0, 0.0, 0.0])
    rhat = np.array([0.0, 0.0, -1.0])  # from sphere 2 to sphere 1
    omega = np.cross(force, rhat) / (8 * math.pi * f["r"] ** 2)
    np.testing.assert_allclose(f["rt12"] @ force, omega, rtol=ROUND_OFF, atol=0)
    # the velocity of sphere 1 from a torque on sphere 2 is the rotlet T × r̂/(8πμr²) (exact leading order)
    torque = np.array([0.0, 1.0, 0.0])
    np.testing.assert_allclose(f["tr12"] @ torque, np.cross(torque, rhat) / (8 * math.pi * f["r"] ** 2),
                               rtol=ROUND_OFF, atol=0)


@pytest.mark.parametrize("lam", [0.25, 1.0, 4.0])
def test_pair_self_mobility_is_isolated_sphere(lam):
    # Batchelor (1976): x11a = 1 − 60λ³/((1+λ)⁴s⁴) + O(s⁻⁶) (the reflection of sphere 1's Stokeslet as a
    # stresslet −(20/3)πμa2³E at sphere 2); y11a = 1 + O(s⁻⁶). RPY keeps the exact isolated-sphere self
    # mobility for every non-overlapping partner (x11a = y11a = 1, round-off), so its error in x11a is
    # that s⁻⁴ reflection term (tabulated in docs/hydrodynamics.md; λ = α/a_f ≈ 27 for a filament blob
    # beside the sphere: 0.11 at s = 2.05, 1.5e-3 at s = 6).
    for s in (2.05, 2.5, 5.0, 20.0):
        f = _pair(lam, s)
        assert f["xa11"] == pytest.approx(1.0, rel=ROUND_OFF)
        assert f["ya11"] == pytest.approx(1.0, rel=ROUND_OFF)


def stimson_jeffery(rho: float, terms: int = 4000) -> float:
    """Exact drag factor λ = F/(6πμaU) of each of two equal spheres (radius a, centres ρa apart)
    translating together along their line of centres (Stimson & Jeffery 1926; Happel & Brenner §6.3):
    λ = (4/3) sinh ξ Σ n(n+1)/((2n−1)(2n+3)) [1 − (4 sinh²((n+½)ξ) − (2n+1)² sinh²ξ) /
    (2 sinh((2n+1)ξ) + (2n+1) sinh 2ξ)], cosh ξ = ρ/2. Written as a stable sum of exponentials."""
    xi = math.acosh(rho / 2.0)
    n = np.arange(1, terms + 1, dtype=float)
    k = 2 * n + 1
    sh = math.sinh(xi)
    # the bracket with numerator and denominator divided by e^{(2n+1)ξ}
    num = 1.0 - 2.0 * np.exp(-k * xi) + np.exp(-2 * k * xi) - k**2 * sh**2 * np.exp(-k * xi)
    den = 1.0 - np.exp(-2 * k * xi) + k * math.sinh(2 * xi) * np.exp(-k * xi)
    bracket = 1.0 - num / den
    return 4.0 / 3.0 * sh * float(np.sum(n * (n + 1) / ((2 * n - 1) * (2 * n + 3)) * bracket))


def _rpy_sedimenting_pair(rho: float) -> float:
    f = _pair(1.0, rho)
    return 1.0 / (f["xa11"] + f["xa12"])  # equal forces along the line of centres


def test_stimson_jeffery_reference_far_field():
    # Self-check of the exact series against the method of reflections: 1/λ = 1 + 3/(2ρ) − 1/ρ³
    # − 15/(4ρ⁴) + O(ρ⁻⁶) (Batchelor 1976 A11 + A12, equal spheres); tolerance 20ρ⁻⁶.
    for rho in (4.0, 8.0, 16.0):
        far = 1.0 / (1 + 1.5 / rho - 1 / rho**3 - 3.75 / rho**4)
        assert abs(stimson_jeffery(rho) - far) < 20.0 / rho**6


def test_rpy_pair_against_exact_stimson_jeffery():
    # Exact two-sphere result (Stimson & Jeffery 1926) vs RPY for two equal spheres sedimenting along
    # their line of centres. Measured RPY error (this model): −4.6 % at gap (ρ−2) = 0.01, −3.3 % at 0.5,
    # −0.89 % at ρ = 4, −0.032 % at ρ = 10. Checks: |error| < 5 % at every gap ≥ 0.01 (RPY's known
    # near-contact accuracy, no lubrication), and it decays as ρ⁻⁴ (the missed −15/(4ρ⁴) reflection):
    # fitted exponent over ρ ∈ [6, 24] within 0.25 of −4.
    for rho in (2.01, 2.1, 2.5, 3.0, 4.0, 6.0, 10.0):
        err = _rpy_sedimenting_pair(rho) / stimson_jeffery(rho) - 1.0
        assert abs(err) < 0.05
    rhos = np.array([6.0, 9.0, 12.0, 18.0, 24.0])
    errs = np.array([abs(_rpy_sedimenting_pair(r) / stimson_jeffery(r) - 1.0) for r in rhos])
    slope = np.polyfit(np.log(rhos), np.log(errs), 1)[0]
    assert abs(slope + 4.0) < 0.25


# ---------------------------------------------------------------- SPD -----------------------------------


def test_rpy_blocks_continuous_at_overlap_boundaries():
    # Zuk et al. (2014): the generalised RPY tensor is continuous at r = a_i + a_j (touching) and at
    # r = |a_i − a_j| (engulfed). Tolerance: 1e-8 of the self mobility for a 1e-9 relative step.
    for ai, aj in [(1.0, 1.0), (1.0, 0.3), (0.3, 1.0), (0.05, 0.7)]:
        for r0 in {ai + aj, abs(ai - aj)} - {0.0}:
            ms = [hydro.grand_mobility(np.array([[0, 0, 0], [r * 0.6, r * 0.8, 0]]), np.array([ai, aj]),
                                       1.0) for r in (r0 * (1 - 1e-9), r0 * (1 + 1e-9))]
            assert np.abs(ms[0] - ms[1]).max() < 1e-8 / (6 * math.pi * min(ai, aj) ** 3)


def _fibonacci_sphere(n: int, twist: float = 0.0) -> np.ndarray:
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = math.pi * (1.0 + math.sqrt(5.0)) * k + twist
    rho = np.sqrt(1.0 - z * z)
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], 1)


def _surface_averaged_oseen(ai: float, aj: float, d: np.ndarray, n: int = 400):
    """The definition behind RPY (Zuk et al. 2014): forces spread uniformly over sphere j's surface,
    their Oseen flow averaged over sphere i's surface (velocity) or turned into Ω_i = (3/2a_i)⟨n × u⟩;
    a torque T on j as the surface traction (3/8πa_j³) T × n. Quadrature on Fibonacci point sets (μ = 1).
    Returns the (tt, rt, rr) 3×3 blocks."""
    ni, nj = _fibonacci_sphere(n), _fibonacci_sphere(n + 7, 0.3)
    diff = ai * ni[:, None, :] - (d + aj * nj)[None, :, :]
    r = np.linalg.norm(diff, axis=-1)
    e = diff / r[..., None]
    g = (np.eye(3) + e[..., :, None] * e[..., None, :]) / (8 * math.pi * r[..., None, None])
    tt = g.mean((0, 1))
    eps3 = np.zeros((3, 3, 3))
    eps3[0, 1, 2] = eps3[1, 2, 0] = eps3[2, 0, 1] = 1.0
    eps3[0, 2, 1] = eps3[2, 1, 0] = eps3[1, 0, 2] = -1.0
    # Ω_a = (3/2a_i) ε_abc n_b u_c, u_c = G_ck F_k
    rt = 1.5 / ai * np.einsum("abc,pb,pqck->ak", eps3, ni, g) / (ni.shape[0] * nj.shape[0])
    # traction (3/2a_j)(T × n_j) per unit averaged area: u_c = G_cm (3/2a_j) ε_mlk T_l n_k
    trac = 1.5 / aj * np.einsum("mlk,qk->qml", eps3, nj)
    u = np.einsum("pqcm,qml->pqcl", g, trac)
    rr = 1.5 / ai * np.einsum("abc,pb,pqcl->al", eps3, ni, u) / (ni.shape[0] * nj.shape[0])
    return tt, rt, rr


@pytest.mark.parametrize("ai, aj, r", [(1.0, 0.4, 3.0), (1.0, 0.4, 1.2), (0.4, 1.0, 1.2), (1.0, 1.0, 1.0),
                                       (1.0, 0.4, 0.3), (0.4, 1.0, 0.3)])
def test_rpy_blocks_are_surface_averaged_oseen(ai, aj, r):
    # Independent check of the closed forms (far, overlapping either way round, equal, engulfed either
    # way round) against their definition by quadrature (400 points per sphere): measured differences
    # ≤ 2.1e-3 of the block's scale (its largest entry, or |tt|/a_i if larger; quadrature error of the
    # integrable 1/r singularity where the surfaces cross); tolerance 1e-2. In the engulfed case with
    # i inside j the rotation from a force on j vanishes.
    d = np.array([0.3, -0.5, 0.81])
    d *= r / np.linalg.norm(d)
    m = hydro.grand_mobility(np.stack([np.zeros(3), d]), np.array([ai, aj]), 1.0)
    tt, rt, rr = _surface_averaged_oseen(ai, aj, d)
    for quad_block, exact in ((tt, m[0:3, 3:6]), (rt, m[6:9, 3:6]), (rr, m[6:9, 9:12])):
        scale = max(np.abs(exact).max(), np.abs(tt).max() / ai)
        assert np.abs(quad_block - exact).max() <= 1e-2 * scale


@pytest.mark.parametrize("seed", range(12))
def test_grand_mobility_is_spd_with_overlaps(seed):
    # The RPY tensor is a surface-averaged Green's function, so the grand mobility is symmetric positive
    # definite for every configuration, overlapping and engulfed blobs included (Zuk et al. 2014).
    # Seeded random clusters of 2–40 blobs with radii over 1.5 decades packed so that most pairs overlap.
    # Tolerances: symmetry to round-off; all eigenvalues > 0 and Cholesky succeeds.
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 41))
    a = 10 ** rng.uniform(-1.5, 0.0, n)
    x = rng.normal(size=(n, 3)) * rng.uniform(0.05, 1.0)
    rot = np.flatnonzero(rng.random(n) < 0.5)
    m = hydro.grand_mobility(x, a, hydro.viscosity(635.0), rotating=rot)
    assert np.abs(m - m.T).max() <= 1e-14 * np.abs(m).max()
    assert np.linalg.eigvalsh(m).min() > 0.0
    np.linalg.cholesky(m)


@pytest.mark.parametrize("seed", range(4))
def test_compiled_assembly_equals_numpy_reference(seed):
    # The numba kernel and the NumPy reference implement the same formulas: round-off (1e-14 of the
    # largest entry), overlapping and engulfed pairs included.
    rng = np.random.default_rng(100 + seed)
    n = 25
    a = 10 ** rng.uniform(-1.5, 0.0, n)
    x = rng.normal(size=(n, 3)) * 0.3
    m1 = hydro.grand_mobility(x, a, 0.3, rotating=[0, 3])
    m0 = hydro.grand_mobility(x, a, 0.3, rotating=[0, 3], compiled=False)
    assert np.abs(m1 - m0).max() <= 1e-14 * np.abs(m0).max()


def test_sphere_and_rod_mobility_spd():
    # The blob model of the paper's geometry (sphere α = 0.3, clamped filament, ε = 0.01, first blob on
    # the sphere surface, heavily overlapping chain): SPD (Cholesky succeeds), symmetric to round-off.
    body = hydro.sphere_with_rod(101, 0.3, 0.01)
    m = hydro.body_mobility(body, 1.0, 0.01)
    assert np.abs(m - m.T).max() <= 1e-14 * np.abs(m).max()
    np.linalg.cholesky(m)


# ---------------------------------------------------------------- straight filament --------------------


def _sbt(eps: float):
    """Slender-body theory of a cylinder of radius εL (Batchelor 1970; Keller & Rubinow 1976), two
    terms in 1/ln(L/a): ξ_∥ = 2πμL/(ln(2L/a) − 3/2), ξ_⊥ = 4πμL/(ln(2L/a) − 1/2),
    ξ_rot = πμL³/(3(ln(2L/a) − 11/6)); relative error O(1/ln²(L/a)). Units μ = L = 1."""
    g = math.log(2.0 / eps)
    return np.array([2 * math.pi / (g - 1.5), 4 * math.pi / (g - 0.5), math.pi / (3 * (g - 11.0 / 6.0))])


def _filament_extrapolated(eps: float, h_over_a=(0.5, 0.25)):
    """RPY chain resistances at two blob spacings h = a_f/2, a_f/4, Richardson-extrapolated (order 2)."""
    vals = []
    for q in h_over_a:
        n = int(round(1.0 / (q * hydro.filament_blob_radius(eps)))) + 1
        vals.append(np.array(hydro.filament_resistances(n | 1, eps)))
    return vals[1] + (vals[1] - vals[0]) / 3.0


@pytest.mark.parametrize("eps, n", [(1e-2, 715), (1e-3, 7141)])
def test_blob_radius_matches_slender_body_operator(eps, n):
    # The choice a_f = (e^{3/2}/4)ε (module docstring): for a uniform force density f on a straight
    # chain, the blob velocity tends to the Keller–Rubinow–Johnson operator of a cylinder of radius εL,
    # 8πμu = [ln(4s(1−s)/ε²)(I + tt) + (I − 3tt)]·f (its nonlocal integral vanishes for uniform f).
    # Spacing h ≈ a_f/8; measured differences ≤ 1.6e-4 (ε = 1e-2), ≤ 1.3e-4 (ε = 1e-3); tolerance 1e-3.
    a = hydro.filament_blob_radius(eps)
    s = np.linspace(0.0, 1.0, n)
    w = hydro.quadrature_weights(n)
    for i in (n // 2, n // 4):
        r = np.abs(s - s[i])
        f, g = hydro._scalars_tt(r, np.full(n, a), np.full(n, a), 1.0)
        log = math.log(4 * s[i] * (1 - s[i]) / eps**2)
        assert 8 * math.pi * (f @ w) == pytest.approx(log + 1, rel=1e-3)
        assert 8 * math.pi * ((f + g) @ w) == pytest.approx(2 * log - 2, rel=1e-3)


def test_filament_toeplitz_equals_dense():
    # The collinear fast path solves the same equations: agreement to round-off (1e-12).
    for n in (21, 101):
        np.testing.assert_allclose(hydro.filament_resistances(n, 0.01),
                                   hydro.filament_resistances(n, 0.01, method="dense"), rtol=1e-12)


def test_filament_local_limit_is_the_papers_drag():
    # The local model (eq. local) for a straight rod: ξ_⊥ = −8πμ/c, ξ_∥ = −4πμ/c, ξ_rot = −8πμ/(12c),
    # c = 1 + 2 log ε; Simpson weights integrate s² exactly: round-off.
    c = 1 + 2 * math.log(0.01)
    np.testing.assert_allclose(hydro.filament_resistances(51, 0.01, filament="local"),
                               [-4 * math.pi / c, -8 * math.pi / c, -8 * math.pi / (12 * c)], rtol=1e-12)


def test_filament_converges_second_order_in_n():
    # Convergence in N at fixed ε = 0.01 (a_f fixed, h = 1/(N−1) → 0): successive differences over
    # N = 101, 201, 401, 801 shrink with orders ≥ 1.7 (measured 1.98–2.18 over ∥, ⊥, rot: the blob chain
    # is a trapezoid-like quadrature of the RPY line integral, whose kernel has kinks at r = 0, 2a_f).
    ns = [101, 201, 401, 801]
    v = np.array([hydro.filament_resistances(n, 0.01) for n in ns])
    d = np.abs(np.diff(v, axis=0))
    orders = np.log2(d[:-1] / d[1:])
    assert orders.min() >= 1.7, orders
    assert np.abs(d[-1] / v[-1]).max() < 5e-4  # N = 801 within 0.05 % of N = 401


def test_filament_matches_slender_body_theory_to_its_order():
    # Against the two-term SBT asymptotics (_sbt): measured relative differences (Richardson in h/a_f)
    # ε = 1e-2: ∥ +3.7 %, ⊥ +2.9 %, rot +8.4 %; ε = 1e-3: ∥ +1.1 %, ⊥ +0.79 %, rot +1.94 %. Checks:
    # (i) within 10 % / 3 % at ε = 1e-2 / 1e-3 (the O(1/ln²) size: 1/ln²(100) = 4.7 %, 1/ln²(1000) = 2.1 %);
    # (ii) the difference falls faster than 1/ln²(L/a) from ε = 1e-2 to 1e-3 — the blob model agrees
    # with SBT through the orders the two-term formula contains (ratio < (ln 100/ln 1000)² = 0.44;
    # measured 0.23–0.31).
    e2 = _filament_extrapolated(1e-2) / _sbt(1e-2) - 1.0
    e3 = _filament_extrapolated(1e-3) / _sbt(1e-3) - 1.0
    assert np.abs(e2).max() < 0.10 and np.abs(e3).max() < 0.03
    assert np.all(np.abs(e3) / np.abs(e2) < (math.log(100) / math.log(1000)) ** 2)


# ---------------------------------------------------------------- sphere + rigid rod -------------------

#: Ē_cri^rod with interactions (RPY blob model, ε = 0.01), Richardson-extrapolated from N = 401, 801
#: (order fitted 2.03–2.04); beside the Appendix C table without interactions (5.278 … 1.136).
ROD_WITH_HI = {0.1: 5.51355, 0.3: 1.83708, 0.5: 1.31878, 0.7: 1.15680, 0.9: 1.08928}


@pytest.mark.parametrize("alpha", [0.1, 0.3, 0.5, 0.7, 0.9])
@pytest.mark.parametrize("n", [51, 101])
def test_rod_without_interactions_is_appendix_c_exactly(alpha, n):
    # Interactions off: filament–filament blocks replaced by the local drag (eq. local), sphere–filament
    # blocks zeroed. The force-free rotational resistance about P is then 8πμα³(1 + F) of Appendix C
    # (theory.rigid_rod.drag_factor) — Simpson quadrature of quadratic integrands: round-off.
    f = hydro.rod_drag_factor(alpha, 0.01, n, filament="local", coupling=False)
    assert f - 1.0 == pytest.approx(rigid_rod.drag_factor(alpha, 0.01), rel=1e-12)


@pytest.mark.parametrize("alpha", [0.1, 0.3, 0.9])
def test_rod_with_interactions_converged(alpha):
    # Convergence in N of Ē_cri^rod with interactions: N = 101, 201 against the extrapolated value
    # (regression from this model, ROD_WITH_HI): error(201) < 5e-4 relative (measured 3.9e-4 at α = 0.1,
    # 9.9e-5 at α = 0.9) and error(101)/error(201) in [3.5, 5] (second order; measured 4.3–4.4).
    e = [abs(hydro.rod_critical_field(alpha, 0.01, n) / ROD_WITH_HI[alpha] - 1.0) for n in (101, 201)]
    assert e[1] < 5e-4
    assert 3.5 < e[0] / e[1] < 5.0


def _arc(n: int, alpha: float, theta: float):
    """Sphere at the origin and a filament clamped radially at α e_y, bent into a circular arc of total
    turning angle θ in the yz-plane: r(s) = α e_y + (sin θs e_y + (1 − cos θs) e_z)/θ."""
    s = np.linspace(0.0, 1.0, n)
    r = np.stack([0 * s, alpha + np.sin(theta * s) / theta, (1 - np.cos(theta * s)) / theta], 1)
    t = np.stack([0 * s, np.cos(theta * s), np.sin(theta * s)], 1)
    return r, t


def test_local_limit_for_a_bent_filament_matches_quadrature():
    # Local model with a curved frozen shape (arc, θ = 3π/4, α = 0.3, ε = 0.01): the force-free
    # rotational resistance from the blob code (local drag, no coupling, N = 201, Simpson) against an
    # independent adaptive quadrature (scipy quad) of eq. local, f = (8πμ/−c)(I − tt/2)·v on the fluid,
    # v = U + Ω × r, plus the sphere's 6πμαU and 8πμα³Ω. Tolerance 1e-9 (Simpson's O(h⁴) error).
    from scipy.integrate import quad

    alpha, eps, theta = 0.3, 0.01, 0.75 * math.pi
    xi = 8 * math.pi / -(1 + 2 * math.log(eps))

    def geom(s):
        r = np.array([0.0, alpha + math.sin(theta * s) / theta, (1 - math.cos(theta * s)) / theta])
        t = np.array([0.0, math.cos(theta * s), math.sin(theta * s)])
        return r, t

    def gen(s, k):  # generalised velocity k: U_y, U_z, Ω_x
        r, t = geom(s)
        v = [np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]), np.cross([1.0, 0.0, 0.0], r)][k]
        return r, xi * (v - 0.5 * t * (t @ v))

    def entry(j, k):
        def integrand(s):
            r, f = gen(s, k)
            vj = [np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]), np.cross([1.0, 0.0, 0.0], r)][j]
            return vj @ f  # power pairing: force components, and torque about P for j = 2
        return quad(integrand, 0.0, 1.0, epsabs=1e-14, epsrel=1e-13)[0]

    res = np.array([[entry(j, k) for k in range(3)] for j in range(3)])
    res += np.diag([6 * math.pi * alpha, 6 * math.pi * alpha, 8 * math.pi * alpha**3])
    zeta = res[2, 2] - res[2, :2] @ np.linalg.solve(res[:2, :2], res[:2, 2])
    r, t = _arc(201, alpha, theta)
    body = hydro.sphere_and_filament(np.zeros(3), alpha, r, t, eps)
    got = hydro.rotational_resistance(body, eps, filament="local", coupling=False)
    assert got == pytest.approx(zeta / (8 * math.pi * alpha**3), rel=1e-9)


def test_multiblob_sphere_calibration():
    # Resolved sphere (icosphere shell of blobs, translational drag 6πμα by construction): its rotational
    # drag tends to 8πμα³ as the shell is refined (measured 0.947, 0.984, 0.996 for M = 42, 162, 642;
    # cf. Usabiaga et al. 2016 for such rigid multiblobs). Checks: monotone, within 2 % at M = 162.
    rot = [hydro.multiblob_sphere(0.3, lev)[2] for lev in (1, 2)]
    assert rot[0] < rot[1] < 1.0 and rot[1] > 0.98


# 1 + F (α = 0.3, ε = 0.01, N = 101) with the one-blob sphere, and with resolved spheres of 42, 162, 642
# shell blobs (measured 3.3639; 3.5080, 3.4086, 3.3761).
def test_one_blob_sphere_against_resolved_sphere():
    # The one-blob sphere lacks the sphere's reflections of the filament's flow (RPY error ~ the
    # Batchelor s⁻⁴ term with λ = α/a_f ≫ 1). Check against the resolved sphere: the differences shrink
    # ≈ 3× per refinement (extrapolated limit within ~0.2 % of the one-blob value; M = 642 in the slow
    # test below). Tolerances: the sequence approaches monotonically, M = 162 within 1.5 % (measured 1.33 %).
    one = hydro.rod_drag_factor(0.3, 0.01, 101)
    gaps = [abs(hydro.rod_drag_factor_multiblob(0.3, 0.01, 101, lev) / one - 1.0) for lev in (1, 2)]
    assert gaps[0] > gaps[1] and gaps[1] < 1.5e-2


@pytest.mark.slow
def test_one_blob_sphere_against_finest_resolved_sphere():
    # As above with M = 642 shell blobs (2229 unknowns; a few seconds with one BLAS thread, more when
    # multi-threaded BLAS oversubscribes): rotational drag within 0.5 % of 8πμα³ (measured 0.996) and
    # 1 + F within 0.5 % of the one-blob value (measured 0.36 %), closer than M = 162.
    assert hydro.multiblob_sphere(0.3, 3)[2] > 0.995
    one = hydro.rod_drag_factor(0.3, 0.01, 101)
    gaps = [abs(hydro.rod_drag_factor_multiblob(0.3, 0.01, 101, lev) / one - 1.0) for lev in (2, 3)]
    assert gaps[0] > gaps[1] and gaps[1] < 5e-3


def test_rod_interactions_change_appendix_c():
    # Sign and size of the change at α = 0.3 (ε = 0.01): 1.8025 → 1.8371 (+1.9 %); at α = 0.9:
    # 1.1364 → 1.0893 (−4.1 %); N = 201 is within 4e-4 of those. Bounds: +1.5 % and −3 %.
    assert hydro.rod_critical_field(0.3, 0.01, 201) > rigid_rod.critical_field(0.3, 0.01) * 1.015
    assert hydro.rod_critical_field(0.9, 0.01, 201) < rigid_rod.critical_field(0.9, 0.01) * 0.97


@pytest.mark.parametrize("eps, n", [(1e-2, 101), (1e-2, 201), (1e-3, 201), (1e-4, 101)])
def test_bending_model_problem_implicit_is_stable(eps, n):
    # Linearised clamped–free bending under the blob mobility, backward Euler at the paper's Δt = 5e-3,
    # μ̄ = 635: the paper's local drag and the fully implicit RPY mobility both have spectral radius < 1
    # (measured 0.9983–0.9992 and 0.9894–0.9993).
    assert hydro.bending_amplification(n, eps, 635.0, 5e-3, "local") < 1.0
    assert hydro.bending_amplification(n, eps, 635.0, 5e-3, "implicit") < 1.0


@pytest.mark.parametrize("eps, n, mu_bar, expected_min",
                         [(1e-4, 101, 635.0, 2.0), (1e-2, 401, 100.0, 1.0005)])
def test_bending_model_problem_explicit_remainder_is_unstable(eps, n, mu_bar, expected_min):
    # The splitting "local drag implicit, nonlocal remainder explicit" is not safe: unstable when the
    # blobs are far apart (h/a_f = 89: spectral radius 8.1) and when they overlap strongly at a smaller
    # μ̄ (h/a_f = 0.22, μ̄ = 100: 1.0011). Δt = 5e-3. Bounds below the measured values.
    assert hydro.bending_amplification(n, eps, mu_bar, 5e-3, "split") > expected_min


def test_bad_input_raises_parameter_error():
    with pytest.raises(ParameterError, match="eps"):
        hydro.filament_blob_radius(0.9)
    with pytest.raises(ParameterError, match="alpha"):
        hydro.sphere_with_rod(11, -0.3, 0.01)
    with pytest.raises(ParameterError, match="filament"):
        hydro.rod_drag_factor(0.3, 0.01, 11, filament="sbt")
    with pytest.raises(ParameterError, match="radii"):
        hydro.grand_mobility(np.zeros((2, 3)), np.array([1.0, 0.0]), 1.0)
