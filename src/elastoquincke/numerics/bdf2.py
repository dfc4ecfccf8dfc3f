r"""Second-order time stepping with implicit tension and penalty: ``scheme="bdf2"``.

Why: the paper's scheme (Appendix A, :class:`~.paper_numpy.PaperStepper`) is first order in Δt — backward
Euler, with the tension T^{k+1} computed from r^k before the coupled solve — and the lagged penalty
term μ̄β_p(1 − |r_s|²) of eq. fila_T makes it unstable beyond β_p·Δt ≈ 0.5 (Δt ≈ 5e-3 at β_p = 100),
where it is still ~6 % off the converged growth rate. This scheme removes both limits:

* **Tension in the coupled solve.** T^{k+1} is an unknown next to r^{k+1} (3N + 5 unknowns): eq.
  fila_T is imposed at step k+1 with every product linearised about the extrapolated state (one
  Newton step): the penalty |r_s^{k+1}|² ≈ 2 r_s*·r_s^{k+1} − |r_s*|², so the decay of the
  extensibility error at the rate 2β_p is treated implicitly (A-stable) instead of explicitly; and the
  curvature terms r_ss·r_ssss, |r_sss|², T|r_ss|² likewise (taken explicitly at r* they make BDF2
  blow up in strongly bent states, e.g. the spin-up at μ̄ = 2000, N = 41). The products T r_ss and
  T_s r_s of eq. fila_pos, T r_s of eq. num_force_free and r_ss·r_sss of the tension condition at
  s = 0 are linearised the same way, e.g. T r_ss ≈ T^{k+1} r_ss* + T^k r_ss^{k+1} − T^k r_ss*
  (an O(Δt³) error per step).
* **BDF2** for r, x_p, θ, P_Q, P_3: (3X^{k+1} − 4X^k + X^{k−1}) / (2Δt) = rhs^{k+1}, with the explicit
  coefficients (the tangent of the projection term c(r_s·r_ssss)r_s, |r_ss|² and the curvature terms
  of eq. fila_T, θ̌ of eq. num_torque_free_dis) extrapolated to second order,
  r* = 2r^k − r^{k−1}, θ* = 2θ^k − θ^{k−1} (as Tornberg & Shelley 2004, §4, do for the tangent).
  The clamp eq. num_fix_tangent and the dipole eqs. num_PQ3 use sin θ^{k+1}, cos θ^{k+1} linearised
  about θ*, where θ^{k+1} = (4θ^k − θ^{k−1} + 2ΔtΩ^{k+1}) / 3; eq. num_bc_s0_1 uses x_p^{k+1} likewise.
  The first step (no history) is the same system with backward-Euler coefficients.
* The tension boundary condition at s = 0, 2c T_s + 6c r_ss·r_sss = −μ̄ r_s·r_t with r_s·r_t = r_s·U,
  takes U^{k+1} implicitly (the paper's scheme lags it).

For Δt → 0 at fixed N both schemes converge to the same semi-discrete solution (the Richardson
limits of their growth rates at Ē = 1.5, μ̄ = 635, N = 201 agree to 2e-6), this one with error O(Δt²)
(``tests/test_bdf2.py`` fits the order). Cost per step at N = 201 is ~2× the compiled paper step
(~39 µs against ~19 µs, ``benchmarks/step_cost.py``: a wider band, 3 unknowns per node, 5–7 below and
6–8 above the diagonal in the interior; threshold pivoting swaps about a dozen rows per solve); but Δt
can be 8× larger for 1 % on the growth rate, and the error falls 4× per halving —
``benchmarks/work_precision.py``. The state carries what BDF2 needs of
step k−1 in :attr:`State.history`, so checkpoint and resume are exact.
"""

from __future__ import annotations

import importlib

import numpy as np

from ..params import Numerics, Params
from ._jit import warn_once
from .banded import pattern_extents
from .fast import compiled_diagnostics, stencil_arrays
from .fd import Grid
from .paper_numpy import PaperStepper
from .state import N_PARTICLE, State, base_tangent

__all__ = ["BDF2Stepper", "build"]

#: Pivoting threshold of the coupled solve (see :mod:`.banded`).
PIVOT_TAU = 0.1


def _kernels():
    mod = importlib.import_module("elastoquincke.numerics._bdf2_kernels")
    if not mod.COMPILED:
        warn_once(
            "bdf2-python",
            "elastoquincke: numba's JIT is disabled (NUMBA_DISABLE_JIT); the bdf2 scheme runs its "
            "kernels as plain Python (~1000x slower).",
        )
    return mod


class BDF2Stepper:
    """Second-order BDF scheme with the tension solved together with the shape (module docstring)."""

    model = "full"
    backend = "numba"

    def __init__(self, params: Params, numerics: Numerics):
        self.params = params
        self.numerics = numerics
        self.dt = numerics.dt
        self.grid = Grid(numerics.n)
        self._k = _kernels()
        from . import _paper_kernels

        self._pk = _paper_kernels
        self.backend = "numba" if self._k.COMPILED else "python"
        self._setup()
        try:  # compile now (or load numba's on-disk cache), so that a failure is reported here
            self.step(self.step(self.initial_state()))
        except Exception as exc:
            raise RuntimeError(
                f"the bdf2 kernels failed ({type(exc).__name__}: {exc}); use scheme='paper' "
                "(which falls back to NumPy) or repair the numba installation"
            ) from exc

    def _setup(self) -> None:
        p, g = self.params, self.grid
        n, h = g.n, g.h
        nu = 3 * n + N_PARTICLE
        self.n_unknowns = nu
        self._SS, self._SW = stencil_arrays(g)
        s3 = h**3
        self._co = np.array(
            [h, p.mu, p.c, p.beta_p, p.kappa, p.eta, p.E, p.alpha, -p.translational_drag * s3,
             h / max(p.alpha, h), 1.0 / self.dt, self.dt, PIVOT_TAU]
        )
        # sparsity pattern: a dry run of the assembly in pattern mode
        cap = 40 * nu
        rows = np.zeros(cap, dtype=np.int64)
        cols = np.zeros(cap, dtype=np.int64)
        b = np.zeros(nu)
        dummy = np.zeros((1, 1))
        r0 = (p.alpha + g.s)[:, None] * base_tangent(0.0)[None, :]
        m = self._k.bdf_system(r0, r0, np.zeros(n), 0.0, 0.0, 0.0, 0.0, np.zeros(2), self._co, self._SS,
                               self._SW, 0, 0, rows, cols, dummy, b)
        kl, ku, ext0, lastrow = pattern_extents(rows[:m], cols[:m], nu)
        self._kl, self._ku = kl, ku
        self._ext0, self._lastrow = ext0, lastrow
        self._M = np.zeros((nu, 2 * kl + ku + 1))
        self._ext = np.zeros(nu, dtype=np.int64)
        self._b = np.zeros(nu)
        self._rows, self._cols = rows, cols
        self._work = np.zeros(4 * n + 2 + nu)
        o_T = N_PARTICLE + 2 * n
        o_x = o_T + n
        o_h = o_x + 3
        self._sl = (slice(N_PARTICLE, o_T), slice(o_T, o_x), slice(o_x, o_x + 2), o_x + 2,
                    slice(o_h, o_h + 2 * n + 4), o_h + 2 * n + 4)

    #: the paper's initial condition (straight filament, perturbed dipole of eq. bp_perturb)
    initial_state = PaperStepper.initial_state

    def _previous(self, st: State):
        """(order, r^{k−1}, x_p^{k−1}, P_Q^{k−1}, P_3^{k−1}) of a state (order 1 at the start)."""
        n = self.grid.n
        hist = st.history
        if hist is None:
            return 1, st.r, st.x_p, st.P_Q, st.P_3
        return (2, hist[: 2 * n].reshape(n, 2), hist[2 * n : 2 * n + 2], float(hist[2 * n + 2]),
                float(hist[2 * n + 3]))

    def step(self, st: State) -> State:
        """Advance one time step: backward Euler when ``st.history`` is None (the start), else BDF2.

        One step of the compiled :meth:`advance` (the same numbers as the kernel's ``bdf_step``): a run
        then loads one stepping kernel from numba's cache instead of two.
        """
        return self.advance(st, 1)[0]

    def advance(self, st: State, n_steps: int) -> tuple[State, int]:
        """Up to ``n_steps`` steps in one compiled call (no Python objects per step).

        Returns ``(state, n_done)``: the state after the last step taken — the same numbers, bit for
        bit, as ``n_done`` calls of :meth:`step` — and ``n_done``, which is ``n_steps`` unless a step
        gave a non-finite Ω or r: the loop stops after that step and returns its (non-finite) state,
        so that the caller reports the blow-up at its time ``state.t`` (docs/architecture.md).
        """
        n_steps = int(n_steps)
        if n_steps < 1:
            raise ValueError(f"n_steps must be >= 1, got {n_steps}")
        order, r_prev, xp_prev, pq_prev, p3_prev = self._previous(st)
        out, th_prev, done = self._k.bdf_advance(
            st.r, r_prev, st.tension, st.theta, st.theta_prev, st.P_Q, st.P_3, pq_prev, p3_prev,
            st.x_p, xp_prev, order, n_steps, self._co, self._SS, self._SW, self._kl, self._ext0,
            self._lastrow, self._M, self._ext, self._b, self._rows, self._cols, self._work,
        )
        return self._state(out, st.step + int(done), float(th_prev)), int(done)

    def _state(self, out: np.ndarray, step: int, theta_prev: float) -> State:
        """The :class:`State` of step ``step`` from the kernel's output array."""
        n = self.grid.n
        s_r, s_T, s_x, i_th, s_h, i_thc = self._sl
        return State(
            t=step * self.dt,
            step=step,
            theta=float(out[i_th]),
            theta_prev=theta_prev,
            P_Q=float(out[3]),
            P_3=float(out[4]),
            omega=float(out[2]),
            x_p=out[s_x],
            U=out[:2],
            r=out[s_r].reshape(n, 2),
            tension=out[s_T],
            theta_check=float(out[i_thc]),
            history=out[s_h],
        )

    def diagnostics(self, st: State) -> dict[str, float]:
        """Torques on the particle (with θ̌ = 2θ^k − θ^{k−1}), base tension, inextensibility error."""
        return compiled_diagnostics(self._pk, self.params, st, self._SS, self._SW)


def build(params: Params, numerics: Numerics, backend: str | None = None) -> BDF2Stepper:
    """The registry's builder of ``scheme="bdf2"`` with the filament (compiled kernels only)."""
    if backend == "numpy":
        raise ValueError("scheme 'bdf2' has no NumPy implementation; use backend='numba' (or None)")
    return BDF2Stepper(params, numerics)
