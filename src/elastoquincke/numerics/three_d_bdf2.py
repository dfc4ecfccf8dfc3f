r"""The second-order scheme ``scheme="bdf2"`` for the three-dimensional model (``Params(motion="3d")``).

The planar bdf2 scheme (:mod:`.bdf2`: tension solved together with the shape, BDF2, coefficients
extrapolated to second order) with the filament in x, y, z and the orientation a rotation. Started in
the yz-plane it is the planar scheme, term by term (``tests/test_three_d_bdf2.py``). One step k → k+1:

* **One coupled linear solve** for [U (3), Ω (3), P_b (3), (r_j, T_j) (4N)], 4N + 9 unknowns: eq. fila_T
  at step k+1 next to eq. fila_pos, every product linearised about the extrapolated state
  (r* = 2r^k − r^{k−1}, T^k), as in the plane; the force balance eq. num_force_free with
  T r_s ≈ T^{k+1} t* + T^k r_s^{k+1} − T^k t*; the tension flux condition at s = 0 with U^{k+1}
  implicit (plus Ω^{k+1} × δb* for an off-centre clamp); BDF2 differences
  (3X^{k+1} − 4X^k + X^{k−1}) / (2Δt) for r, x_p and the body components of the dipole.
* **Orientation.** With v the lab rotation vector of the last step, q^k ⊗ (q^{k−1})* = exp(v), the
  extrapolated orientation is q* = exp(v) ⊗ q^k (= the paper scheme's Ř; in the plane θ* = 2θ^k −
  θ^{k−1}) and the new one q^{k+1} = exp(ξ) ⊗ q^k with ξ = v/3 + (2Δt/3)Ω^{k+1}: BDF2 in the chart
  q = exp(ψ) ⊗ q^k, where ψ^{k−1} = −v exactly and ψ^k = 0; dropping the dexp correction
  −½ψ × Ω of dψ/dt costs O(Δt³) per step because ψ^{k+1} ∥ Ω^{k+1} to O(Δt²) (in the plane it is
  θ^{k+1} = (4θ^k − θ^{k−1} + 2ΔtΩ^{k+1}) / 3 exactly). The torque balance
  eq. num_torque_free_dis is taken at R* (the planar θ̌ = θ*); the dipole equation, the clamp tangent
  r_s^{k+1}(0) = R^{k+1} t_b (eq. num_fix_tangent) and, for an off-centre clamp, the base point use
  R^{k+1} ≈ (I + [δ]×) R*, δ = (Ω^{k+1} + ½ v × Ω^{k+1}) / a0 − (2/3) v, a0 = 3/(2Δt) — the
  Baker–Campbell–Hausdorff expansion of exp(ξ) exp(−v), exact to first order in δ (in the plane
  δ = θ^{k+1} − θ*, the planar linearisation).
* The first step (no history) is the same system with backward-Euler coefficients (v = 0).

The state carries what BDF2 needs of step k−1 besides q^{k−1} in :attr:`State3D.history`
([r^{k−1} (3N), x_p^{k−1} (3), P_b^{k−1} (3)]; the lone sphere [P_b^{k−1}]), so checkpoint and resume
are exact. The whole step is one numba kernel (:mod:`._three_d_bdf2_kernels`), the elimination the
planar one (:func:`.banded.band_solve`). The lone sphere (``filament=False``) is
:class:`ParticleBDF2Stepper3D`, the same dipole, torque and orientation equations in NumPy.
"""

from __future__ import annotations

import importlib
import math

import numpy as np

from ..params import Numerics, ParameterError, Params
from ..physics import quincke3d as q3
from ._jit import warn_once
from .banded import pattern_extents
from .fast import stencil_arrays
from .three_d import ParticleStepper3D, State3D, ThreeDStepper, _check_ic, init_filament_3d
from .three_d_fast import FastThreeDStepper

__all__ = ["ThreeDBDF2Stepper", "ParticleBDF2Stepper3D", "build"]

#: Pivoting threshold of the coupled solve (see :mod:`.banded`), as for the planar bdf2 scheme.
PIVOT_TAU = 0.1


def _kernels():
    mod = importlib.import_module("elastoquincke.numerics._three_d_bdf2_kernels")
    if not mod.COMPILED:
        warn_once(
            "bdf2-3d-python",
            "elastoquincke: numba's JIT is disabled (NUMBA_DISABLE_JIT); the 3D bdf2 scheme runs its "
            "kernels as plain Python (~1000x slower).",
        )
    return mod


class ThreeDBDF2Stepper:
    """The bdf2 scheme in 3D for the sphere with its filament (module docstring), 4N + 9 unknowns.

    Interface and options as :class:`~.three_d.ThreeDStepper` (``eps_P_out``, ``phi0``, ``axial_drag``,
    the clamp geometry of ``params``; the same initial state, saved sample and diagnostics), plus
    :meth:`advance` (many steps per compiled call).
    """

    model = "full3d"
    motion = "3d"
    backend = "numba"

    def __init__(self, params: Params, numerics: Numerics, *, eps_P_out: float = 0.0, phi0: float = 0.0,
                 axial_drag: bool = False):
        if getattr(params, "n_filaments", 1) > 1:
            raise ParameterError(f"ThreeDBDF2Stepper has one filament, got clamps for {params.n_filaments}: "
                                 "several filaments are the model 'multi3d' (scheme='paper')")
        init_filament_3d(self, params, numerics, eps_P_out, phi0, axial_drag)
        self._kb = _kernels()
        self._k = importlib.import_module("elastoquincke.numerics._three_d_kernels")  # diagnostics
        self.backend = "numba" if self._kb.COMPILED else "python"
        self._setup()
        try:  # compile now (or load numba's on-disk cache), so that a failure is reported here
            self.step(self.step(self.initial_state()))
        except Exception as exc:
            raise RuntimeError(
                f"the 3D bdf2 kernels failed ({type(exc).__name__}: {exc}); use scheme='paper' "
                "(which falls back to NumPy) or repair the numba installation"
            ) from exc

    def _setup(self) -> None:
        p, g = self.params, self.grid
        n, h = g.n, g.h
        nu = 4 * n + self._kb.NP3
        self.n_unknowns = nu
        self._SS, self._SW = stencil_arrays(g)
        s3 = h**3
        self._co = np.array(
            [h, p.mu, p.c, p.beta_p, p.kappa, p.eta, p.E, p.alpha, -p.translational_drag * s3,
             h / max(p.alpha, h), 1.0 / self.dt, self.dt, PIVOT_TAU, self.gamma_axial, *self.clamp_t,
             *self.clamp_db, 1.0 if self.clamp_offset else 0.0]
        )
        # sparsity pattern: a dry run of the assembly in pattern mode
        cap = 80 * nu
        rows = np.zeros(cap, dtype=np.int64)
        cols = np.zeros(cap, dtype=np.int64)
        b = np.zeros(nu)
        r0 = (p.alpha + g.s)[:, None] * self.clamp_t[None, :]
        eye = np.eye(3)
        m = self._kb.bdf3_system(r0, r0, np.zeros(n), np.zeros(3), np.zeros(3), eye, eye / self.dt,
                                 np.zeros(3), self._co, self._SS, self._SW, 0, 0, rows, cols,
                                 np.zeros((1, 1)), b, np.zeros(nu, dtype=np.int64))
        kl, ku, ext0, lastrow = pattern_extents(rows[:m], cols[:m], nu)
        self._kl, self._ku = kl, ku
        self._ext0, self._lastrow = ext0, lastrow
        self._M = np.zeros((nu, 2 * kl + ku + 1))
        self._ext = np.full(nu, -1, dtype=np.int64)  # M is zero (the kernel clears M[k, k…ext[k]])
        self._b = np.zeros(nu)
        self._rows, self._cols = rows, cols
        self._work = np.zeros(6 * n + 28 + nu)
        np_ = self._kb.NP3
        o_T = np_ + 3 * n
        o_x = o_T + n
        self._sl = (slice(np_, o_T), slice(o_T, o_x), slice(o_x, o_x + 3), slice(o_x + 3, o_x + 7),
                    slice(o_x + 7, o_x + 11), slice(o_x + 11, o_x + 11 + 3 * n + 6))

    #: the initial state, the saved sample and the diagnostics of the paper scheme's 3D steppers
    #: (straight filament along the clamp, dipole with ``eps_P`` and ``eps_P_out``; torques at q*)
    initial_state = ThreeDStepper.initial_state
    record = ThreeDStepper.record
    diagnostics = FastThreeDStepper.diagnostics

    def _previous(self, st: State3D):
        """(order, r^{k−1}, x_p^{k−1}, P_b^{k−1}) of a state (order 1 at the start)."""
        n = self.grid.n
        hist = st.history
        if hist is None:
            return 1, st.r, st.x_p, st.P
        return 2, hist[: 3 * n].reshape(n, 3), hist[3 * n : 3 * n + 3], hist[3 * n + 3 : 3 * n + 6]

    def _args(self, st: State3D):
        order, r_prev, xp_prev, P_prev = self._previous(st)
        return (np.ascontiguousarray(st.r, dtype=float), np.ascontiguousarray(r_prev, dtype=float),
                np.ascontiguousarray(st.tension, dtype=float), np.asarray(st.q, dtype=float),
                np.asarray(st.q_prev, dtype=float), np.asarray(st.P, dtype=float),
                np.ascontiguousarray(P_prev, dtype=float), np.asarray(st.x_p, dtype=float),
                np.ascontiguousarray(xp_prev, dtype=float), order)

    def _scratch(self):
        return (self._co, self._SS, self._SW, self._kl, self._ext0, self._lastrow, self._M, self._ext,
                self._b, self._rows, self._cols, self._work)

    def step(self, st: State3D) -> State3D:
        """Advance one time step: backward Euler when ``st.history`` is None (the start), else BDF2."""
        out = self._kb.bdf3_step(*self._args(st), *self._scratch())
        return self._state(out, st.step + 1, st.q.copy())

    def advance(self, st: State3D, n_steps: int) -> tuple[State3D, int]:
        """Up to ``n_steps`` steps in one compiled call (no Python objects per step).

        Returns ``(state, n_done)``: the state after the last step taken — the same numbers, bit for
        bit, as ``n_done`` calls of :meth:`step` — and ``n_done``, which is ``n_steps`` unless a step
        gave a non-finite U, Ω, P or r: the loop stops after that step and returns its (non-finite)
        state, so that the caller reports the blow-up at its time ``state.t`` (docs/architecture.md).
        """
        n_steps = int(n_steps)
        if n_steps < 1:
            raise ValueError(f"n_steps must be >= 1, got {n_steps}")
        args = self._args(st)
        co, *rest = self._scratch()
        out, q_k, done = self._kb.bdf3_advance(*args, n_steps, co, *rest)
        return self._state(out, st.step + int(done), np.array(q_k)), int(done)

    def _state(self, out: np.ndarray, step: int, q_prev: np.ndarray) -> State3D:
        """The :class:`State3D` of step ``step`` from the kernel's output array."""
        s_r, s_T, s_x, s_q, s_qc, s_h = self._sl
        return State3D(
            t=step * self.dt,
            step=step,
            q=out[s_q],
            q_prev=q_prev,
            P=out[6:9],
            omega=out[3:6],
            x_p=out[s_x],
            U=out[0:3],
            r=out[s_r].reshape(-1, 3),
            tension=out[s_T],
            q_check=out[s_qc],
            history=out[s_h],
        )


class ParticleBDF2Stepper3D(ParticleStepper3D):
    """The lone sphere in 3D with the bdf2 scheme: the dipole, torque and orientation equations of
    :class:`ThreeDBDF2Stepper` (module docstring), 6 unknowns [Ω (3), P_b (3)] per step, NumPy.

    Second order in Δt; the state keeps P_b^{k−1} in :attr:`State3D.history`.
    """

    def __init__(self, params: Params, numerics: Numerics, *, eps_P_out: float = 0.0, phi0: float = 0.0):
        self.params = params
        self.numerics = numerics
        self.dt = numerics.dt
        self.eps_P_out, self.phi0 = _check_ic(eps_P_out, phi0)

    def step(self, st: State3D) -> State3D:
        """Advance one time step: backward Euler when ``st.history`` is None (the start), else BDF2."""
        p, dt = self.params, self.dt
        k, eta = p.kappa, p.eta
        E = q3.field_vector(p)
        if st.history is None:
            a0, a1, a2, P_prev = 1.0 / dt, 1.0 / dt, 0.0, st.P
        else:
            a0, a1, a2, P_prev = 1.5 / dt, 2.0 / dt, 0.5 / dt, st.history
        d = q3.quat_mul(st.q, q3.quat_conj(st.q_prev))
        if d[0] < 0.0:
            d = -d
        sn = math.sqrt(float(d[1:] @ d[1:]))
        v = (2.0 * math.atan2(sn, d[0]) / sn if sn > 0.0 else 2.0 / d[0]) * d[1:]
        qc = q3.quat_normalize(q3.quat_mul(d, st.q))
        Rs = q3.rotation_matrix(qc)
        Am = (np.eye(3) + 0.5 * q3.skew(v)) / a0
        d0 = -(1.0 - a2 / a0) * v
        SE = q3.skew(E)
        g = k * k * eta / a0
        A = np.zeros((6, 6))
        b = np.zeros(6)
        # dipole rows (0..2), ÷ a0: (1 + κ/a0) P + (κ²η̄/a0) R*ᵀ [E]× Am Ω = P̃ − (κ²η̄/a0) R*ᵀ (E + E × d0)
        A[0:3, 0:3] = g * (Rs.T @ SE @ Am)
        A[0:3, 3:6] = (1.0 + k / a0) * np.eye(3)
        b[0:3] = (a1 * st.P - a2 * P_prev) / a0 - g * (Rs.T @ (E + np.cross(E, d0)))
        # torque rows (3..5): η̄Ω + E × (R* P_b) = 0
        A[3:6, 0:3] = eta * np.eye(3)
        A[3:6, 3:6] = SE @ Rs
        u = np.linalg.solve(A, b)
        om, P = u[0:3], u[3:6]
        xi = (a2 / a0) * v + om / a0
        return State3D(
            t=(st.step + 1) * dt,
            step=st.step + 1,
            q=q3.quat_normalize(q3.quat_mul(q3.quat_exp(xi), st.q)),
            q_prev=st.q.copy(),
            P=P,
            omega=om,
            x_p=st.x_p.copy(),
            U=np.zeros(3),
            q_check=qc,
            history=st.P.copy(),
        )


def build(params: Params, numerics: Numerics, backend: str | None = None):
    """The registry's builder of ``scheme="bdf2"`` for the 3D model variants ``"full3d"`` and
    ``"particle3d"`` (compiled kernels only; the lone sphere is NumPy for every backend).

    The out-of-plane perturbation and the rotation about the field axis are ``numerics.eps_P_out`` and
    ``numerics.phi0``, the axial drag ``params.axial_drag``; ``numerics.stop`` is the run's, as for the
    paper scheme's 3D builder (:func:`.three_d_fast.build`).
    """
    if not params.filament:
        return ParticleBDF2Stepper3D(params, numerics, eps_P_out=numerics.eps_P_out, phi0=numerics.phi0)
    if backend == "numpy":
        raise ValueError("scheme 'bdf2' has no NumPy implementation; use backend='numba' (or None)")
    return ThreeDBDF2Stepper(params, numerics, eps_P_out=numerics.eps_P_out, phi0=numerics.phi0,
                             axial_drag=params.axial_drag)
