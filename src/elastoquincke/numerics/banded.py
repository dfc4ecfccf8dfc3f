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
    wide = S - kl >= 11  # kl + ku >= 11: 11 entries right of a diagonal lie in its row's storage
    swaps = 0
    # The eliminations go through views that start at a row's diagonal entry (rk = F[dk : dk + w + 1],
    # rk[0] = A[k, k]): indices into them are small non-negative constants, which need no
    # negative-index correction (numba's wraparound), ~20 % faster than indexing F itself.
    for k in range(n):
        lk = lastrow[k]
        nb = lk - k  # rows below k that may be non-zero in column k
        dk = k * S + kl + k  # A[k, k]; A[k + t, k] is F[dk + t S]
        akk = abs(F[dk])
        amax = akk
        for i in range(k + 1, lk + 1):
            amax = max(amax, abs(F[np.uint64(i * S + kl + k)]))
        if akk < tau * amax:  # swap in the first row of largest |a_ik|
            p = k
            for i in range(k + 1, lk + 1):
                if abs(F[np.uint64(i * S + kl + k)]) == amax:
                    p = i
                    break
            dp = p * S + kl
            e = max(ext[k], ext[p])
            d0 = k * S + kl
            for c in range(k, e + 1):
                tmp = F[d0 + c]
                F[d0 + c] = F[dp + c]
                F[dp + c] = tmp
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
            ep = ext[p]
            ext[p] = ext[k]
            ext[k] = ep
            swaps += 1
        e = ext[k]
        w = e - k
        bk = b[k]
        if w <= 5 and k + 5 < n:
            # the common case (interior of a pentadiagonal-like band): unrolled, branch-free
            rk = F[dk : dk + 6]
            inv = 1.0 / rk[0]
            rk[0] = inv
            u1 = rk[1]
            u2 = rk[2]
            u3 = rk[3]
            u4 = rk[4]
            u5 = rk[5]  # entries right of ext[k] are zero
            for t in range(1, nb + 1):
                ri = F[dk + t * S : dk + t * S + 6]
                m = ri[0] * inv
                ri[0] = 0.0
                ri[1] -= m * u1
                ri[2] -= m * u2
                ri[3] -= m * u3
                ri[4] -= m * u4
                ri[5] -= m * u5
                b[k + t] -= m * bk
                ext[k + t] = max(ext[k + t], e)
        elif w <= 8 and k + 8 < n:
            # wider bands (3 unknowns per node): the same with 8 entries
            rk = F[dk : dk + 9]
            inv = 1.0 / rk[0]
            rk[0] = inv
            u1 = rk[1]
            u2 = rk[2]
            u3 = rk[3]
            u4 = rk[4]
            u5 = rk[5]
            u6 = rk[6]
            u7 = rk[7]
            u8 = rk[8]
            for t in range(1, nb + 1):
                ri = F[dk + t * S : dk + t * S + 9]
                m = ri[0] * inv
                ri[0] = 0.0
                ri[1] -= m * u1
                ri[2] -= m * u2
                ri[3] -= m * u3
                ri[4] -= m * u4
                ri[5] -= m * u5
                ri[6] -= m * u6
                ri[7] -= m * u7
                ri[8] -= m * u8
                b[k + t] -= m * bk
                ext[k + t] = max(ext[k + t], e)
        elif w <= 11 and k + 11 < n and wide:
            rk = F[dk : dk + 12]
            inv = 1.0 / rk[0]
            rk[0] = inv
            u1 = rk[1]
            u2 = rk[2]
            u3 = rk[3]
            u4 = rk[4]
            u5 = rk[5]
            u6 = rk[6]
            u7 = rk[7]
            u8 = rk[8]
            u9 = rk[9]
            u10 = rk[10]
            u11 = rk[11]
            for t in range(1, nb + 1):
                ri = F[dk + t * S : dk + t * S + 12]
                m = ri[0] * inv
                ri[0] = 0.0
                ri[1] -= m * u1
                ri[2] -= m * u2
                ri[3] -= m * u3
                ri[4] -= m * u4
                ri[5] -= m * u5
                ri[6] -= m * u6
                ri[7] -= m * u7
                ri[8] -= m * u8
                ri[9] -= m * u9
                ri[10] -= m * u10
                ri[11] -= m * u11
                b[k + t] -= m * bk
                ext[k + t] = max(ext[k + t], e)
        else:
            rk = F[dk : dk + w + 1]
            inv = 1.0 / rk[0]
            rk[0] = inv
            for t in range(1, nb + 1):
                ri = F[dk + t * S : dk + t * S + w + 1]
                m = ri[0] * inv
                ri[0] = 0.0
                for c in range(1, w + 1):
                    ri[c] -= m * rk[c]
                b[k + t] -= m * bk
                ext[k + t] = max(ext[k + t], e)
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
                acc -= F[np.uint64(dk + c)] * x[np.uint64(c)]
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
