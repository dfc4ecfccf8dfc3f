r"""Hydrodynamic interactions of the sphere and the filament: a Rotne–Prager–Yamakawa blob model.

The paper (§2, eqs. local and force_torque_non) keeps only the local slender-body drag on the filament
and the isolated-sphere drags on the particle. This module builds the validated core of an interacting
alternative (issue 14): a dense, symmetric positive-definite grand mobility for the sphere and the
filament, plus the rigid-body resistances used to validate it. The planar time stepper with these
interactions is :mod:`elastoquincke.numerics.hydro_stepper`.

Units
-----
Lengths are in units of L, velocities of L/τ_s, forces of D/L² and torques of D/L (paper §2.2), so that
the viscosity enters only through μ̄ = 8πμL⁴/(Dτ_s) (eq. barmu): the dimensionless viscosity is

    μ = μ̄ / (8π)                                                    (:func:`viscosity`).

With it the Stokes drag 6πμa U of a sphere of radius a becomes (3/4) a μ̄ U — for a = α this is the
F^{f→p} = 3αμ̄U/4 of eq. force-free-non — and the rotational drag 8πμa³Ω becomes a³μ̄ Ω, i.e.
η̄ = α³μ̄ (eq. bareta). The local filament law (eq. local) reads μ̄ r_t = c (I + r_s r_s)·f with
c = 1 + 2 log ε < 0 (eq. c) and f the force per length of the fluid on the filament.

The model
---------
The sphere is one blob of radius α that translates and rotates; the filament is N blobs at the nodes
s_j = j/(N−1) of its centreline, each of hydrodynamic radius a_f and without rotational degrees of
freedom. Unknowns are the forces F (3 per blob, exerted on the fluid) and the sphere's torque T; the
grand mobility 𝓜 maps them to the blob velocities and the sphere's angular velocity,

    [U_p, U_1 … U_N, Ω_p] = 𝓜 · [F_p, F_1 … F_N, T_p].

The pair blocks are the generalised RPY tensors for spheres of unequal radii, including the overlapping
and the engulfed cases (Zuk, Wajnryb, Mizerski & Szymczak 2014, JFM 741 R5): translation–translation,
rotation–rotation and rotation–translation. 𝓜 is symmetric positive definite for every configuration
(the RPY tensor is the flow of surface-distributed forces averaged over another sphere's surface), so
the resistances 𝓡 = 𝓚ᵀ𝓜⁻¹𝓚 of rigid assemblies are well defined.

Choice of a_f. For blob spacing h ≪ a_f the chain's velocity tends to the RPY line integral
u(s) = ∫ M_RPY(r(s) − r(s'); a_f) f(s') ds' (Maxian & Donev's regularised slender-body theory). For a
straight filament with locally uniform f it gives, away from the ends,

    8πμ u_⊥ = f [4 + ln(s(1−s)/(4a_f²))],   8πμ u_∥ = 2f [2 + ln(s(1−s)/(4a_f²))],

which equal the Keller–Rubinow–Johnson slender-body operator of a cylinder of radius εL,
8πμ u = [ln(4s(1−s)/ε²)(I + tt) + (I − 3tt)]·f, in both directions at once if and only if

    a_f = (e^{3/2}/4) ε   (≈ 1.1204 ε; :data:`BLOB_RADIUS_FACTOR`).

Its leading order in 1/ln(1/ε), 8πμu ≈ ln(1/ε²)(I + tt)·f, is the paper's local drag c(I + tt) up to
O(1) in the logarithm; the blob model adds the O(1) terms, the end effects and the nonlocal coupling.

Local limit
-----------
``filament="local"`` replaces the filament–filament blocks by the paper's local drag (eq. local),
U_j = (−c/(8πμ w_j)) (I + t_j t_j)·F_j with quadrature weights w_j (Simpson for odd N, which integrates
the rigid-rod integrands of Appendix C exactly), and ``coupling=False`` zeroes the sphere–filament
blocks. Together they are the paper's model, so that the rigid-rod resistance reproduces
:func:`elastoquincke.theory.rigid_rod.drag_factor` to round-off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg import cho_factor, cho_solve

from ..params import ParameterError

__all__ = [
    "BLOB_RADIUS_FACTOR",
    "FILAMENT_MODELS",
    "viscosity",
    "filament_blob_radius",
    "rpy_translation",
    "rpy_rotation",
    "rpy_rotation_translation",
    "grand_mobility",
    "quadrature_weights",
    "BlobBody",
    "straight_filament",
    "sphere_and_filament",
    "sphere_with_rod",
    "rotational_resistance",
    "body_mobility",
    "rigid_resistance",
    "filament_resistances",
    "rod_drag_factor",
    "rod_critical_field",
    "icosphere",
    "multiblob_sphere",
    "rod_drag_factor_multiblob",
    "BENDING_SCHEMES",
    "bending_amplification",
]

#: a_f / ε that makes the RPY line integral equal the slender-body operator of a cylinder of radius εL.
BLOB_RADIUS_FACTOR = math.exp(1.5) / 4.0

#: Filament–filament hydrodynamics: "rpy" (blobs, nonlocal) or "local" (the paper's eq. local).
FILAMENT_MODELS = ("rpy", "local")


def viscosity(mu_bar: float) -> float:
    """Dimensionless viscosity μ = μ̄/(8π) in units of L, τ_s and D (eq. barmu)."""
    return float(mu_bar) / (8.0 * math.pi)


def filament_blob_radius(eps: float) -> float:
    """Hydrodynamic radius a_f = (e^{3/2}/4) ε of a filament blob (see the module docstring)."""
    if not (0.0 < eps < math.exp(-0.5)):
        raise ParameterError(f"eps (filament slenderness) must be in (0, exp(-1/2)), got {eps!r}")
    return BLOB_RADIUS_FACTOR * eps


def _scalars_tt(r, ai, aj, mu):
    """Coefficients (f, g) of M_tt = f I + g r̂r̂ (Zuk et al. 2014, eqs. for μ^tt)."""
    big, small = np.maximum(ai, aj), np.minimum(ai, aj)
    f = np.empty_like(r)
    g = np.empty_like(r)
    far = r > ai + aj
    inside = r <= big - small
    over = ~far & ~inside
    rf, s2 = r[far], ai[far] ** 2 + aj[far] ** 2
    f[far] = (1.0 + s2 / (3.0 * rf**2)) / (8.0 * np.pi * mu * rf)
    g[far] = (1.0 - s2 / rf**2) / (8.0 * np.pi * mu * rf)
    ro, p, q = r[over], ai[over], aj[over]
    pref = 1.0 / (6.0 * np.pi * mu * p * q * 32.0 * ro**3)
    f[over] = pref * (16.0 * ro**3 * (p + q) - ((p - q) ** 2 + 3.0 * ro**2) ** 2)
    g[over] = pref * 3.0 * ((p - q) ** 2 - ro**2) ** 2
    f[inside] = 1.0 / (6.0 * np.pi * mu * big[inside])
    g[inside] = 0.0
    return f, g


def _scalars_rr(r, ai, aj, mu):
    """Coefficients (f, g) of M_rr = f I + g r̂r̂ (Zuk et al. 2014, eqs. for μ^rr)."""
    big, small = np.maximum(ai, aj), np.minimum(ai, aj)
    f = np.empty_like(r)
    g = np.empty_like(r)
    far = r > ai + aj
    inside = r <= big - small
    over = ~far & ~inside
    rf = r[far]
    f[far] = -1.0 / (16.0 * np.pi * mu * rf**3)
    g[far] = 3.0 / (16.0 * np.pi * mu * rf**3)
    ro, p, q = r[over], ai[over], aj[over]
    pref = 1.0 / (8.0 * np.pi * mu * p**3 * q**3 * 64.0 * ro**3)
    f[over] = pref * (5.0 * ro**6 - 27.0 * ro**4 * (p**2 + q**2) + 32.0 * ro**3 * (p**3 + q**3)
                      - 9.0 * ro**2 * (p**2 - q**2) ** 2 - (p - q) ** 4 * (p**2 + 4.0 * p * q + q**2))
    g[over] = pref * 3.0 * ((p - q) ** 2 - ro**2) ** 2 * (p**2 + 4.0 * p * q + q**2 - ro**2)
    f[inside] = 1.0 / (8.0 * np.pi * mu * big[inside] ** 3)
    g[inside] = 0.0
    return f, g


def _scalar_rt(r, ai, aj, mu):
    """h(r) with Ω_i = h F_j × r̂_ij for a force F_j on blob j (Zuk et al. 2014, μ^rt; ai is blob i)."""
    h = np.zeros_like(r)
    far = r > ai + aj
    over = ~far & (r > np.abs(ai - aj))
    own = (r <= ai - aj) & (r > 0.0)  # j engulfed by i: Ω_i = (x_j − x_i) × F_j / (8πμ a_i³)
    h[far] = 1.0 / (8.0 * np.pi * mu * r[far] ** 2)
    ro, p, q = r[over], ai[over], aj[over]
    h[over] = ((p - q + ro) ** 2 * (q**2 + 2.0 * q * (p + ro) - 3.0 * (p - ro) ** 2)
               / (16.0 * np.pi * mu * p**3 * q * 8.0 * ro**2))
    h[own] = r[own] / (8.0 * np.pi * mu * ai[own] ** 3)
    return h  # zero when i is engulfed by j: the flow inside j is a rigid translation


def _tensor(f, g, e):
    eye = np.eye(3)
    return f[..., None, None] * eye + g[..., None, None] * e[..., :, None] * e[..., None, :]


def _tensor_flat(f, g, e):
    """f I + g r̂r̂ for every pair, written straight into the (3n, 3m) matrix layout."""
    n, m = f.shape
    out = np.empty((n, 3, m, 3))
    for k in range(3):
        gk = g * e[..., k]
        for l in range(3):  # noqa: E741
            out[:, k, :, l] = gk * e[..., l]
        out[:, k, :, k] += f
    return out.reshape(3 * n, 3 * m)


def _cross_matrix(v):
    """[v]_× with [v]_× w = v × w, for v of shape (..., 3)."""
    z = np.zeros(v.shape[:-1])
    return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1),
                     np.stack([v[..., 2], z, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


def _check(x, a, mu):
    x = np.asarray(x, dtype=float)
    a = np.asarray(a, dtype=float)
    if x.ndim != 2 or x.shape[1] != 3 or a.shape != (x.shape[0],):
        raise ParameterError(f"positions must have shape (n, 3) and radii (n,), got {x.shape}, {a.shape}")
    if not np.all(a > 0.0):
        raise ParameterError(f"blob radii must be > 0, got min {a.min()!r}")
    if not mu > 0.0:
        raise ParameterError(f"mu (viscosity) must be > 0, got {mu!r}")
    return x, a


def _geometry(x, a, mu, rows=None, cols=None):
    x, a = _check(x, a, mu)
    xi = x if rows is None else x[rows]
    xj = x if cols is None else x[cols]
    d = xi[:, None, :] - xj[None, :, :]  # d[i, j] = x_i − x_j
    r = np.sqrt(np.einsum("ijk,ijk->ij", d, d))
    e = np.divide(d, r[..., None], out=np.zeros_like(d), where=r[..., None] > 0.0)
    ai = np.broadcast_to((a if rows is None else a[rows])[:, None], r.shape)
    aj = np.broadcast_to((a if cols is None else a[cols])[None, :], r.shape)
    return r, e, ai, aj


def rpy_translation(x, a, mu: float, rows=None) -> np.ndarray:
    """Translation–translation blocks, shape (m, n, 3, 3) for the blobs ``rows`` (default all):
    U_i = Σ_j M[i, j]·F_j (self: I/(6πμa_i))."""
    r, e, ai, aj = _geometry(x, a, mu, rows, None)
    return _tensor(*_scalars_tt(r, ai, aj, mu), e)


def rpy_rotation(x, a, mu: float, rows=None) -> np.ndarray:
    """Rotation–rotation blocks, shape (m, m, 3, 3) for the blobs ``rows`` (default all):
    Ω_i = Σ_j M[i, j]·T_j (self: I/(8πμa_i³))."""
    r, e, ai, aj = _geometry(x, a, mu, rows, rows)
    return _tensor(*_scalars_rr(r, ai, aj, mu), e)


def rpy_rotation_translation(x, a, mu: float, rows=None) -> np.ndarray:
    """Rotation–translation blocks, shape (m, n, 3, 3): Ω_i = Σ_j M[i, j]·F_j for i in ``rows``
    (default all); far field Ω_i = F_j × r̂_ij /(8πμr²), r̂_ij = (x_i − x_j)/r. The
    translation–rotation blocks (velocity from a torque) are the transposes, M_tr[j, i] = M[i, j]ᵀ."""
    r, e, ai, aj = _geometry(x, a, mu, rows, None)
    h = _scalar_rt(r, ai, aj, mu)
    return -h[..., None, None] * _cross_matrix(e)  # F × r̂ = −[r̂]_× F


def _assemble(blocks: np.ndarray) -> np.ndarray:
    n, m = blocks.shape[0], blocks.shape[1]
    return blocks.transpose(0, 2, 1, 3).reshape(3 * n, 3 * m)


def grand_mobility(x, a, mu: float, rotating=None, *, compiled: bool | None = None) -> np.ndarray:
    """Dense RPY grand mobility for blobs at ``x`` (n, 3) with radii ``a`` (n,).

    ``rotating`` lists the blobs that carry a torque and an angular velocity (default: all). Unknowns
    are ordered [F_1 … F_n, T_k for k in rotating]; the matrix is symmetric positive definite.
    ``compiled`` assembles the translation blocks with the numba kernel (same numbers to round-off as
    the NumPy reference, ``compiled=False``); default: the kernel unless numba's JIT is disabled.
    """
    x, a = _check(x, a, mu)
    n = x.shape[0]
    rot = np.arange(n) if rotating is None else np.asarray(rotating, dtype=int).reshape(-1)
    if compiled is None:
        from ..numerics._jit import COMPILED as compiled
    if compiled:
        from ._hydro_kernels import rpy_tt_matrix

        mtt = rpy_tt_matrix(np.ascontiguousarray(x), np.ascontiguousarray(a), float(mu))
    else:
        r, e, ai, aj = _geometry(x, a, mu)
        mtt = _tensor_flat(*_scalars_tt(r, ai, aj, mu), e)
    if rot.size == 0:
        return mtt
    mrt = _assemble(rpy_rotation_translation(x, a, mu, rows=rot))
    mrr = _assemble(rpy_rotation(x, a, mu, rows=rot))
    return np.block([[mtt, mrt.T], [mrt, mrr]])


def quadrature_weights(n: int) -> np.ndarray:
    """Composite Simpson weights on n equispaced nodes of [0, 1] (n odd; trapezoid for n even)."""
    if n < 3:
        raise ParameterError(f"n (filament blobs) must be >= 3, got {n!r}")
    h = 1.0 / (n - 1)
    if n % 2 == 0:
        w = np.full(n, h)
        w[[0, -1]] = h / 2.0
        return w
    w = np.where(np.arange(n) % 2 == 1, 4.0, 2.0) * h / 3.0
    w[[0, -1]] = h / 3.0
    return w


@dataclass(frozen=True)
class BlobBody:
    """Blob geometry of a sphere (optional, blob 0) and a filament (the rest).

    ``x`` (n, 3) positions, ``a`` (n,) radii, ``tangents`` (N, 3) unit tangents r_s of the filament
    blobs, ``weights`` (N,) their quadrature weights, ``has_sphere`` whether blob 0 is the sphere.
    """

    x: np.ndarray
    a: np.ndarray
    tangents: np.ndarray
    weights: np.ndarray
    has_sphere: bool


def _blob_radius(eps: float, blob_radius: float | None) -> float:
    if blob_radius is None:
        return filament_blob_radius(eps)
    if not blob_radius > 0.0:
        raise ParameterError(f"blob_radius (filament blob radius / L) must be > 0, got {blob_radius!r}")
    return float(blob_radius)


def straight_filament(n: int, eps: float, axis=(0.0, 1.0, 0.0), *, blob_radius: float | None = None
                      ) -> BlobBody:
    """A straight filament of unit length centred at the origin along ``axis``, as n blobs of radius
    ``blob_radius`` (default :func:`filament_blob_radius`)."""
    t = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    s = np.linspace(-0.5, 0.5, n)
    return BlobBody(s[:, None] * t, np.full(n, _blob_radius(eps, blob_radius)), np.tile(t, (n, 1)),
                    quadrature_weights(n), False)


def sphere_and_filament(x_p, alpha: float, r, r_s, eps: float, *, blob_radius: float | None = None
                        ) -> BlobBody:
    """Blob geometry of the sphere (centre ``x_p``, radius α) and a filament given by its N centreline
    nodes ``r`` (N, 3) at s_j = j/(N−1) and unit tangents ``r_s`` (N, 3) — e.g. a simulation state."""
    if not alpha > 0.0:
        raise ParameterError(f"alpha (sphere radius / filament length) must be > 0, got {alpha!r}")
    r = np.asarray(r, dtype=float)
    r_s = np.asarray(r_s, dtype=float)
    if r.ndim != 2 or r.shape[1] != 3 or r_s.shape != r.shape:
        raise ParameterError(f"r and r_s (filament nodes, tangents) must both have shape (N, 3), got "
                             f"{r.shape}, {r_s.shape}")
    n = r.shape[0]
    x = np.vstack([np.asarray(x_p, dtype=float).reshape(1, 3), r])
    a = np.concatenate([[alpha], np.full(n, _blob_radius(eps, blob_radius))])
    return BlobBody(x, a, r_s, quadrature_weights(n), True)


def sphere_with_rod(n: int, alpha: float, eps: float, *, blob_radius: float | None = None) -> BlobBody:
    """The rigid limit of Appendix C: a sphere of radius α at the origin and a straight filament
    clamped radially along +e_y from the surface, r(s) = (α + s) e_y, s ∈ [0, 1]."""
    if not alpha > 0.0:
        raise ParameterError(f"alpha (sphere radius / filament length) must be > 0, got {alpha!r}")
    s = np.linspace(0.0, 1.0, n)
    t = np.array([0.0, 1.0, 0.0])
    return sphere_and_filament(np.zeros(3), alpha, (alpha + s)[:, None] * t, np.tile(t, (n, 1)), eps,
                               blob_radius=blob_radius)


def body_mobility(body: BlobBody, mu: float, eps: float, *, filament: str = "rpy",
                  coupling: bool = True) -> np.ndarray:
    """Grand mobility of ``body``: unknowns [F_blobs…, T_sphere] (T only when there is a sphere).

    ``filament="local"`` uses the paper's local drag for the filament–filament blocks; ``coupling=False``
    zeroes the sphere–filament blocks (translation and rotation). Both together: the paper's model.
    """
    if filament not in FILAMENT_MODELS:
        raise ParameterError(f"filament (hydrodynamics) must be one of {FILAMENT_MODELS}, got {filament!r}")
    rot = [0] if body.has_sphere else []
    m = grand_mobility(body.x, body.a, mu, rotating=rot)
    k = 1 if body.has_sphere else 0
    nb = body.x.shape[0]
    fil = slice(3 * k, 3 * nb)
    if filament == "local":
        c = 1.0 + 2.0 * math.log(eps)
        t = body.tangents
        blocks = (-c / (8.0 * np.pi * mu * body.weights))[:, None, None] * (
            np.eye(3) + t[:, :, None] * t[:, None, :])
        loc = np.zeros((nb - k, nb - k, 3, 3))
        loc[np.arange(nb - k), np.arange(nb - k)] = blocks
        m[fil, fil] = _assemble(loc)
    if body.has_sphere and not coupling:
        sph = np.r_[0:3, 3 * nb:3 * nb + 3]
        m[np.ix_(sph, np.arange(3, 3 * nb))] = 0.0
        m[np.ix_(np.arange(3, 3 * nb), sph)] = 0.0
    return m


def _rigid_map(body: BlobBody, centre) -> np.ndarray:
    """𝓚: rigid motion (U, Ω) about ``centre`` → blob velocities (and the sphere's Ω)."""
    nb = body.x.shape[0]
    rows = 3 * nb + (3 if body.has_sphere else 0)
    k = np.zeros((rows, 6))
    arm = body.x - np.asarray(centre, dtype=float)
    for i in range(nb):
        k[3 * i:3 * i + 3, :3] = np.eye(3)
        k[3 * i:3 * i + 3, 3:] = -_cross_matrix(arm[i])  # Ω × arm = −[arm]_× Ω
    if body.has_sphere:
        k[3 * nb:, 3:] = np.eye(3)
    return k


def rigid_resistance(mobility: np.ndarray, body: BlobBody, centre=(0.0, 0.0, 0.0)) -> np.ndarray:
    """6×6 resistance 𝓡 = 𝓚ᵀ𝓜⁻¹𝓚 of the rigid assembly: [F; T about centre] = 𝓡 [U; Ω] (forces and
    torques exerted on the fluid). Raises ParameterError if 𝓜 is not positive definite."""
    k = _rigid_map(body, centre)
    try:
        fac = cho_factor(mobility)
    except np.linalg.LinAlgError as err:
        raise ParameterError("mobility (grand mobility matrix) must be positive definite; it is not "
                             "for this configuration and model") from err
    r = k.T @ cho_solve(fac, k)
    return 0.5 * (r + r.T)


def filament_resistances(n: int, eps: float, mu: float = 1.0, *, filament: str = "rpy",
                         method: str = "toeplitz", blob_radius: float | None = None):
    """(ξ_∥, ξ_⊥, ξ_rot) of a straight rigid filament of unit length: force along and across per unit
    velocity, and torque about its centre per unit angular velocity (across the axis).

    ``method="dense"`` solves the full 3n×3n grand mobility (:func:`rigid_resistance`);
    ``method="toeplitz"`` (RPY only) uses that for equispaced collinear blobs the along- and
    across-axis problems decouple into two scalar symmetric Toeplitz systems, M_∥(|i−j|h) and
    M_⊥(|i−j|h), solved by Levinson recursion in O(n²) — the same numbers to round-off.
    """
    if method not in ("toeplitz", "dense"):
        raise ParameterError(f"method must be 'toeplitz' or 'dense', got {method!r}")
    if method == "dense" or filament == "local":
        body = straight_filament(n, eps, blob_radius=blob_radius)
        r = rigid_resistance(body_mobility(body, mu, eps, filament=filament), body)
        return r[1, 1], r[0, 0], r[3, 3]
    if n < 3:
        raise ParameterError(f"n (filament blobs) must be >= 3, got {n!r}")
    from scipy.linalg import solve_toeplitz

    a = _blob_radius(eps, blob_radius)
    s = np.linspace(-0.5, 0.5, n)
    r = s - s[0]
    aa = np.full(n, a)
    f, g = _scalars_tt(r, aa, aa, mu)
    one = np.ones(n)
    xi_par = one @ solve_toeplitz(f + g, one)
    xi_perp = one @ solve_toeplitz(f, one)
    xi_rot = s @ solve_toeplitz(f, s)
    return float(xi_par), float(xi_perp), float(xi_rot)


def rotational_resistance(body: BlobBody, eps: float, *, filament: str = "rpy", coupling: bool = True,
                          axis=(1.0, 0.0, 0.0)) -> float:
    """Force-free rotational resistance of the rigid sphere + frozen filament ``body`` about the sphere
    centre, ζ = R_ΩΩ − R_ΩU R_UU⁻¹ R_UΩ for rotation about ``axis`` (the assembly translates freely and
    only that rotation is imposed), over the lone sphere's 8πμα³."""
    if not body.has_sphere:
        raise ParameterError("body (blob geometry) must contain the sphere as blob 0")
    mu = 1.0
    n = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    r = rigid_resistance(body_mobility(body, mu, eps, filament=filament, coupling=coupling), body,
                         centre=body.x[0])
    ruu, ruo, roo = r[:3, :3], r[:3, 3:] @ n, n @ r[3:, 3:] @ n
    zeta = roo - ruo @ np.linalg.solve(ruu, ruo)
    return float(zeta / (8.0 * np.pi * mu * body.a[0] ** 3))


def rod_drag_factor(alpha: float, eps: float, n: int, *, filament: str = "rpy",
                    coupling: bool = True, blob_radius: float | None = None) -> float:
    """1 + F with interactions: the force-free rotational resistance about the sphere centre P of the
    sphere + radial rigid rod (:func:`rotational_resistance` about e_x) over 8πμα³.

    With ``filament="local", coupling=False`` this is 1 + F of Appendix C
    (:func:`elastoquincke.theory.rigid_rod.drag_factor`) to round-off for odd n.
    """
    body = sphere_with_rod(n, alpha, eps, blob_radius=blob_radius)
    return rotational_resistance(body, eps, filament=filament, coupling=coupling)


def rod_critical_field(alpha: float, eps: float = 0.01, n: int = 201, **model) -> float:
    """Ē_cri^rod = √(1 + F) (Appendix C) from the blob model's rotational resistance."""
    return math.sqrt(rod_drag_factor(alpha, eps, n, **model))


def _midpoint(verts: list, mids: dict, i: int, j: int) -> int:
    key = (min(i, j), max(i, j))
    if key not in mids:
        m = verts[i] + verts[j]
        verts.append(m / np.linalg.norm(m))
        mids[key] = len(verts) - 1
    return mids[key]


def icosphere(levels: int) -> np.ndarray:
    """Vertices of the icosahedron refined ``levels`` times (edge midpoints projected on the unit
    sphere): 12, 42, 162, 642, … points, shape (M, 3)."""
    if not (isinstance(levels, int) and 0 <= levels <= 5):
        raise ParameterError(f"levels (icosphere refinements) must be an integer in [0, 5], got {levels!r}")
    p = (1.0 + math.sqrt(5.0)) / 2.0
    verts = [np.array(v, float) / math.hypot(1.0, p) for v in
             [(-1, p, 0), (1, p, 0), (-1, -p, 0), (1, -p, 0), (0, -1, p), (0, 1, p), (0, -1, -p),
              (0, 1, -p), (p, 0, -1), (p, 0, 1), (-p, 0, -1), (-p, 0, 1)]]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
             (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(levels):
        mids: dict[tuple[int, int], int] = {}
        new = []
        for a, b, c in faces:
            ab, bc, ca = (_midpoint(verts, mids, i, j) for i, j in ((a, b), (b, c), (c, a)))
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    return np.array(verts)


@lru_cache(maxsize=8)
def _unit_shell(levels: int):
    """Icosphere shell with blob radius half the smallest vertex spacing; its translational hydrodynamic
    radius and rotational drag (μ = 1, unit shell), computed once per refinement level."""
    x = icosphere(levels)
    d = np.linalg.norm(x[:, None] - x[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    ab = 0.5 * d.min()
    body = BlobBody(x, np.full(len(x), ab), np.zeros((0, 3)), np.zeros(0), False)
    r = rigid_resistance(grand_mobility(x, body.a, 1.0, rotating=[]), body)
    return x, float(ab), float(r[0, 0] / (6.0 * math.pi)), float(r[3, 3])


def multiblob_sphere(alpha: float, levels: int = 3):
    """A rigid sphere resolved by blobs on a shell (a check of the one-blob sphere): icosphere vertices,
    blob radius half the smallest vertex spacing, the shell scaled so that its translational drag is
    exactly 6πμα. Returns (positions (M, 3), blob radius, rotational drag / (8πμα³))."""
    if not alpha > 0.0:
        raise ParameterError(f"alpha (sphere radius / filament length) must be > 0, got {alpha!r}")
    x, ab, r_h, rot = _unit_shell(levels)
    scale = alpha / r_h
    return x * scale, ab * scale, rot * scale**3 / (8.0 * math.pi * alpha**3)


def rod_drag_factor_multiblob(alpha: float, eps: float, n: int, levels: int = 3) -> float:
    """1 + F of :func:`rod_drag_factor` with the sphere resolved by :func:`multiblob_sphere` (no-slip on
    its surface up to the blob spacing, all sphere–filament reflections included), normalised by that
    shell's own rotational drag. Converges to within ~0.2 % of the one-blob value (docs/hydrodynamics)."""
    xs, ab, rot = multiblob_sphere(alpha, levels)
    rod = sphere_with_rod(n, alpha, eps)
    x = np.vstack([xs, rod.x[1:]])
    a = np.concatenate([np.full(len(xs), ab), rod.a[1:]])
    whole = BlobBody(x, a, np.zeros((0, 3)), np.zeros(0), False)
    r = rigid_resistance(grand_mobility(x, a, 1.0, rotating=[]), whole)
    zeta = r[3, 3] - r[:3, 3] @ np.linalg.solve(r[:3, :3], r[:3, 3])
    return float(zeta / (8.0 * math.pi * alpha**3 * rot))


#: Time schemes of the linear model problem of :func:`bending_amplification`.
BENDING_SCHEMES = ("local", "split", "implicit")


def bending_amplification(n: int, eps: float, mu_bar: float, dt: float, scheme: str = "implicit") -> float:
    """Spectral radius of one backward-Euler step of a model problem for the stepper design: small
    transverse deflections y(s) of a straight filament, clamped at s = 0 (y = y_s = 0) and free at
    s = 1 (y_ss = y_sss = 0), tension-free, moving under its bending force alone, y_t = −𝓜_⊥ W D⁴ y
    (eq. fila_pos linearised; W the quadrature weights, D⁴ the second-order stencils of
    :mod:`elastoquincke.numerics.fd`, 𝓜_⊥ the across-axis blob mobility in units μ = μ̄/8π).

    ``scheme``: ``"local"`` the paper's drag, implicit; ``"implicit"`` the RPY mobility, implicit;
    ``"split"`` the local part implicit and the nonlocal remainder 𝓜 − 𝓜_local explicit. A value > 1
    means the scheme is unstable at this Δt.
    """
    from ..numerics.fd import Grid

    if scheme not in BENDING_SCHEMES:
        raise ParameterError(f"scheme must be one of {BENDING_SCHEMES}, got {scheme!r}")
    if not (mu_bar > 0.0 and dt > 0.0):
        raise ParameterError(f"mu_bar and dt must be > 0, got {mu_bar!r}, {dt!r}")
    grid = Grid(n)
    d = [None] + [getattr(grid, f"d{k}").matrix().toarray() for k in (1, 2, 3, 4)]
    mu = viscosity(mu_bar)
    w = quadrature_weights(n)
    m_loc = np.diag(-(1.0 + 2.0 * math.log(eps)) / (8.0 * math.pi * mu * w))
    if scheme == "local":
        m_imp, m_exp = m_loc, np.zeros_like(m_loc)
    else:
        a = np.full((n, n), filament_blob_radius(eps))
        m_rpy, _ = _scalars_tt(np.abs(grid.s[:, None] - grid.s[None, :]), a, a, mu)
        m_imp, m_exp = (m_rpy, np.zeros_like(m_rpy)) if scheme == "implicit" else (m_loc, m_rpy - m_loc)
    k = w[:, None] * d[4]
    inner = np.arange(2, n - 2)
    bc = np.vstack([np.eye(n)[0], d[1][0], d[2][-1], d[3][-1]])
    lhs = np.vstack([(np.eye(n) + dt * m_imp @ k)[inner], bc])
    rhs = np.vstack([(np.eye(n) - dt * m_exp @ k)[inner], np.zeros((4, n))])
    return float(np.abs(np.linalg.eigvals(np.linalg.solve(lhs, rhs))).max())
