r"""The paper's scheme in 3D with hydrodynamic interactions (``Params(hydrodynamics="rpy", motion="3d")``).

:class:`HydroThreeDStepper` is the 3D Appendix A scheme of :class:`~.three_d.ThreeDStepper` (quaternion
orientation, lab 3-vectors Ω, U, x_p, the dipole in body components) with the paper's local drag
replaced by the Rotne–Prager–Yamakawa blob model of :mod:`elastoquincke.physics.hydro` — the same
equations as the planar :class:`~.hydro_stepper.HydroPaperStepper` (issue 14,
``docs/hydrodynamics.md``, "Interactions in three dimensions"): the sphere is one blob of radius α that
translates and rotates, the filament N blobs of radius a_f = (e^{3/2}/4) ε at its nodes.

The equations of motion
-----------------------
With f(s) = (T r_s)_s − r_ssss the force per length the filament exerts on the fluid (the bracket of
eq. fila_pos), F_p the force the sphere exerts on the fluid (the base force (−r_sss + T r_s)(0) of
eq. num_force_free) and T_p its torque about its centre (the electric torque (ŘP_b) × E plus the
elastic torque ť × (r_ss − α r_sss)(0) of eq. num_torque_free_dis, and the moment of the base force of
an off-centre clamp), all lab 3-vectors,

    r_t(s_i) = Σ_j 𝓜_ij w_j f_j + 𝓜_ip F_p + 𝓜_iT T_p,
    U        = F_p / (3αμ̄/4) + Σ_j 𝓜_pj w_j f_j,
    Ω        = T_p / (α³μ̄)   + Σ_j 𝓜_Tj w_j f_j,

with 𝓜 the grand mobility (3×3 blocks: translation–translation everywhere, the sphere's
rotation–translation blocks 𝓜_Tj and their transposes 𝓜_iT = 𝓜_Tiᵀ for all three components of Ω,
U), trapezoid weights w_j, the filament's self term split as 𝓜_ff W = 𝓛 + (𝓜_ff W − 𝓛) with 𝓛 the
paper's local drag (−c/μ̄)(I + r_s r_s) per node discretised exactly as :class:`~.three_d.ThreeDStepper`
does it (:func:`~.paper_numpy.pde_row_blocks`: the tangent identities and the linearised projection of
Appendix A), the remainder applied to f as it stands.

Time discretisation (semi-implicit: the mobility lagged, the forces implicit)
---------------------------------------------------------------------------
𝓜 is evaluated at r^k, x_p^k; f, F_p and T_p are linear (affine for an off-centre clamp) in the unknowns
[U (3), Ω (3), P_b (3), r^{k+1} (3N)] with T^{k+1} known, so every interaction term enters the one
coupled backward-Euler solve of step 2 of :class:`~.three_d.ThreeDStepper`. The matrix is dense
((3N + 9)²) and solved by LAPACK's LU in place. The filament's self-interaction is one compiled pass
over node pairs (:mod:`._hydro_step_kernels_3d`), the coupling needs the sphere's six O(N) rows of 𝓜,
and F_p, T_p (read off the paper's force and torque rows of the step matrix) touch only the sphere's and
the base nodes' unknowns. The tension is the paper's eq. fila_T with its β_p penalty, solved first
with r^k (as in the planar interacting stepper: not the exact inextensibility of the nonlocal velocity).
Started in the yz-plane the step is the planar :class:`~.hydro_stepper.HydroPaperStepper`, term by term.

Local limit
-----------
``filament="local", coupling=False`` makes every interaction term exactly zero: the stepper is the
3D paper scheme with a dense instead of a banded solve (the same trajectory to round-off; a test).
Not implemented with interactions: ``axial_drag`` (a torque of the filament's rotation about its own
axis, which the translating blobs do not carry) and several filaments (``Params.clamps``).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.linalg import lu_factor, lu_solve

from ..params import Numerics, Params
from ..physics.hydro import grand_mobility
from . import _hydro_common as hc
from .three_d import N_BASE_ROWS, N_PARTICLE_3D, State3D, ThreeDStepper, state_after_step

__all__ = ["HydroThreeDStepper", "build"]

#: Rows of the torque (3..5) and force (6..8) balances of the step matrix (:class:`~.three_d.ThreeDStepper`)
_TORQUE, _FORCE = slice(3, 6), slice(6, 9)


class HydroThreeDStepper(ThreeDStepper):
    """The 3D Appendix A scheme with RPY hydrodynamic interactions (module docstring).

    ``filament``: ``"rpy"`` (nonlocal filament self-interaction) or ``"local"`` (the paper's drag);
    ``coupling``: the sphere–filament blocks of the grand mobility on or off. Defaults: both on for
    ``params.hydrodynamics == "rpy"``, both off (the paper's model) for ``"local"``. ``eps_P_out`` and
    ``phi0`` as for :class:`~.three_d.ThreeDStepper`.
    """

    #: the output layout (series, shapes) of the 3D model with the filament; the registry's variant
    #: name is "full3d-rpy" (:func:`~.registry.model_of`)
    model = "full3d"
    motion = "3d"

    def __init__(self, params: Params, numerics: Numerics, *, eps_P_out: float = 0.0, phi0: float = 0.0,
                 filament: str | None = None, coupling: bool | None = None):
        self.filament_model, self.coupling = hc.hydro_switches("HydroThreeDStepper", params, filament,
                                                               coupling, motion="3d")
        super().__init__(params, numerics, eps_P_out=eps_P_out, phi0=phi0)

    def _setup(self) -> None:
        super()._setup()
        n = self.grid.n
        hc.set_up_blobs(self)
        self._pde = slice(N_BASE_ROWS, N_BASE_ROWS + 3 * (n - 4))  # PDE rows of the nodes 2 … N−3
        self._int = slice(6, 3 * n - 6)  # their rows in node ordering (3j + a)
        (self._f_indptr, self._f_indices, self._f_rows, self._f_d1, self._f_d2,
         self._f_d4) = hc.force_pattern(self.grid)
        self._band_ok, self._band_flat = hc.band_maps(self.n_unknowns, self.kl, self.ku,
                                                      self.kl + self.ku + 1)

    # ---- the pieces of the interaction terms ------------------------------------------------------
    def dense_matrix(self, ab: np.ndarray) -> np.ndarray:
        """The (3N+9)² matrix of the banded LAPACK storage ``ab`` of :meth:`assemble`."""
        return hc.dense_from_band(ab, self.n_unknowns, self._band_ok, self._band_flat)

    def force_density(self, tension: np.ndarray) -> sp.csr_matrix:
        """f = T_s r_s + T r_ss − r_ssss at every node as a sparse (N, N) map acting on each of the
        x, y, z components of r^{k+1}, with T = T^{k+1} known (one-sided stencils at the ends)."""
        n = self.grid.n
        return sp.csr_matrix((self._force_values(tension), self._f_indices, self._f_indptr), shape=(n, n))

    def _force_values(self, tension: np.ndarray) -> np.ndarray:
        return hc.force_values(self.grid.d1.apply(tension), tension, self._f_rows, self._f_d1, self._f_d2,
                               self._f_d4)

    def _times_force(self, cols: np.ndarray, fn: sp.csr_matrix) -> np.ndarray:
        """``cols`` (q, 3N) · W · f as a map of r^{k+1} (q, 3N)."""
        return hc.times_force(cols, fn, self._weights, 3)

    def _positions(self, st: State3D) -> np.ndarray:
        return np.vstack([np.asarray(st.x_p, dtype=float)[None, :], st.r])

    def mobility(self, st: State3D) -> np.ndarray:
        """Grand mobility at ``st`` (sphere blob 0, filament blobs 1 … N, the sphere's torque last),
        μ = μ̄/8π (:func:`~elastoquincke.physics.hydro.grand_mobility`; the step never forms it)."""
        return grand_mobility(self._positions(st), self._radii, self._visc, rotating=[0])

    def local_drag_blocks(self, st: State3D) -> np.ndarray:
        """𝓛_i = (−c/μ̄)(I + r_s r_s) per node, (N, 3, 3), at the lagged (unnormalised) tangent."""
        return hc.local_drag_blocks(self.grid, self.params, st.r)

    def sphere_loads(self, a: np.ndarray, rhs: np.ndarray):
        """(F_p, F_p0, T_p, T_p0): the force and torque the sphere exerts on the fluid as affine maps
        F_p u + F_p0, T_p u + T_p0 of the unknowns u ((3, 3N+9) and (3,) each), read off the paper's
        rows of the dense step matrix ``a``: rows 6..8 are h³(−(3αμ̄/4) U + F_p) = 0 (eq.
        num_force_free), rows 3..5 h³(η̄ Ω − T_p) = 0 (eq. num_torque_free_dis)."""
        s3 = self.grid.h ** 3
        f_p = a[_FORCE].copy()
        f_p[:, 0:3] = 0.0
        t_p = -a[_TORQUE].copy()
        t_p[:, 3:6] = 0.0
        return f_p / s3, -rhs[_FORCE] / s3, t_p / s3, rhs[_TORQUE] / s3

    def sphere_mobility_rows(self, st: State3D) -> np.ndarray:
        """The sphere's rows (U (3), Ω (3)) of the grand mobility against the filament blobs' forces,
        shape (6, 3N), from the NumPy grand mobility (the reference of the compiled
        :func:`._hydro_step_kernels_3d.sphere_rows`)."""
        return hc.sphere_rows_3d(self.mobility(st), self.grid.n)

    def add_interactions(self, a: np.ndarray, rhs: np.ndarray, st: State3D, tension: np.ndarray, *,
                         compiled: bool | None = None) -> None:
        """Add the interaction terms (module docstring) to the dense step matrix ``a`` (and, for an
        off-centre clamp, the constant part of T_p to ``rhs``) in place. ``compiled`` (default: unless
        numba's JIT is disabled) uses :mod:`._hydro_step_kernels_3d`; ``compiled=False`` is the NumPy
        reference that forms the grand mobility and multiplies (the same numbers to round-off)."""
        if compiled is None:
            from ._jit import COMPILED as compiled
        p, h = self.params, self.grid.h
        c0, s3, n = N_PARTICLE_3D, h**3, self.grid.n
        factor = -self.scale_pde * p.mu
        r = np.ascontiguousarray(st.r, dtype=float)
        if compiled:
            from . import _hydro_step_kernels_3d as kern

            data, fn = self._force_values(tension), None
        else:
            fn = self.force_density(tension)
        if self.filament_model == "rpy":
            loc = self.local_drag_blocks(st)
            if compiled:
                kern.add_filament_rows(a, self._pde.start, c0, factor, r, self._af, self._visc,
                                       self._weights, loc, self._f_indptr, self._f_indices, data, 2, n - 2)
            else:
                mg = self.mobility(st)
                ft = np.arange(3, 3 * (n + 1))
                v = self._times_force(mg[np.ix_(ft, ft)], fn)
                v -= (loc[:, :, None, :] * fn.toarray()[:, None, :, None]).reshape(3 * n, 3 * n)
                a[self._pde, c0:] += factor * v[self._int]
        if self.coupling:
            f_p, f_0, t_p, t_0 = self.sphere_loads(a, rhs)
            if compiled:
                rows = kern.sphere_rows(np.ascontiguousarray(st.x_p, dtype=float), p.alpha, r, self._af,
                                        self._visc)
                back = kern.rows_times_force(rows, self._weights, self._f_indptr, self._f_indices, data)
            else:
                rows = self.sphere_mobility_rows(st)
                back = self._times_force(rows, fn)
            # the filament's velocity from the sphere's force and torque (the transposed rows), only on
            # the few unknowns F_p, T_p depend on (the sphere's and the base nodes')
            nz = np.flatnonzero((f_p != 0.0).any(0) | (t_p != 0.0).any(0))
            ru, ro = rows[0:3, self._int].T, rows[3:6, self._int].T
            a[self._pde, nz] += factor * (ru @ f_p[:, nz] + ro @ t_p[:, nz])
            if np.any(f_0 != 0.0) or np.any(t_0 != 0.0):
                rhs[self._pde] -= factor * (ru @ f_0 + ro @ t_0)
            a[_FORCE, c0:] += (s3 * p.translational_drag) * back[0:3]
            a[_TORQUE, c0:] -= (s3 * p.eta) * back[3:6]

    def step(self, st: State3D) -> State3D:
        """One step: the paper's tension solve, then the coupled dense solve with the interactions."""
        tension = self.solve_tension(st)
        ab, rhs, qc = self.assemble(st, tension)
        a = self.dense_matrix(ab)
        self.add_interactions(a, rhs, st, tension)
        lu = lu_factor(a, overwrite_a=True, check_finite=False)
        u = lu_solve(lu, rhs, check_finite=False)
        return state_after_step(st, u, tension, qc, self.dt)

    def diagnostics(self, st: State3D) -> dict:
        """:meth:`ThreeDStepper.diagnostics`; with the coupling on, ``torque_hydro`` is the hydrodynamic
        torque on the sphere including the filament's flow (the one that balances the elastic and
        electric torques in the step, not −η̄Ω of the isolated sphere), so the three still sum to zero."""
        return hc.hydro_torque(super().diagnostics(st), self.coupling, residual=True)


def build(params: Params, numerics: Numerics, backend: str | None = None) -> HydroThreeDStepper:
    """The registry's builder of ``scheme="paper"`` with ``motion="3d"``, ``hydrodynamics="rpy"``: one
    NumPy/SciPy implementation (compiled interaction kernels) for every backend; ``numerics.eps_P_out``
    and ``numerics.phi0`` are the 3D initial conditions (:func:`.registry.make_stepper`)."""
    return HydroThreeDStepper(params, numerics, eps_P_out=numerics.eps_P_out, phi0=numerics.phi0)
