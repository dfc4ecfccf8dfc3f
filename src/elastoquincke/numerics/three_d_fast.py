"""Compiled fast path of the 3D scheme: :class:`FastThreeDStepper`.

Same scheme, same numbers as :class:`~.three_d.ThreeDStepper` (the Appendix A scheme in 3D), the whole
step one numba kernel (:mod:`._three_d_kernels`): tension by a tridiagonal sweep, assembly straight
into row-band storage, banded elimination with threshold pivoting that follows the actual fill
(:func:`.banded.band_solve`), and the quaternion update. The trajectory agrees with the reference to
round-off (``tests/test_three_d.py``).

:func:`make_stepper_3d` picks it (or the reference, with a one-time warning when the kernels cannot
be compiled); :func:`build` is the registry's builder of the 3D model variants ``"full3d"`` and
``"particle3d"`` (:func:`~.registry.make_stepper` with ``Params(motion="3d")``). Both live here, above
:mod:`.three_d`, so that the reference module never imports the compiled one.
"""

from __future__ import annotations

import importlib

import numpy as np

from ..params import Numerics, ParameterError, Params
from ..physics import quincke3d as q3
from ._jit import warn_once
from .banded import pattern_extents
from .three_d import (
    N_BASE_ROWS,
    N_PARTICLE_3D,
    ParticleStepper3D,
    State3D,
    ThreeDStepper,
    _check_ic,
    _check_numerics,
)

__all__ = ["FastThreeDStepper", "load_kernels", "BACKENDS_3D", "make_stepper_3d", "build"]

#: Pivoting threshold of the coupled solve, as for the planar compiled stepper (:mod:`.fast`).
PIVOT_TAU = 0.1
#: ``"numba"`` (compiled, the default) or ``"numpy"`` (the reference :class:`~.three_d.ThreeDStepper`).
BACKENDS_3D = ("numba", "numpy")

_KERNELS = None
_FAILED: str | None = None


def load_kernels():
    """The compiled kernel module, or None (reason in a one-time warning) when it is unusable."""
    global _KERNELS, _FAILED
    if _KERNELS is not None or _FAILED is not None:
        return _KERNELS
    try:
        mod = importlib.import_module("elastoquincke.numerics._three_d_kernels")
        if not mod.COMPILED:
            raise RuntimeError("numba's JIT compilation is disabled (NUMBA_DISABLE_JIT)")
        p = Params(E=1.5, mu=635.0, alpha=0.3)
        st = FastThreeDStepper(p, Numerics(n=11, dt=1e-3, t_end=1.0, scheme="paper"), _kernels=mod)
        s1 = st.step(st.initial_state())
        if not np.isfinite(s1.r).all():
            raise FloatingPointError("the compiled 3D step gave non-finite numbers on a test problem")
    except Exception as exc:  # ImportError, numba errors, anything from compilation
        _FAILED = f"{type(exc).__name__}: {exc}"
        warn_once(
            "numba-fallback-3d",
            f"elastoquincke: the compiled 3D stepper is unavailable ({_FAILED}); using the NumPy/SciPy "
            "reference ThreeDStepper.",
        )
        return None
    _KERNELS = mod
    return mod


def _stencil_arrays(grid) -> tuple[np.ndarray, np.ndarray]:
    """D1..D4 stencils as (start (4, N) int64, weights (4, N, 6)); the kernels assume widths 3..6."""
    n = grid.n
    SS = np.zeros((4, n), dtype=np.int64)
    SW = np.zeros((4, n, 6))
    for d, st in enumerate((grid.d1, grid.d2, grid.d3, grid.d4)):
        if st.width != d + 3:
            raise ValueError(f"unexpected width {st.width} of the order-{d + 1} stencil")
        SS[d] = st.start
        SW[d, :, : st.width] = st.weights
    return SS, SW


class FastThreeDStepper(ThreeDStepper):
    """The 3D scheme as one compiled kernel per step (numba); drop-in for :class:`~.three_d.ThreeDStepper`."""

    backend = "numba"

    def __init__(self, params: Params, numerics: Numerics, *, eps_P_out: float = 0.0, phi0: float = 0.0,
                 axial_drag: bool = False, _kernels=None):
        self._k = _kernels if _kernels is not None else load_kernels()
        if self._k is None:
            raise RuntimeError("the numba kernels are unavailable; use ThreeDStepper")
        super().__init__(params, numerics, eps_P_out=eps_P_out, phi0=phi0, axial_drag=axial_drag)
        self._setup_fast()

    def _setup_fast(self) -> None:
        k = self._k
        g, p = self.grid, self.params
        n, h = g.n, g.h
        nu = self.n_unknowns
        if self._nb > 5 or self._ne0 < n - 5:
            raise ValueError("the kernels assume base stencils on nodes 0..4 and free-end ones on N-5..N-1")
        self._SS, self._SW = _stencil_arrays(g)
        al, s3 = p.alpha, h**3

        def base(row):  # weights of a base stencil over nodes 0..4
            out = np.zeros(5)
            out[row[0]] = row[1]
            return out

        def end(row):  # weights of a free-end stencil over nodes N-5..N-1
            out = np.zeros(5)
            out[row[0] - (n - 5)] = row[1]
            return out

        bw = np.zeros(k.BW_SIZE)
        w1, w2, w3 = base(self._d1_0), base(self._d2_0), base(self._d3_0)
        bw[0:5] = (w2 - al * w3) * s3
        bw[5:10] = w1 * s3
        bw[10:15] = w3 * s3
        sb = h / max(al, h)
        wpos = -al * w1 * sb
        wpos[0] += sb
        bw[15:20] = wpos
        bw[20:25] = w1 * h
        bw[25:30] = end(self._d2_1) * h**2
        bw[30:35] = end(self._d3_1) * h**3
        bw[35:40], bw[40:45], bw[45:50] = self._w1c, self._w2c, self._w4c
        self._bw = bw
        self._prm = np.array(
            [h, self.dt, p.mu, p.c, p.beta_p, p.kappa, p.eta, p.E, al, -p.translational_drag * s3,
             sb, self.scale_pde, PIVOT_TAU, self.gamma_axial, *self.clamp_t, *self.clamp_db,
             1.0 if self.clamp_offset else 0.0]
        )
        rows, cols = self._fast_pattern()
        kl, ku, ext0, lastrow = pattern_extents(rows, cols, nu)
        self._kl_fast, self._ku_fast = kl, ku
        self._ext0, self._lastrow = ext0, lastrow
        self._M = np.zeros((nu, 2 * kl + ku + 1))
        self._ext = np.zeros(nu, dtype=np.int64)
        self._work = np.zeros(3 * n + nu + 3 * n)
        self._R = np.zeros((2, 3, 3))
        # the kernels apply the centred interior stencils with the weights of node 2 and drop the
        # zero middle weight of the odd orders: check that this is what the grid has
        # (storage may shift a stencil near the end, so compare the weights by offset from the node)
        half = (1, 1, 2, 2)
        for d in range(4):
            by_offset = np.zeros((n - 4, 11))
            for jj in range(2, n - 2):
                by_offset[jj - 2, self._SS[d, jj] - jj + 5 : self._SS[d, jj] - jj + 11] = self._SW[d, jj]
            ref = np.zeros(11)
            ref[5 - half[d] : 5 - half[d] + 6] = self._SW[d, 2]
            same = np.array_equal(by_offset, np.broadcast_to(ref, by_offset.shape))
            if self._SS[d, 2] != 2 - half[d] or not same:
                raise ValueError(f"interior stencil of order {d + 1} is not the same centred one")
        if self._SW[0, 2, 1] != 0.0 or self._SW[2, 2, 2] != 0.0:
            raise ValueError("centred odd-order stencils must have a zero middle weight")

    def _fast_pattern(self) -> tuple[np.ndarray, np.ndarray]:
        """Every (row, col) the kernel writes, rows in the fast ordering (module docstring of
        :mod:`._three_d_kernels`), zero weights included: they must all lie inside the band."""
        n = self.grid.n
        rows, cols = [self._pde_rows], [self._pde_cols]
        node_cols = lambda i: 9 + 3 * np.arange(5) + i  # noqa: E731
        for i in range(3):
            for r, cs in (
                (i, [3, 4, 6 + i]),
                (3 + i, np.concatenate([[i, 3, 4, 5] if self.clamp_offset else [i], node_cols(i)])),
                (6 + i, np.concatenate([[3, 4, 5], node_cols(i)])),
                (9 + i, np.concatenate([[i], node_cols(i)])),
                (12 + i, np.concatenate([[3, 4, 5, 6, 7, 8], 9 + np.arange(15)])),
            ):
                cs = np.asarray(cs)
                rows.append(np.full(cs.size, r))
                cols.append(cs)
        last = N_BASE_ROWS + 3 * (n - 4)
        for a in range(6):
            cs = 9 + 3 * (n - 5 + np.arange(5)) + a % 3
            rows.append(np.full(5, last + a))
            cols.append(cs)
        return np.concatenate(rows), np.concatenate(cols)

    def step(self, st: State3D) -> State3D:
        """Advance one time step (the scheme of :class:`~.three_d.ThreeDStepper`, compiled)."""
        out = self._k.three_d_step(
            st.r, st.U, st.omega, st.x_p, st.q, st.q_prev, st.P, self._prm, self._SS, self._SW, self._bw,
            self._ext0, self._lastrow, self._kl_fast, self._M, self._ext, self._work, self._R,
        )
        nu, n = self.n_unknowns, self.grid.n
        o = nu + n + 3
        return State3D(
            t=(st.step + 1) * self.dt,
            step=st.step + 1,
            q=out[o : o + 4],
            q_prev=st.q.copy(),
            P=out[6:9],
            omega=out[3:6],
            x_p=out[nu + n : nu + n + 3],
            U=out[0:3],
            r=out[N_PARTICLE_3D:nu].reshape(-1, 3),
            tension=out[nu : nu + n],
            q_check=out[o + 4 : o + 8],
        )

    def diagnostics(self, st: State3D) -> dict:
        """As :meth:`ThreeDStepper.diagnostics`, the filament pass compiled."""
        p = self.params
        Rc = q3.rotation_matrix(st.q_check)
        tc = Rc @ self.clamp_t
        el, err = self._k.three_d_diagnostics(st.r, self._SS, self._SW, tc, p.alpha)
        if self.clamp_offset:  # + δb̌ × (T₀ ť − r_sss) (q3.elastic_torque_about_centre)
            r_sss0 = self._SW[2, 0, :5] @ st.r[self._SS[2, 0] : self._SS[2, 0] + 5]
            el = el + np.cross(Rc @ self.clamp_db, float(st.tension[0]) * tc - r_sss0)
        ele = q3.electric_torque(p, Rc @ st.P)
        hyd = -p.eta * st.omega - self.gamma_axial * (tc @ st.omega) * tc
        r_s0 = self._SW[0, 0, :3] @ st.r[self._SS[0, 0] : self._SS[0, 0] + 3]
        return {
            "torque_elastic": el,
            "torque_electric": ele,
            "torque_hydro": hyd,
            "torque_residual": float(np.max(np.abs(el + ele + hyd))),
            "tension_base": float(st.tension[0]),
            "inextensibility_error": float(err),
            "clamp_error": float(np.linalg.norm(r_s0 - st.R @ self.clamp_t)),
        }


def make_stepper_3d(params: Params, numerics: Numerics, *, eps_P_out: float = 0.0, phi0: float = 0.0,
                    axial_drag: bool = False, backend: str | None = None):
    """The 3D stepper for a parameter set.

    :class:`~.three_d.ParticleStepper3D` when ``params.filament`` is False; else, with ``backend`` None
    or ``"numba"``, :class:`FastThreeDStepper` (compiled; the reference
    :class:`~.three_d.ThreeDStepper` with a one-time warning on the ``elastoquincke.numerics`` logger
    when the kernels cannot be used), with ``"numpy"`` the reference. Both give the same trajectory to
    round-off. ``numerics.scheme`` must be ``"paper"`` (bdf2 in 3D: :mod:`.three_d_bdf2`). ``axial_drag``:
    see :class:`~.three_d.ThreeDStepper` (no effect without the filament).
    """
    if backend is not None and backend not in BACKENDS_3D:
        raise ParameterError(f"backend must be one of {', '.join(BACKENDS_3D)} or None, got {backend!r}")
    _check_numerics(numerics)
    _check_ic(eps_P_out, phi0)
    if not params.filament:
        return ParticleStepper3D(params, numerics, eps_P_out=eps_P_out, phi0=phi0)
    if backend != "numpy" and load_kernels() is not None:
        try:
            return FastThreeDStepper(params, numerics, eps_P_out=eps_P_out, phi0=phi0, axial_drag=axial_drag)
        except ValueError as exc:  # set-up failure for this grid: keep running, say why once
            warn_once("fast-setup-3d", f"elastoquincke: the compiled 3D stepper could not be set up "
                      f"({exc}); using the NumPy/SciPy reference ThreeDStepper.")
    return ThreeDStepper(params, numerics, eps_P_out=eps_P_out, phi0=phi0, axial_drag=axial_drag)


def build(params: Params, numerics: Numerics, backend: str | None = None):
    """Registry builder (``function(params, numerics, backend)``, :mod:`.registry`) of the 3D model.

    The out-of-plane perturbation and the rotation about the field axis are ``numerics.eps_P_out`` and
    ``numerics.phi0``, the axial drag ``params.axial_drag``. ``numerics.stop="decided"`` is the run's
    (:func:`~elastoquincke.analysis.stopping.rule_for` picks the 3D classifier for these models).
    """
    return make_stepper_3d(params, numerics, eps_P_out=numerics.eps_P_out, phi0=numerics.phi0,
                           axial_drag=params.axial_drag, backend=backend)
