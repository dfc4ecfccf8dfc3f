"""Step-size control ``scheme="bdf2-adaptive"`` (numerics/bdf2_adaptive.py): order, tolerance, sample
grid, resume, validation.

Variable-step BDF2 (the equations of ``scheme="bdf2"``) with Milne's error estimate (corrector minus
the quadratic predictor) and a standard controller; one stepper call goes from one saved sample to
the next, landing on it exactly.
"""

from __future__ import annotations

import numpy as np
import pytest

from elastoquincke import Numerics, Params, resume, simulate
from elastoquincke.numerics.registry import make_stepper, scheme_info
from elastoquincke.params import ParameterError

P = Params(E=1.5, mu=1000.0, alpha=0.3)


def _vec(st) -> np.ndarray:
    return np.concatenate([st.r.ravel(), [st.omega, st.theta, st.P_Q / 100.0, st.P_3 / 100.0]])


def _fixed(dt: float, n: int = 31, t_end: float = 4.0) -> np.ndarray:
    s = make_stepper(P, Numerics(n=n, dt=dt, t_end=t_end, eps_P=0.2, scheme="bdf2"))
    st, _ = s.advance(s.initial_state(), int(round(t_end / dt)))
    return _vec(st)


def _adaptive(rtol: float, n: int = 31, t_end: float = 4.0):
    s = make_stepper(P, Numerics(n=n, dt=1e-3, t_end=t_end, eps_P=0.2, scheme="bdf2-adaptive",
                                 rtol=rtol, save_every=t_end, shape_every=t_end))
    st = s.step(s.initial_state())
    return s, st


def test_registered_as_adaptive():
    info = scheme_info("bdf2-adaptive")
    assert info.adaptive and info.order == 2
    assert not scheme_info("bdf2").adaptive and not scheme_info("paper").adaptive


def test_error_falls_with_rtol_at_the_order_of_the_scheme():
    # the state at t = 4 (μ̄ = 1000, ε_P = 0.2, N = 31: the nonlinear spin-up), one sample interval so
    # that the controller alone chooses the steps, against the Richardson extrapolation of fixed-step
    # bdf2 at Δt = 1.25e-3 / 6.25e-4 (error ~1e-8, far below the smallest fitted). Control of the local
    # error (~h³ per step) gives a global error ∝ rtol^(2/3) for a second-order scheme; measured
    # slope 0.61 (errors 1.6e-3 … 5.9e-6 for rtol 1e-3 … 1e-7, 48 … 433 steps).
    ref = (4.0 * _fixed(6.25e-4) - _fixed(1.25e-3)) / 3.0
    rtols = np.array([1e-3, 1e-4, 1e-5, 1e-6, 1e-7])
    errs, steps = [], []
    for rt in rtols:
        s, st = _adaptive(rt)
        assert st.t == 4.0
        errs.append(np.max(np.abs(_vec(st) - ref)))
        steps.append(sum(s.step_counts(st)))
    slope = np.polyfit(np.log(rtols), np.log(errs), 1)[0]
    assert 0.5 <= slope <= 0.75, (slope, errs)
    assert np.all(np.diff(errs) < 0) and np.all(np.diff(steps) > 0)


def test_samples_land_on_the_requested_grid():
    nm = Numerics(n=21, dt=5e-3, t_end=3.0, save_every=0.05, shape_every=0.5, scheme="bdf2-adaptive",
                  rtol=1e-3)
    res = simulate(P, nm)
    t = res.dataset["t"].values
    k = np.arange(t.size)
    # the same floats as the fixed-step schemes' samples: t = (step index) · Δt, step = k · save_stride
    np.testing.assert_array_equal(t, (k * nm.save_stride) * nm.dt)
    assert t[-1] == 3.0 and res.state.step == nm.n_steps
    ts = res.dataset["t_shape"].values
    np.testing.assert_array_equal(ts, (np.arange(ts.size) * nm.shape_stride) * nm.dt)
    s = make_stepper(P, nm)
    acc, rej = s.step_counts(res.state)
    # the steps were chosen by the controller: far fewer than the Δt grid has (and ≥ 1 per sample)
    assert t.size - 1 <= acc < nm.n_steps // 4


def test_resume_is_bit_for_bit(tmp_path):
    nm = Numerics(n=21, dt=5e-3, t_end=4.0, save_every=0.05, shape_every=0.5, scheme="bdf2-adaptive",
                  rtol=1e-4)
    whole = simulate(P, nm)
    f = tmp_path / "a.nc"
    simulate(P, nm.replace(t_end=2.0), out=f)
    cont = resume(f, t_end=4.0)
    a, b = whole.dataset, cont.dataset
    np.testing.assert_array_equal(a["t"].values, b["t"].values)
    np.testing.assert_array_equal(a["omega"].values, b["omega"].values)
    np.testing.assert_array_equal(whole.state.r, cont.state.r)
    np.testing.assert_array_equal(whole.state.history, cont.state.history)  # controller state too


def test_bad_tolerances_are_refused():
    for kw, word in (({"rtol": 0.0}, "rtol"), ({"rtol": 1.5}, "rtol"), ({"atol": -1e-9}, "atol"),
                     ({"rtol": "x"}, "rtol")):
        with pytest.raises(ParameterError, match=word):
            Numerics(scheme="bdf2-adaptive", **kw)


@pytest.mark.slow
def test_default_rtol_meets_the_growth_rate_target():
    # μ̄ = 635, N = 201 (benchmarks/work_precision.py: same run, same fit window 50 ≤ t ≤ 400): σ_r
    # within 0.5 % of the converged value 0.00469568 (fixed-step bdf2, Richardson in Δt) with the
    # default tolerances (issue 12.2)
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(
        "work_precision", Path(__file__).resolve().parents[1] / "benchmarks" / "work_precision.py")
    wp = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(wp)
    r = wp.run_adaptive(Numerics().rtol)
    assert abs(r["growth_rate"] / wp.REFERENCE["growth_rate"] - 1.0) <= 0.005
