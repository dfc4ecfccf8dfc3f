"""Finite-difference operators on the uniform filament grid (Appendix A, after Tornberg & Shelley 2004).

The centreline r(s) is sampled at N points s_j = j h, h = 1/(N-1). Every derivative of order 1–4 is
second-order accurate: centred stencils where they fit, one-sided (skewed) stencils of the same order
near the ends. The stencils are stored per node as ``(start, weights)`` so that both the banded
assembly of the implicit step and the explicit evaluation of derivatives use the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from math import factorial
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # SciPy is imported only where a sparse matrix is built (start-up of a run)
    import scipy.sparse as sp

__all__ = ["fd_weights", "Stencil", "Grid"]


def fd_weights(offsets: np.ndarray, order: int) -> np.ndarray:
    """Weights w with sum_i w_i f(x0 + o_i) ≈ f^(order)(x0) for unit spacing.

    Solves the Vandermonde (moment) conditions sum_i w_i o_i^k / k! = δ_{k,order}, k < len(offsets).
    """
    offsets = np.asarray(offsets, dtype=float)
    m = offsets.size
    if m <= order:
        raise ValueError(f"need more than {order} points for derivative order {order}")
    vander = np.vander(offsets, m, increasing=True).T  # vander[k, i] = o_i^k
    rhs = np.zeros(m)
    rhs[order] = factorial(order)
    return np.linalg.solve(vander, rhs)


@dataclass(frozen=True)
class Stencil:
    """Second-order stencil of one derivative order on N nodes.

    ``start[j]`` is the first node of node j's stencil and ``weights[j]`` its ``width`` weights (already
    divided by h**order): (D f)_j = sum_k weights[j, k] f[start[j] + k].
    """

    order: int
    start: np.ndarray  # (N,) int
    weights: np.ndarray  # (N, width)

    @property
    def width(self) -> int:
        return self.weights.shape[1]

    def apply(self, f: np.ndarray) -> np.ndarray:
        """Derivative of f (shape (N,) or (N, k)) at every node."""
        idx = self.start[:, None] + np.arange(self.width)[None, :]
        if f.ndim == 1:
            return np.einsum("jk,jk->j", self.weights, f[idx])
        return np.einsum("jk,jkc->jc", self.weights, f[idx])

    def matrix(self) -> sp.csr_matrix:
        import scipy.sparse as sp  # here, not at module level: a run never builds one

        n = self.start.size
        rows = np.repeat(np.arange(n), self.width)
        cols = (self.start[:, None] + np.arange(self.width)[None, :]).ravel()
        return sp.csr_matrix((self.weights.ravel(), (rows, cols)), shape=(n, n))


def _stencil(n: int, h: float, order: int) -> Stencil:
    # Second order: centred stencils of 2*floor((order+1)/2)+1 points where they fit, else one-sided
    # stencils of order+2 points (shifted as little as possible towards the boundary).
    half = (order + 1) // 2
    centred = 2 * half + 1
    skew = order + 2
    width = max(centred, skew)
    start = np.empty(n, dtype=np.int64)
    weights = np.zeros((n, width))
    for j in range(n):
        if half <= j <= n - 1 - half:
            offs = np.arange(-half, half + 1)
            s = j - half
        else:
            s = min(max(j - (skew - 1) // 2, 0), n - skew)
            offs = np.arange(s, s + skew) - j
        w = fd_weights(offs, order) / h**order
        # store left-aligned in a common width; trailing zeros for shorter centred stencils
        start[j] = s
        weights[j, : w.size] = w
    # clip starts so that start + width stays inside the grid (zero weights beyond the stencil)
    over = start + width - n
    shift = np.maximum(over, 0)
    if np.any(shift):
        for j in np.nonzero(shift)[0]:
            k = shift[j]
            weights[j] = np.concatenate([np.zeros(k), weights[j, : width - k]])
            start[j] -= k
    return Stencil(order=order, start=start, weights=weights)


class Grid:
    """Uniform grid on s ∈ [0, 1] with second-order derivative stencils ``d1`` … ``d4``."""

    def __init__(self, n: int):
        if n < 9:
            raise ValueError(f"n (grid points) must be >= 9, got {n}")
        self.n = int(n)
        self.h = 1.0 / (self.n - 1)
        self.s = np.linspace(0.0, 1.0, self.n)

    @cached_property
    def d1(self) -> Stencil:
        return _stencil(self.n, self.h, 1)

    @cached_property
    def d2(self) -> Stencil:
        return _stencil(self.n, self.h, 2)

    @cached_property
    def d3(self) -> Stencil:
        return _stencil(self.n, self.h, 3)

    @cached_property
    def d4(self) -> Stencil:
        return _stencil(self.n, self.h, 4)

    def derivatives(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(r_s, r_ss, r_sss, r_ssss) of r, shape (N, 2) each."""
        return self.d1.apply(r), self.d2.apply(r), self.d3.apply(r), self.d4.apply(r)

    def row(self, stencil: Stencil, j: int) -> tuple[np.ndarray, np.ndarray]:
        """(node indices, weights) of one node's stencil, zero weights dropped."""
        w = stencil.weights[j]
        cols = stencil.start[j] + np.arange(stencil.width)
        keep = w != 0.0
        return cols[keep], w[keep]
