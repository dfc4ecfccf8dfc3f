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
explicitly is unstable at the paper's Δt.) The matrix is dense ((2N+5)², O(N²) to assemble) and is
solved by LU, O(N³); up to N = 401 the assembly costs more than the solve (``docs/hydrodynamics.md``,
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

from ..params import Numerics, ParameterError, Params
from ..physics.hydro import FILAMENT_MODELS, filament_blob_radius, grand_mobility, viscosity
from .paper_numpy import PaperStepper
from .state import N_PARTICLE, State

__all__ = ["HydroPaperStepper", "trapezoid_weights", "build"]


def trapezoid_weights(n: int) -> np.ndarray:
    """Trapezoid weights on n equispaced nodes of [0, 1]: the blob forces F_j = w_j f(s_j) of a smooth
    force density do not alternate from node to node (Simpson's 4h/3, 2h/3 would make them)."""
    w = np.full(n, 1.0 / (n - 1))
    w[[0, -1]] *= 0.5
    return w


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
        if params.motion != "planar" or not params.filament:
            raise ParameterError(f"HydroPaperStepper needs motion='planar' and filament=True, got "
                                 f"motion={params.motion!r}, filament={params.filament!r}")
        rpy = params.hydrodynamics == "rpy"
        filament = ("rpy" if rpy else "local") if filament is None else filament
        if filament not in FILAMENT_MODELS:
            raise ParameterError(f"filament (filament hydrodynamics) must be one of "
                                 f"{', '.join(FILAMENT_MODELS)}, got {filament!r}")
        self.filament_model = filament
        self.coupling = rpy if coupling is None else bool(coupling)
        super().__init__(params, numerics)

    def _setup(self) -> None:
        super()._setup()
        g, p = self.grid, self.params
        n = g.n
        self._d1m, self._d2m, self._d4m = (d.matrix().toarray() for d in (g.d1, g.d2, g.d4))
        self._weights = trapezoid_weights(n)
        self._radii = np.concatenate([[p.alpha], np.full(n, filament_blob_radius(p.eps))])
        self._visc = viscosity(p.mu)
        b = np.arange(1, n + 1)  # filament blob b = node + 1; blob 0 is the sphere
        self._ft = np.stack([3 * b + 1, 3 * b + 2], 1).ravel()  # (y, z) of every node, interleaved
        self._sp = np.array([1, 2])  # the sphere's (y, z)
        self._rx = 3 * (n + 1)  # the sphere's rotation about e_x (θ_t = Ω, see base_tangent)
        self._pde = slice(9, 9 + 2 * (n - 4))  # PDE rows of the interior nodes 2 … N−3
        self._int = slice(4, 2 * n - 4)  # their rows in node ordering (2j + a)

    def dense_matrix(self, ab: np.ndarray) -> np.ndarray:
        """The (2N+5)² matrix of the banded LAPACK storage ``ab`` of :meth:`assemble`."""
        m, ku = self.n_unknowns, self.ku
        a = np.zeros((m, m))
        cols = np.arange(m)
        for d in range(ab.shape[0]):
            rows = cols + d - ku
            ok = (rows >= 0) & (rows < m)
            a[rows[ok], cols[ok]] = ab[d, cols[ok]]
        return a

    def force_density(self, tension: np.ndarray) -> sp.csr_matrix:
        """f = T_s r_s + T r_ss − r_ssss at every node as a sparse (N, N) map acting on each of the
        y and z components of r^{k+1}, with T = T^{k+1} known (one-sided stencils at the ends)."""
        ts = self.grid.d1.apply(tension)
        return sp.csr_matrix(ts[:, None] * self._d1m + tension[:, None] * self._d2m - self._d4m)

    def _times_force(self, cols: np.ndarray, fn: sp.csr_matrix) -> np.ndarray:
        """``cols`` (q, 2N) · W · f: the velocities (q rows) of the blob forces F_j = w_j f_j as a map
        of r^{k+1} (q, 2N), in O(q N) operations for the banded f."""
        q, n = cols.shape[0], self.grid.n
        b = (cols.reshape(q, n, 2) * self._weights[None, :, None]).transpose(0, 2, 1).reshape(2 * q, n)
        return (fn.T @ b.T).T.reshape(q, 2, n).transpose(0, 2, 1).reshape(q, 2 * n)

    def mobility(self, st: State) -> np.ndarray:
        """Grand mobility at the state ``st`` (sphere blob 0, filament blobs 1 … N, the sphere's torque
        last), in the 3D layout of :func:`~elastoquincke.physics.hydro.grand_mobility`, μ = μ̄/8π."""
        n = self.grid.n
        x = np.zeros((n + 1, 3))
        x[0, 1:] = st.x_p
        x[1:, 1:] = st.r
        return grand_mobility(x, self._radii, self._visc, rotating=[0])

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

    def add_interactions(self, a: np.ndarray, st: State, tension: np.ndarray) -> None:
        """Add the interaction terms (module docstring) to the dense step matrix ``a`` in place."""
        p, h = self.params, self.grid.h
        c0, s3 = N_PARTICLE, h**3
        fn = self.force_density(tension)  # f of r^{k+1}, per component
        mg = self.mobility(st)
        ft, n = self._ft, self.grid.n
        v = np.zeros((2 * n, self.n_unknowns))  # extra filament velocity, a map of u
        if self.filament_model == "rpy":
            # 𝓜_ff W f − 𝓛 f, with 𝓛 the paper's local drag at the lagged (unnormalised) tangent
            v[:, c0:] = self._times_force(mg[np.ix_(ft, ft)], fn)
            t = self.grid.d1.apply(st.r)
            loc = (-p.c / p.mu) * (np.eye(2)[None] + t[:, :, None] * t[:, None, :])  # (N, 2, 2)
            v[:, c0:] -= (loc[:, :, None, :] * fn.toarray()[:, None, :, None]).reshape(2 * n, 2 * n)
        if self.coupling:
            f_p, t_p = self.sphere_loads(a)
            v += mg[np.ix_(ft, self._sp)] @ f_p + np.outer(mg[ft, self._rx], t_p)
            back = self._times_force(mg[np.r_[self._sp, self._rx]][:, ft], fn)  # U, Ω from W f
            a[3:5, c0:] += (s3 * p.translational_drag) * back[:2]
            a[2, c0:] -= (s3 * p.eta) * back[2]
        a[self._pde] -= (self.scale_pde * p.mu) * v[self._int]

    def step(self, st: State) -> State:
        """One step: the paper's tension solve, then the coupled solve with the interactions."""
        tension = self.solve_tension(st)
        ab, rhs = self.assemble(st, tension)
        a = self.dense_matrix(ab)
        self.add_interactions(a, st, tension)
        u = lu_solve(lu_factor(a, check_finite=False), rhs, check_finite=False)
        return self._unpack(st, u, tension)


    def diagnostics(self, st: State) -> dict[str, float]:
        """:meth:`PaperStepper.diagnostics`; with the coupling on, ``torque_hydro`` is the hydrodynamic
        torque on the sphere including the filament's flow, i.e. the one that balances the elastic
        and electric torques in the step (not −η̄Ω of the isolated sphere), so the three still sum
        to zero."""
        d = super().diagnostics(st)
        if self.coupling:
            d["torque_hydro"] = -(d["torque_elastic"] + d["torque_electric"])
        return d


def build(params: Params, numerics: Numerics, backend: str | None = None) -> HydroPaperStepper:
    """The registry's builder of ``scheme="paper"`` with ``hydrodynamics="rpy"``: one NumPy/SciPy
    implementation for every backend (:func:`.registry.make_stepper`)."""
    return HydroPaperStepper(params, numerics)
