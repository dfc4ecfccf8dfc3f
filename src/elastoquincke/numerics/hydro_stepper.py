r"""The paper's scheme with hydrodynamic interactions (``Params(hydrodynamics="rpy")``, planar).

:class:`HydroPaperStepper` is the Appendix A scheme of :class:`~.paper_numpy.PaperStepper` with the
paper's local drag replaced by the Rotne–Prager–Yamakawa blob model of
:mod:`elastoquincke.physics.hydro`: the sphere is one blob of radius α, the filament N blobs of radius
a_f = (e^{3/2}/4) ε at its nodes (issue 14, ``docs/hydrodynamics.md``).

The equations of motion
-----------------------
With f(s) = (T r_s)_s − r_ssss = T_s r_s + T r_ss − r_ssss the force per length the filament exerts on
the fluid (the bracket of eq. fila_pos), F_p the force the sphere exerts on the fluid (the base force
(−r_sss + T r_s)(0) of eq. num_force_free) and T_p its torque (the electric torque plus the elastic
torque of eq. num_torque_free_dis), the velocities are those of the grand mobility 𝓜 applied to the
blob forces F_j = w_j f(s_j) (trapezoid weights w_j) and to F_p, T_p:

    r_t(s_i) = Σ_j 𝓜_ij w_j f_j + 𝓜_ip F_p + 𝓜_iT T_p,
    U        = F_p / (3αμ̄/4) + Σ_j 𝓜_pj w_j f_j,
    Ω        = T_p / (α³μ̄)   + Σ_j 𝓜_Tj w_j f_j.

The sphere's self-mobilities are the isolated-sphere drags of eqs. force-free-non and bareta (the
one-blob RPY self terms, equal to them exactly); its self rotation–translation block is zero. The
filament's self-mobility is split as 𝓜_ff W = 𝓛 + (𝓜_ff W − 𝓛), with 𝓛 the paper's local drag
(−c/μ̄)(I + r_s r_s) per node (eq. local): 𝓛 f is discretised exactly as in the paper's scheme (its
tangent identities and linearisation, Appendix A), the remainder is applied to f as it stands.

Time discretisation (semi-implicit, say which: the mobility lagged, the forces implicit)
----------------------------------------------------------------------------------------
𝓜 is evaluated at the positions r^k, x_p^k (frozen over the step); f, F_p and T_p are linear in the
unknowns [U, Ω, P_Q, P_3, r^{k+1}] with the tension T^{k+1} known, exactly as the paper's terms are, so
the whole interaction enters the one coupled backward-Euler solve of step 2 of
:class:`~.paper_numpy.PaperStepper`: nothing of it is explicit. (The linear model problem of
:func:`~elastoquincke.physics.hydro.bending_amplification` shows why: the nonlocal remainder treated
explicitly is unstable at the paper's Δt.) The matrix is dense ((2N+5)²) and is solved by LAPACK's LU
in place, O(N³). Its assembly is O(N²) without forming 𝓜: the filament's self-interaction is one
compiled pass over the node pairs (:mod:`._hydro_step_kernels`, each symmetric RPY block evaluated
once and applied to the few nonzeros of the banded force density f), the coupling needs only the
sphere's O(N) rows of 𝓜 (by symmetry its columns too), and the sphere's loads F_p, T_p touch only the
unknowns of the sphere and the base nodes. From N ≈ 201 on the LU dominates (``docs/hydrodynamics.md``,
``benchmarks/step_cost_hydro.py``).

Inextensibility (an approximation, said plainly)
------------------------------------------------
The tension comes from the paper's local tension equation eq. fila_T with its β_p penalty (step 1 of
:class:`~.paper_numpy.PaperStepper`, unchanged). That equation is r_s·∂_s r_t = 0 for the *local*
velocity only; with the nonlocal mobility it is not the exact inextensibility condition, and the β_p
penalty corrects the stretching the remainder causes. The inextensibility error of a run is reported
by :meth:`~.paper_numpy.PaperStepper.diagnostics` and measured in ``docs/hydrodynamics.md``.

Local limit
-----------
``filament="local", coupling=False`` makes every interaction term exactly zero: the stepper is the
paper's scheme, with a dense instead of a banded solve (the same trajectory to round-off; a test).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.linalg import lu_factor, lu_solve

from ..params import Numerics, Params
from ..physics.hydro import grand_mobility, rpy_rotation_translation, rpy_translation
from . import _hydro_common as hc
from ._hydro_common import trapezoid_weights
from .paper_numpy import PaperStepper
from .state import N_PARTICLE, State

__all__ = ["HydroPaperStepper", "trapezoid_weights", "build"]  # trapezoid_weights: of _hydro_common


class HydroPaperStepper(PaperStepper):
    """The Appendix A scheme with RPY hydrodynamic interactions (module docstring), planar.

    ``filament``: ``"rpy"`` (nonlocal filament self-interaction) or ``"local"`` (the paper's drag);
    ``coupling``: the sphere–filament blocks of the grand mobility on or off. Defaults: both on for
    ``params.hydrodynamics == "rpy"``, both off (the paper's model) for ``"local"``.
    """

    #: the output layout (series, shapes) of the planar model with the filament; the registry's variant
    #: name is "full-rpy" (:func:`~.registry.model_of`)
    model = "full"

    def __init__(self, params: Params, numerics: Numerics, *, filament: str | None = None,
                 coupling: bool | None = None):
        self.filament_model, self.coupling = hc.hydro_switches("HydroPaperStepper", params, filament,
                                                               coupling, motion="planar")
        super().__init__(params, numerics)

    def _setup(self) -> None:
        super()._setup()
        n = self.grid.n
        hc.set_up_blobs(self)
        b = np.arange(1, n + 1)  # filament blob b = node + 1; blob 0 is the sphere
        self._ft = np.stack([3 * b + 1, 3 * b + 2], 1).ravel()  # (y, z) of every node, interleaved
        self._sp = np.array([1, 2])  # the sphere's (y, z)
        self._rx = 3 * (n + 1)  # the sphere's rotation about e_x (θ_t = Ω, see base_tangent)
        self._pde = slice(9, 9 + 2 * (n - 4))  # PDE rows of the interior nodes 2 … N−3
        self._int = slice(4, 2 * n - 4)  # their rows in node ordering (2j + a)
        # f = T_s D1 + T D2 − D4 on the union of the three stencils' patterns (CSR), so that each
        # step only forms the values (force_density)
        (self._f_indptr, self._f_indices, self._f_rows, self._f_d1, self._f_d2,
         self._f_d4) = hc.force_pattern(self.grid)
        # dense_matrix: where each entry of the banded LAPACK storage goes (solve_banded's storage may
        # have kl extra rows)
        self._band_ok, self._band_flat = hc.band_maps(self.n_unknowns, self.kl, self.ku,
                                                      2 * self.kl + self.ku + 1)

    def dense_matrix(self, ab: np.ndarray) -> np.ndarray:
        """The (2N+5)² matrix of the banded LAPACK storage ``ab`` of :meth:`assemble`."""
        return hc.dense_from_band(ab, self.n_unknowns, self._band_ok, self._band_flat)

    def force_density(self, tension: np.ndarray) -> sp.csr_matrix:
        """f = T_s r_s + T r_ss − r_ssss at every node as a sparse (N, N) map acting on each of the
        y and z components of r^{k+1}, with T = T^{k+1} known (one-sided stencils at the ends)."""
        n = self.grid.n
        return sp.csr_matrix((self._force_values(tension), self._f_indices, self._f_indptr), shape=(n, n))

    def _force_values(self, tension: np.ndarray) -> np.ndarray:
        """The CSR values of :meth:`force_density` (pattern ``_f_indptr``, ``_f_indices``)."""
        return hc.force_values(self.grid.d1.apply(tension), tension, self._f_rows, self._f_d1, self._f_d2,
                               self._f_d4)

    def _times_force(self, cols: np.ndarray, fn: sp.csr_matrix) -> np.ndarray:
        """``cols`` (q, 2N) · W · f: the velocities (q rows) of the blob forces F_j = w_j f_j as a map
        of r^{k+1} (q, 2N), in O(q N) operations for the banded f."""
        return hc.times_force(cols, fn, self._weights, 2)

    def _positions(self, st: State) -> np.ndarray:
        n = self.grid.n
        x = np.zeros((n + 1, 3))
        x[0, 1:] = st.x_p
        x[1:, 1:] = st.r
        return x

    def mobility(self, st: State) -> np.ndarray:
        """Grand mobility at the state ``st`` (sphere blob 0, filament blobs 1 … N, the sphere's torque
        last), in the 3D layout of :func:`~elastoquincke.physics.hydro.grand_mobility`, μ = μ̄/8π.
        (The step itself never forms it: :meth:`add_interactions`.)"""
        return grand_mobility(self._positions(st), self._radii, self._visc, rotating=[0])

    def sphere_mobility_rows(self, st: State) -> np.ndarray:
        """The rows of the grand mobility of the sphere's (U_y, U_z, Ω_x) against the filament blobs'
        (y, z) forces, shape (3, 2N), in O(N); by symmetry of 𝓜 their transpose is the filament's
        velocity from the sphere's force and torque."""
        x = self._positions(st)
        tt = rpy_translation(x, self._radii, self._visc, rows=[0])[0, 1:]  # (N, 3, 3)
        rt = rpy_rotation_translation(x, self._radii, self._visc, rows=[0])[0, 1:]
        out = np.empty((3, 2 * self.grid.n))
        out[0:2] = tt[:, 1:, 1:].transpose(1, 0, 2).reshape(2, -1)
        out[2] = rt[:, 0, 1:].ravel()
        return out

    def sphere_loads(self, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(F_p (2, 2N+5), T_p (2N+5,)): the force and torque the sphere exerts on the fluid as linear
        maps of the unknowns, read off the paper's rows of the dense step matrix ``a`` — rows 3, 4 are
        h³(−(3αμ̄/4) U + F_p) = 0 (eq. num_force_free), row 2 is h³(η Ω − T_p) = 0 (eq.
        num_torque_free_dis; T_p = electric + elastic torque)."""
        s3 = self.grid.h ** 3
        f_p = a[3:5].copy()
        f_p[0, 0] = f_p[1, 1] = 0.0
        t_p = -a[2].copy()
        t_p[2] = 0.0
        return f_p / s3, t_p / s3

    def local_drag_blocks(self, st: State) -> np.ndarray:
        """𝓛_i = (−c/μ̄)(I + r_s r_s) per node, (N, 2, 2), at the lagged (unnormalised) tangent."""
        return hc.local_drag_blocks(self.grid, self.params, st.r)

    def add_interactions(self, a: np.ndarray, st: State, tension: np.ndarray, *,
                         compiled: bool | None = None) -> None:
        """Add the interaction terms (module docstring) to the dense step matrix ``a`` in place.

        ``compiled`` (default: unless numba's JIT is disabled) adds the filament's self-interaction with
        the kernel of :mod:`._hydro_step_kernels` (the RPY blocks evaluated pairwise, once per pair, and
        applied to the banded f, never forming 𝓜); ``compiled=False`` is the NumPy reference that forms
        the grand mobility and multiplies (the same numbers to round-off; a test)."""
        if compiled is None:
            from ._jit import COMPILED as compiled
        p, h = self.params, self.grid.h
        c0, s3 = N_PARTICLE, h**3
        n = self.grid.n
        factor = -self.scale_pde * p.mu
        if compiled:
            from . import _hydro_step_kernels as kern

            data, r = self._force_values(tension), np.ascontiguousarray(st.r)
            fn = None
        else:
            fn = self.force_density(tension)  # f of r^{k+1}, per component
        if self.filament_model == "rpy":
            loc = self.local_drag_blocks(st)
            if compiled:
                kern.add_filament_rows(a, self._pde.start, c0, factor, r, self._af, self._visc,
                                       self._weights, loc, self._f_indptr, self._f_indices, data, 2, n - 2)
            else:
                mg = self.mobility(st)
                ft = self._ft
                # 𝓜_ff W f − 𝓛 f, with 𝓛 the paper's local drag at the lagged (unnormalised) tangent
                v = self._times_force(mg[np.ix_(ft, ft)], fn)
                v -= (loc[:, :, None, :] * fn.toarray()[:, None, :, None]).reshape(2 * n, 2 * n)
                a[self._pde, c0:] += factor * v[self._int]
        if self.coupling:
            f_p, t_p = self.sphere_loads(a)
            # (3, 2N): U_y, U_z, Ω_x of the sphere from the blob forces; U, Ω from W f
            if compiled:
                rows = kern.sphere_rows(np.ascontiguousarray(st.x_p, dtype=float), p.alpha, r, self._af,
                                        self._visc)
                back = kern.rows_times_force(rows, self._weights, self._f_indptr, self._f_indices, data)
            else:
                rows = self.sphere_mobility_rows(st)
                back = self._times_force(rows, fn)
            # the filament's velocity from the sphere's force and torque (the transposed rows), only on
            # the few unknowns F_p, T_p depend on (the sphere's and the base nodes')
            nz = np.flatnonzero((f_p != 0.0).any(0) | (t_p != 0.0))
            v = rows[:2, self._int].T @ f_p[:, nz] + np.outer(rows[2, self._int], t_p[nz])
            a[3:5, c0:] += (s3 * p.translational_drag) * back[:2]
            a[2, c0:] -= (s3 * p.eta) * back[2]
            a[self._pde, nz] += factor * v

    def step(self, st: State) -> State:
        """One step: the paper's tension solve, then the coupled solve with the interactions."""
        tension = self.solve_tension(st)
        ab, rhs = self.assemble(st, tension)
        a = self.dense_matrix(ab)
        self.add_interactions(a, st, tension)
        lu = lu_factor(a, overwrite_a=True, check_finite=False)
        return self._unpack(st, lu_solve(lu, rhs, check_finite=False), tension)

    def diagnostics(self, st: State) -> dict[str, float]:
        """:meth:`PaperStepper.diagnostics`; with the coupling on, ``torque_hydro`` is the hydrodynamic
        torque on the sphere including the filament's flow, i.e. the one that balances the elastic
        and electric torques in the step (not −η̄Ω of the isolated sphere), so the three still sum
        to zero."""
        return hc.hydro_torque(super().diagnostics(st), self.coupling)


def build(params: Params, numerics: Numerics, backend: str | None = None) -> HydroPaperStepper:
    """The registry's builder of ``scheme="paper"`` with ``hydrodynamics="rpy"``: one NumPy/SciPy
    implementation for every backend (:func:`.registry.make_stepper`)."""
    return HydroPaperStepper(params, numerics)
