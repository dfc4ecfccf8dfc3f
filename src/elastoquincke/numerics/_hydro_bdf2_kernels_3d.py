"""Compiled interaction rows of the 3D second-order scheme with hydrodynamic interactions
(``hydro_bdf2_3d``).

:func:`add_remainder_rows` adds the filament's nonlocal self-interaction (𝓜_ff W − 𝓛) f to the
eq. fila_pos rows of the dense 3D BDF2 step matrix of
:class:`~elastoquincke.numerics.hydro_bdf2_3d.HydroThreeDBDF2Stepper`, without forming the
filament–filament mobility: the 3D counterpart of :func:`._hydro_bdf2_kernels.add_remainder_rows`
(which stays the planar stepper's, unchanged). The force density is bdf2's linearised
f = G u + φ0, an affine map of the unknowns u (positions *and* tensions) given per (node, component)
row as CSR (row 3k + c: node k, component c); for every pair of nodes (i, k) the symmetric 3×3 RPY
block f I + g r̂r̂ (:func:`._hydro_pair_kernels.pair_block_3d`) is evaluated once and used for
both rows i and k. The NumPy product in ``HydroThreeDBDF2Stepper.add_interactions(..., compiled=False)``
is the reference (tests/test_hydro_bdf2_3d.py). numba's on-disk cache of this module does not track
its callees in :mod:`._hydro_pair_kernels`: if they ever change, delete this module's cache files.
"""

from __future__ import annotations

import numpy as np

from ._hydro_pair_kernels import diagonal_block_3d, pair_block_3d, rpy_constants
from ._jit import njit


@njit
def _scatter(a, b, row, factor, m, wk, gp, gi, gv, phi, k):  # pragma: no cover - compiled
    """Rows row … row + 2 += factor · wk · m · (G u + φ0)_k: a gets the G part, b minus the φ0 part."""
    for d in range(3):  # component d of f_k
        for q in range(gp[3 * k + d], gp[3 * k + d + 1]):
            v = factor * wk * gv[q]
            col = gi[q]
            for c in range(3):
                a[row + c, col] += m[c, d] * v
    for c in range(3):
        s = m[c, 0] * phi[k, 0] + m[c, 1] * phi[k, 1] + m[c, 2] * phi[k, 2]
        b[row + c] -= factor * wk * s


@njit
def add_remainder_rows(a, b, row0, stride, factor, x, af, mu, w, loc, gp, gi, gv, phi, i0, i1):
    # pragma: no cover - compiled
    """a[row0 + stride·i + c, :] += factor · [(𝓜_ff W − 𝓛) G]_{(i,c),:} and b[…] −= factor ·
    [(𝓜_ff W − 𝓛) φ0]_{(i,c)} for the nodes i0 ≤ i < i1 (the eq. fila_pos rows), in place.

    ``x`` (N, 3) the node positions at which 𝓜 is evaluated, ``af`` the blob radius, ``mu`` = μ̄/8π,
    ``w`` (N,) the quadrature weights, ``loc`` (N, 3, 3) the local drag blocks 𝓛_i, (``gp``, ``gi``,
    ``gv``) the CSR arrays of G (3N rows; columns those of ``a``), ``phi`` (N, 3) the constant part φ0.
    """
    n = x.shape[0]
    c6, c8, f0 = rpy_constants(mu, af)
    m = np.empty((3, 3))
    for i in range(i0, i1):  # the diagonal block M_ii w_i − 𝓛_i (g = 0 at r = 0)
        diagonal_block_3d(m, f0, w[i], loc, i)
        _scatter(a, b, row0 + stride * i, factor, m, 1.0, gp, gi, gv, phi, i)
    e = np.empty(3)
    for i in range(n):
        i_in = i0 <= i < i1
        for k in range(i + 1, n):
            k_in = i0 <= k < i1
            if not (i_in or k_in):
                continue
            pair_block_3d(x, i, k, af, c6, c8, e, m)
            if i_in:  # row i, the force at node k
                _scatter(a, b, row0 + stride * i, factor, m, w[k], gp, gi, gv, phi, k)
            if k_in:  # row k, the force at node i (M_ki = M_ik)
                _scatter(a, b, row0 + stride * k, factor, m, w[i], gp, gi, gv, phi, i)
    return a
