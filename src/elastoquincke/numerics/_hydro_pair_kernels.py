"""Compiled pieces shared by the interaction kernels (``_hydro_step_kernels``, ``_hydro_step_kernels_3d``,
``_hydro_bdf2_kernels``, ``_hydro_bdf2_kernels_3d``).

:func:`tt_fg` and :func:`rt_h` are the scalars of the RPY translation–translation block f I + g r̂r̂ and
of the rotation–translation coupling (Zuk et al. 2014; the formulas of
:func:`elastoquincke.physics._hydro_kernels.rpy_tt_matrix` and
:func:`elastoquincke.physics.hydro._scalar_rt`); :func:`pair_block_2d` / :func:`pair_block_3d` the
symmetric block of two filament blobs (planar (y, z) and 3D), :func:`diagonal_block_3d` the 3D
self block M_ii w_i − 𝓛_i, :func:`rpy_constants` the constants every pair pass starts from, and
:func:`rows_times_force` the product of mobility rows with W f (planar and 3D alike).

numba's on-disk cache of a kernel module does not track callees in other modules: after changing a
function here, delete the cache files (``__pycache__/*.nbi``, ``*.nbc``) of the ``_hydro_*kernels*``
modules.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import njit


@njit
def tt_fg(r, p, q, c6, c8):
    """(f, g) of the translation–translation RPY block f I + g r̂r̂ of blobs of radii p, q at distance r
    (far, overlapping and engulfed cases; c6 = 1/(6πμ), c8 = 1/(8πμ))."""
    big = max(p, q)
    small = min(p, q)
    if r > p + q:
        s2 = p * p + q * q
        return c8 * (1.0 + s2 / (3.0 * r * r)) / r, c8 * (1.0 - s2 / (r * r)) / r
    if r <= big - small:
        return c6 / big, 0.0
    pref = c6 / (p * q * 32.0 * r**3)
    return (pref * (16.0 * r**3 * (p + q) - ((p - q) ** 2 + 3.0 * r * r) ** 2),
            pref * 3.0 * ((p - q) ** 2 - r * r) ** 2)


@njit
def rt_h(r, p, q, c8):
    """h(r) with Ω_i = h F_j × r̂_ij for a force F_j on blob j, p = a_i, q = a_j (Zuk et al. 2014, μ^rt;
    the formulas of :func:`elastoquincke.physics.hydro._scalar_rt`)."""
    if r > p + q:
        return c8 / (r * r)
    if r > abs(p - q):
        return ((p - q + r) ** 2 * (q * q + 2.0 * q * (p + r) - 3.0 * (p - r) ** 2)
                * c8 / (2.0 * p**3 * q * 8.0 * r * r))
    if r <= p - q and r > 0.0:
        return r * c8 / p**3
    return 0.0


@njit
def rpy_constants(mu, af):
    """(c6, c8, f0): c6 = 1/(6πμ), c8 = 1/(8πμ) and the self mobility f0 of a blob of radius ``af``."""
    c6 = 1.0 / (6.0 * math.pi * mu)
    c8 = 1.0 / (8.0 * math.pi * mu)
    f0, _ = tt_fg(0.0, af, af, c6, c8)
    return c6, c8, f0


@njit
def unit_2d(d0, d1):
    """(r, e0, e1): the length of the planar separation (d0, d1) and its unit vector (0 at r = 0)."""
    r = math.sqrt(d0 * d0 + d1 * d1)
    if r > 0.0:
        return r, d0 / r, d1 / r
    return r, 0.0, 0.0


@njit
def pair_block_2d(y, i, k, af, c6, c8):
    """(m00, m01, m11) of the symmetric (y, z) RPY block of the blobs (radius ``af``) at nodes i, k of
    ``y`` (N, 2)."""
    r, e0, e1 = unit_2d(y[i, 0] - y[k, 0], y[i, 1] - y[k, 1])
    f, g = tt_fg(r, af, af, c6, c8)
    return f + g * e0 * e0, g * e0 * e1, f + g * e1 * e1


@njit
def pair_block_3d(x, i, k, af, c6, c8, e, m):
    """The symmetric 3×3 RPY block f I + g r̂r̂ of the blobs (radius ``af``) at nodes i, k of ``x``
    (N, 3), written into ``m`` (``e`` (3,) scratch for r̂)."""
    r2 = 0.0
    for c in range(3):
        e[c] = x[i, c] - x[k, c]
        r2 += e[c] * e[c]
    r = math.sqrt(r2)
    f, g = tt_fg(r, af, af, c6, c8)
    for c in range(3):
        e[c] = e[c] / r if r > 0.0 else 0.0
    for c in range(3):
        for b in range(3):
            m[c, b] = g * e[c] * e[b]
        m[c, c] += f


@njit
def diagonal_block_3d(m, f0, wi, loc, i):
    """The 3D self block M_ii w_i − 𝓛_i of node i (g = 0 at r = 0), written into ``m``."""
    for c in range(3):
        for b in range(3):
            m[c, b] = (f0 * wi if c == b else 0.0) - loc[i, c, b]


@njit
def rows_times_force(rows, w, indptr, indices, data):
    """``rows`` (q, dN) · W · f as a map of r^{k+1}, d = 2 (planar) or 3 components per node:
    out[p, dj + b] = Σ_k rows[p, dk + b] w_k f[k, j]."""
    q = rows.shape[0]
    n = w.shape[0]
    dim = rows.shape[1] // n
    out = np.zeros((q, dim * n))
    for k in range(n):
        for m in range(indptr[k], indptr[k + 1]):
            j = indices[m]
            v = w[k] * data[m]
            for p in range(q):
                for b in range(dim):
                    out[p, dim * j + b] += rows[p, dim * k + b] * v
    return out
