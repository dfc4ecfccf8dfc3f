"""Banded Gaussian elimination with row pivoting, written for numba (see :mod:`._jit`).

Storage ("row band"): row i of an n×n matrix A with at most ``kl`` sub-diagonals is kept in
``M[i, c - i + kl] = A[i, c]``; a row is ``2 kl + ku + 1`` wide so that the fill-in of partial
pivoting (up to ``kl + ku`` super-diagonals) fits. Each row's reach is tracked as it goes
(``ext[i]``, the last column that may be non-zero), so the work follows the actual fill instead of
the worst-case band: for the coupled filament system, whose interior rows have 5 sub- and 5
super-diagonals, the elimination costs ~5 × 5–10 multiply-adds per column rather than the
kl × (kl + ku) = 8 × 20 of a general band solver sized by the boundary rows.

``lastrow[k]`` must bound the rows that are structurally non-zero in column k *or any earlier
column* (a running maximum); then rows below it never need touching at step k, also after pivoting.

Pivoting: with ``tau = 1`` this is ordinary partial pivoting (the row of largest |a_ik| is swapped
up, ties keep the diagonal — what LAPACK's dgbtrf does). With ``tau < 1`` the diagonal is kept when
|a_kk| >= tau · max_i |a_ik| (threshold pivoting); multipliers are then bounded by 1/tau.
"""

from __future__ import annotations

import numpy as np

from ._jit import njit

__all__ = ["band_solve", "pattern_extents", "to_row_band"]


@njit
def band_solve(M, b, kl, ext, lastrow, tau, x):  # pragma: no cover - compiled
    """Solve A x = b in place (M and b are overwritten; ``ext`` is updated); returns the swap count.

    ``M`` (n, 2 kl + ku + 1) is A in row-band storage, ``ext[i]`` the last structurally non-zero
    column of row i, ``lastrow`` as in the module docstring.
    """
    n = b.shape[0]
    swaps = 0
    for k in range(n):
        lk = lastrow[k]
        # pivot search in column k, rows k..lk (A[i, k] is M[i, k - i + kl])
        p = k
        amax = abs(M[k, kl])
        for i in range(k + 1, lk + 1):
            v = abs(M[i, k - i + kl])
            if v > amax:
                amax = v
                p = i
        if p != k and abs(M[k, kl]) < tau * amax:
            e = max(ext[k], ext[p])
            for c in range(k, e + 1):
                tmp = M[k, c - k + kl]
                M[k, c - k + kl] = M[p, c - p + kl]
                M[p, c - p + kl] = tmp
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
            ep = ext[p]
            ext[p] = ext[k]
            ext[k] = ep
            swaps += 1
        piv = M[k, kl]
        e = ext[k]
        bk = b[k]
        for i in range(k + 1, lk + 1):
            off = k - i + kl
            a = M[i, off]
            if a != 0.0:
                m = a / piv
                M[i, off] = 0.0
                # A[i, c] -= m A[k, c] for c = k+1..e, i.e. M[i, c - i + kl] -= m M[k, c - k + kl]
                d = kl - i
                for c in range(k + 1, e + 1):
                    M[i, c + d] -= m * M[k, c - k + kl]
                b[i] -= m * bk
                if e > ext[i]:
                    ext[i] = e
    for k in range(n - 1, -1, -1):
        acc = b[k]
        for c in range(k + 1, ext[k] + 1):
            acc -= M[k, c - k + kl] * x[c]
        x[k] = acc / M[k, kl]
    return swaps


def pattern_extents(rows: np.ndarray, cols: np.ndarray, n: int) -> tuple[int, int, np.ndarray, np.ndarray]:
    """(kl, ku, ext, lastrow) of a sparsity pattern given as (row, col) pairs of an n×n matrix."""
    rows = np.asarray(rows, dtype=np.int64)
    cols = np.asarray(cols, dtype=np.int64)
    kl = int(np.max(rows - cols))
    ku = int(np.max(cols - rows))
    ext = np.full(n, -1, dtype=np.int64)
    np.maximum.at(ext, rows, cols)
    if np.any(ext < np.arange(n)):
        raise ValueError("every row needs a structural diagonal or an entry right of it")
    last = np.arange(n, dtype=np.int64)
    np.maximum.at(last, cols, rows)
    return kl, ku, ext, np.maximum.accumulate(last)


def to_row_band(ab: np.ndarray, kl: int, ku: int) -> np.ndarray:
    """LAPACK band storage ``ab[ku + i - j, j]`` → row-band storage of width 2 kl + ku + 1."""
    n = ab.shape[1]
    M = np.zeros((n, 2 * kl + ku + 1))
    for d in range(-kl, ku + 1):  # A[i, i + d]
        i = np.arange(max(0, -d), min(n, n - d))
        M[i, d + kl] = ab[ku - d, i + d]
    return M
