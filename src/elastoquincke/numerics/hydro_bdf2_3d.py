r"""The second-order scheme in 3D with interactions (``Params(hydrodynamics="rpy", motion="3d")``,
``scheme="bdf2"``).

:class:`HydroThreeDBDF2Stepper` is the 3D BDF2 scheme of :class:`~.three_d_bdf2.ThreeDBDF2Stepper` —
the tension T^{k+1} unknown in the coupled solve beside r^{k+1}, the products linearised about the
extrapolated state (one Newton step), (3X^{k+1} − 4X^k + X^{k−1})/(2Δt) for r, x_p and the dipole in
body components, the orientation q^{k+1} = exp(ξ) ⊗ q^k, a backward-Euler start-up step, the history of
step k−1 in :attr:`State3D.history` — with the paper's local drag replaced by the Rotne–Prager–Yamakawa
blob model: the planar :class:`~.hydro_bdf2.HydroBDF2Stepper` (its treatment of bdf2 with interactions)
with the 3D interaction rows of :class:`~.hydro_stepper_3d.HydroThreeDStepper` (``docs/hydrodynamics.md``,
"Interactions in three dimensions").

The equations of motion
-----------------------
With f = (T r_s)_s − r_ssss the force per length on the fluid (the bracket of eq. fila_pos), F_p the
base force (−r_sss + T r_s)(0) of eq. num_force_free and T_p the electric plus elastic torque of eq.
num_torque_free_dis (and the moment of the base force of an off-centre clamp), all lab 3-vectors,

    r_t(s_i) = Σ_j 𝓜_ij w_j f_j + 𝓜_ip F_p + 𝓜_iT T_p,
    U        = F_p / (3αμ̄/4) + Σ_j 𝓜_pj w_j f_j,      Ω = T_p / (α³μ̄) + Σ_j 𝓜_Tj w_j f_j,

𝓜 the grand mobility (3×3 blocks; the sphere's six rows, translation and rotation), w_j trapezoid
weights, the filament's self term split as 𝓜_ff W = 𝓛 + (𝓜_ff W − 𝓛), 𝓛 = (−c/μ̄)(I + r_s r_s) the
paper's local drag (eq. local): 𝓛 f is the 3D bdf2 discretisation (its eq. fila_pos rows, unchanged);
the remainder and the coupling act on f as it stands.

Time discretisation (second order), as in the plane
---------------------------------------------------
* The BDF2 left-hand sides and the orientation of :mod:`.three_d_bdf2` (the torque balance at the
  extrapolated orientation R*); the right-hand sides at step k+1.
* 𝓜 and the tangent of 𝓛 in the remainder are lagged to the second-order extrapolation
  r* = 2r^k − r^{k−1}, x_p* = 2x_p^k − x_p^{k−1} (r^k, x_p^k in the start-up step), where bdf2 takes its
  explicit coefficients: an O(Δt²) error in the velocity, so the scheme stays second order (a test).
* The forces are implicit: f is linear in (r^{k+1}, T^{k+1}) after bdf2's Newton linearisation of the
  products (T r_ss ≈ T^{k+1} r_ss* + T^k r_ss^{k+1} − T^k r_ss*, T_s r_s likewise); F_p likewise and
  T_p are read off bdf2's force (6..8) and torque (3..5) rows, so every interaction term enters the
  one coupled solve.
* Inextensibility: bdf2's eq. fila_T with its penalty, implicit (the approximation of every interacting
  stepper: eq. fila_T is r_s·∂_s r_t = 0 of the *local* velocity).

The matrix is dense, (4N + 9)²: :func:`._three_d_bdf2_kernels.bdf3_system` writes the 3D bdf2 rows
straight into it, the filament's self-interaction is added by one compiled pass over node pairs
(:mod:`._hydro_bdf2_kernels_3d`), the sphere's six O(N) rows of 𝓜 come from
:func:`._hydro_step_kernels_3d.sphere_rows`; solved by LAPACK's LU. Started in the yz-plane the step is
the planar :class:`~.hydro_bdf2.HydroBDF2Stepper` term by term (a test).

Local limit: ``filament="local", coupling=False`` makes every interaction term exactly zero — the
stepper is the 3D bdf2 with a dense instead of a banded solve (the same trajectory to round-off; a
test). Not implemented with interactions, as for the paper scheme: ``axial_drag`` and several
filaments.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.linalg import lu_factor, lu_solve

from ..params import Numerics, Params
from ..physics.hydro import grand_mobility
from . import _hydro_common as hc
from .three_d import State3D
from .three_d_bdf2 import ThreeDBDF2Stepper

__all__ = ["HydroThreeDBDF2Stepper", "build"]

#: columns of node j in the 3D bdf2 system: position OX + 4j + a, tension OT + 4j
#: (:mod:`._three_d_bdf2_kernels`); rows of the torque (3..5) and force (6..8) balances
OX, OT = 9, 12
_TORQUE, _FORCE = slice(3, 6), slice(6, 9)


class HydroThreeDBDF2Stepper(ThreeDBDF2Stepper):
    """The 3D bdf2 scheme with RPY hydrodynamic interactions (module docstring).

    ``filament``: ``"rpy"`` (nonlocal filament self-interaction) or ``"local"`` (the paper's drag);
    ``coupling``: the sphere–filament blocks of the grand mobility on or off. Defaults: both on for
    ``params.hydrodynamics == "rpy"``, both off for ``"local"``. ``eps_P_out`` and ``phi0`` as for
    :class:`~.three_d_bdf2.ThreeDBDF2Stepper`.
    """

    #: the output layout of the 3D model with the filament; the registry's variant is "full3d-rpy"
    model = "full3d"
    motion = "3d"

    def __init__(self, params: Params, numerics: Numerics, *, eps_P_out: float = 0.0, phi0: float = 0.0,
                 filament: str | None = None, coupling: bool | None = None):
        self.filament_model, self.coupling = hc.hydro_switches("HydroThreeDBDF2Stepper", params, filament,
                                                               coupling, motion="3d")
        self.compiled: bool | None = None  # add_interactions' default (the kernels unless JIT is off)
        super().__init__(params, numerics, eps_P_out=eps_P_out, phi0=phi0)

    def _setup(self) -> None:
        super()._setup()
        n = self.grid.n
        hc.set_up_blobs(self)
        # the linearised force density f = G u + φ0 as CSR with a fixed pattern: row 3k + c (node k,
        # component c), columns those of the 3D bdf2 unknowns (position OX + 4j + c, tension OT + 4j)
        hc.set_up_linearised_force(self, 3, OX, OT, 4)
        self._pde_rows = (OX + 4 * np.arange(2, n - 2)[:, None] + np.arange(3)[None, :]).ravel()
        self._int = slice(6, 3 * n - 6)  # the same nodes 2 … N−3 in node ordering (3j + a)

    # ---- the pieces of one step -------------------------------------------------------------------
    def bdf_matrix(self, st: State3D):
        """The 3D bdf2 system of the step from ``st`` as a dense matrix: (a, b, a0, r*, x_p*, terms),
        ``terms`` the history and orientation quantities the step's update needs."""
        order, r_prev, xp_prev, P_prev = self._previous(st)
        dt = self.dt
        if order == 1:
            a0, a1, a2 = 1.0 / dt, 1.0 / dt, 0.0
        else:
            a0, a1, a2 = 1.5 / dt, 2.0 / dt, 0.5 / dt
        r = np.asarray(st.r, dtype=float)
        x_p, P = np.asarray(st.x_p, dtype=float), np.asarray(st.P, dtype=float)
        if order == 1:
            r_ext, r_hist, xp_ext = r.copy(), r.copy(), x_p.copy()
        else:
            r_ext = 2.0 * r - r_prev
            r_hist = (a1 * r - a2 * r_prev) / a0
            xp_ext = 2.0 * x_p - xp_prev
        ph = (a1 * P - a2 * np.asarray(P_prev)) / a0
        xh = (a1 * x_p - a2 * np.asarray(xp_prev)) / a0
        rs, am, d0, qc = np.empty((3, 3)), np.empty((3, 3)), np.empty(3), np.empty(4)
        v = self._kb.orientation_terms(np.asarray(st.q, dtype=float), np.asarray(st.q_prev, dtype=float),
                                       a0, a2, rs, am, d0, qc)
        self._co[10] = a0
        # the kernel writes entry (row, col) at flat index row·S + kl + col of its storage, S its width
        # − 1: storage of shape (nu, nu + 1) holds the dense matrix at offset kl, with no copy; ext = −1
        # (nothing to clear in a zeroed storage)
        nu, kl = self.n_unknowns, self._kl
        buf = np.zeros((nu, nu + 1))
        b = np.zeros(nu)
        r_ext = np.ascontiguousarray(r_ext)
        tension = np.ascontiguousarray(st.tension, dtype=float)
        self._kb.bdf3_system(r_ext, np.ascontiguousarray(r_hist), tension, ph, xh, rs, am, d0, self._co,
                             self._SS, self._SW, kl, 1, self._rows, self._cols, buf, b,
                             np.full(nu, -1, dtype=np.int64))
        a = buf.reshape(-1)[kl : kl + nu * nu].reshape(nu, nu)
        terms = dict(a2=a2, v=v, xh=xh, qc=qc)
        return a, b, a0, r_ext, np.ascontiguousarray(xp_ext), terms

    def force_density(self, tension: np.ndarray, r_ext: np.ndarray) -> tuple[sp.csr_matrix, np.ndarray]:
        """The linearised f = G u + φ0 at every node: G (3N, 4N+9) CSR (row 3k + c: node k, component
        c), φ0 (N, 3); T^k = ``tension``, r* = ``r_ext``."""
        return hc.linearised_force_density(self, tension, r_ext)

    def local_drag_blocks(self, r_ext: np.ndarray) -> np.ndarray:
        """𝓛_i = (−c/μ̄)(I + r_s* r_s*) per node, (N, 3, 3), at the extrapolated (unnormalised) tangent."""
        return hc.local_drag_blocks(self.grid, self.params, r_ext)

    def sphere_loads(self, a: np.ndarray, b: np.ndarray):
        """(P_F, q_F, P_T, q_T): the sphere's force F_p = P_F u − q_F and torque T_p = P_T u − q_T on the
        fluid as affine maps of the unknowns ((3, 4N+9) and (3,) each), read off bdf2's rows 6..8
        (h³(F_p − (3αμ̄/4) U) = 0, eq. num_force_free, T r_s linearised) and 3..5 (h³(η̄Ω − T_p) = 0,
        eq. num_torque_free_dis)."""
        s3 = self.grid.h**3
        pf = a[_FORCE].copy()
        pf[:, 0:3] = 0.0
        pt = -a[_TORQUE].copy()
        pt[:, 3:6] = 0.0
        return pf / s3, b[_FORCE] / s3, pt / s3, -b[_TORQUE] / s3

    def mobility(self, r: np.ndarray, x_p: np.ndarray) -> np.ndarray:
        """Grand mobility (sphere blob 0, filament blobs 1 … N, the sphere's torque last) at positions
        r, x_p (:func:`~elastoquincke.physics.hydro.grand_mobility`; the step never forms it)."""
        x = np.vstack([np.asarray(x_p, dtype=float)[None, :], r])
        return grand_mobility(x, self._radii, self._visc, rotating=[0])

    def add_interactions(self, a: np.ndarray, b: np.ndarray, st: State3D, r_ext: np.ndarray,
                         xp_ext: np.ndarray, *, compiled: bool | None = None) -> None:
        """Add the interaction terms (module docstring) to the dense 3D BDF2 system a u = b in place;
        the mobility at r* = ``r_ext``, x_p* = ``xp_ext``.

        ``compiled`` (default: unless numba's JIT is disabled) uses :mod:`._hydro_bdf2_kernels_3d` and
        :func:`._hydro_step_kernels_3d.sphere_rows`; ``compiled=False`` is the NumPy reference that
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
        ft = np.arange(3, 3 * (n + 1))
        mg = None
        if self.filament_model == "rpy":
            loc = self.local_drag_blocks(r_ext)
            if compiled:
                from . import _hydro_bdf2_kernels_3d as kern

                kern.add_remainder_rows(a, b, OX, 4, factor, r_ext, self._af, self._visc, w, loc,
                                        gm.indptr, gm.indices, gm.data, phi, 2, n - 2)
            else:
                mg = self.mobility(r_ext, xp_ext)
                rem = mg[np.ix_(ft, ft)] * np.repeat(w, 3)[None, :]
                for c in range(3):
                    for d in range(3):
                        rem[3 * np.arange(n) + c, 3 * np.arange(n) + d] -= loc[:, c, d]
                a[pde] += factor * (rem @ gm.toarray())[self._int]
                b[pde] -= factor * (rem @ phi.ravel())[self._int]
        if self.coupling:
            pf, qf, pt, qt = self.sphere_loads(a, b)
            if compiled:
                from . import _hydro_step_kernels_3d as hk

                rows = hk.sphere_rows(xp_ext, p.alpha, r_ext, self._af, self._visc)
            else:
                if mg is None:
                    mg = self.mobility(r_ext, xp_ext)
                rows = hc.sphere_rows_3d(mg, n)
            # (6, 4N+9): U, Ω of the sphere from W G, and from W φ0
            back, back0 = hc.rows_times_linearised_force(rows, gm, phi, w, 3)
            a[_FORCE] += (s3 * p.translational_drag) * back[0:3]
            b[_FORCE] -= (s3 * p.translational_drag) * back0[0:3]
            a[_TORQUE] -= (s3 * p.eta) * back[3:6]
            b[_TORQUE] += (s3 * p.eta) * back0[3:6]
            # the filament's velocity from the sphere's force and torque (the transposed rows), on the
            # few unknowns F_p, T_p depend on
            nz = np.flatnonzero((pf != 0.0).any(0) | (pt != 0.0).any(0))
            ru, ro = rows[0:3, self._int].T, rows[3:6, self._int].T
            a[np.ix_(pde, nz)] += factor * (ru @ pf[:, nz] + ro @ pt[:, nz])
            b[pde] += factor * (ru @ qf + ro @ qt)

    def step(self, st: State3D) -> State3D:
        """One step: backward Euler when ``st.history`` is None (the start), else BDF2; the 3D bdf2
        system with the interaction rows, solved densely; the update of :func:`._three_d_bdf2_kernels.
        bdf3_step` (the same output layout, so the state and its history are those of the local 3D
        bdf2)."""
        a, b, a0, r_ext, xp_ext, terms = self.bdf_matrix(st)
        self.add_interactions(a, b, st, r_ext, xp_ext)
        u = lu_solve(lu_factor(a, overwrite_a=True, check_finite=False), b, check_finite=False)
        n = self.grid.n
        out = np.empty(9 + 3 * n + n + 3 + 4 + 4 + 3 * n + 3 + 3 + 1)
        out[:9] = u[:9]
        o_t = 9 + 3 * n
        pos = u[OX:].reshape(n, 4)
        out[9:o_t] = pos[:, 0:3].ravel()
        out[o_t : o_t + n] = pos[:, 3]
        o = o_t + n
        out[o : o + 3] = terms["xh"] + u[0:3] / a0
        f, v = terms["a2"] / a0, terms["v"]
        qn = np.empty(4)
        self._kb.rotate_by(f * v[0] + u[3] / a0, f * v[1] + u[4] / a0, f * v[2] + u[5] / a0,
                           np.asarray(st.q, dtype=float), qn)
        out[o + 3 : o + 7] = qn
        out[o + 7 : o + 11] = terms["qc"]
        o += 11
        out[o : o + 3 * n] = np.asarray(st.r).ravel()
        o += 3 * n
        out[o : o + 3] = st.x_p
        out[o + 3 : o + 6] = st.P
        out[o + 6] = 0.0
        return self._state(out, st.step + 1, np.array(st.q, dtype=float))

    def advance(self, st: State3D, n_steps: int) -> tuple[State3D, int]:
        """Up to ``n_steps`` calls of :meth:`step`, stopping after a step with a non-finite U, Ω, P or r
        (the contract of :meth:`.three_d_bdf2.ThreeDBDF2Stepper.advance`)."""
        return hc.advance_while_finite(self.step, st, n_steps,
                                       lambda s: all(np.isfinite(x).all() for x in (s.U, s.omega, s.P, s.r)))

    def diagnostics(self, st: State3D) -> dict:
        """:meth:`.three_d_bdf2.ThreeDBDF2Stepper.diagnostics`; with the coupling on, ``torque_hydro`` is
        the torque that balances the elastic and electric torques in the step (it includes the
        filament's flow), as for :class:`~.hydro_stepper_3d.HydroThreeDStepper`."""
        return hc.hydro_torque(super().diagnostics(st), self.coupling, residual=True)


def build(params: Params, numerics: Numerics, backend: str | None = None) -> HydroThreeDBDF2Stepper:
    """The registry's builder of ``scheme="bdf2"`` with ``motion="3d"``, ``hydrodynamics="rpy"`` (one
    implementation for every backend: the 3D bdf2 system, the interaction rows, a dense LU);
    ``numerics.eps_P_out`` and ``numerics.phi0`` are the 3D initial conditions."""
    return HydroThreeDBDF2Stepper(params, numerics, eps_P_out=numerics.eps_P_out, phi0=numerics.phi0)

