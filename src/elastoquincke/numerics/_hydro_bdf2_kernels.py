"""Compiled interaction rows of the second-order scheme with hydrodynamic interactions (``hydro_bdf2``).

:func:`add_remainder_rows` adds the filament's nonlocal self-interaction (𝓜_ff W − 𝓛) f to the
eq. fila_pos rows of the dense BDF2 step matrix of
:class:`~elastoquincke.numerics.hydro_bdf2.HydroBDF2Stepper`, without forming the filament–filament
mobility. Unlike :func:`._hydro_step_kernels.add_filament_rows` (the paper scheme, where the tension
is known and f acts alike on the y and z components of r^{k+1}), the force density here is the
linearised f = T_s^{k+1} r_s* + T_s^k r_s^{k+1} − T_s^k r_s* + T^{k+1} r_ss* + T^k r_ss^{k+1}
− T^k r_ss* − r_ssss^{k+1} (one Newton step, as bdf2 linearises every product): an affine map
G u + φ0 of the unknowns u (positions *and* tensions), given per (node, component) row as CSR. The
pair loop is the same as there (each symmetric 2×2 RPY block evaluated once, by
:func:`._hydro_pair_kernels.pair_block_2d`, and used for both nodes of the pair); the NumPy product in
``HydroBDF2Stepper.add_interactions(..., compiled=False)`` is the reference (tests/test_hydro_bdf2.py).
numba's on-disk cache of this module does not track its callees in :mod:`._hydro_pair_kernels`: if
they ever change, delete this module's cache files.
"""

from __future__ import annotations

from ._hydro_pair_kernels import pair_block_2d, rpy_constants
from ._jit import njit


@njit
def _scatter(a, b, row, factor, b00, b01, b10, b11, gp, gi, gv, phi, k):  # pragma: no cover - compiled
    """Rows (row, row + 1) += factor · B · (G u + φ0) of node k: a gets B·G, b gets −B·φ0."""
    for m in range(gp[2 * k], gp[2 * k + 1]):  # component y of f_k
        v = factor * gv[m]
        a[row, gi[m]] += b00 * v
        a[row + 1, gi[m]] += b10 * v
    for m in range(gp[2 * k + 1], gp[2 * k + 2]):  # component z of f_k
        v = factor * gv[m]
        a[row, gi[m]] += b01 * v
        a[row + 1, gi[m]] += b11 * v
    b[row] -= factor * (b00 * phi[k, 0] + b01 * phi[k, 1])
    b[row + 1] -= factor * (b10 * phi[k, 0] + b11 * phi[k, 1])


@njit
def add_remainder_rows(a, b, row0, stride, factor, y, af, mu, w, loc, gp, gi, gv, phi, i0, i1):
    # pragma: no cover - compiled
    """a[row0 + stride·i + c, :] += factor · [(𝓜_ff W − 𝓛) G]_{(i,c),:} and b[…] −= factor ·
    [(𝓜_ff W − 𝓛) φ0]_{(i,c)} for the nodes i0 ≤ i < i1 (the eq. fila_pos rows), in place.

    ``y`` (N, 2) the node positions at which 𝓜 is evaluated, ``af`` the blob radius, ``mu`` = μ̄/8π,
    ``w`` (N,) the quadrature weights, ``loc`` (N, 2, 2) the local drag blocks 𝓛_i, (``gp``, ``gi``,
    ``gv``) the CSR arrays of G (2N rows: node k, component c at row 2k + c; columns those of ``a``),
    ``phi`` (N, 2) the constant part φ0 of the force density.
    """
    n = y.shape[0]
    c6, c8, f0 = rpy_constants(mu, af)
    for i in range(i0, i1):  # the diagonal block M_ii w_i − 𝓛_i (g = 0 at r = 0)
        _scatter(a, b, row0 + stride * i, factor, f0 * w[i] - loc[i, 0, 0], -loc[i, 0, 1], -loc[i, 1, 0],
                 f0 * w[i] - loc[i, 1, 1], gp, gi, gv, phi, i)
    for i in range(n):
        i_in = i0 <= i < i1
        for k in range(i + 1, n):
            k_in = i0 <= k < i1
            if not (i_in or k_in):
                continue
            m00, m01, m11 = pair_block_2d(y, i, k, af, c6, c8)
            if i_in:  # row i, the force at node k
                _scatter(a, b, row0 + stride * i, factor, m00 * w[k], m01 * w[k], m01 * w[k], m11 * w[k],
                         gp, gi, gv, phi, k)
            if k_in:  # row k, the force at node i (M_ki = M_ik)
                _scatter(a, b, row0 + stride * k, factor, m00 * w[i], m01 * w[i], m01 * w[i], m11 * w[i],
                         gp, gi, gv, phi, i)
    return a
