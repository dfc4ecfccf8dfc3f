r"""The pieces the four steppers with hydrodynamic interactions share (``hydro_stepper``,
``hydro_stepper_3d``, ``hydro_bdf2``, ``hydro_bdf2_3d``; ``docs/hydrodynamics.md``).

Plain functions, planar and 3D alike (``dim`` = 2 or 3 components per node): the ``filament=`` /
``coupling=`` switches of the constructors, the blob set-up (trapezoid weights, the filament's blob
radius a_f = (e^{3/2}/4) ε, the radii, μ = μ̄/8π), the CSR pattern and values of the force density
f = T_s D1 + T D2 − D4 (the bracket of eq. fila_pos with T known, and its Newton-linearised form of the
bdf2 steppers), the paper's local drag blocks 𝓛_i = (−c/μ̄)(I + r_s r_s) (eq. local), the product of
mobility rows with W f, and the maps from banded LAPACK storage to a dense matrix. What differs between
the planar and the 3D layouts of the unknowns (the rows of the sphere's balances, the columns of a
node) stays in the steppers.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..params import ParameterError, Params
from ..physics.hydro import FILAMENT_MODELS, filament_blob_radius, viscosity

__all__ = ["trapezoid_weights"]


def trapezoid_weights(n: int) -> np.ndarray:
    """Trapezoid weights on n equispaced nodes of [0, 1]: the blob forces F_j = w_j f(s_j) of a smooth
    force density do not alternate from node to node (Simpson's 4h/3, 2h/3 would make them)."""
    w = np.full(n, 1.0 / (n - 1))
    w[[0, -1]] *= 0.5
    return w


def hydro_switches(name: str, params: Params, filament: str | None, coupling: bool | None, *,
                   motion: str) -> tuple[str, bool]:
    """The constructors' checks and defaults: ``(filament_model, coupling)`` of a stepper ``name`` for
    ``params.motion == motion`` with the filament — ``filament`` ``"rpy"`` or ``"local"``, ``coupling``
    on or off, both defaulting to on for ``params.hydrodynamics == "rpy"`` and off for ``"local"``.
    In 3D ``axial_drag`` is refused (the RPY filament blobs carry no torque about the filament's axis).
    """
    if params.motion != motion or not params.filament:
        raise ParameterError(f"{name} needs motion={motion!r} and filament=True, got "
                             f"motion={params.motion!r}, filament={params.filament!r}")
    if motion == "3d" and params.axial_drag:
        raise ParameterError("axial_drag=True is not implemented with hydrodynamics='rpy' in 3D (the "
                             "RPY filament blobs carry no torque about the filament's axis); pass "
                             "axial_drag=False")
    rpy = params.hydrodynamics == "rpy"
    filament = ("rpy" if rpy else "local") if filament is None else filament
    if filament not in FILAMENT_MODELS:
        raise ParameterError(f"filament (filament hydrodynamics) must be one of "
                             f"{', '.join(FILAMENT_MODELS)}, got {filament!r}")
    return filament, rpy if coupling is None else bool(coupling)


def set_up_blobs(stepper) -> None:
    """The stepper's blob model: ``_weights`` (trapezoid), ``_af`` (filament blob radius), ``_radii``
    (sphere blob α first, then the N filament blobs) and ``_visc`` (μ = μ̄/8π)."""
    p, n = stepper.params, stepper.grid.n
    stepper._weights = trapezoid_weights(n)
    stepper._af = filament_blob_radius(p.eps)
    stepper._radii = np.concatenate([[p.alpha], np.full(n, stepper._af)])
    stepper._visc = viscosity(p.mu)


def force_pattern(grid):
    """The union pattern of the stencils D1, D2, D4 as CSR (sorted): ``(indptr, indices, rows, v1, v2,
    v4)`` with ``rows`` the row of every nonzero and v1, v2, v4 the stencils' values on the pattern,
    so that f = T_s D1 + T D2 − D4 only forms values each step (:func:`force_values`)."""
    d1, d2, d4 = (d.matrix() for d in (grid.d1, grid.d2, grid.d4))
    pattern = (abs(d1) + abs(d2) + abs(d4)).tocsr()
    pattern.sort_indices()
    rows = np.repeat(np.arange(grid.n), np.diff(pattern.indptr))
    v1, v2, v4 = (np.asarray(d[rows, pattern.indices]).ravel() for d in (d1, d2, d4))
    return pattern.indptr, pattern.indices, rows, v1, v2, v4


def force_values(ts: np.ndarray, tension: np.ndarray, rows: np.ndarray, v1: np.ndarray, v2: np.ndarray,
                 v4: np.ndarray) -> np.ndarray:
    """The values of T_s D1 + T D2 − D4 on the pattern of :func:`force_pattern` (``ts`` = D1 T)."""
    return ts[rows] * v1 + tension[rows] * v2 - v4


def set_up_linearised_force(stepper, dim: int, o_pos: int, o_t: int, stride: int) -> None:
    """The bdf2 steppers' linearised force density f = G u + φ0 as CSR with a fixed pattern: row
    dim·k + c (node k, component c); the r-part on the union pattern of D1, D2, D4 (column
    o_pos + c + stride·j), the T-part D1 T (times t*_k[c]) and T_k (times r_ss*_k[c]) (column
    o_t + stride·j). Sets ``_p_rows``, ``_p_cols``, ``_p_d1/2/4``, ``_q_rows``, ``_q_cols``, ``_q_w``,
    ``_g_perm``, ``_g_cols``, ``_g_indptr`` (:func:`linearised_force_density`)."""
    g = stepper.grid
    n = g.n
    _, cols, prow, v1, v2, v4 = force_pattern(g)
    stepper._p_rows, stepper._p_cols = prow, cols
    stepper._p_d1, stepper._p_d2, stepper._p_d4 = v1, v2, v4
    d1c = g.d1.matrix().tocoo()
    stepper._q_rows, stepper._q_cols, stepper._q_w = d1c.row, d1c.col, d1c.data
    rows_g, cols_g = [], []
    for c in range(dim):
        rows_g.append(dim * prow + c)
        cols_g.append(o_pos + c + stride * cols)
    for c in range(dim):
        rows_g.append(dim * d1c.row + c)
        cols_g.append(o_t + stride * d1c.col)
    for c in range(dim):
        rows_g.append(dim * np.arange(n) + c)
        cols_g.append(o_t + stride * np.arange(n))
    rows_g, cols_g = np.concatenate(rows_g), np.concatenate(cols_g)
    stepper._g_perm = np.lexsort((cols_g, rows_g))
    stepper._g_cols = cols_g[stepper._g_perm].astype(np.int64)
    stepper._g_indptr = np.searchsorted(rows_g[stepper._g_perm], np.arange(dim * n + 1)).astype(np.int64)


def linearised_force_density(stepper, tension: np.ndarray, r_ext: np.ndarray) -> tuple[sp.csr_matrix,
                                                                                        np.ndarray]:
    """f = G u + φ0 of :func:`set_up_linearised_force`: G (dim·N, unknowns) CSR, φ0 (N, dim), with
    T^k = ``tension`` and r* = ``r_ext`` (N, dim)."""
    g = stepper.grid
    n, dim = g.n, r_ext.shape[1]
    ts = g.d1.apply(tension)
    t_ext, rss = g.d1.apply(r_ext), g.d2.apply(r_ext)
    vr = force_values(ts, tension, stepper._p_rows, stepper._p_d1, stepper._p_d2, stepper._p_d4)
    qr = stepper._q_rows
    vals = np.concatenate([*([vr] * dim), *(t_ext[qr, c] * stepper._q_w for c in range(dim)),
                           *(rss[:, c] for c in range(dim))])[stepper._g_perm]
    gm = sp.csr_matrix((vals, stepper._g_cols, stepper._g_indptr), shape=(dim * n, stepper.n_unknowns))
    phi = -ts[:, None] * t_ext - tension[:, None] * rss
    return gm, np.ascontiguousarray(phi)


def local_drag_blocks(grid, params: Params, r: np.ndarray) -> np.ndarray:
    """𝓛_i = (−c/μ̄)(I + r_s r_s) per node, (N, dim, dim), at the (unnormalised) tangent D1 r of the
    positions ``r`` (N, dim)."""
    t = grid.d1.apply(r)
    return (-params.c / params.mu) * (np.eye(r.shape[1])[None] + t[:, :, None] * t[:, None, :])


def times_force(cols: np.ndarray, fn: sp.csr_matrix, weights: np.ndarray, dim: int) -> np.ndarray:
    """``cols`` (q, dim·N) · W · f: the velocities (q rows) of the blob forces F_j = w_j f_j as a map of
    r^{k+1} (q, dim·N), in O(q N) operations for the banded (N, N) map f acting on each component."""
    q, n = cols.shape[0], weights.shape[0]
    b = (cols.reshape(q, n, dim) * weights[None, :, None]).transpose(0, 2, 1).reshape(dim * q, n)
    return (fn.T @ b.T).T.reshape(q, dim, n).transpose(0, 2, 1).reshape(q, dim * n)


def band_maps(m: int, kl: int, ku: int, nd: int) -> tuple[np.ndarray, np.ndarray]:
    """Where each entry of a banded LAPACK storage of ``nd`` rows (upper bandwidth ``ku``) of an m × m
    matrix goes: ``(ok, flat)``, ``ok`` (nd, m) the entries inside the matrix, ``flat`` their flat
    indices in the dense matrix (:func:`dense_from_band`)."""
    dd, cc = np.meshgrid(np.arange(nd), np.arange(m), indexing="ij")
    rr = cc + dd - ku
    ok = (rr >= 0) & (rr < m)
    return ok, (rr * m + cc)[ok]


def dense_from_band(ab: np.ndarray, m: int, ok: np.ndarray, flat: np.ndarray) -> np.ndarray:
    """The m × m matrix of the banded storage ``ab`` (its first rows of the maps of :func:`band_maps`)."""
    a = np.zeros(m * m)
    ok = ok[: ab.shape[0]]
    a[flat[: np.count_nonzero(ok)]] = ab[ok]
    return a.reshape(m, m)


def hydro_torque(d: dict, coupling: bool, *, residual: bool = False) -> dict:
    """The diagnostics with interactions: with the coupling on, ``torque_hydro`` is the torque that
    balances the elastic and electric torques in the step (it includes the filament's flow), so the
    three sum to zero; ``residual`` (3D) also reports that sum's max |·| as ``torque_residual``."""
    if coupling:
        d["torque_hydro"] = -(d["torque_elastic"] + d["torque_electric"])
        if residual:
            d["torque_residual"] = float(np.max(np.abs(d["torque_elastic"] + d["torque_electric"]
                                                       + d["torque_hydro"])))
    return d


def sphere_rows_3d(mg: np.ndarray, n: int) -> np.ndarray:
    """The sphere's rows (U (3), Ω (3)) of the 3D grand mobility ``mg`` (sphere blob 0, N filament
    blobs, the sphere's torque last) against the filament blobs' forces, shape (6, 3N)."""
    ft = np.arange(3, 3 * (n + 1))
    return np.vstack([mg[0:3, ft], mg[3 * (n + 1) : 3 * (n + 1) + 3, ft]])


def advance_while_finite(step, st, n_steps: int, finite):
    """Up to ``n_steps`` calls ``st = step(st)``, stopping after a step whose state is not ``finite``
    (the contract of the bdf2 steppers' ``advance``): ``(st, steps done)``."""
    n_steps = int(n_steps)
    if n_steps < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps}")
    done = 0
    while done < n_steps:
        st = step(st)
        done += 1
        if not finite(st):
            break
    return st, done


def rows_times_linearised_force(rows: np.ndarray, gm: sp.csr_matrix, phi: np.ndarray, weights: np.ndarray,
                                dim: int) -> tuple[np.ndarray, np.ndarray]:
    """The bdf2 steppers' ``rows`` (q, dim·N) of 𝓜 times W (G u + φ0): ``(rows W G, rows W φ0)``."""
    rw = rows * np.repeat(weights, dim)[None, :]
    return np.asarray((gm.T @ rw.T).T), rw @ phi.ravel()
