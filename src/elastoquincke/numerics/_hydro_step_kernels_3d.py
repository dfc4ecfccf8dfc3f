"""Compiled interaction rows of the 3D stepper with hydrodynamic interactions (``hydro_stepper_3d``).

The 3D counterparts of :mod:`._hydro_step_kernels` (which stays the planar stepper's, unchanged):
:func:`add_filament_rows` adds the filament's nonlocal self-interaction (𝓜_ff W − 𝓛) f of
:class:`~elastoquincke.numerics.hydro_stepper_3d.HydroThreeDStepper` to the PDE rows of the dense step
matrix without forming the filament–filament mobility — for every pair of nodes (i, k) the 3×3 RPY
block f I + g r̂r̂ (Zuk et al. 2014; the scalars of :func:`._hydro_pair_kernels.tt_fg`)
is evaluated once and, being symmetric in (i, k), used for rows i and k on the few nonzeros of the
banded force-density map f; :func:`sphere_rows` gives the sphere's six rows of 𝓜 (translation and
rotation) against the filament blobs' forces in O(N); :func:`rows_times_force` multiplies such rows by
W f. The NumPy product of ``HydroThreeDStepper.add_interactions(..., compiled=False)`` is the
reference (tests/test_hydro_3d.py).
"""

from __future__ import annotations

import math

import numpy as np

from ._hydro_pair_kernels import (
    diagonal_block_3d,
    pair_block_3d,
    rows_times_force,
    rpy_constants,
    rt_h,
    tt_fg,
)
from ._jit import njit

__all__ = ["add_filament_rows", "sphere_rows", "rows_times_force"]  # rows_times_force: shared


@njit
def _scatter3(a, row, col0, factor, m, wk, indptr, indices, data, k):
    """a[row + c, col0 + 3j + b] += factor · wk · m[c, b] · f[k, j] over the nonzeros j of row k of f."""
    for q in range(indptr[k], indptr[k + 1]):
        v = factor * wk * data[q]
        col = col0 + 3 * indices[q]
        for c in range(3):
            for b in range(3):
                a[row + c, col + b] += m[c, b] * v


@njit
def add_filament_rows(a, row0, col0, factor, x, af, mu, w, loc, indptr, indices, data, i0, i1):
    """a[row0 + 3(i − i0) + c, col0 + 3j + b] += factor · [(𝓜_ff W − 𝓛) f]_{(i,c),(j,b)} for the nodes
    i0 ≤ i < i1 (the PDE rows), in place.

    ``x`` (N, 3) the node positions, ``af`` the blob radius, ``mu`` = μ̄/8π, ``w`` (N,) the quadrature
    weights, ``loc`` (N, 3, 3) the local drag blocks 𝓛_i, and (``indptr``, ``indices``, ``data``) the
    CSR arrays of the (N, N) force-density map f (acting on each component alike).
    """
    n = x.shape[0]
    c6, c8, f0 = rpy_constants(mu, af)
    m = np.empty((3, 3))
    for i in range(i0, i1):  # the diagonal block: M_ii w_i − 𝓛_i (g = 0 for r = 0)
        diagonal_block_3d(m, f0, w[i], loc, i)
        _scatter3(a, row0 + 3 * (i - i0), col0, factor, m, 1.0, indptr, indices, data, i)
    e = np.empty(3)
    for i in range(n):
        i_in = i0 <= i < i1
        for k in range(i + 1, n):
            k_in = i0 <= k < i1
            if not (i_in or k_in):
                continue
            pair_block_3d(x, i, k, af, c6, c8, e, m)
            if i_in:  # row i, the force at node k
                _scatter3(a, row0 + 3 * (i - i0), col0, factor, m, w[k], indptr, indices, data, k)
            if k_in:  # row k, the force at node i (the same block: M_ki = M_ik)
                _scatter3(a, row0 + 3 * (k - i0), col0, factor, m, w[i], indptr, indices, data, i)
    return a


@njit
def sphere_rows(xp, alpha, x, af, mu):
    """The sphere's rows of the grand mobility, shape (6, 3N): (U_x, U_y, U_z, Ω_x, Ω_y, Ω_z) of the
    sphere (centre ``xp`` (3,), radius α) per unit (x, y, z) force on each filament blob (``x`` (N, 3),
    radius ``af``); by the symmetry of 𝓜 also the blobs' velocity per unit force and torque on the
    sphere. Rotation: Ω = h F × r̂ = −h [r̂]_× F, r̂ = (x_p − r_j)/|x_p − r_j|."""
    n = x.shape[0]
    c6 = 1.0 / (6.0 * math.pi * mu)
    c8 = 1.0 / (8.0 * math.pi * mu)
    out = np.empty((6, 3 * n))
    e = np.empty(3)
    for j in range(n):
        r2 = 0.0
        for c in range(3):
            e[c] = xp[c] - x[j, c]
            r2 += e[c] * e[c]
        r = math.sqrt(r2)
        f, g = tt_fg(r, alpha, af, c6, c8)
        for c in range(3):
            e[c] = e[c] / r if r > 0.0 else 0.0
        for c in range(3):
            for b in range(3):
                out[c, 3 * j + b] = g * e[c] * e[b] + (f if c == b else 0.0)
        h = rt_h(r, alpha, af, c8)
        # −h [e]_×: rows Ω_x, Ω_y, Ω_z against F_x, F_y, F_z
        out[3, 3 * j] = 0.0
        out[3, 3 * j + 1] = h * e[2]
        out[3, 3 * j + 2] = -h * e[1]
        out[4, 3 * j] = -h * e[2]
        out[4, 3 * j + 1] = 0.0
        out[4, 3 * j + 2] = h * e[0]
        out[5, 3 * j] = h * e[1]
        out[5, 3 * j + 1] = -h * e[0]
        out[5, 3 * j + 2] = 0.0
    return out

