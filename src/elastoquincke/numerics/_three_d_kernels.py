"""Compiled kernels of the 3D scheme (:class:`.three_d.ThreeDStepper`), used by
:class:`.three_d_fast.FastThreeDStepper`.

One call of :func:`three_d_step` does the whole step: the tension solve of eq. fila_T from r^k, the
assembly of the coupled system (3N + 9 unknowns) straight into row-band storage, its elimination
(:func:`.banded.band_solve`) and the orientation update q^{k+1} = exp(Δt Ω^{k+1}/2) ⊗ q^k. The numbers
are those of ``ThreeDStepper`` (same stencils, row scaling and lagged quantities); only the order of
the rows differs, which changes the solution at the level of round-off.

Row order (``pos``), unknowns as in ``ThreeDStepper`` ([U (3), Ω (3), P_b (3), x_0, y_0, z_0, …]):

======  ================================================  ==================
pos     equation                                          ThreeDStepper row
======  ================================================  ==================
0–2     dipole, eq. num_PQ3 in body components (× Δt)     0–2
3–5     base position, eq. num_bc_s0_1                    9–11
6–8     base tangent, eq. num_fix_tangent (× h)           12–14
9–11    force balance, eq. num_force_free (× h³)          6–8
12–14   torque balance, eq. num_torque_free_dis (× h³)    3–5
15 …    eq. fila_pos at nodes 2 … N−3 (× h⁴/|c|)          same
last    free end, eq. BC_s1_r: D3 x, y, z; D2 x, y, z      last+3…5, last+0…2
======  ================================================  ==================
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import COMPILED, njit
from ._paper_kernels import tension_sweep
from .banded import band_solve

__all__ = ["COMPILED", "three_d_step", "three_d_diagnostics", "PRM", "ROW_OF", "BW_SIZE"]

#: layout of the float parameter vector ``prm``
PRM = ("h", "dt", "mu", "c", "beta_p", "kappa", "eta", "E", "alpha", "drag", "sb", "sc", "tau",
       "gamma_axial", "t_1", "t_2", "t_3", "db_1", "db_2", "db_3", "offset")
#: the clamp (body components, :func:`..physics.quincke3d.clamp_geometry`): base tangent t at
#: ``prm[14:17]``, δb = b − α t at ``prm[17:20]``, ``prm[20]`` = 1 when δb ≠ 0 (off-centre clamp)
#: layout of the boundary-weight vector ``bw``: base stencils over nodes 0..4 (already scaled),
#: free-end stencils over nodes N-5..N-1 (scaled), centred interior weights
#: wt = (D2 − α D3)·h³ [0:5], w1f = D1·h³ [5:10], w3f = D3·h³ [10:15], wpos [15:20], w1b = D1·h [20:25],
#: w2e·h² [25:30], w3e·h³ [30:35], w1c [35:40], w2c [40:45], w4c [45:50]
BW_SIZE = 50
#: position of ThreeDStepper's rows 0..14 in the fast ordering
ROW_OF = (0, 1, 2, 12, 13, 14, 9, 10, 11, 3, 4, 5, 6, 7, 8)


@njit
def _qmul(a0, a1, a2, a3, b0, b1, b2, b3):  # pragma: no cover - compiled
    return (
        a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
        a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
        a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
        a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
    )


@njit
def _rot(q0, q1, q2, q3, R):  # pragma: no cover - compiled
    """R(q) into the 3×3 array R (as :func:`..physics.quincke3d.rotation_matrix`)."""
    R[0, 0] = 1.0 - 2.0 * (q2 * q2 + q3 * q3)
    R[0, 1] = 2.0 * (q1 * q2 - q0 * q3)
    R[0, 2] = 2.0 * (q1 * q3 + q0 * q2)
    R[1, 0] = 2.0 * (q1 * q2 + q0 * q3)
    R[1, 1] = 1.0 - 2.0 * (q1 * q1 + q3 * q3)
    R[1, 2] = 2.0 * (q2 * q3 - q0 * q1)
    R[2, 0] = 2.0 * (q1 * q3 - q0 * q2)
    R[2, 1] = 2.0 * (q2 * q3 + q0 * q1)
    R[2, 2] = 1.0 - 2.0 * (q1 * q1 + q2 * q2)


@njit
def _deriv(f, SS, SW, d, j, a):  # pragma: no cover - compiled
    """Derivative of order d+1 of component a of the (N, 3) array f at node j (stencil width d+3)."""
    s = SS[d, j]
    acc = 0.0
    for k in range(d + 3):
        acc += SW[d, j, k] * f[s + k, a]
    return acc


@njit
def tension_solve(r, U, prm, SS, SW, T, t_int, tri):  # pragma: no cover - compiled
    """T^{k+1} of eq. fila_T from r^k into ``T``; the tangents r_s^k go to ``t_int`` (N, 3).

    Rows: 0 — base condition (× h, one-sided D1), combined with row 1 to drop its T_2 entry;
    1 … N−2 — T_ss − ½|r_ss|² T = rhs; N−1 — T = 0: a tridiagonal system, solved without pivoting
    (as the planar compiled kernel does).
    """
    n = r.shape[0]
    h, mu, c, beta = prm[0], prm[2], prm[3], prm[4]
    ih2 = 1.0 / h**2
    diag = tri[0]
    rhs = tri[1]
    cp = tri[2]
    pc = mu * beta / c
    flux = 0.0
    # centred weights (node 2): D1 at offsets -1, +1; D2 -1, 0, +1; D3 -2, -1, +1, +2; D4 -2..+2
    a1m, a1p = SW[0, 2, 0], SW[0, 2, 2]
    b2m, b20, b2p = SW[1, 2, 0], SW[1, 2, 1], SW[1, 2, 2]
    c3mm, c3m, c3p, c3pp = SW[2, 2, 0], SW[2, 2, 1], SW[2, 2, 3], SW[2, 2, 4]
    d4mm, d4m, d40, d4p, d4pp = SW[3, 2, 0], SW[3, 2, 1], SW[3, 2, 2], SW[3, 2, 3], SW[3, 2, 4]
    for j in range(2, n - 2):  # branch-free interior
        ss2 = 0.0
        s2 = 0.0
        d24 = 0.0
        d33 = 0.0
        for a in range(3):
            fmm = r[j - 2, a]
            fm = r[j - 1, a]
            f0 = r[j, a]
            fp = r[j + 1, a]
            fpp = r[j + 2, a]
            s1 = a1m * fm + a1p * fp
            v2 = b2m * fm + b20 * f0 + b2p * fp
            v3 = c3mm * fmm + c3m * fm + c3p * fp + c3pp * fpp
            v4 = d4mm * fmm + d4m * fm + d40 * f0 + d4p * fp + d4pp * fpp
            t_int[j, a] = s1
            s2 += s1 * s1
            ss2 += v2 * v2
            d24 += v2 * v4
            d33 += v3 * v3
        pen = pc * (1.0 - s2)
        rhs[j] = 0.5 * (-7.0 * d24 - 6.0 * d33 - pen)
        diag[j] = -2.0 * ih2 - 0.5 * ss2
    for j in (0, 1, n - 2, n - 1):  # the ends: the grid's stencils
        ss2 = 0.0
        s2 = 0.0
        d24 = 0.0
        d33 = 0.0
        d23 = 0.0
        sU = 0.0
        for a in range(3):
            s1 = _deriv(r, SS, SW, 0, j, a)
            v2 = _deriv(r, SS, SW, 1, j, a)
            v3 = _deriv(r, SS, SW, 2, j, a)
            t_int[j, a] = s1
            if j == 0:
                d23 += v2 * v3
                sU += s1 * U[a]
            elif j < n - 1:
                v4 = _deriv(r, SS, SW, 3, j, a)
                s2 += s1 * s1
                ss2 += v2 * v2
                d24 += v2 * v4
                d33 += v3 * v3
        if j == 0:
            flux = -3.0 * d23 - mu * sU / (2.0 * c)
        elif j < n - 1:
            pen = pc * (1.0 - s2)
            rhs[j] = 0.5 * (-7.0 * d24 - 6.0 * d33 - pen)
            diag[j] = -2.0 * ih2 - 0.5 * ss2
    tension_sweep(SS, SW, h, ih2, flux, diag, rhs, cp, T, n)


@njit
def three_d_assemble(r, T, t_int, x_p, P, Rk, Rc, G, prm, bw, kl, M, b):  # pragma: no cover
    """The coupled system in row-band storage ``M`` (rows in the order of the module docstring) and
    its right-hand side ``b``; ``Rk`` = R(q^k), ``Rc`` = Ř; ``G`` (4, 3): the lab clamp vectors t^k,
    ť, δb^k, δb̌ (:class:`.three_d.ThreeDStepper`: the extra base terms of an off-centre clamp)."""
    n = r.shape[0]
    h, dt, mu, c = prm[0], prm[1], prm[2], prm[3]
    kap, eta, E, drag, sb, sc = prm[5], prm[6], prm[7], prm[9], prm[10], prm[11]
    M[:, :] = 0.0
    mdt = mu / dt
    d1m = bw[36]
    d1p = bw[38]
    for j in range(2, n - 2):
        Tj = T[j]
        Ts = d1m * T[j - 1] + d1p * T[j + 1]
        row = 15 + 3 * (j - 2)
        for o in range(5):
            dp = (mdt if o == 2 else 0.0) + 2.0 * c * Ts * bw[35 + o] + c * Tj * bw[40 + o]
            cw = c * bw[45 + o]
            col = 9 + 3 * (j + o - 2)
            for a in range(3):
                for bb in range(3):
                    v = -cw * t_int[j, a] * t_int[j, bb]
                    if a == bb:
                        v += dp - cw
                    M[row + a, col + bb - row - a + kl] = v * sc
        for a in range(3):
            b[row + a] = (mdt * sc) * r[j, a]
    g2 = kap * kap * eta
    s3 = h**3
    T0 = T[0]
    # [E]× with E = (0, 0, E): rows (0, -E, 0), (E, 0, 0), (0, 0, 0)
    for i in range(3):
        # pos 0..2: dipole. (1+κΔt) P_i + κ²η̄Δt² ((R^k)ᵀ[E]×)_{i,m} Ω_m = P_i^k − κ²η̄Δt ((R^k)ᵀ E)_i
        pr = i
        M[pr, 6 + i - pr + kl] += 1.0 + kap * dt
        # ((R^k)ᵀ [E]×)_{i,0} = R[1,i] E, _{i,1} = −R[0,i] E, _{i,2} = 0
        M[pr, 3 - pr + kl] += g2 * dt * dt * Rk[1, i] * E
        M[pr, 4 - pr + kl] += -g2 * dt * dt * Rk[0, i] * E
        b[pr] = P[i] - g2 * dt * Rk[2, i] * E
        # pos 3..5: base position: sb (r_0 − α D1 r_0) − Δt sb U = sb x_p^k
        pr = 3 + i
        M[pr, i - pr + kl] += -dt * sb
        for k in range(5):
            M[pr, 9 + 3 * k + i - pr + kl] += bw[15 + k]
        b[pr] = x_p[i] * sb
        # pos 6..8: tangent: h D1 r_0 − h Δt [e_p^k]× Ω = −h e_p^k
        pr = 6 + i
        for k in range(5):
            M[pr, 9 + 3 * k + i - pr + kl] += bw[20 + k]
        b[pr] = G[0, i] * h
        # pos 9..11: force: (−D3 + T0 D1) r h³ − drag h³ U = 0
        pr = 9 + i
        M[pr, i - pr + kl] += drag
        for k in range(5):
            M[pr, 9 + 3 * k + i - pr + kl] += -bw[10 + k] + T0 * bw[5 + k]
        b[pr] = 0.0
        # pos 12..14: torque: η̄ h³ Ω + h³ [E]× Ř P_b − [ť]× (D2 − α D3) r h³ = 0
        pr = 12 + i
        M[pr, 3 + i - pr + kl] += eta * s3
        b[pr] = 0.0
    # tangent rows, Ω columns: −h Δt [e_p]×
    ep0, ep1, ep2 = -G[0, 0], -G[0, 1], -G[0, 2]  # minus the tangent t^k (e_p^k: radial clamp)
    f = -dt * h
    M[6, 4 - 6 + kl] += f * (-ep2)
    M[6, 5 - 6 + kl] += f * ep1
    M[7, 3 - 7 + kl] += f * ep2
    M[7, 5 - 7 + kl] += f * (-ep0)
    M[8, 3 - 8 + kl] += f * (-ep1)
    M[8, 4 - 8 + kl] += f * ep0
    # torque rows, Ω columns: the optional axial drag h³ γ ť ťᵀ
    ga = prm[13] * s3
    for i in range(3):
        for m in range(3):
            M[12 + i, 3 + m - 12 - i + kl] += ga * G[1, i] * G[1, m]
    # torque rows, P columns: h³ ([E]× Ř)_{i,m}: row 0 = −E Ř[1, m], row 1 = E Ř[0, m], row 2 = 0
    for m in range(3):
        M[12, 6 + m - 12 + kl] += -E * Rc[1, m] * s3
        M[13, 6 + m - 13 + kl] += E * Rc[0, m] * s3
    # torque rows, r columns: −[ť]× ⊗ wt with ť = −Ř e_z
    t0, t1, t2 = G[1, 0], G[1, 1], G[1, 2]
    for k in range(5):
        w = bw[k]
        cx = 9 + 3 * k
        # [ť]× = [[0, −t2, t1], [t2, 0, −t0], [−t1, t0, 0]]
        M[12, cx + 1 - 12 + kl] += t2 * w
        M[12, cx + 2 - 12 + kl] += -t1 * w
        M[13, cx + 0 - 13 + kl] += -t2 * w
        M[13, cx + 2 - 13 + kl] += t0 * w
        M[14, cx + 0 - 14 + kl] += t1 * w
        M[14, cx + 1 - 14 + kl] += -t0 * w
    if prm[20] != 0.0:
        # off-centre clamp: torque += δb̌ × (T₀ ť − D3 r) h³; base position: + Δt sb [δb^k]× Ω = sb δb^k
        q0, q1, q2 = G[3, 0], G[3, 1], G[3, 2]
        b[12] += s3 * T0 * (q1 * t2 - q2 * t1)
        b[13] += s3 * T0 * (q2 * t0 - q0 * t2)
        b[14] += s3 * T0 * (q0 * t1 - q1 * t0)
        for k in range(5):
            w = bw[10 + k]
            cx = 9 + 3 * k
            M[12, cx + 1 - 12 + kl] += -q2 * w
            M[12, cx + 2 - 12 + kl] += q1 * w
            M[13, cx + 0 - 13 + kl] += q2 * w
            M[13, cx + 2 - 13 + kl] += -q0 * w
            M[14, cx + 0 - 14 + kl] += -q1 * w
            M[14, cx + 1 - 14 + kl] += q0 * w
        d0, d1, d2 = G[2, 0], G[2, 1], G[2, 2]
        f = dt * sb
        M[3, 4 - 3 + kl] += -f * d2
        M[3, 5 - 3 + kl] += f * d1
        M[4, 3 - 4 + kl] += f * d2
        M[4, 5 - 4 + kl] += -f * d0
        M[5, 3 - 5 + kl] += -f * d1
        M[5, 4 - 5 + kl] += f * d0
        b[3] += d0 * sb
        b[4] += d1 * sb
        b[5] += d2 * sb
    # free end: D3 (pos last..last+2), D2 (last+3..last+5), nodes N-5..N-1
    last = 15 + 3 * (n - 4)
    for k in range(5):
        cx = 9 + 3 * (n - 5 + k)
        for a in range(3):
            M[last + a, cx + a - last - a + kl] += bw[30 + k]
            M[last + 3 + a, cx + a - last - 3 - a + kl] += bw[25 + k]
    for i in range(6):
        b[last + i] = 0.0


@njit
def three_d_step(r, U, omega, x_p, q, q_prev, P, prm, SS, SW, bw, ext0, lastrow, kl, M, ext, work, R):
    # pragma: no cover - compiled
    """One step. Returns one new array ``[u (3N+9), T (N), x_p^{k+1} (3), q^{k+1} (4), q̌ (4), swaps]``.
    ``M``, ``ext``, ``work`` (3N + (3N+9) + 3N) and ``R`` (2, 3, 3) are scratch; ``omega`` (Ω^k) enters
    the tension flux of an off-centre clamp only (base velocity U^k + Ω^k × δb^k)."""
    n = r.shape[0]
    nu = 3 * n + 9
    out = np.empty(nu + n + 12)
    u = out[:nu]
    T = out[nu : nu + n]
    tri = work[: 3 * n].reshape(3, n)
    b = work[3 * n : 3 * n + nu]
    t_int = work[3 * n + nu : 3 * n + nu + 3 * n].reshape(n, 3)
    _rot(q[0], q[1], q[2], q[3], R[0])
    G = np.empty((4, 3))
    Ue = np.empty(3)
    for i in range(3):
        G[0, i] = R[0, i, 0] * prm[14] + R[0, i, 1] * prm[15] + R[0, i, 2] * prm[16]
        G[2, i] = R[0, i, 0] * prm[17] + R[0, i, 1] * prm[18] + R[0, i, 2] * prm[19]
        Ue[i] = U[i]
    if prm[20] != 0.0:
        Ue[0] += omega[1] * G[2, 2] - omega[2] * G[2, 1]
        Ue[1] += omega[2] * G[2, 0] - omega[0] * G[2, 2]
        Ue[2] += omega[0] * G[2, 1] - omega[1] * G[2, 0]
    tension_solve(r, Ue, prm, SS, SW, T, t_int, tri)
    # Ř = q^k ⊗ (q^{k−1})* ⊗ q^k, normalised
    d0, d1, d2, d3 = _qmul(q[0], q[1], q[2], q[3], q_prev[0], -q_prev[1], -q_prev[2], -q_prev[3])
    c0, c1, c2, c3 = _qmul(d0, d1, d2, d3, q[0], q[1], q[2], q[3])
    nc = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2 + c3 * c3)
    c0, c1, c2, c3 = c0 / nc, c1 / nc, c2 / nc, c3 / nc
    _rot(c0, c1, c2, c3, R[1])
    for i in range(3):
        G[1, i] = R[1, i, 0] * prm[14] + R[1, i, 1] * prm[15] + R[1, i, 2] * prm[16]
        G[3, i] = R[1, i, 0] * prm[17] + R[1, i, 1] * prm[18] + R[1, i, 2] * prm[19]
    three_d_assemble(r, T, t_int, x_p, P, R[0], R[1], G, prm, bw, kl, M, b)
    for i in range(nu):
        ext[i] = ext0[i]
    swaps = band_solve(M, b, kl, ext, lastrow, prm[12], u)
    dt = prm[1]
    for i in range(3):
        out[nu + n + i] = x_p[i] + dt * u[i]
    # q^{k+1} = exp(Δt Ω / 2) ⊗ q^k (as physics.quincke3d.quat_exp), normalised
    v0, v1, v2 = dt * u[3], dt * u[4], dt * u[5]
    a = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    if a < 1e-8:
        fa = 0.5 - a * a / 48.0
        e0, e1, e2, e3 = 1.0 - a * a / 8.0, fa * v0, fa * v1, fa * v2
        ne = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3)
        e0, e1, e2, e3 = e0 / ne, e1 / ne, e2 / ne, e3 / ne
    else:
        fa = math.sin(0.5 * a) / a
        e0, e1, e2, e3 = math.cos(0.5 * a), fa * v0, fa * v1, fa * v2
    w0, w1, w2, w3 = _qmul(e0, e1, e2, e3, q[0], q[1], q[2], q[3])
    nw = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2 + w3 * w3)
    o = nu + n + 3
    out[o], out[o + 1], out[o + 2], out[o + 3] = w0 / nw, w1 / nw, w2 / nw, w3 / nw
    out[o + 4], out[o + 5], out[o + 6], out[o + 7] = c0, c1, c2, c3
    out[o + 8] = swaps
    return out


@njit
def three_d_diagnostics(r, SS, SW, tc, alpha):  # pragma: no cover - compiled
    """(elastic torque ť × (r_ss − α r_sss) at s = 0 as a 3-vector, max_s | |r_s| − 1 |)."""
    n = r.shape[0]
    err = 0.0
    for j in range(n):
        s = 0.0
        for a in range(3):
            v = _deriv(r, SS, SW, 0, j, a)
            s += v * v
        e = abs(math.sqrt(s) - 1.0)
        if e > err or e != e:
            err = e
    v = np.empty(3)
    for a in range(3):
        v[a] = _deriv(r, SS, SW, 1, 0, a) - alpha * _deriv(r, SS, SW, 2, 0, a)
    el = np.empty(3)
    el[0] = tc[1] * v[2] - tc[2] * v[1]
    el[1] = tc[2] * v[0] - tc[0] * v[2]
    el[2] = tc[0] * v[1] - tc[1] * v[0]
    return el, err
