"""Several filaments on one sphere, in 3D: the scheme of :class:`.three_d.ThreeDStepper` with the
filaments' forces and torques summed in the sphere's balances (prototype, reference only).

Each filament k has its own clamp (base point b_k and base tangent t_k in the body frame, given as
``Params.clamp_angle`` / ``clamp_tangent_angle`` pairs, :func:`~..physics.quincke3d.clamp_geometry`), its
own tension solve (eq. fila_T, base flux with the base velocity U + Ω × δb_k) and its own rows of the
coupled solve: eq. fila_pos, the base position and tangent (r_k(0) = x_p + b_k, r_{k,s}(0) = t_k, both
linearised in Ω as in the one-filament scheme) and the free end. The sphere's rows are shared: the
dipole (eq. num_PQ3 in body components), the torque balance η̄Ω = P × E + Σ_k Γ_k and the force balance
(3αμ̄/4) U = Σ_k F_k. The filaments interact only through the sphere (local drag: no hydrodynamic
interaction between them, as between the sphere and its filament in the paper).

The step reuses the one-filament stepper's assembly for each filament and solves the assembled system
(9 + 3N·K unknowns) with a general sparse LU: a correctness-first prototype for modest N (≈ 31–41),
not wired into ``Params``, the file format or the registry. With one filament it is
:class:`.three_d.ThreeDStepper` (same rows; the sparse solve changes the numbers at round-off level).

Known limit: two filaments on one line through the centre (opposite radial clamps) are unstable at
Δt = 5e-3 (Ē = 1.5, μ̄ = 800, N = 31: within t < 1 the tensions run to ±300 and the inextensibility
error to 0.17) and stable at Δt = 1e-3 — the lagged tension (computed from r^k and U^k) is explicit
in the axial motion they share. Filaments 90° apart are stable at Δt = 5e-3.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sps
from scipy.sparse.linalg import spsolve

from ..params import Numerics, ParameterError, Params
from ..physics import quincke3d as q3
from .three_d import N_PARTICLE_3D, State3D, ThreeDStepper

__all__ = ["MultiFilamentStepper3D"]


def _band_pattern(n: int, kl: int, ku: int) -> tuple[np.ndarray, np.ndarray]:
    """(row, column) of every position of an n × n matrix inside the band (kl below, ku above)."""
    rows, cols = [], []
    for d in range(-ku, kl + 1):
        j = np.arange(max(0, -d), min(n, n - d))
        rows.append(j + d)
        cols.append(j)
    return np.concatenate(rows), np.concatenate(cols)


class MultiFilamentStepper3D:
    """K filaments clamped on one Quincke sphere in 3D (module docstring). ``clamps``: a sequence of
    (clamp_angle, clamp_tangent_angle) in radians, one per filament (overriding those of ``params``).

    State: a :class:`~.three_d.State3D` whose ``r`` and ``tension`` stack the filaments ((K·N, 3) and
    (K·N,)), filament k in rows k·N … (k+1)·N − 1. Interface as the other steppers:
    ``initial_state()``, ``step(state)``, ``diagnostics(state)``; :meth:`filament` splits a state.
    """

    model = "multi3d"
    motion = "3d"

    def __init__(self, params: Params, numerics: Numerics, clamps: Sequence[tuple[float, float]], *,
                 eps_P_out: float = 0.0, phi0: float = 0.0):
        if params.motion != "3d" or not params.filament:
            raise ParameterError("MultiFilamentStepper3D needs Params(motion='3d', filament=True), got "
                                 f"motion={params.motion!r}, filament={params.filament!r}")
        if params.axial_drag:
            raise ParameterError("axial_drag=True is not implemented for several filaments")
        clamps = [tuple(map(float, c)) for c in clamps]
        if not clamps or any(len(c) != 2 for c in clamps):
            raise ParameterError(f"clamps must be a non-empty list of (clamp_angle, clamp_tangent_angle) "
                                 f"pairs, got {clamps!r}")
        self.params = params
        self.numerics = numerics
        self.dt = numerics.dt
        #: one single-filament stepper per filament: their assembly and tension solve are reused
        self.subs = [ThreeDStepper(params.replace(clamp_angle=a, clamp_tangent_angle=c), numerics,
                                   eps_P_out=eps_P_out, phi0=phi0) for a, c in clamps]
        self.grid = self.subs[0].grid
        self.n_filaments = len(self.subs)
        n = self.grid.n
        self.n_unknowns = N_PARTICLE_3D + 3 * n * self.n_filaments
        # where each sub-system's band entries go in the big matrix (the pattern is fixed)
        m = 3 * n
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

    def step(self, st: State3D) -> State3D:
        """One step: each filament's tension and rows from its own stepper, the sphere's rows shared."""
        nu = self.n_unknowns
        rows, cols, vals = [], [], []
        rhs = np.zeros(nu)
        tensions = []
        qc = None
        for k, sub in enumerate(self.subs):
            sk = self.filament(st, k)
            T = sub.solve_tension(sk)
            tensions.append(T)
            ab, rk, qc = sub.assemble(sk, T)
            src, grow, gcol, (rsrc, rdst) = self._maps[k]
            rows.append(grow)
            cols.append(gcol)
            vals.append(ab[src])
            np.add.at(rhs, rdst, rk[rsrc])
        A = sps.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                           shape=(nu, nu))  # duplicates (the shared torque and force rows) are summed
        u = spsolve(A, rhs)
        dt = self.dt
        U, om = u[0:3].copy(), u[3:6].copy()
        return State3D(
            t=(st.step + 1) * dt,
            step=st.step + 1,
            q=q3.quat_normalize(q3.quat_mul(q3.quat_exp(dt * om), st.q)),
            q_prev=st.q.copy(),
            P=u[6:9].copy(),
            omega=om,
            x_p=st.x_p + dt * U,
            U=U,
            r=u[N_PARTICLE_3D:].reshape(-1, 3).copy(),
            tension=np.concatenate(tensions),
            q_check=qc,
        )

    def diagnostics(self, st: State3D) -> dict:
        """Torques on the sphere (the elastic one summed over the filaments), their residual, and the
        worst inextensibility and clamp errors over the filaments."""
        ds = [s.diagnostics(self.filament(st, k)) for k, s in enumerate(self.subs)]
        el = sum(d["torque_elastic"] for d in ds)
        ele, hyd = ds[0]["torque_electric"], ds[0]["torque_hydro"]
        return {
            "torque_elastic": el,
            "torque_electric": ele,
            "torque_hydro": hyd,
            "torque_residual": float(np.max(np.abs(el + ele + hyd))),
            "inextensibility_error": max(d["inextensibility_error"] for d in ds),
            "clamp_error": max(d["clamp_error"] for d in ds),
        }

