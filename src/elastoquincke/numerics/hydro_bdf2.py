r"""The second-order scheme with interactions (``Params(hydrodynamics="rpy")``, ``scheme="bdf2"``).

:class:`HydroBDF2Stepper` is the BDF2 scheme of :class:`~.bdf2.BDF2Stepper` — the tension T^{k+1}
unknown in the coupled solve beside r^{k+1}, the products linearised about the extrapolated state
(one Newton step), (3X^{k+1} − 4X^k + X^{k−1})/(2Δt) for r, x_p, θ, P_Q, P_3, a backward-Euler
start-up step, the history of step k−1 in :attr:`State.history` — with the paper's local drag
replaced by the Rotne–Prager–Yamakawa blob model exactly as :class:`~.hydro_stepper.HydroPaperStepper`
adds it to the paper's scheme (``docs/hydrodynamics.md``, "Time stepping with interactions" and "The
second-order scheme with interactions").

The equations of motion
-----------------------
With f = (T r_s)_s − r_ssss the force per length on the fluid (the bracket of eq. fila_pos), F_p the
base force (−r_sss + T r_s)(0) of eq. num_force_free and T_p the electric plus elastic torque of eq.
num_torque_free_dis, the velocities are those of the grand mobility 𝓜 applied to the blob forces
w_j f_j (trapezoid weights) and to F_p, T_p:

    r_t(s_i) = Σ_j 𝓜_ij w_j f_j + 𝓜_ip F_p + 𝓜_iT T_p,
    U        = F_p / (3αμ̄/4) + Σ_j 𝓜_pj w_j f_j,      Ω = T_p / (α³μ̄) + Σ_j 𝓜_Tj w_j f_j,

the filament's self term split as 𝓜_ff W = 𝓛 + (𝓜_ff W − 𝓛), 𝓛 = (−c/μ̄)(I + r_s r_s) the paper's
local drag (eq. local). 𝓛 f is bdf2's own discretisation (its rows of eq. fila_pos, unchanged); the
remainder (𝓜_ff W − 𝓛) f and the coupling act on f as it stands.

Time discretisation (second order)
----------------------------------
* The BDF2 left-hand sides a0 X^{k+1} − (a1 X^k − a2 X^{k−1}) of bdf2 for r (the eq. fila_pos rows),
  x_p (eq. num_bc_s0_1), θ (eq. num_fix_tangent) and the dipole; the right-hand sides at step k+1.
* The mobility 𝓜 and the tangent of 𝓛 in the remainder are lagged to the **second-order
  extrapolation** r* = 2r^k − r^{k−1}, x_p* = 2x_p^k − x_p^{k−1} (r^k, x_p^k in the start-up step),
  the same r* at which bdf2 takes its explicit coefficients: an O(Δt²) error in the velocity, so the
  scheme stays second order (a test fits the order). Lagged to r^k instead, it adds an O(Δt) error
  that halves with Δt (measured in ``docs/hydrodynamics.md``); about the straight stationary state the
  forces vanish and the lag drops out of the linearisation either way.
* The forces are implicit and enter the one coupled solve: f is linear in (r^{k+1}, T^{k+1}) after
  bdf2's Newton linearisation of the products, T r_ss ≈ T^{k+1} r_ss* + T^k r_ss^{k+1} − T^k r_ss*,
  T_s r_s likewise (an O(Δt³) error per step); F_p likewise (bdf2's rows 3, 4), and T_p is linear.
  Nothing of the interaction is explicit (``physics.hydro.bending_amplification`` shows why).
* Inextensibility: the tension equation is bdf2's eq. fila_T with its penalty, implicit — the same
  approximation as the paper-scheme rpy stepper: that equation is r_s·∂_s r_t = 0 for the *local*
  velocity, and the β_p penalty corrects the stretching the remainder causes.

The matrix is dense, (3N + 5)², bdf2's rows written straight into it and the interaction rows added (the
filament's self-interaction by one compiled pass over node pairs, :mod:`._hydro_bdf2_kernels`; the
sphere's O(N) rows of 𝓜 by :func:`._hydro_step_kernels.sphere_rows`), solved by LAPACK's LU.

Local limit: ``filament="local", coupling=False`` makes every interaction term exactly zero — the
stepper is bdf2 with a dense instead of a banded solve (the same trajectory to round-off; a test).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from scipy.linalg import lu_factor, lu_solve

from ..params import Numerics, Params
from ..physics.hydro import grand_mobility
from . import _hydro_common as hc
from .bdf2 import BDF2Stepper
from .state import State

__all__ = ["HydroBDF2Stepper", "build"]

#: columns of node j in the bdf2 system: tension OT + 3j, y OY + 3j, z OZ + 3j (:mod:`._bdf2_kernels`)
OT, OY, OZ = 5, 6, 7


class HydroBDF2Stepper(BDF2Stepper):
    """BDF2 with RPY hydrodynamic interactions (module docstring), planar.

    ``filament``: ``"rpy"`` (nonlocal filament self-interaction) or ``"local"`` (the paper's drag);
    ``coupling``: the sphere–filament blocks of the grand mobility on or off. Defaults: both on for
    ``params.hydrodynamics == "rpy"``, both off for ``"local"``.
    """

    #: the output layout of the planar model with the filament; the registry's variant is "full-rpy"
    model = "full"

    def __init__(self, params: Params, numerics: Numerics, *, filament: str | None = None,
                 coupling: bool | None = None):
        self.filament_model, self.coupling = hc.hydro_switches("HydroBDF2Stepper", params, filament,
                                                               coupling, motion="planar")
        self.compiled: bool | None = None  # add_interactions' default (the kernel unless JIT is off)
        super().__init__(params, numerics)

    def _setup(self) -> None:
        super()._setup()
        n = self.grid.n
        hc.set_up_blobs(self)
        # the linearised force density f = G u + φ0 (module docstring) as CSR with a fixed pattern:
        # row 2k + c (node k, component c), columns those of bdf2's unknowns (y OY + 3j, T OT + 3j)
        hc.set_up_linearised_force(self, 2, OY, OT, 3)
        self._pde_rows = np.concatenate([[OY + 3 * j, OZ + 3 * j] for j in range(2, n - 2)])

    # ---- one step ---------------------------------------------------------------------------------
    def _coefficients(self, st: State):
        """BDF coefficients and the extrapolated / history quantities of bdf2's ``bdf_step``."""
        order, r_prev, xp_prev, pq_prev, p3_prev = self._previous(st)
        dt = self.dt
        if order == 1:
            a0, a1, a2 = 1.0 / dt, 1.0 / dt, 0.0
            r_ext, r_hist, xp_ext = st.r, st.r, st.x_p
        else:
            a0, a1, a2 = 1.5 / dt, 2.0 / dt, 0.5 / dt
            r_ext = 2.0 * st.r - r_prev
            r_hist = (a1 * st.r - a2 * r_prev) / a0
            xp_ext = 2.0 * st.x_p - xp_prev
        hist = dict(
            th_ext=2.0 * st.theta - st.theta_prev,
            th_hist=(a1 * st.theta - a2 * st.theta_prev) / a0,
            pq_hist=(a1 * st.P_Q - a2 * pq_prev) / a0,
            p3_hist=(a1 * st.P_3 - a2 * p3_prev) / a0,
            xh=(a1 * np.asarray(st.x_p) - a2 * np.asarray(xp_prev)) / a0,
        )
        return a0, np.ascontiguousarray(r_ext, dtype=float), np.ascontiguousarray(r_hist, dtype=float), \
            np.ascontiguousarray(xp_ext, dtype=float), hist

    def bdf_matrix(self, st: State) -> tuple[np.ndarray, np.ndarray, float, np.ndarray, np.ndarray, dict]:
        """bdf2's system of the step from ``st`` as a dense matrix: (a, b, a0, r*, x_p*, history)."""
        a0, r_ext, r_hist, xp_ext, hist = self._coefficients(st)
        self._co[10] = a0
        # the kernel writes entry (row, col) at flat index row·S + kl + col of its storage, S its width
        # − 1: storage of shape (nu, nu + 1) holds the dense matrix at offset kl, with no copy
        nu, kl = self.n_unknowns, self._kl
        buf = np.empty((nu, nu + 1))  # zeroed by the kernel
        self._k.bdf_system(r_ext, r_hist, np.ascontiguousarray(st.tension, dtype=float), hist["th_ext"],
                           hist["th_hist"], hist["pq_hist"], hist["p3_hist"], hist["xh"], self._co,
                           self._SS, self._SW, kl, 1, self._rows, self._cols, buf, self._b)
        a = buf.reshape(-1)[kl : kl + nu * nu].reshape(nu, nu)
        return a, self._b.copy(), a0, r_ext, xp_ext, hist

    def force_density(self, tension: np.ndarray, r_ext: np.ndarray) -> tuple[sp.csr_matrix, np.ndarray]:
        """The linearised f = G u + φ0 at every node (module docstring): G (2N, 3N+5) CSR (row 2k + c:
        node k, component c), φ0 (N, 2); T^k = ``tension``, r* = ``r_ext``."""
        return hc.linearised_force_density(self, tension, r_ext)

    def local_drag_blocks(self, r_ext: np.ndarray) -> np.ndarray:
        """𝓛_i = (−c/μ̄)(I + r_s* r_s*) per node, (N, 2, 2), at the extrapolated (unnormalised) tangent
        r_s* of bdf2's projection term."""
        return hc.local_drag_blocks(self.grid, self.params, r_ext)

    def sphere_loads(self, a: np.ndarray, b: np.ndarray):
        """F_p = (P_F u − q_F) (P_F (2, 3N+5), q_F (2,)) and T_p = (P_T u − q_T): the sphere's force and
        torque on the fluid as affine maps of the unknowns, read off bdf2's rows 3, 4 (h³(F_p − drag U)
        = 0, eq. num_force_free, T r_s linearised) and row 2 (h³(ηΩ − T_p) = 0, eq.
        num_torque_free_dis)."""
        s3 = self.grid.h**3
        pf = a[3:5].copy()
        pf[0, 0] = pf[1, 1] = 0.0
        pt = -a[2].copy()
        pt[2] = 0.0
        return pf / s3, b[3:5] / s3, pt / s3, -b[2] / s3

    def add_interactions(self, a: np.ndarray, b: np.ndarray, st: State, r_ext: np.ndarray,
                         xp_ext: np.ndarray, *, compiled: bool | None = None) -> None:
        """Add the interaction terms (module docstring) to the dense BDF2 system a u = b in place; the
        mobility at r* = ``r_ext``, x_p* = ``xp_ext``.

        ``compiled`` (default: unless numba's JIT is disabled) adds the filament's self-interaction with
        :func:`._hydro_bdf2_kernels.add_remainder_rows`; ``compiled=False`` is the NumPy reference that
        forms the grand mobility and multiplies (the same numbers to round-off; a test)."""
        if compiled is None:
            compiled = self.compiled
        if compiled is None:
            from ._jit import COMPILED as compiled
        p, g = self.params, self.grid
        n, h = g.n, g.h
        s3 = h**3
        factor = -(h**4 / abs(p.c)) * p.mu  # bdf2's eq. fila_pos rows are scaled by h⁴/|c|
        gm, phi = self.force_density(np.asarray(st.tension, dtype=float), r_ext)
        w = self._weights
        pde = self._pde_rows
        mg = None
        if self.filament_model == "rpy":
            loc = self.local_drag_blocks(r_ext)
            if compiled:
                from . import _hydro_bdf2_kernels as kern

                kern.add_remainder_rows(a, b, OY, 3, factor, r_ext, self._af, self._visc, w, loc,
                                        gm.indptr, gm.indices, gm.data, phi, 2, n - 2)
            else:
                mg = self.mobility(r_ext, xp_ext)
                ft = self._filament_dofs()
                rem = mg[np.ix_(ft, ft)] * np.repeat(w, 2)[None, :]
                rem -= _block_diag(loc)
                gd = gm.toarray()
                a[pde] += factor * (rem @ gd)[4 : 2 * n - 4]
                b[pde] -= factor * (rem @ phi.ravel())[4 : 2 * n - 4]
        if self.coupling:
            pf, qf, pt, qt = self.sphere_loads(a, b)
            if compiled:
                from . import _hydro_step_kernels as hk

                rows = hk.sphere_rows(xp_ext, p.alpha, r_ext, self._af, self._visc)
            else:
                if mg is None:
                    mg = self.mobility(r_ext, xp_ext)
                rows = mg[np.ix_([1, 2, 3 * (n + 1)], self._filament_dofs())]
            # (3, 3N+5): U_y, U_z, Ω_x of the sphere from W G, and from W φ0
            back, back0 = hc.rows_times_linearised_force(rows, gm, phi, w, 2)
            a[3:5] += (s3 * p.translational_drag) * back[:2]
            b[3:5] -= (s3 * p.translational_drag) * back0[:2]
            a[2] -= (s3 * p.eta) * back[2]
            b[2] += (s3 * p.eta) * back0[2]
            # the filament's velocity from the sphere's force and torque (the transposed rows), on the
            # few unknowns F_p, T_p depend on
            nz = np.flatnonzero((pf != 0.0).any(0) | (pt != 0.0))
            rp = rows[:, 4 : 2 * n - 4]
            a[np.ix_(pde, nz)] += factor * (rp[:2].T @ pf[:, nz] + np.outer(rp[2], pt[nz]))
            b[pde] += factor * (rp[:2].T @ qf + rp[2] * qt)

    def _filament_dofs(self) -> np.ndarray:
        b = np.arange(1, self.grid.n + 1)
        return np.stack([3 * b + 1, 3 * b + 2], 1).ravel()

    def mobility(self, r: np.ndarray, x_p: np.ndarray) -> np.ndarray:
        """Grand mobility (sphere blob 0, filament blobs 1 … N, the sphere's torque last; the 3D layout
        of :func:`~elastoquincke.physics.hydro.grand_mobility`) at positions r, x_p."""
        n = self.grid.n
        x = np.zeros((n + 1, 3))
        x[0, 1:] = x_p
        x[1:, 1:] = r
        return grand_mobility(x, self._radii, self._visc, rotating=[0])

    def step(self, st: State) -> State:
        """One step: backward Euler when ``st.history`` is None (the start), else BDF2; the bdf2 system
        with the interaction rows, solved densely."""
        a, b, a0, r_ext, xp_ext, hist = self.bdf_matrix(st)
        self.add_interactions(a, b, st, r_ext, xp_ext)
        u = lu_solve(lu_factor(a, overwrite_a=True, check_finite=False), b, check_finite=False)
        n = self.grid.n
        out = np.empty(5 + 2 * n + n + 2 + 1 + 2 * n + 2 + 2 + 1 + 1)  # the layout of bdf_step
        out[:5] = u[:5]
        o_t = 5 + 2 * n
        out[5:o_t:2] = u[OY::3]
        out[6:o_t:2] = u[OZ::3]
        out[o_t : o_t + n] = u[OT::3]
        o = o_t + n
        out[o : o + 2] = hist["xh"] + u[0:2] / a0
        out[o + 2] = hist["th_hist"] + u[2] / a0
        o += 3
        out[o : o + 2 * n] = np.asarray(st.r).ravel()
        o += 2 * n
        out[o : o + 2] = st.x_p
        out[o + 2], out[o + 3], out[o + 4], out[o + 5] = st.P_Q, st.P_3, hist["th_ext"], 0.0
        return self._state(out, st.step + 1, float(st.theta))

    def advance(self, st: State, n_steps: int) -> tuple[State, int]:
        """Up to ``n_steps`` calls of :meth:`step`, stopping after a step with a non-finite Ω or r
        (the contract of :meth:`.bdf2.BDF2Stepper.advance`)."""
        return hc.advance_while_finite(self.step, st, n_steps,
                                       lambda s: math.isfinite(s.omega) and np.isfinite(s.r).all())

    def diagnostics(self, st: State) -> dict[str, float]:
        """:meth:`.bdf2.BDF2Stepper.diagnostics`; with the coupling on, ``torque_hydro`` is the torque
        that balances the elastic and electric torques in the step (it includes the filament's flow)."""
        return hc.hydro_torque(super().diagnostics(st), self.coupling)


def _block_diag(blocks: np.ndarray) -> np.ndarray:
    """The (2N, 2N) block-diagonal matrix of (N, 2, 2) blocks."""
    n = blocks.shape[0]
    out = np.zeros((2 * n, 2 * n))
    for c in range(2):
        for d in range(2):
            out[2 * np.arange(n) + c, 2 * np.arange(n) + d] = blocks[:, c, d]
    return out


def build(params: Params, numerics: Numerics, backend: str | None = None) -> HydroBDF2Stepper:
    """The registry's builder of ``scheme="bdf2"`` with ``hydrodynamics="rpy"`` (one implementation
    for every backend: bdf2's compiled system, the interaction rows, a dense LU)."""
    return HydroBDF2Stepper(params, numerics)
