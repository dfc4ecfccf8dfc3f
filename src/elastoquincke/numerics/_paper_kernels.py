"""Compiled kernels of the paper's scheme (Appendix A), used by :class:`.fast.FastPaperStepper`.

One call of :func:`paper_step` does the whole step of :class:`.paper_numpy.PaperStepper` — the tension
solve of eq. fila_T from r^k, the assembly of the coupled banded system (eqs. fila_pos, num_bc_s0_1,
num_fix_tangent, BC_s1_r, num_force_free, num_torque_free_dis, num_PQ3) straight into row-band
storage, and its elimination (:func:`.banded.band_solve`) — without allocating anything but the
two arrays the new state keeps. The numbers are those of ``PaperStepper`` (same stencils, same row
scaling, same lagged quantities); only the order of the rows differs (the boundary rows are moved
next to the columns they touch so that the band is 6 below / 7 above instead of 8 / 12), which
changes the solution at the level of round-off only.

Row order (``pos``) of the coupled system, unknowns as in ``PaperStepper``
([U_y, U_z, Ω, P_Q, P_3, y_0, z_0, …, y_{N−1}, z_{N−1}]):

====  =========================================================  ===============
pos   equation                                                   PaperStepper row
====  =========================================================  ===============
0, 1  dipole, eq. num_PQ3 (× Δt)                                  0, 1
2, 3  base position, eq. num_bc_s0_1                              5, 6
4, 5  base tangent, eq. num_fix_tangent                           7, 8
6, 7  force-free, eq. num_force_free (× h³)                       3, 4
8     torque-free, eq. num_torque_free_dis (× h³)                 2
9 …   eq. fila_pos at nodes 2 … N−3 (× h⁴/|c|)                    same
last  free end, eq. BC_s1_r: D3 y, D3 z, D2 y, D2 z              last+2, +3, +0, +1
====  =========================================================  ===============
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import COMPILED, njit
from .banded import band_solve

__all__ = ["COMPILED", "paper_step", "paper_advance", "prescribed_step", "paper_diagnostics", "PRM", "BW",
           "ROW_OF"]

#: layout of the float parameter vector ``prm``
PRM = ("h", "dt", "mu", "c", "beta_p", "kappa", "eta", "E", "alpha", "drag", "sb", "sc", "tau")
#: layout of the boundary-weight vector ``bw`` (offset, length)
BW = {"wt": (0, 5), "w1f": (5, 5), "w3f": (10, 5), "wpos": (15, 3), "w1b": (18, 3), "w2e": (21, 4),
      "w3e": (25, 5), "w1c": (30, 5), "w2c": (35, 5), "w4c": (40, 5)}
BW_SIZE = 45
#: position of PaperStepper's rows 0..8 in the fast ordering
ROW_OF = (0, 1, 8, 6, 7, 2, 3, 4, 5)


@njit
def _stencil(f, SS, SW, d, j):  # pragma: no cover - compiled
    """Derivative of order d+1 of the (N, 2) array f at node j, as (y, z) (stencil width d+3)."""
    s = SS[d, j]
    ay = 0.0
    az = 0.0
    for k in range(d + 3):
        w = SW[d, j, k]
        ay += w * f[s + k, 0]
        az += w * f[s + k, 1]
    return ay, az


@njit
def _derivs(r, SS, SW, j):  # pragma: no cover - compiled
    """(r_s, r_ss, r_sss, r_ssss) at node j from the stored stencils, as 8 floats (y, z each)."""
    sy, sz = _stencil(r, SS, SW, 0, j)
    ssy, ssz = _stencil(r, SS, SW, 1, j)
    s3y, s3z = _stencil(r, SS, SW, 2, j)
    s4y, s4z = _stencil(r, SS, SW, 3, j)
    return sy, sz, ssy, ssz, s3y, s3z, s4y, s4z


@njit
def tension_sweep(SS, SW, h, ih2, flux, diag, rhs, cp, T, n):  # pragma: no cover - compiled
    """Solve the tridiagonal tension system of eq. fila_T (interior rows in ``diag``/``rhs``, the
    off-diagonals 1/h²) with the base condition ``flux`` at s = 0 (one-sided first derivative) and
    T = 0 at s = 1; ``rhs`` and ``cp`` are work arrays. Shared by the planar and the 3D kernels."""
    # row 0 (one-sided D1 times h) minus (a2 / ih2) × row 1
    s0 = SS[0, 0]
    a0 = SW[0, 0, 0 - s0] * h
    a1 = SW[0, 0, 1 - s0] * h
    a2 = SW[0, 0, 2 - s0] * h
    f = a2 / ih2
    A0 = a0 - f * ih2
    B0 = a1 - f * diag[1]
    b0 = h * flux - f * rhs[1]
    # Thomas sweep: cp = eliminated super-diagonal, rhs overwritten by the eliminated right side
    cp[0] = B0 / A0
    rhs[0] = b0 / A0
    for i in range(1, n - 1):
        inv = 1.0 / (diag[i] - ih2 * cp[i - 1])
        cp[i] = ih2 * inv
        rhs[i] = (rhs[i] - ih2 * rhs[i - 1]) * inv
    T[n - 1] = 0.0
    for i in range(n - 2, -1, -1):
        T[i] = rhs[i] - cp[i] * T[i + 1]


@njit
def tension_solve(r, U, prm, SS, SW, T, t_int, tri):  # pragma: no cover - compiled
    """T^{k+1} of eq. fila_T from r^k into ``T``; the tangents r_s^k (nodes 0..N-2) go to ``t_int``.

    Rows: 0 — base condition 2c T_s + 6c r_ss·r_sss = −μ̄ r_s·U^k (× h, one-sided D1); 1 … N−2 —
    T_ss − ½|r_ss|² T = rhs; N−1 — T = 0. Row 0 is first combined with row 1 to drop its T_2
    entry, which leaves a tridiagonal system (weakly diagonally dominant), solved without pivoting.
    ``tri`` is (3, N) work space. At the nodes 2..N-3 the centred stencils are applied with their
    non-zero weights only (the weights are those of the grid, identical at every interior node).
    """
    n = r.shape[0]
    h, mu, c, beta = prm[0], prm[2], prm[3], prm[4]
    ih2 = 1.0 / h**2
    diag = tri[0]
    rhs = tri[1]
    cp = tri[2]
    pc = mu * beta / c
    # node 0: the flux of the base condition
    sy, sz, ssy, ssz, s3y, s3z, s4y, s4z = _derivs(r, SS, SW, 0)
    t_int[0, 0] = sy
    t_int[0, 1] = sz
    flux = -3.0 * (ssy * s3y + ssz * s3z) - mu * (sy * U[0] + sz * U[1]) / (2.0 * c)
    # centred weights (node 2): D1 at offsets -1, +1; D2 -1, 0, +1; D3 -2, -1, +1, +2; D4 -2..+2
    a1m, a1p = SW[0, 2, 0], SW[0, 2, 2]
    b2m, b20, b2p = SW[1, 2, 0], SW[1, 2, 1], SW[1, 2, 2]
    c3mm, c3m, c3p, c3pp = SW[2, 2, 0], SW[2, 2, 1], SW[2, 2, 3], SW[2, 2, 4]
    d4mm, d4m, d40, d4p, d4pp = SW[3, 2, 0], SW[3, 2, 1], SW[3, 2, 2], SW[3, 2, 3], SW[3, 2, 4]
    for j in (1, n - 2):  # centred D1, D2 but one-sided D3, D4
        sy, sz, ssy, ssz, s3y, s3z, s4y, s4z = _derivs(r, SS, SW, j)
        t_int[j, 0] = sy
        t_int[j, 1] = sz
        pen = pc * (1.0 - (sy * sy + sz * sz))
        rhs[j] = 0.5 * (-7.0 * (ssy * s4y + ssz * s4z) - 6.0 * (s3y * s3y + s3z * s3z) - pen)
        diag[j] = -2.0 * ih2 - 0.5 * (ssy * ssy + ssz * ssz)
    for j in range(2, n - 2):  # branch-free interior
        ymm = r[j - 2, 0]
        ym = r[j - 1, 0]
        y0 = r[j, 0]
        yp = r[j + 1, 0]
        ypp = r[j + 2, 0]
        zmm = r[j - 2, 1]
        zm = r[j - 1, 1]
        z0 = r[j, 1]
        zp = r[j + 1, 1]
        zpp = r[j + 2, 1]
        sy = a1m * ym + a1p * yp
        sz = a1m * zm + a1p * zp
        ssy = b2m * ym + b20 * y0 + b2p * yp
        ssz = b2m * zm + b20 * z0 + b2p * zp
        s3y = c3mm * ymm + c3m * ym + c3p * yp + c3pp * ypp
        s3z = c3mm * zmm + c3m * zm + c3p * zp + c3pp * zpp
        s4y = d4mm * ymm + d4m * ym + d40 * y0 + d4p * yp + d4pp * ypp
        s4z = d4mm * zmm + d4m * zm + d40 * z0 + d4p * zp + d4pp * zpp
        t_int[j, 0] = sy
        t_int[j, 1] = sz
        pen = pc * (1.0 - (sy * sy + sz * sz))
        rhs[j] = 0.5 * (-7.0 * (ssy * s4y + ssz * s4z) - 6.0 * (s3y * s3y + s3z * s3z) - pen)
        diag[j] = -2.0 * ih2 - 0.5 * (ssy * ssy + ssz * ssz)
    tension_sweep(SS, SW, h, ih2, flux, diag, rhs, cp, T, n)


@njit
def paper_step(r, U, x_p, th, th_prev, P_Q, P_3, prm, SS, SW, bw, ext0, lastrow, kl, M, ext, work):
    # pragma: no cover - compiled
    """One step of the Appendix A scheme. Returns one new array
    ``[U_y, U_z, Ω, P_Q, P_3, y_0, z_0, …, y_{N−1}, z_{N−1}, T_0, …, T_{N−1}, x_p^{k+1}, swaps]``
    (the coupled solution, the new tension, the new particle position and the number of row
    interchanges of the solve). ``M`` (2N+5, W), ``ext`` (2N+5,) and ``work`` (7N+5,) are scratch.
    """
    n = r.shape[0]
    nu = 2 * n + 5
    out = np.empty(nu + n + 3)
    u = out[:nu]
    T = out[nu : nu + n]
    tri = work[: 3 * n].reshape(3, n)
    b = work[3 * n : 3 * n + nu]
    t_int = work[3 * n + nu : 3 * n + nu + 2 * n].reshape(n, 2)
    tension_solve(r, U, prm, SS, SW, T, t_int, tri)
    paper_assemble(r, T, t_int, x_p, th, th_prev, P_Q, P_3, prm, SS, SW, bw, kl, M, b)
    for i in range(nu):
        ext[i] = ext0[i]
    swaps = band_solve(M, b, kl, ext, lastrow, prm[12], u)
    dt = prm[1]
    out[nu + n] = x_p[0] + dt * u[0]
    out[nu + n + 1] = x_p[1] + dt * u[1]
    out[nu + n + 2] = swaps
    return out


@njit
def _finite_step(out, n):  # pragma: no cover - compiled
    """True if Ω (``out[2]``) and r^{k+1} (``out[5:5+2n]``) are finite: what the run loop checks."""
    if not math.isfinite(out[2]):
        return False
    for i in range(5, 5 + 2 * n):
        if not math.isfinite(out[i]):
            return False
    return True


@njit
def paper_advance(r, U, x_p, th, th_prev, P_Q, P_3, n_steps, prm, SS, SW, bw, ext0, lastrow, kl, M,
                  ext, work):  # pragma: no cover - compiled
    """``n_steps`` (>= 1) steps of :func:`paper_step` in one call, stopping after the first step whose
    Ω or r is not finite. Returns ``(out, θ, θ_prev, θ̌, n_done)``: the array of the last step taken
    (as :func:`paper_step` returns it), θ^{k+1} = θ^k + Δt Ω^{k+1}, θ^k, θ̌ = 2θ^k − θ^{k−1} of that
    step and the number of steps taken — the same numbers, bit for bit, as ``n_done`` separate calls.
    """
    n = r.shape[0]
    nu = 2 * n + 5
    dt = prm[1]
    done = 0
    thc = th
    out = np.empty(0)
    while done < n_steps:
        out = paper_step(r, U, x_p, th, th_prev, P_Q, P_3, prm, SS, SW, bw, ext0, lastrow, kl, M, ext,
                         work)
        done += 1
        thc = 2.0 * th - th_prev
        th_prev = th
        th = th + dt * out[2]
        if not _finite_step(out, n):
            break
        r = out[5:nu].reshape(n, 2)
        U = out[:2]
        x_p = out[nu + n : nu + n + 2]
        P_Q = out[3]
        P_3 = out[4]
    return out, th, th_prev, thc, done


@njit
def paper_assemble(r, T, t_int, x_p, th, th_prev, P_Q, P_3, prm, SS, SW, bw, kl, M, b):
    # pragma: no cover - compiled
    """The coupled system of step 2 in row-band storage ``M`` (rows in the order of the module
    docstring) and its right-hand side ``b``, given the new tension ``T`` and the tangents r_s^k
    (``t_int``, from :func:`tension_solve`)."""
    n = r.shape[0]
    h, dt, mu, c = prm[0], prm[1], prm[2], prm[3]
    kap, eta, E = prm[5], prm[6], prm[7]
    drag, sb, sc = prm[9], prm[10], prm[11]
    M[:, :] = 0.0
    # ---- eq. fila_pos at the interior nodes (backward Euler, tension implicit in r^{k+1}) -------
    mdt = mu / dt
    # centred D1, D2, D4 weights of PaperStepper (offsets -2..2), in registers
    w1c = (bw[30], bw[31], bw[32], bw[33], bw[34])
    w2c = (bw[35], bw[36], bw[37], bw[38], bw[39])
    w4c = (bw[40], bw[41], bw[42], bw[43], bw[44])
    d1m = SW[0, 2, 0]
    d1p = SW[0, 2, 2]
    for j in range(2, n - 2):
        ty = t_int[j, 0]
        tz = t_int[j, 1]
        Tj = T[j]
        Ts = d1m * T[j - 1] + d1p * T[j + 1]  # centred D1 (middle weight 0)
        pyy = 1.0 + ty * ty
        pyz = ty * tz
        pzz = 1.0 + tz * tz
        row = 9 + 2 * (j - 2)
        for o in range(5):
            dp = (mdt if o == 2 else 0.0) + 2.0 * c * Ts * w1c[o] + c * Tj * w2c[o]
            cw = c * w4c[o]
            col = 5 + 2 * (j + o - 2)
            # row (j, y): cols (j+o, y), (j+o, z); row (j, z) likewise
            M[row, col - row + kl] = (dp - cw * pyy) * sc
            M[row, col + 1 - row + kl] = (0.0 - cw * pyz) * sc
            M[row + 1, col - row - 1 + kl] = (0.0 - cw * pyz) * sc
            M[row + 1, col + 1 - row - 1 + kl] = (dp - cw * pzz) * sc
        b[row] = (mdt * sc) * r[j, 0]
        b[row + 1] = (mdt * sc) * r[j, 1]
    # ---- particle and base rows --------------------------------------------------------------------
    g = kap * kap * eta * E
    cth = math.cos(th)
    sth = math.sin(th)
    thc = 2.0 * th - th_prev
    cck = math.cos(thc)
    sck = math.sin(thc)
    s3 = h**3
    T0 = T[0]
    # pos 0, 1: eq. num_PQ3 (times dt)
    M[0, 3 - 0 + kl] += 1.0 + kap * dt
    M[0, 2 - 0 + kl] += g * dt * dt * cth
    b[0] = P_Q - g * dt * sth
    M[1, 4 - 1 + kl] += 1.0 + kap * dt
    M[1, 2 - 1 + kl] += -g * dt * dt * sth
    b[1] = P_3 - g * dt * cth
    # pos 2, 3: eq. num_bc_s0_1, r_0 - alpha D1 r_0 - dt U = x_p^k (times h / max(alpha, h))
    M[2, 0 - 2 + kl] += -dt * sb
    M[3, 1 - 3 + kl] += -dt * sb
    for k in range(3):
        cy = 5 + 2 * k
        M[2, cy - 2 + kl] += bw[15 + k]
        M[3, cy + 1 - 3 + kl] += bw[15 + k]
    b[2] = x_p[0] * sb
    b[3] = x_p[1] * sb
    # pos 4, 5: eq. num_fix_tangent (times h)
    M[4, 2 - 4 + kl] += -dt * cth * h
    M[5, 2 - 5 + kl] += -dt * sth * h
    for k in range(3):
        cy = 5 + 2 * k
        M[4, cy - 4 + kl] += bw[18 + k] * h
        M[5, cy + 1 - 5 + kl] += bw[18 + k] * h
    b[4] = sth * h
    b[5] = -cth * h
    # pos 6, 7: eq. num_force_free (times h^3)
    M[6, 0 - 6 + kl] += drag
    M[7, 1 - 7 + kl] += drag
    for k in range(5):
        cy = 5 + 2 * k
        wf = (-bw[10 + k] + T0 * bw[5 + k]) * s3
        M[6, cy - 6 + kl] += wf
        M[7, cy + 1 - 7 + kl] += wf
    b[6] = 0.0
    b[7] = 0.0
    # pos 8: eq. num_torque_free_dis with theta_check = 2 theta^k - theta^{k-1} (times h^3)
    M[8, 2 - 8 + kl] += eta * s3
    M[8, 3 - 8 + kl] += -E * cck * s3
    M[8, 4 - 8 + kl] += E * sck * s3
    for k in range(5):
        cy = 5 + 2 * k
        M[8, cy - 8 + kl] += -cck * bw[k]
        M[8, cy + 1 - 8 + kl] += -sck * bw[k]
    b[8] = 0.0
    # free end, eq. BC_s1_r: D3 y, D3 z (nodes N-5..N-1), D2 y, D2 z (nodes N-4..N-1)
    last = 9 + 2 * (n - 4)
    for k in range(5):
        cy = 5 + 2 * (n - 5 + k)
        M[last, cy - last + kl] += bw[25 + k]
        M[last + 1, cy + 1 - last - 1 + kl] += bw[25 + k]
    for k in range(4):
        cy = 5 + 2 * (n - 4 + k)
        M[last + 2, cy - last - 2 + kl] += bw[21 + k]
        M[last + 3, cy + 1 - last - 3 + kl] += bw[21 + k]
    for i in range(4):
        b[last + i] = 0.0


@njit
def prescribed_step(r, U_eff, base_rhs, prm, SS, SW, bw, ext0, lastrow, kl, M, ext, work):
    # pragma: no cover - compiled
    """One step of :class:`.prescribed.PrescribedBaseStepper` (base driven on an arc, no sphere).

    The tension of eq. fila_T from r^k with the base flux of the velocity ``U_eff``, the interior rows
    (eq. fila_pos) and free-end rows (eq. BC_s1_r) of :func:`paper_assemble`, and the nine base rows
    of the prescribed motion in place of the particle rows: identity on U_y, U_z, Ω, P_Q, P_3, the
    Dirichlet base position (y_0, z_0) and h·D1 r|_0, kept in PaperStepper's row order 0..8 (not
    :data:`ROW_OF`: these rows have their diagonal there); ``base_rhs`` holds their right-hand sides.
    ``M``, ``ext0``, ``lastrow``, ``kl`` are those of that row order. Returns
    ``[U_y, U_z, Ω, P_Q, P_3, y_0, z_0, …, T_0, …, T_{N−1}]``.
    """
    n = r.shape[0]
    nu = 2 * n + 5
    out = np.empty(nu + n)
    u = out[:nu]
    T = out[nu : nu + n]
    tri = work[: 3 * n].reshape(3, n)
    b = work[3 * n : 3 * n + nu]
    t_int = work[3 * n + nu : 3 * n + nu + 2 * n].reshape(n, 2)
    tension_solve(r, U_eff, prm, SS, SW, T, t_int, tri)
    zero2 = np.zeros(2)
    paper_assemble(r, T, t_int, zero2, 0.0, 0.0, 0.0, 0.0, prm, SS, SW, bw, kl, M, b)
    h = prm[0]
    # the particle/base rows 0..8 are replaced, here in PaperStepper's order (each then has its
    # diagonal: identity on U_y, U_z, Ω, P_Q, P_3, then y_0, z_0, then h D1 y|_0, h D1 z|_0)
    for i in range(9):
        for c in range(M.shape[1]):
            M[i, c] = 0.0
        b[i] = base_rhs[i]
    for i in range(7):  # rows 0..4: identity on the particle unknowns; rows 5, 6: r_0 = J
        M[i, kl] = 1.0
    for k in range(3):  # rows 7, 8: h D1 r|_0 = h e_r
        cy = 5 + 2 * k
        M[7, cy - 7 + kl] = bw[18 + k] * h
        M[8, cy + 1 - 8 + kl] = bw[18 + k] * h
    for i in range(nu):
        ext[i] = ext0[i]
    band_solve(M, b, kl, ext, lastrow, prm[12], u)
    return out


@njit
def paper_diagnostics(r, SS, SW, theta_check, alpha):  # pragma: no cover - compiled
    """(elastic torque about the centre with tangent (sin θ̌, −cos θ̌), max_s | |r_s| − 1 |)."""
    n = r.shape[0]
    err = 0.0
    for j in range(n):
        sy, sz = _stencil(r, SS, SW, 0, j)
        e = abs(math.hypot(sy, sz) - 1.0)
        if e > err or e != e:
            err = e
    ssy, ssz = _stencil(r, SS, SW, 1, 0)
    s3y, s3z = _stencil(r, SS, SW, 2, 0)
    ty = math.sin(theta_check)
    tz = -math.cos(theta_check)
    el = ty * (ssz - alpha * s3z) - tz * (ssy - alpha * s3y)
    return el, err
