"""Compiled kernels of the second-order scheme in 3D, ``scheme="bdf2"`` with ``motion="3d"``
(see :mod:`.three_d_bdf2`).

:func:`bdf3_system` writes the coupled linear system of one step — the filament in x, y, z *and* its
line tension unknown together — straight into row-band storage (or, with ``mode = 0``, only records
its sparsity pattern); :func:`bdf3_step` assembles and solves it with :func:`.banded.band_solve` and
advances the orientation; :func:`bdf3_advance` takes many steps in one call. The equations are those
of the planar kernels (:mod:`._bdf2_kernels`) with every dot product over x, y, z, and the
orientation a rotation (module docstring of :mod:`.three_d_bdf2`).

Unknowns (4N + 9): [U (3), Ω (3), P_b (3), x_0, y_0, z_0, T_0, x_1, …] — lab U and Ω, the dipole
in body components, the tension of node j right after its position (the band stays narrow; with the
tension first, as in the planar kernels, the pivoting fills in more: 1.3× the cost per step at
N = 201).

Rows, in this order (every row has an entry on or right of its diagonal):

====================  ======================================================================
0–2                   dipole, eq. num_PQ3 in body components, BDF form (÷ a0)
3–5                   torque balance, eq. num_torque_free_dis at the extrapolated orientation (× h³)
6–8                   force balance, eq. num_force_free, T r_s linearised about (T^k, r_s*) (× h³)
node 0                base position eq. num_bc_s0_1 (x, y, z); tension flux condition at s = 0
node 1                base tangent eq. num_fix_tangent (x, y, z); eq. fila_T at node 1
node 2 … N−3          eq. fila_pos (x, y, z) (× h⁴/|c|); eq. fila_T (× h²/2|c|)
node N−2              free end D3 r = 0 (x, y, z); eq. fila_T at node N−2
node N−1              free end D2 r = 0 (x, y, z); T = 0
====================  ======================================================================
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import COMPILED, njit
from .banded import band_solve

__all__ = ["COMPILED", "bdf3_system", "bdf3_step", "bdf3_advance", "CO", "OT", "OX", "NP3"]

#: particle unknowns ahead of the filament: U (3), Ω (3), P_b (3)
NP3 = 9
#: columns (and rows) of node j: OX + 4j + a (component a of r), OT + 4j (tension)
OT, OX = 12, 9

#: layout of the float parameter vector ``co`` (a0 is set per step: 1/Δt for the first-order start,
#: 3/(2Δt) for BDF2); ``t_b``, ``db_b``: the clamp's base tangent and δb = b − α t in body components
#: (:func:`..physics.quincke3d.clamp_geometry`), ``offset`` = 1 when δb ≠ 0
CO = ("h", "mu", "c", "beta_p", "kappa", "eta", "E", "alpha", "drag", "sb", "a0", "dt", "tau",
      "gamma_axial", "t_b1", "t_b2", "t_b3", "db_b1", "db_b2", "db_b3", "offset")


@njit
def _put(F, S, kl, rows, cols, q, mode, row, col, val):  # pragma: no cover - compiled
    if mode == 0:
        rows[q] = row
        cols[q] = col
    else:
        F[np.uint64(row * S + kl + col)] += val  # unsigned: no negative-index correction
    return q + 1


@njit
def _put_r(F, S, kl, rows, cols, q, mode, row, SS, SW, d, j, cx, cy, cz):  # pragma: no cover - compiled
    """Add cx·(D x)_j + cy·(D y)_j + cz·(D z)_j to a row, D the stencil of order d+1 at node j."""
    s = SS[d, j]
    for k in range(d + 3):
        w = SW[d, j, k]
        if w != 0.0:  # the grid's weights: the same pattern in both modes
            col = OX + 4 * (s + k)
            q = _put(F, S, kl, rows, cols, q, mode, row, col, cx * w)
            q = _put(F, S, kl, rows, cols, q, mode, row, col + 1, cy * w)
            q = _put(F, S, kl, rows, cols, q, mode, row, col + 2, cz * w)
    return q


@njit
def _dv(f, SS, SW, d, j, out):  # pragma: no cover - compiled
    """Derivative of order d+1 of the (N, 3) array f at node j into ``out`` (3)."""
    s = SS[d, j]
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    for k in range(d + 3):
        w = SW[d, j, k]
        i = np.uint64(s + k)  # unsigned: no negative-index correction
        a0 += w * f[i, 0]
        a1 += w * f[i, 1]
        a2 += w * f[i, 2]
    out[0] = a0
    out[1] = a1
    out[2] = a2


@njit
def _cross_cols(F, S, kl, rows, cols, q, mode, r0, c0, v, A, f):  # pragma: no cover - compiled
    """Add f·[v]× A (3×3, into rows r0..r0+2, columns c0..c0+2)."""
    for i in range(3):
        for m in range(3):
            # ([v]× A)_{i,m} = Σ_n [v]×_{i,n} A_{n,m}, [v]× = [[0, −v2, v1], [v2, 0, −v0], [−v1, v0, 0]]
            if i == 0:
                val = -v[2] * A[1, m] + v[1] * A[2, m]
            elif i == 1:
                val = v[2] * A[0, m] - v[0] * A[2, m]
            else:
                val = -v[1] * A[0, m] + v[0] * A[1, m]
            q = _put(F, S, kl, rows, cols, q, mode, r0 + i, c0 + m, f * val)
    return q


@njit
def _cross(a, b, out):  # pragma: no cover - compiled
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit
def bdf3_system(r_ext, r_hist, T_old, P_hist, xp_hist, Rs, Am, d0, co, SS, SW, kl, mode, rows, cols, M,
                b, ext):  # pragma: no cover - compiled
    """The coupled system of one BDF step in 3D (see :mod:`.three_d_bdf2` for the equations).

    ``r_ext`` (N, 3) is the extrapolated shape r* (2r^k − r^{k−1}, or r^k for the first-order start),
    ``r_hist`` = (a1 r^k − a2 r^{k−1}) / a0, ``T_old`` the tension T^k about which the products T r_s and
    T r_ss are linearised, ``P_hist``, ``xp_hist`` likewise for the dipole (body) and the particle
    position; ``Rs`` = R* (3×3) the extrapolated orientation, and R^{k+1} ≈ (I + [Am Ω + d0]×) R*.
    Returns the number of entries written.

    ``M`` must be zero, or hold what :func:`.banded.band_solve` left in it with ``ext`` its final row
    extents: U in columns k … ext[k] of row k, zeros elsewhere (the elimination zeroes every entry
    below the diagonal, and fill never reaches right of a row's extent). Only those entries are
    cleared (a full clear of the row-band storage is ~25 % of a step at N = 101);
    :func:`bdf3_step` clears the whole of ``M`` after a solve that gave non-finite numbers.
    """
    n = r_ext.shape[0]
    h, mu, c, beta = co[0], co[1], co[2], co[3]
    kap, eta, E, al = co[4], co[5], co[6], co[7]
    drag, sb, a0, gam = co[8], co[9], co[10], co[13]
    offset = co[20] != 0.0
    S = M.shape[1] - 1
    F = M.reshape(M.size)
    if mode != 0:
        for i in range(M.shape[0]):
            for col in range(kl, kl + ext[i] - i + 1):
                M[i, col] = 0.0
    q = 0
    s3 = h**3
    sc = h**4 / abs(c)
    st = h**2 / (2.0 * abs(c)) / (1.0 + mu * beta * h / (2.0 * abs(c)))
    tb = np.empty(3)  # t* = R* t_b (the extrapolated clamp tangent), δb* = R* δb_b
    db = np.empty(3)
    for i in range(3):
        tb[i] = Rs[i, 0] * co[14] + Rs[i, 1] * co[15] + Rs[i, 2] * co[16]
        db[i] = Rs[i, 0] * co[17] + Rs[i, 1] * co[18] + Rs[i, 2] * co[19]
    gE = kap * kap * eta * E
    # ---- rows 0..2: dipole in body components, divided by a0 ---------------------------------------
    # (1 + κ/a0) P + (κ²η̄/a0) R*ᵀ [E]× (Am Ω) = P̃ − (κ²η̄/a0) R*ᵀ (E + E × d0),  E = Ē e_z
    for i in range(3):
        q = _put(F, S, kl, rows, cols, q, mode, i, 6 + i, 1.0 + kap / a0)
        for m in range(3):
            q = _put(F, S, kl, rows, cols, q, mode, i, 3 + m,
                     gE * (Rs[1, i] * Am[0, m] - Rs[0, i] * Am[1, m]) / a0)
        b[i] = P_hist[i] - gE * (-Rs[0, i] * d0[1] + Rs[1, i] * d0[0] + Rs[2, i]) / a0
    # ---- rows 3..5: torque balance at R*, times h³ ------------------------------------------------
    # η̄Ω + γ t* (t*·Ω) + E × (R* P) − t* × (r_ss − α r_sss)|₀ [− δb* × (T₀ t* − r_sss|₀)] = 0
    for i in range(3):
        for m in range(3):
            v = gam * tb[i] * tb[m] * s3
            if i == m:
                v += eta * s3
            q = _put(F, S, kl, rows, cols, q, mode, 3 + i, 3 + m, v)
    for m in range(3):  # E × (R* P): row x: −Ē (R* P)_y, row y: Ē (R* P)_x
        q = _put(F, S, kl, rows, cols, q, mode, 3, 6 + m, -E * Rs[1, m] * s3)
        q = _put(F, S, kl, rows, cols, q, mode, 4, 6 + m, E * Rs[0, m] * s3)
    s2 = SS[1, 0]
    s3n = SS[2, 0]
    for k in range(5):  # nodes 0..4: D2 (nodes 0..3) and D3 (0..4) at s = 0
        w2 = SW[1, 0, k - s2] if 0 <= k - s2 < 4 else 0.0
        w3 = SW[2, 0, k - s3n] if 0 <= k - s3n < 5 else 0.0
        wt = (w2 - al * w3) * s3
        cx = OX + 4 * k
        # −t* × v: row 0: +t2 v1 − t1 v2; row 1: −t2 v0 + t0 v2; row 2: +t1 v0 − t0 v1
        q = _put(F, S, kl, rows, cols, q, mode, 3, cx + 1, tb[2] * wt)
        q = _put(F, S, kl, rows, cols, q, mode, 3, cx + 2, -tb[1] * wt)
        q = _put(F, S, kl, rows, cols, q, mode, 4, cx + 0, -tb[2] * wt)
        q = _put(F, S, kl, rows, cols, q, mode, 4, cx + 2, tb[0] * wt)
        q = _put(F, S, kl, rows, cols, q, mode, 5, cx + 0, tb[1] * wt)
        q = _put(F, S, kl, rows, cols, q, mode, 5, cx + 1, -tb[0] * wt)
        if offset:  # + δb* × D3 r
            w = w3 * s3
            q = _put(F, S, kl, rows, cols, q, mode, 3, cx + 1, -db[2] * w)
            q = _put(F, S, kl, rows, cols, q, mode, 3, cx + 2, db[1] * w)
            q = _put(F, S, kl, rows, cols, q, mode, 4, cx + 0, db[2] * w)
            q = _put(F, S, kl, rows, cols, q, mode, 4, cx + 2, -db[0] * w)
            q = _put(F, S, kl, rows, cols, q, mode, 5, cx + 0, -db[1] * w)
            q = _put(F, S, kl, rows, cols, q, mode, 5, cx + 1, db[0] * w)
    bt = np.empty(3)
    _cross(db, tb, bt)  # δb* × t*
    if offset:  # − (δb* × t*) T₀
        for i in range(3):
            q = _put(F, S, kl, rows, cols, q, mode, 3 + i, OT, -bt[i] * s3)
    for i in range(3):
        b[3 + i] = 0.0
    # ---- rows 6..8: force balance, times h³ ------------------------------------------------------
    # −D3 r + T r_s − drag U = 0 with T r_s ≈ T^{k+1} t* + T^k D1 r^{k+1} − T^k t*  (t* = D1 r*)
    t0 = np.empty(3)
    _dv(r_ext, SS, SW, 0, 0, t0)
    T0 = T_old[0]
    s1 = SS[0, 0]
    for k in range(5):
        w1 = SW[0, 0, k - s1] if 0 <= k - s1 < 3 else 0.0
        w3 = SW[2, 0, k - s3n] if 0 <= k - s3n < 5 else 0.0
        wf = (-w3 + T0 * w1) * s3
        for a in range(3):
            q = _put(F, S, kl, rows, cols, q, mode, 6 + a, OX + 4 * k + a, wf)
    for a in range(3):
        q = _put(F, S, kl, rows, cols, q, mode, 6 + a, a, drag)
        q = _put(F, S, kl, rows, cols, q, mode, 6 + a, OT, t0[a] * s3)
        b[6 + a] = T0 * t0[a] * s3
    # ---- node 0: tension flux condition and base position ---------------------------------------
    # h [D1 T + μ̄/(2c) t*·(U [+ Ω × δb*]) + 3 r_ss·r_sss] = 0, r_ss·r_sss linearised (Newton)
    ss0 = np.empty(3)
    s30 = np.empty(3)
    _dv(r_ext, SS, SW, 1, 0, ss0)
    _dv(r_ext, SS, SW, 2, 0, s30)
    for k in range(3):
        q = _put(F, S, kl, rows, cols, q, mode, OT, OT + 4 * k, SW[0, 0, k - s1] * h)
    for a in range(3):
        q = _put(F, S, kl, rows, cols, q, mode, OT, a, h * mu * t0[a] / (2.0 * c))
    if offset:  # t*·(Ω × δb*) = Ω·(δb* × t*)
        for a in range(3):
            q = _put(F, S, kl, rows, cols, q, mode, OT, 3 + a, h * mu * bt[a] / (2.0 * c))
    q = _put_r(F, S, kl, rows, cols, q, mode, OT, SS, SW, 2, 0, 3.0 * h * ss0[0], 3.0 * h * ss0[1],
               3.0 * h * ss0[2])
    q = _put_r(F, S, kl, rows, cols, q, mode, OT, SS, SW, 1, 0, 3.0 * h * s30[0], 3.0 * h * s30[1],
               3.0 * h * s30[2])
    b[OT] = 3.0 * h * (ss0[0] * s30[0] + ss0[1] * s30[1] + ss0[2] * s30[2])
    # r_0 − α D1 r_0 − U / a0 [+ [δb*]× Am Ω] = x̃_p [+ δb* − [δb*]× d0]   (times h / max(α, h))
    for k in range(3):
        w1 = SW[0, 0, k - s1]
        wpos = -al * w1 * sb + (sb if k == 0 else 0.0)
        for a in range(3):
            q = _put(F, S, kl, rows, cols, q, mode, OX + a, OX + 4 * k + a, wpos)
    dd = np.empty(3)
    _cross(db, d0, dd)
    for a in range(3):
        q = _put(F, S, kl, rows, cols, q, mode, OX + a, a, -sb / a0)
        b[OX + a] = xp_hist[a] * sb
        if offset:
            b[OX + a] += (db[a] - dd[a]) * sb
    if offset:
        q = _cross_cols(F, S, kl, rows, cols, q, mode, OX, 3, db, Am, sb)
    # ---- node 1: base tangent (eq. num_fix_tangent), times h ------------------------------------
    # D1 r_0 + [t*]× Am Ω = t* − [t*]× d0   (r_s^{k+1}(0) = R^{k+1} t_b ≈ t* + δ × t*)
    td = np.empty(3)
    _cross(tb, d0, td)
    for k in range(3):
        w1 = SW[0, 0, k - s1] * h
        for a in range(3):
            q = _put(F, S, kl, rows, cols, q, mode, OX + 4 + a, OX + 4 * k + a, w1)
    q = _cross_cols(F, S, kl, rows, cols, q, mode, OX + 4, 3, tb, Am, h)
    for a in range(3):
        b[OX + 4 + a] = (tb[a] - td[a]) * h
    # ---- eq. fila_T at nodes 1..N-2, times h^2 / (2|c|) (as the planar kernel, over x, y, z) --------
    tj = np.empty(3)
    ssj = np.empty(3)
    s3j = np.empty(3)
    s4j = np.empty(3)
    pb = -2.0 * mu * beta
    for j in range(1, n - 1):
        row = OT + 4 * j
        _dv(r_ext, SS, SW, 0, j, tj)
        _dv(r_ext, SS, SW, 1, j, ssj)
        _dv(r_ext, SS, SW, 2, j, s3j)
        _dv(r_ext, SS, SW, 3, j, s4j)
        Tk = T_old[j]
        sT = SS[1, j]
        ss2 = ssj[0] * ssj[0] + ssj[1] * ssj[1] + ssj[2] * ssj[2]
        for k in range(4):
            w = SW[1, j, k]
            if w != 0.0:  # the grid's weights: the same pattern in both modes
                dg = -c * ss2 if sT + k == j else 0.0
                q = _put(F, S, kl, rows, cols, q, mode, row, OT + 4 * (sT + k), (2.0 * c * w + dg) * st)
        q = _put_r(F, S, kl, rows, cols, q, mode, row, SS, SW, 0, j, pb * tj[0] * st, pb * tj[1] * st,
                   pb * tj[2] * st)
        q = _put_r(F, S, kl, rows, cols, q, mode, row, SS, SW, 1, j,
                   (7.0 * c * s4j[0] - 2.0 * c * Tk * ssj[0]) * st,
                   (7.0 * c * s4j[1] - 2.0 * c * Tk * ssj[1]) * st,
                   (7.0 * c * s4j[2] - 2.0 * c * Tk * ssj[2]) * st)
        q = _put_r(F, S, kl, rows, cols, q, mode, row, SS, SW, 2, j, 12.0 * c * s3j[0] * st,
                   12.0 * c * s3j[1] * st, 12.0 * c * s3j[2] * st)
        q = _put_r(F, S, kl, rows, cols, q, mode, row, SS, SW, 3, j, 7.0 * c * ssj[0] * st,
                   7.0 * c * ssj[1] * st, 7.0 * c * ssj[2] * st)
        rhs = (-2.0 * c * Tk * ss2 + 7.0 * c * (ssj[0] * s4j[0] + ssj[1] * s4j[1] + ssj[2] * s4j[2])
               + 6.0 * c * (s3j[0] * s3j[0] + s3j[1] * s3j[1] + s3j[2] * s3j[2])
               - mu * beta * (1.0 + tj[0] * tj[0] + tj[1] * tj[1] + tj[2] * tj[2]))
        b[row] = rhs * st
        # ---- eq. fila_pos at nodes 2..N-3, times h^4/|c| (in the same loop: r*'s stencils shared) --
        # μ̄ a0 r + 2c t* D1T + 2c T_s^k D1 r + c r_ss* T + c T^k D2 r − c (I + t* t*) D4 r
        #     = μ̄ a0 r̃ + 2c T_s^k t* + c T^k r_ss*
        if j < 2 or j > n - 3:
            continue
        row = OX + 4 * j
        Tsk = SW[0, j, 0] * T_old[j - 1] + SW[0, j, 2] * T_old[j + 1]
        s4 = SS[3, j]
        for k in range(6):
            w = SW[3, j, k]
            if w != 0.0:  # the grid's weights: the same pattern in both modes
                cx = OX + 4 * (s4 + k)
                for a in range(3):
                    for bb in range(3):
                        pr = tj[a] * tj[bb] + (1.0 if a == bb else 0.0)
                        q = _put(F, S, kl, rows, cols, q, mode, row + a, cx + bb, -c * w * pr * sc)
        s1j = SS[0, j]
        s2j = SS[1, j]
        for k in range(3):
            node = j - 1 + k
            w1 = SW[0, j, node - s1j]
            w2 = SW[1, j, node - s2j]
            v = 2.0 * c * Tsk * w1 + c * Tk * w2 + (mu * a0 if node == j else 0.0)
            for a in range(3):
                q = _put(F, S, kl, rows, cols, q, mode, row + a, OX + 4 * node + a, v * sc)
                q = _put(F, S, kl, rows, cols, q, mode, row + a, OT + 4 * node, 2.0 * c * tj[a] * w1 * sc)
        for a in range(3):
            q = _put(F, S, kl, rows, cols, q, mode, row + a, OT + 4 * j, c * ssj[a] * sc)
            b[row + a] = (mu * a0 * r_hist[j, a] + 2.0 * c * Tsk * tj[a] + c * Tk * ssj[a]) * sc
    # ---- free end, eq. BC_s1_r: D3 r = 0 at node N-2's rows, D2 r = 0 and T = 0 at node N-1's ------
    rd3 = OX + 4 * (n - 2)
    rd2 = OX + 4 * (n - 1)
    s3e = SS[2, n - 1]
    for k in range(5):
        w = SW[2, n - 1, k] * h**3
        for a in range(3):
            q = _put(F, S, kl, rows, cols, q, mode, rd3 + a, OX + 4 * (s3e + k) + a, w)
    s2e = SS[1, n - 1]
    for k in range(4):
        w = SW[1, n - 1, k] * h**2
        for a in range(3):
            q = _put(F, S, kl, rows, cols, q, mode, rd2 + a, OX + 4 * (s2e + k) + a, w)
    q = _put(F, S, kl, rows, cols, q, mode, OT + 4 * (n - 1), OT + 4 * (n - 1), 1.0)
    for a in range(3):
        b[rd3 + a] = 0.0
        b[rd2 + a] = 0.0
    b[OT + 4 * (n - 1)] = 0.0
    return q


@njit
def _qmul(a0, a1, a2, a3, b0, b1, b2, b3):  # pragma: no cover - compiled
    return (
        a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
        a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
        a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
        a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
    )


@njit
def orientation_terms(q, q_prev, a0, a2, Rs, Am, d0, qc):  # pragma: no cover - compiled
    """The orientation of a BDF step: v = log(q^k ⊗ (q^{k−1})*) (the lab rotation vector of the last
    step, returned as a tuple), the extrapolated orientation q* = q^k ⊗ (q^{k−1})* ⊗ q^k into ``qc`` and
    R* = R(q*) into ``Rs``, and the linearisation R^{k+1} ≈ (I + [Am Ω + d0]×) R* into ``Am``, ``d0``.

    With q^{k+1} = exp(ξ) ⊗ q^k, ξ = (a2/a0) v + Ω/a0, the Baker–Campbell–Hausdorff formula gives
    R^{k+1} R*ᵀ = exp(ξ) exp(−v) = exp(ξ − v − ½ ξ × v + …), so Am = (I + ½[v]×)/a0,
    d0 = −(1 − a2/a0) v (in the plane, v = θ^k − θ^{k−1} about e_x: θ^{k+1} − θ*).
    """
    d0_, d1, d2, d3 = _qmul(q[0], q[1], q[2], q[3], q_prev[0], -q_prev[1], -q_prev[2], -q_prev[3])
    if d0_ < 0.0:
        d0_, d1, d2, d3 = -d0_, -d1, -d2, -d3
    sn = math.sqrt(d1 * d1 + d2 * d2 + d3 * d3)
    f = 2.0 * math.atan2(sn, d0_) / sn if sn > 0.0 else 2.0 / d0_
    v0, v1, v2 = f * d1, f * d2, f * d3
    c0, c1, c2, c3 = _qmul(d0_, d1, d2, d3, q[0], q[1], q[2], q[3])
    nc = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2 + c3 * c3)
    c0, c1, c2, c3 = c0 / nc, c1 / nc, c2 / nc, c3 / nc
    qc[0], qc[1], qc[2], qc[3] = c0, c1, c2, c3
    Rs[0, 0] = 1.0 - 2.0 * (c2 * c2 + c3 * c3)
    Rs[0, 1] = 2.0 * (c1 * c2 - c0 * c3)
    Rs[0, 2] = 2.0 * (c1 * c3 + c0 * c2)
    Rs[1, 0] = 2.0 * (c1 * c2 + c0 * c3)
    Rs[1, 1] = 1.0 - 2.0 * (c1 * c1 + c3 * c3)
    Rs[1, 2] = 2.0 * (c2 * c3 - c0 * c1)
    Rs[2, 0] = 2.0 * (c1 * c3 - c0 * c2)
    Rs[2, 1] = 2.0 * (c2 * c3 + c0 * c1)
    Rs[2, 2] = 1.0 - 2.0 * (c1 * c1 + c2 * c2)
    ia = 1.0 / a0
    hv = 0.5 * ia
    Am[0, 0], Am[0, 1], Am[0, 2] = ia, -hv * v2, hv * v1
    Am[1, 0], Am[1, 1], Am[1, 2] = hv * v2, ia, -hv * v0
    Am[2, 0], Am[2, 1], Am[2, 2] = -hv * v1, hv * v0, ia
    e = 1.0 - a2 / a0
    d0[0], d0[1], d0[2] = -e * v0, -e * v1, -e * v2
    return v0, v1, v2


@njit
def rotate_by(xi0, xi1, xi2, q, out):  # pragma: no cover - compiled
    """exp(ξ) ⊗ q, normalised, into ``out`` (the rotation by the lab vector ξ, as quincke3d.quat_exp)."""
    a = math.sqrt(xi0 * xi0 + xi1 * xi1 + xi2 * xi2)
    if a < 1e-8:
        fa = 0.5 - a * a / 48.0
        e0, e1, e2, e3 = 1.0 - a * a / 8.0, fa * xi0, fa * xi1, fa * xi2
        ne = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3)
        e0, e1, e2, e3 = e0 / ne, e1 / ne, e2 / ne, e3 / ne
    else:
        fa = math.sin(0.5 * a) / a
        e0, e1, e2, e3 = math.cos(0.5 * a), fa * xi0, fa * xi1, fa * xi2
    w0, w1, w2, w3 = _qmul(e0, e1, e2, e3, q[0], q[1], q[2], q[3])
    nw = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2 + w3 * w3)
    out[0], out[1], out[2], out[3] = w0 / nw, w1 / nw, w2 / nw, w3 / nw


@njit
def bdf3_step(r, r_prev, T_old, q, q_prev, P, P_prev, x_p, xp_prev, order, co, SS, SW, kl, ext0, lastrow,
              M, ext, b, rows, cols, work):  # pragma: no cover - compiled
    """One step of order 1 (backward Euler, the start) or 2 (BDF2).

    Returns one new array: [U (3), Ω (3), P_b (3) | r^{k+1} (3N, x/y/z interleaved) | T^{k+1} (N) |
    x_p^{k+1} (3) | q^{k+1} (4) | q* (4) | r^k (3N) | x_p^k (3) | P_b^k (3) | swaps]; the block after
    q* is the history the next step needs.
    """
    n = r.shape[0]
    nu = 4 * n + NP3
    dt = co[11]
    if order == 1:
        a0, a1, a2 = 1.0 / dt, 1.0 / dt, 0.0
    else:
        a0, a1, a2 = 1.5 / dt, 2.0 / dt, 0.5 / dt
    co[10] = a0
    r_ext = work[: 3 * n].reshape(n, 3)
    r_hist = work[3 * n : 6 * n].reshape(n, 3)
    for j in range(n):
        for a in range(3):
            if order == 1:
                r_ext[j, a] = r[j, a]
                r_hist[j, a] = r[j, a]
            else:
                r_ext[j, a] = 2.0 * r[j, a] - r_prev[j, a]
                r_hist[j, a] = (a1 * r[j, a] - a2 * r_prev[j, a]) / a0
    g = work[6 * n : 6 * n + 28]  # P̃ (3), x̃_p (3), R* (9), Am (9), q* (4)
    Ph = g[0:3]
    xh = g[3:6]
    for a in range(3):
        Ph[a] = (a1 * P[a] - a2 * P_prev[a]) / a0
        xh[a] = (a1 * x_p[a] - a2 * xp_prev[a]) / a0
    Rs = g[6:15].reshape(3, 3)
    Am = g[15:24].reshape(3, 3)
    qc = g[24:28]
    d0 = np.empty(3)
    v0, v1, v2 = orientation_terms(q, q_prev, a0, a2, Rs, Am, d0, qc)
    bdf3_system(r_ext, r_hist, T_old, Ph, xh, Rs, Am, d0, co, SS, SW, kl, 1, rows, cols, M, b, ext)
    for i in range(nu):
        ext[i] = ext0[i]
    u = work[6 * n + 28 : 6 * n + 28 + nu]
    swaps = band_solve(M, b, kl, ext, lastrow, co[12], u)
    finite = True
    for i in range(nu):
        if not math.isfinite(u[i]):
            finite = False
    if not finite:  # the elimination may have left non-finite numbers anywhere: clear all
        M[:, :] = 0.0
        for i in range(nu):
            ext[i] = -1
    out = np.empty(NP3 + 3 * n + n + 3 + 4 + 4 + 3 * n + 3 + 3 + 1)
    for i in range(NP3):
        out[i] = u[i]
    o_T = NP3 + 3 * n
    for j in range(n):
        for a in range(3):
            out[NP3 + 3 * j + a] = u[OX + 4 * j + a]
        out[o_T + j] = u[OT + 4 * j]
    o = o_T + n
    for a in range(3):
        out[o + a] = xh[a] + u[a] / a0
    # q^{k+1} = exp(ξ) ⊗ q^k, ξ = (a2/a0) v + Ω/a0 (in the plane θ^{k+1} = (a1θ^k − a2θ^{k−1} + Ω)/a0)
    f = a2 / a0
    qn = out[o + 3 : o + 7]
    rotate_by(f * v0 + u[3] / a0, f * v1 + u[4] / a0, f * v2 + u[5] / a0, q, qn)
    for i in range(4):
        out[o + 7 + i] = qc[i]
    o += 11
    for j in range(n):
        for a in range(3):
            out[o + 3 * j + a] = r[j, a]
    o += 3 * n
    for a in range(3):
        out[o + a] = x_p[a]
        out[o + 3 + a] = P[a]
    out[o + 6] = swaps
    return out


@njit
def bdf3_advance(r, r_prev, T_old, q, q_prev, P, P_prev, x_p, xp_prev, order, n_steps, co, SS, SW, kl,
                 ext0, lastrow, M, ext, b, rows, cols, work):  # pragma: no cover - compiled
    """``n_steps`` (>= 1) steps of :func:`bdf3_step` in one call (the first of order ``order``, the
    others BDF2), stopping after the first step whose Ω or r is not finite. Returns
    ``(out, q^k, n_done)``: the array of the last step taken (as :func:`bdf3_step` returns it), the
    orientation before it and the number of steps taken — the same numbers, bit for bit, as
    ``n_done`` calls.
    """
    n = r.shape[0]
    o_T = NP3 + 3 * n
    o_x = o_T + n
    o_h = o_x + 11
    done = 0
    out = np.empty(0)
    q_k = q.copy()
    while done < n_steps:
        out = bdf3_step(r, r_prev, T_old, q, q_prev, P, P_prev, x_p, xp_prev, order, co, SS, SW, kl, ext0,
                        lastrow, M, ext, b, rows, cols, work)
        done += 1
        q_k = q
        finite = True
        for i in range(o_T):
            if not math.isfinite(out[i]):
                finite = False
        if not finite:
            break
        order = 2
        q_prev = q
        q = out[o_x + 3 : o_x + 7]
        r = out[NP3:o_T].reshape(n, 3)
        T_old = out[o_T:o_x]
        x_p = out[o_x : o_x + 3]
        P = out[6:9]
        r_prev = out[o_h : o_h + 3 * n].reshape(n, 3)
        xp_prev = out[o_h + 3 * n : o_h + 3 * n + 3]
        P_prev = out[o_h + 3 * n + 3 : o_h + 3 * n + 6]
    return out, q_k, done
