"""Compiled assembly of the RPY translation–translation mobility (see :mod:`elastoquincke.physics.hydro`).

One numba loop over all pairs (i, j), row by row so that the writes are contiguous, writes f I + g r̂r̂
(Zuk et al. 2014, far / overlapping / engulfed cases) into the (3n, 3n) matrix; the formulas are
symmetric in (i, j), so the matrix is symmetric exactly. The NumPy version in ``hydro`` is the
reference: the two agree to round-off (tests/test_hydro.py).
"""

from __future__ import annotations

import math

import numpy as np

from ..numerics._jit import njit


@njit
def rpy_tt_matrix(x, a, mu):
    """Translation–translation grand mobility, shape (3n, 3n), of blobs at x (n, 3) with radii a (n,)."""
    n = x.shape[0]
    out = np.empty((3 * n, 3 * n))
    c6 = 1.0 / (6.0 * math.pi * mu)
    c8 = 1.0 / (8.0 * math.pi * mu)
    for i in range(n):
        for j in range(n):
            d0 = x[i, 0] - x[j, 0]
            d1 = x[i, 1] - x[j, 1]
            d2 = x[i, 2] - x[j, 2]
            r = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            p = a[i]
            q = a[j]
            big = max(p, q)
            small = min(p, q)
            if r > p + q:
                s2 = p * p + q * q
                f = c8 * (1.0 + s2 / (3.0 * r * r)) / r
                g = c8 * (1.0 - s2 / (r * r)) / r
            elif r <= big - small:
                f = c6 / big
                g = 0.0
            else:
                pref = c6 / (p * q * 32.0 * r**3)
                f = pref * (16.0 * r**3 * (p + q) - ((p - q) ** 2 + 3.0 * r * r) ** 2)
                g = pref * 3.0 * ((p - q) ** 2 - r * r) ** 2
            if r > 0.0:
                e0 = d0 / r
                e1 = d1 / r
                e2 = d2 / r
            else:
                e0 = 0.0
                e1 = 0.0
                e2 = 0.0
            b = 3 * i
            c = 3 * j
            out[b, c] = f + g * e0 * e0
            out[b, c + 1] = g * e0 * e1
            out[b, c + 2] = g * e0 * e2
            out[b + 1, c] = g * e1 * e0
            out[b + 1, c + 1] = f + g * e1 * e1
            out[b + 1, c + 2] = g * e1 * e2
            out[b + 2, c] = g * e2 * e0
            out[b + 2, c + 1] = g * e2 * e1
            out[b + 2, c + 2] = f + g * e2 * e2
    return out
