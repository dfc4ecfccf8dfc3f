"""Compiled interaction rows of the planar stepper with hydrodynamic interactions (``hydro_stepper``).

:func:`add_filament_rows` adds the filament's nonlocal self-interaction, the velocity
(𝓜_ff W − 𝓛) f of :class:`~elastoquincke.numerics.hydro_stepper.HydroPaperStepper`, to the PDE rows of
the dense step matrix, without ever forming the filament–filament mobility: for every pair of nodes
(i, k) it evaluates the 2×2 RPY block (the (y, z) components of f I + g r̂r̂, Zuk et al. 2014; the
same formulas as :func:`elastoquincke.physics._hydro_kernels.rpy_tt_matrix`), and, because the block is
symmetric in (i, k), uses it for both rows i and k; each block multiplies the few nonzeros of rows k
(and i) of the banded force-density map f. The cost is O(N²) with a small constant and no O(N²)
temporary. The NumPy product in ``HydroPaperStepper.add_interactions(..., compiled=False)`` is the
reference: the two agree to round-off (tests/test_hydro_stepper.py). The RPY scalars, the pair block
and :func:`rows_times_force` are the shared ones of :mod:`._hydro_pair_kernels` (numba's on-disk cache
of this module does not track them: if they change, delete this module's cache files).
"""

from __future__ import annotations

import math

import numpy as np

from ._hydro_pair_kernels import pair_block_2d, rows_times_force, rpy_constants, rt_h, tt_fg, unit_2d
from ._jit import njit

__all__ = ["add_filament_rows", "sphere_rows", "rows_times_force"]  # rows_times_force: shared


@njit
def _scatter(a, row, col0, factor, b00, b01, b10, b11, indptr, indices, data, k):
    """a[row + c, col0 + 2j + b] += factor · B[c, b] · f[k, j] over the nonzeros j of row k of f."""
    for m in range(indptr[k], indptr[k + 1]):
        v = factor * data[m]
        col = col0 + 2 * indices[m]
        a[row, col] += b00 * v
        a[row, col + 1] += b01 * v
        a[row + 1, col] += b10 * v
        a[row + 1, col + 1] += b11 * v


@njit
def add_filament_rows(a, row0, col0, factor, y, af, mu, w, loc, indptr, indices, data, i0, i1):
    """a[row0 + 2(i − i0) + c, col0 + 2j + b] += factor · [(𝓜_ff W − 𝓛) f]_{(i,c),(j,b)} for the nodes
    i0 ≤ i < i1 (the PDE rows), in place.

    ``y`` (N, 2) the node positions (y, z), ``af`` the blob radius, ``mu`` = μ̄/8π, ``w`` (N,) the
    quadrature weights, ``loc`` (N, 2, 2) the local drag blocks 𝓛_i, and (``indptr``, ``indices``,
    ``data``) the CSR arrays of the (N, N) force-density map f (acting on each component alike).
    """
    n = y.shape[0]
    c6, c8, f0 = rpy_constants(mu, af)
    for i in range(i0, i1):  # the diagonal block: M_ii w_i − 𝓛_i (g = 0 for r = 0)
        row = row0 + 2 * (i - i0)
        _scatter(a, row, col0, factor, f0 * w[i] - loc[i, 0, 0], -loc[i, 0, 1], -loc[i, 1, 0],
                 f0 * w[i] - loc[i, 1, 1], indptr, indices, data, i)
    for i in range(n):
        i_in = i0 <= i < i1
        for k in range(i + 1, n):
            k_in = i0 <= k < i1
            if not (i_in or k_in):
                continue
            m00, m01, m11 = pair_block_2d(y, i, k, af, c6, c8)
            if i_in:  # row i, the force at node k
                _scatter(a, row0 + 2 * (i - i0), col0, factor, m00 * w[k], m01 * w[k], m01 * w[k],
                         m11 * w[k], indptr, indices, data, k)
            if k_in:  # row k, the force at node i (the same block: M_ki = M_ik)
                _scatter(a, row0 + 2 * (k - i0), col0, factor, m00 * w[i], m01 * w[i], m01 * w[i],
                         m11 * w[i], indptr, indices, data, i)
    return a


@njit
def sphere_rows(xp, alpha, y, af, mu):
    """The sphere's rows of the planar grand mobility, shape (3, 2N): (U_y, U_z, Ω_x) of the sphere
    (centre ``xp`` (2,), radius α) per unit (y, z) force on each filament blob (``y`` (N, 2), radius
    ``af``); by the symmetry of 𝓜 also the blobs' velocity per unit force and torque on the sphere."""
    n = y.shape[0]
    c6 = 1.0 / (6.0 * math.pi * mu)
    c8 = 1.0 / (8.0 * math.pi * mu)
    out = np.empty((3, 2 * n))
    for j in range(n):
        r, e0, e1 = unit_2d(xp[0] - y[j, 0], xp[1] - y[j, 1])  # x_p − r_j
        f, g = tt_fg(r, alpha, af, c6, c8)
        out[0, 2 * j] = f + g * e0 * e0
        out[0, 2 * j + 1] = g * e0 * e1
        out[1, 2 * j] = g * e1 * e0
        out[1, 2 * j + 1] = f + g * e1 * e1
        h = rt_h(r, alpha, af, c8)  # Ω_x = h (F × r̂)_x = h (F_y e_z − F_z e_y)
        out[2, 2 * j] = h * e1
        out[2, 2 * j + 1] = -h * e0
    return out

