"""Compiled kernels of the second-order scheme ``scheme="bdf2"`` (see :mod:`.bdf2`).

:func:`bdf_system` writes the coupled linear system of one step — filament position *and* line
tension unknown together — straight into row-band storage (or, with ``mode = 0``, only records its
sparsity pattern: the entries it writes, which leave out the stencils' zero weights, so that the
band extents are those of the real fill); :func:`bdf_step` assembles and solves it with
:func:`.banded.band_solve`.

Unknowns (3N + 5): [U_y, U_z, Ω, P_Q, P_3, y_0, z_0, T_0, y_1, z_1, T_1, …] — the tension of node j
next to its position so that the band stays narrow (7 below / 7 above in the interior).

Rows, in this order (every row has an entry on or right of its diagonal):

====================  ======================================================================
0, 1                  dipole, eq. num_PQ3 in BDF form (÷ a0)
2                     torque-free, eq. num_torque_free_dis (× h³)
3, 4                  force-free, eq. num_force_free, T r_s linearised about (T^k, r_s*) (× h³)
node 0                base position eq. num_bc_s0_1 (y, z), tension flux condition at s = 0
node 1                base tangent eq. num_fix_tangent (y, z), eq. fila_T at node 1
node 2 … N−3          eq. fila_pos (y, z) (× h⁴/|c|), eq. fila_T (× h²/2|c|)
node N−2              free end D3 r = 0 (y, z), eq. fila_T at node N−2
node N−1              free end D2 r = 0 (y, z), T = 0
====================  ======================================================================
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import COMPILED, njit
from .banded import band_solve

__all__ = ["COMPILED", "bdf_system", "bdf_step", "bdf_advance", "CO"]

#: columns (and rows) of node j are OT + 3j (tension), OY + 3j (y), OZ + 3j (z). Pivoting pairs
#: the column of T_j with the tension equation of node j+1 (the penalty makes these rows nearly
#: inextensibility constraints between r_j and r_{j+2}), about one row swap per node.
OT, OY, OZ = 5, 6, 7

#: layout of the float parameter vector ``co`` (a0 is set per step: 1/Δt for the first-order start,
#: 3/(2Δt) for BDF2)
CO = ("h", "mu", "c", "beta_p", "kappa", "eta", "E", "alpha", "drag", "sb", "a0", "dt", "tau")


@njit
def _stencil(f, SS, SW, d, j):  # pragma: no cover - compiled
    """Derivative of order d+1 of the (N, 2) array f at node j, as (y, z) (stencil width d+3).

    The same sums as :func:`._paper_kernels._stencil`, with the node index unsigned: no
    negative-index correction (numba's wraparound) in the inner loop."""
    s = SS[d, j]
    ay = 0.0
    az = 0.0
    for k in range(d + 3):
        w = SW[d, j, k]
        i = np.uint64(s + k)
        ay += w * f[i, 0]
        az += w * f[i, 1]
    return ay, az


@njit
def _put(F, S, kl, rows, cols, q, mode, row, col, val):  # pragma: no cover - compiled
    if mode == 0:
        rows[q] = row
        cols[q] = col
    else:
        F[np.uint64(row * S + kl + col)] += val
    return q + 1


@njit
def _put_r(F, S, kl, rows, cols, q, mode, row, SS, SW, d, j, cy, cz):  # pragma: no cover - compiled
    """Add cy·(D y)_j + cz·(D z)_j to a row, D the stencil of order d+1 (width d+3) at node j."""
    s = SS[d, j]
    for k in range(d + 3):
        w = SW[d, j, k]
        if w != 0.0:
            q = _put(F, S, kl, rows, cols, q, mode, row, OY + 3 * (s + k), cy * w)
            q = _put(F, S, kl, rows, cols, q, mode, row, OZ + 3 * (s + k), cz * w)
    return q


@njit
def bdf_system(r_ext, r_hist, T_old, th_ext, th_hist, PQ_hist, P3_hist, xp_hist, co, SS, SW, kl,
               mode, rows, cols, M, b):  # pragma: no cover - compiled
    """The coupled system of one BDF step (see :mod:`.bdf2` for the equations).

    ``r_ext`` is the extrapolated shape r* (2r^k − r^{k−1}, or r^k for the first-order start),
    ``r_hist`` = (a1 r^k − a2 r^{k−1}) / a0, ``T_old`` the tension T^k about which the products
    T r_s and T r_ss are linearised, ``th_ext`` = θ*, ``th_hist`` = θ̃ = (a1 θ^k − a2 θ^{k−1}) / a0,
    and likewise for the dipole and the particle position. Returns the number of entries written.
    """
    n = r_ext.shape[0]
    h, mu, c, beta = co[0], co[1], co[2], co[3]
    kap, eta, E, al = co[4], co[5], co[6], co[7]
    drag, sb, a0 = co[8], co[9], co[10]
    S = M.shape[1] - 1
    F = M.reshape(M.size)
    if mode != 0:
        M[:, :] = 0.0
    q = 0
    s3 = h**3
    sc = h**4 / abs(c)
    # fila_T rows: T coefficients O(1), penalty coefficients of r (~ mu beta h / 2|c|) kept O(1) too
    st = h**2 / (2.0 * abs(c)) / (1.0 + mu * beta * h / (2.0 * abs(c)))
    cth = math.cos(th_ext)
    sth = math.sin(th_ext)
    dth = th_hist - th_ext  # θ^{k+1} − θ* = dth + Ω / a0
    g = kap * kap * eta * E
    # ---- rows 0, 1: dipole (eq. num_PQ3 with BDF differences), divided by a0 ----------------------
    # a0 P_Q + κ P_Q = a0 P̃_Q − κ²ηĒ sin θ^{k+1},  sin θ^{k+1} ≈ sin θ* + cos θ* (dth + Ω/a0)
    q = _put(F, S, kl, rows, cols, q, mode, 0, 3, 1.0 + kap / a0)
    q = _put(F, S, kl, rows, cols, q, mode, 0, 2, g * cth / (a0 * a0))
    b[0] = PQ_hist - g * (sth + cth * dth) / a0
    q = _put(F, S, kl, rows, cols, q, mode, 1, 4, 1.0 + kap / a0)
    q = _put(F, S, kl, rows, cols, q, mode, 1, 2, -g * sth / (a0 * a0))
    b[1] = P3_hist - g * (cth - sth * dth) / a0
    # ---- row 2: torque-free, eq. num_torque_free_dis with θ̌ = θ*, times h^3 ----------------------
    q = _put(F, S, kl, rows, cols, q, mode, 2, 2, eta * s3)
    q = _put(F, S, kl, rows, cols, q, mode, 2, 3, -E * cth * s3)
    q = _put(F, S, kl, rows, cols, q, mode, 2, 4, E * sth * s3)
    s2 = SS[1, 0]
    s3n = SS[2, 0]
    for k in range(5):  # nodes 0..4: D2 (nodes 0..3) and D3 (0..4) at s = 0
        w2 = SW[1, 0, k - s2] if 0 <= k - s2 < 4 else 0.0
        w3 = SW[2, 0, k - s3n] if 0 <= k - s3n < 5 else 0.0
        wt = (w2 - al * w3) * s3
        q = _put(F, S, kl, rows, cols, q, mode, 2, OY + 3 * k, -cth * wt)
        q = _put(F, S, kl, rows, cols, q, mode, 2, OZ + 3 * k, -sth * wt)
    b[2] = 0.0
    # ---- rows 3, 4: force-free, eq. num_force_free, times h^3 --------------------------------------
    # -D3 r + T r_s - drag U = 0 with T r_s ≈ T^{k+1} t* + T^k D1 r^{k+1} − T^k t*
    ty, tz = _stencil(r_ext, SS, SW, 0, 0)
    T0 = T_old[0]
    s1 = SS[0, 0]
    for k in range(5):
        w1 = SW[0, 0, k - s1] if 0 <= k - s1 < 3 else 0.0
        w3 = SW[2, 0, k - s3n] if 0 <= k - s3n < 5 else 0.0
        wf = (-w3 + T0 * w1) * s3
        q = _put(F, S, kl, rows, cols, q, mode, 3, OY + 3 * k, wf)
        q = _put(F, S, kl, rows, cols, q, mode, 4, OZ + 3 * k, wf)
    q = _put(F, S, kl, rows, cols, q, mode, 3, 0, drag)
    q = _put(F, S, kl, rows, cols, q, mode, 4, 1, drag)
    q = _put(F, S, kl, rows, cols, q, mode, 3, OT, ty * s3)
    q = _put(F, S, kl, rows, cols, q, mode, 4, OT, tz * s3)
    b[3] = T0 * ty * s3
    b[4] = T0 * tz * s3
    # ---- node 0: base position (eq. num_bc_s0_1) and the tension flux condition -------------------
    # r_0 − α D1 r_0 − U / a0 = x̃_p  (times h / max(α, h))
    for k in range(3):
        w1 = SW[0, 0, k - s1]
        wpos = -al * w1 * sb + (sb if k == 0 else 0.0)
        q = _put(F, S, kl, rows, cols, q, mode, OY, OY + 3 * k, wpos)
        q = _put(F, S, kl, rows, cols, q, mode, OZ, OZ + 3 * k, wpos)
    q = _put(F, S, kl, rows, cols, q, mode, OY, 0, -sb / a0)
    q = _put(F, S, kl, rows, cols, q, mode, OZ, 1, -sb / a0)
    b[OY] = xp_hist[0] * sb
    b[OZ] = xp_hist[1] * sb
    # h [D1 T + μ̄/(2c) t*·U + 3 r_ss·r_sss] = 0  (2c T_s + 6c r_ss·r_sss = −μ̄ r_s·r_t, r_s·r_t = r_s·U)
    ssy, ssz = _stencil(r_ext, SS, SW, 1, 0)
    s3y, s3z = _stencil(r_ext, SS, SW, 2, 0)
    for k in range(3):
        q = _put(F, S, kl, rows, cols, q, mode, OT, OT + 3 * k, SW[0, 0, k - s1] * h)
    q = _put(F, S, kl, rows, cols, q, mode, OT, 0, h * mu * ty / (2.0 * c))
    q = _put(F, S, kl, rows, cols, q, mode, OT, 1, h * mu * tz / (2.0 * c))
    # r_ss·r_sss ≈ r_ss*·r_sss + r_sss*·r_ss − r_ss*·r_sss* (Newton, as in the tension rows)
    q = _put_r(F, S, kl, rows, cols, q, mode, OT, SS, SW, 2, 0, 3.0 * h * ssy, 3.0 * h * ssz)
    q = _put_r(F, S, kl, rows, cols, q, mode, OT, SS, SW, 1, 0, 3.0 * h * s3y, 3.0 * h * s3z)
    b[OT] = 3.0 * h * (ssy * s3y + ssz * s3z)
    # ---- node 1: base tangent (eq. num_fix_tangent) ------------------------------------------------
    # D1 r_0 − (Ω/a0)(cos θ*, sin θ*) = (sin θ* + cos θ* dth, −cos θ* + sin θ* dth)   (times h)
    for k in range(3):
        w1 = SW[0, 0, k - s1] * h
        q = _put(F, S, kl, rows, cols, q, mode, OY + 3, OY + 3 * k, w1)
        q = _put(F, S, kl, rows, cols, q, mode, OZ + 3, OZ + 3 * k, w1)
    q = _put(F, S, kl, rows, cols, q, mode, OY + 3, 2, -cth * h / a0)
    q = _put(F, S, kl, rows, cols, q, mode, OZ + 3, 2, -sth * h / a0)
    b[OY + 3] = (sth + cth * dth) * h
    b[OZ + 3] = (-cth + sth * dth) * h
    # ---- eq. fila_T at nodes 1..N-2, times h^2 / (2|c|) ----------------------------------------------
    # 2c T_ss − c T|r_ss|² + 7c r_ss·r_ssss + 6c|r_sss|² + μ̄β_p (1 − |r_s|²) = 0 at k+1, every product
    # linearised about (T^k, r*) (Newton): T|r_ss|² ≈ T|r_ss*|² + 2T^k r_ss*·(r_ss − r_ss*),
    # r_ss·r_ssss ≈ r_ss*·r_ssss + r_ssss*·r_ss − r_ss*·r_ssss*, |r_sss|² ≈ 2r_sss*·r_sss − |r_sss*|²,
    # |r_s|² ≈ 2t*·r_s − |t*|². (Taking these curvature terms explicitly at the extrapolated r* is
    # unstable in strongly bent states.)
    for j in range(1, n - 1):
        row = OT + 3 * j
        ty, tz = _stencil(r_ext, SS, SW, 0, j)
        ssy, ssz = _stencil(r_ext, SS, SW, 1, j)
        s3y, s3z = _stencil(r_ext, SS, SW, 2, j)
        s4y, s4z = _stencil(r_ext, SS, SW, 3, j)
        Tk = T_old[j]
        sT = SS[1, j]
        for k in range(4):
            w = SW[1, j, k]
            if w != 0.0:
                dg = -c * (ssy * ssy + ssz * ssz) if sT + k == j else 0.0
                q = _put(F, S, kl, rows, cols, q, mode, row, OT + 3 * (sT + k), (2.0 * c * w + dg) * st)
        pb = -2.0 * mu * beta
        q = _put_r(F, S, kl, rows, cols, q, mode, row, SS, SW, 0, j, pb * ty * st, pb * tz * st)
        q = _put_r(F, S, kl, rows, cols, q, mode, row, SS, SW, 1, j,
                   (7.0 * c * s4y - 2.0 * c * Tk * ssy) * st, (7.0 * c * s4z - 2.0 * c * Tk * ssz) * st)
        q = _put_r(F, S, kl, rows, cols, q, mode, row, SS, SW, 2, j, 12.0 * c * s3y * st, 12.0 * c * s3z * st)
        q = _put_r(F, S, kl, rows, cols, q, mode, row, SS, SW, 3, j, 7.0 * c * ssy * st, 7.0 * c * ssz * st)
        rhs = (-2.0 * c * Tk * (ssy * ssy + ssz * ssz) + 7.0 * c * (ssy * s4y + ssz * s4z)
               + 6.0 * c * (s3y * s3y + s3z * s3z) - mu * beta * (1.0 + ty * ty + tz * tz))
        b[row] = rhs * st
        # ---- eq. fila_pos at nodes 2..N-3, times h^4/|c| (same loop: r*'s stencils at j shared) ----
        # μ̄ a0 r + 2c t* D1T + 2c T_s^k D1 r + c r_ss* T + c T^k D2 r − c (I + t* t*) D4 r
        #     = μ̄ a0 r̃ + 2c T_s^k t* + c T^k r_ss*
        if j < 2 or j > n - 3:
            continue
        row = OY + 3 * j
        Tsk = SW[0, j, 0] * T_old[j - 1] + SW[0, j, 2] * T_old[j + 1]
        pyy = 1.0 + ty * ty
        pyz = ty * tz
        pzz = 1.0 + tz * tz
        # D4 (nodes j-2..j+2; storage may start one node earlier) with the projection
        s4 = SS[3, j]
        for k in range(6):
            w = SW[3, j, k]
            if w != 0.0:
                cy = OY + 3 * (s4 + k)
                q = _put(F, S, kl, rows, cols, q, mode, row, cy, -c * w * pyy * sc)
                q = _put(F, S, kl, rows, cols, q, mode, row, cy + 1, -c * w * pyz * sc)
                q = _put(F, S, kl, rows, cols, q, mode, row + 1, cy, -c * w * pyz * sc)
                q = _put(F, S, kl, rows, cols, q, mode, row + 1, cy + 1, -c * w * pzz * sc)
        # D1, D2 of r (nodes j-1..j+1) and the mass term
        s1j = SS[0, j]
        s2j = SS[1, j]
        for k in range(3):
            node = j - 1 + k
            w1 = SW[0, j, node - s1j]
            w2 = SW[1, j, node - s2j]
            v = 2.0 * c * Tsk * w1 + c * Tk * w2 + (mu * a0 if node == j else 0.0)
            q = _put(F, S, kl, rows, cols, q, mode, row, OY + 3 * node, v * sc)
            q = _put(F, S, kl, rows, cols, q, mode, row + 1, OZ + 3 * node, v * sc)
            # 2c t* D1 T
            q = _put(F, S, kl, rows, cols, q, mode, row, OT + 3 * node, 2.0 * c * ty * w1 * sc)
            q = _put(F, S, kl, rows, cols, q, mode, row + 1, OT + 3 * node, 2.0 * c * tz * w1 * sc)
        # c r_ss* T (node j)
        q = _put(F, S, kl, rows, cols, q, mode, row, OT + 3 * j, c * ssy * sc)
        q = _put(F, S, kl, rows, cols, q, mode, row + 1, OT + 3 * j, c * ssz * sc)
        b[row] = (mu * a0 * r_hist[j, 0] + 2.0 * c * Tsk * ty + c * Tk * ssy) * sc
        b[row + 1] = (mu * a0 * r_hist[j, 1] + 2.0 * c * Tsk * tz + c * Tk * ssz) * sc
    # ---- free end, eq. BC_s1_r: D3 r = 0 at node N-2's rows, D2 r = 0 and T = 0 at node N-1's ------
    rd3 = OY + 3 * (n - 2)
    rd2 = OY + 3 * (n - 1)
    s3e = SS[2, n - 1]
    for k in range(5):
        w = SW[2, n - 1, k] * h**3
        q = _put(F, S, kl, rows, cols, q, mode, rd3, OY + 3 * (s3e + k), w)
        q = _put(F, S, kl, rows, cols, q, mode, rd3 + 1, OZ + 3 * (s3e + k), w)
    s2e = SS[1, n - 1]
    for k in range(4):
        w = SW[1, n - 1, k] * h**2
        q = _put(F, S, kl, rows, cols, q, mode, rd2, OY + 3 * (s2e + k), w)
        q = _put(F, S, kl, rows, cols, q, mode, rd2 + 1, OZ + 3 * (s2e + k), w)
    q = _put(F, S, kl, rows, cols, q, mode, OT + 3 * (n - 1), OT + 3 * (n - 1), 1.0)
    b[rd3] = 0.0
    b[rd3 + 1] = 0.0
    b[rd2] = 0.0
    b[rd2 + 1] = 0.0
    b[OT + 3 * (n - 1)] = 0.0
    return q


@njit
def bdf_step(r, r_prev, T_old, theta, theta_prev, P_Q, P_3, PQ_prev, P3_prev, x_p, xp_prev, order,
             co, SS, SW, kl, ext0, lastrow, M, ext, b, rows, cols, work):  # pragma: no cover - compiled
    """One step of order 1 (backward Euler, the start) or 2 (BDF2).

    Returns one new array: [U_y, U_z, Ω, P_Q, P_3 | r^{k+1} (2N, y/z interleaved) | T^{k+1} (N) |
    x_p^{k+1} (2) | θ^{k+1} | r^k (2N) | x_p^k (2) | P_Q^k, P_3^k | θ̌ | swaps]; the block after
    θ^{k+1} is the history the next step needs.
    """
    n = r.shape[0]
    nu = 3 * n + 5
    dt = co[11]
    if order == 1:
        a0, a1, a2 = 1.0 / dt, 1.0 / dt, 0.0
    else:
        a0, a1, a2 = 1.5 / dt, 2.0 / dt, 0.5 / dt
    co[10] = a0
    r_ext = work[: 2 * n].reshape(n, 2)
    r_hist = work[2 * n : 4 * n].reshape(n, 2)
    for j in range(n):
        for a in range(2):
            if order == 1:
                r_ext[j, a] = r[j, a]
                r_hist[j, a] = r[j, a]
            else:
                r_ext[j, a] = 2.0 * r[j, a] - r_prev[j, a]
                r_hist[j, a] = (a1 * r[j, a] - a2 * r_prev[j, a]) / a0
    th_ext = 2.0 * theta - theta_prev
    th_hist = (a1 * theta - a2 * theta_prev) / a0
    PQ_hist = (a1 * P_Q - a2 * PQ_prev) / a0
    P3_hist = (a1 * P_3 - a2 * P3_prev) / a0
    xh = work[4 * n : 4 * n + 2]
    xh[0] = (a1 * x_p[0] - a2 * xp_prev[0]) / a0
    xh[1] = (a1 * x_p[1] - a2 * xp_prev[1]) / a0
    bdf_system(r_ext, r_hist, T_old, th_ext, th_hist, PQ_hist, P3_hist, xh, co, SS, SW, kl,
               1, rows, cols, M, b)
    for i in range(nu):
        ext[i] = ext0[i]
    u = work[4 * n + 2 : 4 * n + 2 + nu]
    swaps = band_solve(M, b, kl, ext, lastrow, co[12], u)
    out = np.empty(5 + 2 * n + n + 2 + 1 + 2 * n + 2 + 2 + 1 + 1)
    for i in range(5):
        out[i] = u[i]
    o_T = 5 + 2 * n
    for j in range(n):
        out[5 + 2 * j] = u[OY + 3 * j]
        out[6 + 2 * j] = u[OZ + 3 * j]
        out[o_T + j] = u[OT + 3 * j]
    o = o_T + n
    out[o] = xh[0] + u[0] / a0
    out[o + 1] = xh[1] + u[1] / a0
    out[o + 2] = th_hist + u[2] / a0
    o += 3
    for j in range(n):
        out[o + 2 * j] = r[j, 0]
        out[o + 2 * j + 1] = r[j, 1]
    o += 2 * n
    out[o] = x_p[0]
    out[o + 1] = x_p[1]
    out[o + 2] = P_Q
    out[o + 3] = P_3
    out[o + 4] = th_ext
    out[o + 5] = swaps
    return out


@njit
def bdf_advance(r, r_prev, T_old, theta, theta_prev, P_Q, P_3, PQ_prev, P3_prev, x_p, xp_prev, order,
                n_steps, co, SS, SW, kl, ext0, lastrow, M, ext, b, rows, cols, work):
    # pragma: no cover - compiled
    """``n_steps`` (>= 1) steps of :func:`bdf_step` in one call (the first of order ``order``, the
    others BDF2), stopping after the first step whose Ω or r is not finite. Returns
    ``(out, θ_prev, n_done)``: the array of the last step taken (as :func:`bdf_step` returns it), θ^k of
    that step and the number of steps taken — the same numbers, bit for bit, as ``n_done`` calls.
    """
    n = r.shape[0]
    o_T = 5 + 2 * n
    o_x = o_T + n
    o_h = o_x + 3
    done = 0
    out = np.empty(0)
    while done < n_steps:
        out = bdf_step(r, r_prev, T_old, theta, theta_prev, P_Q, P_3, PQ_prev, P3_prev, x_p, xp_prev,
                       order, co, SS, SW, kl, ext0, lastrow, M, ext, b, rows, cols, work)
        done += 1
        theta_prev = theta
        theta = out[o_x + 2]
        finite = math.isfinite(out[2])
        for i in range(5, o_T):
            if not math.isfinite(out[i]):
                finite = False
        if not finite:
            break
        order = 2
        r = out[5:o_T].reshape(n, 2)
        T_old = out[o_T:o_x]
        x_p = out[o_x : o_x + 2]
        P_Q = out[3]
        P_3 = out[4]
        r_prev = out[o_h : o_h + 2 * n].reshape(n, 2)
        xp_prev = out[o_h + 2 * n : o_h + 2 * n + 2]
        PQ_prev = out[o_h + 2 * n + 2]
        P3_prev = out[o_h + 2 * n + 3]
    return out, theta_prev, done
