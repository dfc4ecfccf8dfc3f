"""Compiled fast path of the paper's scheme: :class:`FastPaperStepper`.

Same scheme, same numbers as :class:`~elastoquincke.numerics.paper_numpy.PaperStepper` (Appendix A: the
tension of eq. fila_T from r^k, then one coupled backward-Euler solve of eqs. fila_pos,
num_bc_s0_1, num_fix_tangent, BC_s1_r, num_force_free, num_torque_free_dis and num_PQ3), but the
whole step is one numba kernel (:mod:`._paper_kernels`): tension solve by a tridiagonal sweep,
assembly straight into row-band storage of the fixed sparsity pattern, and banded Gaussian
elimination with partial pivoting that follows the actual fill (:mod:`.banded`). At N = 201 this is
~20× cheaper than the NumPy/SciPy reference (24.6 against 507 µs per step); see
``benchmarks/step_cost.py``.

The trajectory agrees with ``PaperStepper`` to round-off amplified by the conditioning of the
coupled system (after 1000 steps at N = 201: 4e-10 in r, 1e-12 in Ω relative to the Quincke rate;
``tests/test_fast_stepper.py``), and a step depends on nothing but its
:class:`~elastoquincke.numerics.state.State`, so checkpoint and resume are exact.

If compiling the kernels fails (or numba is broken, or its JIT is disabled), :func:`load_kernels`
returns None and :func:`build` — the ``scheme="paper"`` entry of :mod:`.registry` — falls back to
``PaperStepper`` with a one-time warning on the ``elastoquincke.numerics`` logger.
"""

from __future__ import annotations

import importlib
import time

import numpy as np

from ..params import Numerics, Params
from ..physics import quincke
from ._jit import warn_once
from .banded import pattern_extents
from .paper_numpy import PaperStepper
from .state import N_PARTICLE, State

__all__ = ["FastPaperStepper", "build", "load_kernels", "compile_time", "stencil_arrays"]

_KERNELS = None
_COMPILE_S: float | None = None
_FAILED: str | None = None
#: Pivoting threshold of the coupled solve (:mod:`.banded`): 1.0 is ordinary partial pivoting (~400
#: row swaps per step at N = 201, 25 µs for the elimination); 0.1 swaps only where a pivot is below a
#: tenth of its column (8 swaps, 13 µs), with multipliers bounded by 10. Both agree with LAPACK's
#: partial pivoting to round-off (tests/test_fast_stepper.py).
PIVOT_TAU = 0.1


def load_kernels():
    """The compiled kernel module, or None (reason in the one-time warning) when it is unusable.

    The first call in a process compiles the kernels, or loads them from numba's on-disk cache, and
    runs them once on a small problem; :func:`compile_time` says how long that took.
    """
    global _KERNELS, _COMPILE_S, _FAILED
    if _KERNELS is not None or _FAILED is not None:
        return _KERNELS
    t0 = time.perf_counter()
    try:
        mod = importlib.import_module("elastoquincke.numerics._paper_kernels")
        if not mod.COMPILED:
            raise RuntimeError("numba's JIT compilation is disabled (NUMBA_DISABLE_JIT)")
        # compile (or load from cache) and check on a tiny problem
        p = Params(E=1.5, mu=635.0, alpha=0.3)
        st = FastPaperStepper(p, Numerics(n=11, dt=1e-3, t_end=1.0), _kernels=mod)
        s0 = st.initial_state()
        s1 = st.step(s0)
        st.diagnostics(s1)
        if not np.isfinite(s1.r).all():
            raise FloatingPointError("the compiled step gave non-finite numbers on a test problem")
    except Exception as exc:  # a broken numba, typing or lowering errors, anything from compilation
        _FAILED = f"{type(exc).__name__}: {exc}"
        warn_once(
            "numba-fallback",
            "elastoquincke: the compiled (numba) fast path is unavailable "
            f"({_FAILED}); using the NumPy/SciPy reference stepper, about 20x slower. "
            "Repair the numba installation (pip install numba) to get the fast path.",
        )
        return None
    _COMPILE_S = time.perf_counter() - t0
    _KERNELS = mod
    return mod


def compile_time() -> float | None:
    """Seconds the first :func:`load_kernels` of this process took (compile or cache load)."""
    return _COMPILE_S


def stencil_arrays(grid) -> tuple[np.ndarray, np.ndarray]:
    """The grid's D1..D4 stencils as (start (4, N) int64, weights (4, N, 6)) for the kernels."""
    n = grid.n
    SS = np.zeros((4, n), dtype=np.int64)
    SW = np.zeros((4, n, 6))
    for d, st in enumerate((grid.d1, grid.d2, grid.d3, grid.d4)):
        if st.width != d + 3:  # the kernels assume widths 3, 4, 5, 6
            raise ValueError(f"unexpected width {st.width} of the order-{d + 1} stencil")
        SS[d] = st.start
        SW[d, :, : st.width] = st.weights
    return SS, SW


class FastPaperStepper(PaperStepper):
    """The Appendix A scheme as one compiled kernel per step (numba); drop-in for PaperStepper."""

    backend = "numba"

    def __init__(self, params: Params, numerics: Numerics, *, _kernels=None):
        self._k = _kernels if _kernels is not None else load_kernels()
        if self._k is None:
            raise RuntimeError("the numba kernels are unavailable; use PaperStepper")
        super().__init__(params, numerics)
        self._setup_fast()

    def _setup_fast(self, row_of=None) -> None:
        """Kernel arrays; ``row_of``: positions of PaperStepper's rows 0..8 in the compiled system
        (default :data:`._paper_kernels.ROW_OF`; the prescribed-base variant keeps them in place)."""
        k = self._k
        g, p = self.grid, self.params
        n, h = g.n, g.h
        nu = self.n_unknowns
        self._SS, self._SW = stencil_arrays(g)
        # boundary weights, exactly as PaperStepper._boundary_entries computes them
        al, s3 = p.alpha, h**3
        bw = np.zeros(k.BW_SIZE)

        def padded(row, m):  # weights of a base stencil over nodes 0..m-1
            out = np.zeros(m)
            out[row[0]] = row[1]
            return out

        w1 = padded(self._d1_0, 5)
        w2 = padded(self._d2_0, 5)
        w3 = padded(self._d3_0, 5)
        bw[0:5] = (w2 - al * w3) * s3
        bw[5:10] = w1
        bw[10:15] = w3
        sb = h / max(al, h)
        n1, w1b = self._d1_0
        if not np.array_equal(n1, np.arange(3)):
            raise ValueError("the base D1 stencil must use nodes 0, 1, 2")
        wpos = -al * w1b * sb + np.where(n1 == 0, sb, 0.0)
        bw[15:18] = wpos
        bw[18:21] = w1b
        m2, w2e = self._d2_1
        m3, w3e = self._d3_1
        if not (np.array_equal(m2, np.arange(n - 4, n)) and np.array_equal(m3, np.arange(n - 5, n))):
            raise ValueError("unexpected free-end stencils")
        bw[21:25] = w2e * h**2
        bw[25:30] = w3e * h**3
        bw[30:35], bw[35:40], bw[40:45] = self._w1c, self._w2c, self._w4c
        self._bw = bw
        self._prm = np.array(
            [h, self.dt, p.mu, p.c, p.beta_p, p.kappa, p.eta, p.E, al, -p.translational_drag * s3,
             sb, self.scale_pde, PIVOT_TAU]
        )
        # sparsity pattern of PaperStepper with the rows moved to the fast ordering
        rows = np.concatenate([self._pde_rows, self._bnd_rows])
        cols = np.concatenate([self._pde_cols, self._bnd_cols])
        last = 9 + 2 * (n - 4)
        remap = np.arange(nu)
        remap[:9] = k.ROW_OF if row_of is None else row_of
        remap[last : last + 4] = [last + 2, last + 3, last, last + 1]
        kl, ku, ext0, lastrow = pattern_extents(remap[rows], cols, nu)
        self._kl_fast, self._ku_fast = kl, ku
        self._ext0, self._lastrow = ext0, lastrow
        self._M = np.zeros((nu, 2 * kl + ku + 1))
        self._ext = np.zeros(nu, dtype=np.int64)
        self._work = np.zeros(3 * n + nu + 2 * n)
        self._slices = (slice(N_PARTICLE, nu), slice(nu, nu + n), slice(nu + n, nu + n + 2))
        # interior stencils are translation invariant (the kernel loads them from node 2 and applies
        # them at offsets -2..2; storage may shift a stencil, so compare by offset)
        j = np.arange(2, n - 2)
        for d, w in enumerate((g.d1, g.d2, g.d3, g.d4)):
            offs = (w.start[j, None] + np.arange(w.width)) - j[:, None] + 4  # offset + 4, per entry
            by_offset = np.zeros((n - 4, 9))
            np.add.at(by_offset, (np.repeat(j - 2, w.width), offs.ravel()), w.weights[j].ravel())
            ref = np.zeros(9)
            ref[w.start[2] + 2 : w.start[2] + 2 + w.width] = w.weights[2]
            centred = w.start[2] == 2 - (1 if d < 2 else 2)
            if not (centred and np.array_equal(by_offset, np.broadcast_to(ref, by_offset.shape))):
                raise ValueError(f"interior stencil of order {d + 1} is not the same centred one")
        if g.d1.weights[2, 1] != 0.0 or g.d3.weights[2, 2] != 0.0:
            raise ValueError("centred odd-order stencils must have a zero middle weight")

    def step(self, st: State) -> State:
        """Advance one time step (the scheme of :class:`PaperStepper`, compiled)."""
        out = self._k.paper_step(
            st.r, st.U, st.x_p, st.theta, st.theta_prev, st.P_Q, st.P_3, self._prm, self._SS,
            self._SW, self._bw, self._ext0, self._lastrow, self._kl_fast, self._M, self._ext,
            self._work,
        )
        dt = self.dt
        i_r, i_T, i_x = self._slices
        om = float(out[2])
        return State(
            t=(st.step + 1) * dt,
            step=st.step + 1,
            theta=st.theta + dt * om,
            theta_prev=st.theta,
            P_Q=float(out[3]),
            P_3=float(out[4]),
            omega=om,
            x_p=out[i_x],
            U=out[:2],
            r=out[i_r].reshape(-1, 2),
            tension=out[i_T],
            theta_check=2.0 * st.theta - st.theta_prev,
        )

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
        out, th, th_prev, thc, done = self._k.paper_advance(
            st.r, st.U, st.x_p, st.theta, st.theta_prev, st.P_Q, st.P_3, n_steps, self._prm, self._SS,
            self._SW, self._bw, self._ext0, self._lastrow, self._kl_fast, self._M, self._ext,
            self._work,
        )
        i_r, i_T, i_x = self._slices
        step = st.step + int(done)
        return State(
            t=step * self.dt,
            step=step,
            theta=float(th),
            theta_prev=float(th_prev),
            P_Q=float(out[3]),
            P_3=float(out[4]),
            omega=float(out[2]),
            x_p=out[i_x],
            U=out[:2],
            r=out[i_r].reshape(-1, 2),
            tension=out[i_T],
            theta_check=float(thc),
        ), int(done)

    def diagnostics(self, st: State) -> dict[str, float]:
        """As :meth:`PaperStepper.diagnostics`, in one compiled pass over the filament."""
        return compiled_diagnostics(self._k, self.params, st, self._SS, self._SW)


def compiled_diagnostics(kernels, params: Params, st: State, SS, SW) -> dict[str, float]:
    """Torques on the particle (θ̌ of the step), base tension and inextensibility error of a state,
    with the compiled kernel ``paper_diagnostics`` (shared by the paper and BDF2 steppers)."""
    el, err = kernels.paper_diagnostics(st.r, SS, SW, st.theta_check, params.alpha)
    return {
        "torque_elastic": el,
        "torque_electric": quincke.electric_torque(params, st.theta_check, st.P_Q, st.P_3),
        "torque_hydro": -params.eta * st.omega,
        "tension_base": float(st.tension[0]),
        "inextensibility_error": err,
    }


def build(params: Params, numerics: Numerics, backend: str | None = None) -> PaperStepper:
    """The registry's builder of ``scheme="paper"`` with the filament (:func:`.registry.make_stepper`).

    ``backend="numpy"``: the reference :class:`PaperStepper`; None or ``"numba"``:
    :class:`FastPaperStepper`, or the reference with a one-time warning if the compiled kernels cannot
    be used (compilation failed, set-up failed for this grid). Same trajectory to round-off.
    """
    if backend == "numpy":
        return PaperStepper(params, numerics)
    if load_kernels() is not None:
        try:
            return FastPaperStepper(params, numerics)
        except Exception as exc:  # set-up failure for this grid: keep running, say why once
            warn_once(
                "fast-setup",
                f"elastoquincke: the compiled paper stepper could not be set up ({type(exc).__name__}: "
                f"{exc}); using the NumPy/SciPy reference stepper.",
            )
    return PaperStepper(params, numerics)
