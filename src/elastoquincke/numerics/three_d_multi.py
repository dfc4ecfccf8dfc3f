"""Several filaments on one sphere, in 3D: the scheme of :class:`.three_d.ThreeDStepper` with the
filaments' forces and torques summed in the sphere's balances (the model ``"multi3d"``,
``Params(motion="3d", clamps=...)`` with more than one pair, scheme ``"paper"``).

Each filament k has its own clamp (base point b_k and base tangent t_k in the body frame, the k-th
pair of ``Params.clamps``, :func:`~..physics.quincke3d.clamp_geometry`), its own tension solve
(eq. fila_T, base flux with the base velocity U + Ω × δb_k) and its own rows of the coupled solve:
eq. fila_pos, the base position and tangent (r_k(0) = x_p + b_k, r_{k,s}(0) = t_k, both linearised in Ω
as in the one-filament scheme) and the free end. The sphere's rows are shared: the dipole (eq. num_PQ3
in body components), the torque balance η̄Ω = P × E + Σ_k Γ_k and the force balance
(3αμ̄/4) U = Σ_k F_k. The filaments interact only through the sphere (local drag: no hydrodynamic
interaction between them, as between the sphere and its filament in the paper).

The step reuses the one-filament stepper's assembly for each filament (a
:class:`~.three_d.ThreeDStepper` per filament, NumPy). The coupled system, unknowns
[U, Ω, P_b (9), r_1 (3N), …, r_K (3N)], has the arrow structure

    [ S    C_1 … C_K ] [s  ]   [b_s]
    [ B_1  D_1       ] [r_1] = [b_1]
    [ B_K        D_K ] [r_K]   [b_K]

(S: the sphere rows' sphere columns, C_k: filament k's terms of the torque and force rows, B_k: the
sphere columns of its base rows, D_k: its own banded block). It is solved by the Schur complement on
the 9 sphere unknowns: per filament one banded LU solve of D_k with 10 right-hand sides (b_k and the 9
columns of B_k), then the 9 × 9 system (S − Σ C_k D_k⁻¹ B_k) s = b_s − Σ C_k D_k⁻¹ b_k, then
r_k = D_k⁻¹(b_k − B_k s). The cost is linear in N and K. ``solver="sparse"`` solves the whole
assembled system by a general sparse LU instead (the first implementation, kept as a check; equal to
round-off). With one filament it is :class:`.three_d.ThreeDStepper` to round-off.

The state is a :class:`~.three_d.State3D` whose ``r`` and ``tension`` stack the filaments ((K·N, 3)
and (K·N,)): the checkpoint of a file holds them so, and resumes bit for bit. The file keeps the
shapes with a ``filament`` dimension (:mod:`elastoquincke.io`).

Known limit: two filaments on one line through the centre (opposite radial clamps) are unstable at
Δt = 5e-3 (Ē = 1.5, μ̄ = 800, N = 31: within t < 1 the tensions run to ±300 and the inextensibility
error to 0.17) and stable at Δt = 1e-3 — the lagged tension (computed from r^k and U^k) is explicit
in the axial motion they share. Filaments 90° apart are stable at Δt = 5e-3.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sps
from scipy.linalg import solve, solve_banded
from scipy.sparse.linalg import spsolve

from ..params import Numerics, ParameterError, Params
from .three_d import (
    N_PARTICLE_3D,
    State3D,
    ThreeDStepper,
    _check_ic,
    _check_numerics,
    record_3d,
    state_after_step,
)

__all__ = ["MultiFilamentStepper3D", "SOLVERS", "build"]

#: Linear solvers of the coupled step: ``"schur"`` (default: banded per filament + 9 × 9 Schur
#: complement) or ``"sparse"`` (general sparse LU of the whole system, the reference).
SOLVERS = ("schur", "sparse")


def _band_pattern(n: int, kl: int, ku: int) -> tuple[np.ndarray, np.ndarray]:
    """(row, column) of every position of an n × n matrix inside the band (kl below, ku above)."""
    rows, cols = [], []
    for d in range(-ku, kl + 1):
        j = np.arange(max(0, -d), min(n, n - d))
        rows.append(j + d)
        cols.append(j)
    return np.concatenate(rows), np.concatenate(cols)


class _FilamentRows(ThreeDStepper):
    """The one-filament stepper as a part of the coupled step: its free-end rows are the same at every
    step, so they are built once (the same numbers as :meth:`~.three_d.ThreeDStepper._end_block`)."""

    def _end_block(self) -> np.ndarray:
        if getattr(self, "_end_rows", None) is None:
            self._end_rows = super()._end_block()
        return self._end_rows


class MultiFilamentStepper3D:
    """K filaments clamped on one Quincke sphere in 3D (module docstring).

    ``clamps``: a sequence of (clamp_angle, clamp_tangent_angle) in radians, one per filament; default
    ``params.clamp_pairs`` (``Params.clamps``, or the one pair of ``clamp_angle``,
    ``clamp_tangent_angle``). Given explicitly it overrides those of ``params`` (and is validated as
    ``Params.clamps``). ``solver``: one of :data:`SOLVERS`.

    State: a :class:`~.three_d.State3D` whose ``r`` and ``tension`` stack the filaments ((K·N, 3) and
    (K·N,)), filament k in rows k·N … (k+1)·N − 1. Interface as the other steppers:
    ``initial_state()``, ``step(state)``, ``diagnostics(state)``, ``record(state)``, attributes
    ``params``, ``numerics``, ``dt``, ``grid``, ``model = "multi3d"``, ``n_filaments``;
    :meth:`filament` splits a state.
    """

    model = "multi3d"
    motion = "3d"

    def __init__(self, params: Params, numerics: Numerics,
                 clamps: Sequence[tuple[float, float]] | None = None, *, eps_P_out: float = 0.0,
                 phi0: float = 0.0, solver: str = "schur"):
        _check_numerics(numerics)
        if params.motion != "3d" or not params.filament:
            raise ParameterError("MultiFilamentStepper3D needs Params(motion='3d', filament=True), got "
                                 f"motion={params.motion!r}, filament={params.filament!r}")
        if params.axial_drag:
            raise ParameterError("axial_drag=True is not implemented for several filaments")
        if solver not in SOLVERS:
            raise ParameterError(f"solver (linear solver of the step) must be one of {', '.join(SOLVERS)}, "
                                 f"got {solver!r}")
        if clamps is None:
            clamps = params.clamp_pairs
        else:  # validated as Params.clamps (pairs, ranges, distinct base points)
            clamps = params.replace(clamps=tuple(clamps), clamp_angle=0.0, clamp_tangent_angle=0.0).clamps
        self.params = params
        self.numerics = numerics
        self.dt = numerics.dt
        self.solver = solver
        self.clamps = tuple(clamps)
        self.eps_P_out, self.phi0 = _check_ic(eps_P_out, phi0)
        #: one single-filament stepper per filament: their assembly and tension solve are reused
        one = params.replace(clamps=None, clamp_angle=0.0, clamp_tangent_angle=0.0)
        self.subs = [_FilamentRows(one.replace(clamp_angle=a, clamp_tangent_angle=c), numerics,
                                   eps_P_out=eps_P_out, phi0=phi0) for a, c in self.clamps]
        self.grid = self.subs[0].grid
        self.n_filaments = len(self.subs)
        n = self.grid.n
        m = 3 * n
        self.n_unknowns = N_PARTICLE_3D + m * self.n_filaments
        sub = self.subs[0]
        kl, ku, nu = sub.kl, sub.ku, sub.n_unknowns
        # positions of the blocks S (9 × 9), B (3N × 9) and C (9 × 3N) in the band storage of a sub-system
        rr, cc = _band_pattern(nu, kl, ku)
        self._S = (rr < N_PARTICLE_3D) & (cc < N_PARTICLE_3D)
        self._B = (rr >= N_PARTICLE_3D) & (cc < N_PARTICLE_3D)
        self._C = (rr < N_PARTICLE_3D) & (cc >= N_PARTICLE_3D)
        self._rc = (rr, cc)
        self._src = (ku + rr - cc, cc)
        if solver == "sparse":
            self._setup_sparse()

    def _setup_sparse(self) -> None:
        """Where each sub-system's band entries go in the whole matrix (the pattern is fixed)."""
        m = 3 * self.grid.n
        self._maps = []
        row = 0
        for k, sub in enumerate(self.subs):
            rr, cc = _band_pattern(sub.n_unknowns, sub.kl, sub.ku)
            src = (sub.ku + rr - cc, cc)
            gcol = np.where(cc < N_PARTICLE_3D, cc, cc + k * m)
            if k == 0:  # all rows: dipole, torque, force (sphere part + filament 0), the filament's rows
                keep = np.ones(rr.size, dtype=bool)
                grow = rr
                rhs_rows = (np.arange(sub.n_unknowns), np.arange(sub.n_unknowns))
                row = sub.n_unknowns
            else:
                # torque and force rows (3..8): this filament's terms (its r columns; the sphere's part,
                # identical in every sub-system, is counted once); then its own rows 9.. (base position,
                # tangent, fila_pos, free end)
                keep = ((rr >= 3) & (rr < 9) & (cc >= N_PARTICLE_3D)) | (rr >= 9)
                grow = np.where(rr < 9, rr, rr - 9 + row)
                own = np.arange(9, sub.n_unknowns)
                rhs_rows = (np.concatenate([np.arange(3, 9), own]),
                            np.concatenate([np.arange(3, 9), own - 9 + row]))
                row += own.size
            self._maps.append(((src[0][keep], src[1][keep]), grow[keep], gcol[keep], rhs_rows))

    def filament(self, st: State3D, k: int) -> State3D:
        """Filament k's view of ``st`` (shared sphere state, its own r and tension)."""
        n = self.grid.n
        return State3D(t=st.t, step=st.step, q=st.q, q_prev=st.q_prev, P=st.P, omega=st.omega,
                       x_p=st.x_p, U=st.U, r=st.r[k * n : (k + 1) * n],
                       tension=None if st.tension is None else st.tension[k * n : (k + 1) * n],
                       q_check=st.q_check)

    def initial_state(self) -> State3D:
        """Every filament straight from its base along its clamped tangent; the sphere as for one."""
        parts = [s.initial_state() for s in self.subs]
        st = parts[0]
        st.r = np.concatenate([p.r for p in parts])
        st.tension = np.concatenate([p.tension for p in parts])
        return st

    # ---- the coupled solve ------------------------------------------------------------------------
    def _solve_schur(self, systems) -> np.ndarray:
        """The Schur complement on the 9 sphere unknowns (module docstring)."""
        nb = N_PARTICLE_3D
        rr, cc = self._rc
        m = 3 * self.grid.n
        S = np.zeros((nb, nb))
        g = np.zeros(nb)
        sols = []
        for k, (ab, rk) in enumerate(systems):
            sub = self.subs[k]
            vals = ab[self._src]
            B = np.zeros((m, nb))
            B[rr[self._B] - nb, cc[self._B]] = vals[self._B]
            C = np.zeros((nb, m))
            C[rr[self._C], cc[self._C] - nb] = vals[self._C]
            if k == 0:  # the sphere rows' own columns and the dipole rows' right-hand side, once
                S[rr[self._S], cc[self._S]] = vals[self._S]
                g[:] = rk[:nb]
            else:  # the torque and force rows: only this filament's right-hand side (δb terms)
                g[3:nb] += rk[3:nb]
            X = solve_banded((sub.kl, sub.ku), ab[:, nb:], np.column_stack([rk[nb:], B]),
                             check_finite=False)
            S -= C @ X[:, 1:]
            g -= C @ X[:, 0]
            sols.append(X)
        s = solve(S, g, check_finite=False)
        return np.concatenate([s] + [X[:, 0] - X[:, 1:] @ s for X in sols])

    def _solve_sparse(self, systems) -> np.ndarray:
        nu = self.n_unknowns
        rows, cols, vals = [], [], []
        rhs = np.zeros(nu)
        for k, (ab, rk) in enumerate(systems):
            src, grow, gcol, (rsrc, rdst) = self._maps[k]
            rows.append(grow)
            cols.append(gcol)
            vals.append(ab[src])
            np.add.at(rhs, rdst, rk[rsrc])
        A = sps.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                           shape=(nu, nu))  # duplicates (the shared torque and force rows) are summed
        return spsolve(A, rhs)

    def step(self, st: State3D) -> State3D:
        """One step: each filament's tension and rows from its own stepper, the sphere's rows shared."""
        systems, tensions = [], []
        qc = None
        for k, sub in enumerate(self.subs):
            sk = self.filament(st, k)
            T = sub.solve_tension(sk)
            tensions.append(T)
            ab, rk, qc = sub.assemble(sk, T)
            systems.append((ab, rk))
        u = self._solve_schur(systems) if self.solver == "schur" else self._solve_sparse(systems)
        return state_after_step(st, u, np.concatenate(tensions), qc, self.dt)

    # ---- diagnostics and the saved sample ---------------------------------------------------------
    def diagnostics(self, st: State3D) -> dict:
        """Torques on the sphere (the elastic one summed over the filaments), their residual, the worst
        inextensibility and clamp errors over the filaments, and the base tension of each filament
        (``tension_base_1`` … ``tension_base_K``)."""
        ds = [s.diagnostics(self.filament(st, k)) for k, s in enumerate(self.subs)]
        el = sum(d["torque_elastic"] for d in ds)
        ele, hyd = ds[0]["torque_electric"], ds[0]["torque_hydro"]
        out = {
            "torque_elastic": el,
            "torque_electric": ele,
            "torque_hydro": hyd,
            "torque_residual": float(np.max(np.abs(el + ele + hyd))),
            "inextensibility_error": max(d["inextensibility_error"] for d in ds),
            "clamp_error": max(d["clamp_error"] for d in ds),
        }
        for k, d in enumerate(ds):
            out[f"tension_base_{k + 1}"] = d["tension_base"]
        return out

    def record(self, st: State3D) -> dict:
        """The saved sample of ``st``: :func:`~.three_d.record_3d` (the sphere, the summed elastic
        torque, the worst inextensibility and clamp errors) and ``tension_base_1`` … ``tension_base_K``
        (the names are :func:`elastoquincke.io.series_names` of ``"multi3d"``)."""
        out = record_3d(self, st)
        n = self.grid.n
        for k in range(self.n_filaments):
            out[f"tension_base_{k + 1}"] = float(st.tension[k * n])
        return out


def build(params: Params, numerics: Numerics, backend: str | None = None) -> MultiFilamentStepper3D:
    """Registry builder (``function(params, numerics, backend)``, :mod:`.registry`) of ``"multi3d"``.

    The filaments are ``params.clamps``; the out-of-plane perturbation and the rotation about the field
    axis ``numerics.eps_P_out`` and ``numerics.phi0``. One implementation (NumPy assembly, banded
    solves) serves every ``backend``. ``numerics.stop="decided"`` applies the 3D rule
    (:class:`~elastoquincke.analysis.stopping.StopWhenDecided3D`) to the sphere's motion, as for one
    filament.
    """
    if backend is not None and backend not in ("numba", "numpy"):
        raise ValueError(f"backend must be one of numba, numpy or None, got {backend!r}")
    return MultiFilamentStepper3D(params, numerics, eps_P_out=numerics.eps_P_out, phi0=numerics.phi0)
