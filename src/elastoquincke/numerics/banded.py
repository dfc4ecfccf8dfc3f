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
|a_kk| >= tau · max_i |a_ik| (threshold pivoting, as in sparse direct solvers); multipliers are
then bounded by 1/tau, and far fewer swaps mean far less fill.

The right-hand side is eliminated along with the matrix (one right-hand side per factorisation
is all a time step needs), so L is never stored.
"""

from __future__ import annotations

import numpy as np

from ._jit import njit

__all__ = ["band_solve", "pattern_extents", "to_row_band"]


@njit
def band_solve(M, b, kl, ext, lastrow, tau, x):  # pragma: no cover - compiled
    """Solve A x = b; ``M``, ``b`` and ``ext`` are overwritten. Returns the number of row swaps.

    ``M`` (n, 2 kl + ku + 1) is A in row-band storage, zero outside the structure; ``ext[i]`` the
    last structurally non-zero column of row i (>= i); ``lastrow`` as in the module docstring.
    After the call ``M`` holds U (with 1/u_kk on its diagonal) and ``x`` the solution.
    """
    n = b.shape[0]
    S = M.shape[1] - 1  # A[i, c] is F[i * S + kl + c] in the flat view F
    F = M.reshape(M.size)
    swaps = 0
    for k in range(n):
        lk = lastrow[k]
        dk = k * S + kl
        akk = abs(F[dk + k])
        amax = akk
        for i in range(k + 1, lk + 1):
            amax = max(amax, abs(F[i * S + kl + k]))
        if akk < tau * amax:  # swap in the first row of largest |a_ik|
            p = k
            for i in range(k + 1, lk + 1):
                if abs(F[i * S + kl + k]) == amax:
                    p = i
                    break
            dp = p * S + kl
            e = max(ext[k], ext[p])
            for c in range(k, e + 1):
                tmp = F[dk + c]
                F[dk + c] = F[dp + c]
                F[dp + c] = tmp
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
            ep = ext[p]
            ext[p] = ext[k]
            ext[k] = ep
            swaps += 1
        inv = 1.0 / F[dk + k]
        F[dk + k] = inv
        e = ext[k]
        bk = b[k]
        if e - k <= 5 and k + 5 < n:
            # the common case (interior of a pentadiagonal-like band): unrolled, branch-free
            q = dk + k
            u1 = F[q + 1]
            u2 = F[q + 2]
            u3 = F[q + 3]
            u4 = F[q + 4]
            u5 = F[q + 5]  # entries right of ext[k] are zero
            for i in range(k + 1, lk + 1):
                di = i * S + kl + k
                m = F[di] * inv
                F[di] = 0.0
                F[di + 1] -= m * u1
                F[di + 2] -= m * u2
                F[di + 3] -= m * u3
                F[di + 4] -= m * u4
                F[di + 5] -= m * u5
                b[i] -= m * bk
                ext[i] = max(ext[i], e)
        elif e - k <= 8 and k + 8 < n:
            # wider bands (3 unknowns per node): the same with 8 entries
            q = dk + k
            u1 = F[q + 1]
            u2 = F[q + 2]
            u3 = F[q + 3]
            u4 = F[q + 4]
            u5 = F[q + 5]
            u6 = F[q + 6]
            u7 = F[q + 7]
            u8 = F[q + 8]
            for i in range(k + 1, lk + 1):
                di = i * S + kl + k
                m = F[di] * inv
                F[di] = 0.0
                F[di + 1] -= m * u1
                F[di + 2] -= m * u2
                F[di + 3] -= m * u3
                F[di + 4] -= m * u4
                F[di + 5] -= m * u5
                F[di + 6] -= m * u6
                F[di + 7] -= m * u7
                F[di + 8] -= m * u8
                b[i] -= m * bk
                ext[i] = max(ext[i], e)
        else:
            for i in range(k + 1, lk + 1):
                di = i * S + kl
                m = F[di + k] * inv
                F[di + k] = 0.0
                for c in range(k + 1, e + 1):
                    F[di + c] -= m * F[dk + c]
                b[i] -= m * bk
                ext[i] = max(ext[i], e)
    for k in range(n - 1, -1, -1):
        dk = k * S + kl
        e = ext[k]
        if e - k <= 5 and k + 5 < n:
            q = dk + k
            acc = (b[k] - F[q + 5] * x[k + 5] - F[q + 4] * x[k + 4] - F[q + 3] * x[k + 3]
                   - F[q + 2] * x[k + 2] - F[q + 1] * x[k + 1])
        else:
            acc = b[k]
            for c in range(k + 1, e + 1):
                acc -= F[dk + c] * x[c]
        x[k] = acc * F[dk + k]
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
