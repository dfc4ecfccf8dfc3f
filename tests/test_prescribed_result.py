"""The prescribed-oscillation run (paper §4.2, Table 1) as a front door: it returns the package's
:class:`~elastoquincke.result.Result`, and its compiled many-steps-per-call loop (``advance``) gives the
numbers of single steps.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from elastoquincke.analysis.summary import summarize_prescribed
from elastoquincke.numerics.prescribed import (
    FastPrescribedStepper,
    _validate,
    make_prescribed_stepper,
    run_prescribed,
)
from elastoquincke.numerics.state import State
from elastoquincke.result import Result
from elastoquincke.theory.validation import Case, predicted_amplitudes

CASE = Case.table1(1)


@pytest.fixture(scope="module")
def case1_n21():
    # three forcing periods at N = 21, samples every 0.05 (the peer benchmark's coarse setting)
    return run_prescribed(CASE.delta, CASE.amplitude, CASE.sigma_i, CASE.mu, n=21, dt=5e-3,
                          t_end=3.0 * CASE.period, eps=CASE.eps, save_every=0.05)


def test_returns_result(case1_n21):
    res = case1_n21
    assert isinstance(res, Result)
    assert res.status == "completed" and res.success and res.model == "prescribed"
    assert res.message.startswith("reached t_end")
    ds = res.dataset
    assert (ds.attrs["status"], ds.attrs["message"]) == (res.status, res.message)
    assert ds.attrs["wall_time_s"] == res.wall_time > 0
    assert isinstance(res.state, State) and res.state.step == 18850
    assert res.state.t == pytest.approx(float(ds["t"].values[-1]), abs=1e-12)
    np.testing.assert_array_equal(res.state.r, ds["r"].values)


def test_summary_is_the_prescribed_summariser(case1_n21):
    s = case1_n21.summary()
    assert s == summarize_prescribed(case1_n21.dataset)
    assert (s["status"], s["model"]) == ("completed", "prescribed")
    # half the range of F_z over the last forcing period, computed here directly
    ds = case1_n21.dataset
    t, F = ds["t"].values, ds["F_z"].values
    last = t >= t[-1] - 2.0 * math.pi / CASE.sigma_i
    assert s["F_z_amplitude"] == pytest.approx(0.5 * (F[last].max() - F[last].min()), rel=1e-12)
    # against eq. force-torque-full: the simulated amplitude at N = 21 is 1.3 % high (harmonic fit,
    # docs/theory.md §9; the half range measured +1.28 %), inside the 2 % target of the peer benchmark
    pred = abs(predicted_amplitudes(CASE, "full")["F_z"])
    assert 0.0 < s["F_z_amplitude"] / pred - 1.0 < 0.02


def test_blown_up_result():
    # beta_p*dt = 2, four times the stability limit of the lagged tension penalty (~0.5)
    res = run_prescribed(CASE.delta, CASE.amplitude, CASE.sigma_i, CASE.mu, n=21, dt=0.02, t_end=5.0,
                         eps=CASE.eps)
    assert res.status == "blown_up" and not res.success
    assert "reduce dt" in res.message
    assert res.summary()["status"] == "blown_up"


def test_advance_equals_steps():
    # a large amplitude so that every base row matters; measured: bit for bit (the same arithmetic
    # in compiled code as step's), so compared exactly
    delta, amplitude, sigma_i, params, numerics = _validate(0.3, 0.3, 5.0, 1e3, 51, 5e-3, 30.0, 0.01,
                                                            100.0, 0.05)
    f = make_prescribed_stepper(params, numerics, delta=delta, amplitude=amplitude, sigma_i=sigma_i)
    assert type(f) is FastPrescribedStepper
    s0 = f.initial_state()
    s = s0
    for _ in range(300):
        s = f.step(s)
    a, done = f.advance(s0, 300)
    assert done == 300
    np.testing.assert_array_equal(a.r, s.r)
    np.testing.assert_array_equal(a.tension, s.tension)
    assert (a.t, a.step, a.theta, a.theta_prev, a.omega, a.P_Q, a.P_3) == (
        s.t, s.step, s.theta, s.theta_prev, s.omega, s.P_Q, s.P_3)
    np.testing.assert_array_equal(a.x_p, s.x_p)
    np.testing.assert_array_equal(a.U, s.U)
    with pytest.raises(ValueError, match="n_steps"):
        f.advance(s0, 0)


def test_run_with_advance_equals_numpy_run():
    # run_prescribed's loop with advance (compiled, default) against the NumPy stepper one step at a
    # time: Table 1 case 1 at N = 21 over 600 steps; round-off amplified by the coupled system's
    # conditioning, as in tests/test_prescribed.py::test_compiled_equals_numpy (F_z within 1e-9 of its
    # scale)
    kw = dict(n=21, dt=5e-3, t_end=3.0, eps=CASE.eps, save_every=0.05)
    fast = run_prescribed(CASE.delta, CASE.amplitude, CASE.sigma_i, CASE.mu, **kw).dataset
    ref = run_prescribed(CASE.delta, CASE.amplitude, CASE.sigma_i, CASE.mu, backend="numpy", **kw).dataset
    np.testing.assert_array_equal(fast["t"].values, ref["t"].values)
    assert fast.sizes["t"] == 61
    np.testing.assert_array_equal(fast["theta"].values, ref["theta"].values)
    scale = np.max(np.abs(ref["F_z"].values))
    assert np.max(np.abs(fast["F_z"].values - ref["F_z"].values)) < 1e-9 * scale
