"""Prescribed-oscillation mode (paper §4.2, Table 1, Figs. 11-12) against eqs. force-torque-full/simple.

Tolerances come from the measured convergence of case 1 (docs/theory.md, "Validation of the
elastohydrodynamic model, Table 1"): with dt = 5e-3 the error of the simulated F_z amplitude against the
full formula is 2.3 % (N=16), 1.3 % (21), 0.84 % (26), 0.21 % (51), 0.052 % (101), 0.011 % (201), i.e.
O(h^2); the phase error is 0.27 deg at N=26, 0.075 deg at N=51.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from elastoquincke.cli import main
from elastoquincke.numerics.prescribed import (
    FastPrescribedStepper,
    PrescribedBaseStepper,
    make_prescribed_stepper,
    run_prescribed,
)
from elastoquincke.params import Numerics, ParameterError, Params
from elastoquincke.theory.validation import Case, harmonic_fit, validate_case

DT = 5e-3  # beta_p*dt = 0.5, the stability limit of the lagged tension with beta_p = 100


@pytest.fixture(scope="module")
def case1_n51():
    return validate_case(1, n=51, dt=DT, fit_periods=1)


@pytest.fixture(scope="module")
def case1_n26():
    return validate_case(1, n=26, dt=DT, fit_periods=1)


@pytest.fixture(scope="module")
def case5_n51():
    return validate_case(5, n=51, dt=DT, fit_periods=1)


def test_case1_matches_full_formula(case1_n51):
    for q in ("F_z", "torque_V"):
        amp, phase = case1_n51.errors(q, "full")
        # Table 1 case 1, eq. force-torque-full; measured 0.21 % / 0.14 % at N=51 -> tolerance 0.5 %
        assert abs(amp) < 5e-3, (q, amp)
        # measured 0.075 / 0.046 deg at N=51 (dt error sigma*dt/2 = 0.03 deg) -> tolerance 0.2 deg
        assert abs(phase) < 0.2, (q, phase)


def test_case1_error_falls_as_h_squared(case1_n26, case1_n51):
    for q in ("F_z", "torque_V"):
        coarse = abs(case1_n26.errors(q, "full")[0])
        fine = abs(case1_n51.errors(q, "full")[0])
        # second-order FD: h ratio 2 -> error ratio 4 (measured 3.9 for F_z, 4.2 for torque_V); require > 3
        assert coarse > 3.0 * fine, (q, coarse, fine)


def test_case5_leading_order_deviates(case5_n51):
    # paper §4.2: only case 5 (L = 1.25 < 3) shows a visible leading-order deviation
    assert abs(case5_n51.case.L - 1.25) < 0.01  # eq. mL, paper quotes L ~ 1.25
    for q, lead_min in (("F_z", 0.15), ("torque_V", 0.5)):
        full_amp, full_phase = case5_n51.errors(q, "full")
        lead_amp, lead_phase = case5_n51.errors(q, "leading-order")
        # full formula: same N=51 tolerance as case 1 (0.5 %, 0.2 deg)
        assert abs(full_amp) < 5e-3 and abs(full_phase) < 0.2, (q, full_amp, full_phase)
        # leading order (eq. force-torque-simple): measured +22.6 % / -28 deg (F_z) and +65 % / -47 deg
        # (torque) at N=201 -> require > 15 % (50 %) and > 20 deg
        assert abs(lead_amp) > lead_min, (q, lead_amp)
        assert abs(lead_phase) > 20.0, (q, lead_phase)
        assert abs(lead_amp) > 10 * abs(full_amp)


def test_base_conditions_hold_exactly():
    p = Params(E=0.0, mu=1e3, alpha=1.0)
    st_ = PrescribedBaseStepper(p, Numerics(n=21, dt=1e-2, t_end=1.0), delta=0.3, amplitude=0.2, sigma_i=2.0)
    s = st_.initial_state()
    for _ in range(40):
        s = st_.step(s)
    g = st_.grid
    a = 0.2 * math.sin(2.0 * s.t)
    cols, w = g.row(g.d1, 0)
    # rows 5-8 are Dirichlet rows of the linear solve: satisfied to round-off (1e-12)
    np.testing.assert_allclose(s.r[0], 0.3 * np.array([math.cos(a), math.sin(a)]), atol=1e-12)
    np.testing.assert_allclose(w @ s.r[cols], [math.cos(a), math.sin(a)], atol=1e-12)
    # radial tangent on a circle: r_s . r_t = 0 at s = 0 (tension base condition input), to round-off
    assert abs(st_.base_rs_dot_rt(s.t)) < 1e-15
    assert s.theta == pytest.approx(a, abs=1e-15)


def test_compiled_equals_numpy():
    # Table 1 case 1 at N = 51, 3000 steps: the compiled step (numba kernel: tension by a tridiagonal
    # sweep, banded elimination with threshold pivoting) against the NumPy/LAPACK one. The linear
    # systems are the same; the trajectories differ by round-off amplified by the conditioning of the
    # coupled system (1.5e4 at N = 51). Measured: r 5e-13 (units of L), F_z 3.4e-10 and torque_V
    # 1.0e-10 relative to their amplitudes (the base force is D3 r at s = 0, i.e. round-off / h^3);
    # the prescribed motion itself (theta, base position and velocity) bit for bit.
    c = Case.table1(1)
    kw = dict(n=51, dt=DT, t_end=15.0, eps=c.eps)
    fast = run_prescribed(c.delta, c.amplitude, c.sigma_i, c.mu, **kw).dataset
    ref = run_prescribed(c.delta, c.amplitude, c.sigma_i, c.mu, backend="numpy", **kw).dataset
    assert fast.attrs["scheme"].endswith("FastPrescribedStepper)")
    assert ref.attrs["scheme"].endswith("PrescribedBaseStepper)")
    assert fast.sizes == ref.sizes and fast.attrs["status"] == "completed"
    np.testing.assert_array_equal(fast.theta.values, ref.theta.values)
    assert np.max(np.abs(fast.r.values - ref.r.values)) < 1e-10
    for q in ("F_z", "torque_V"):
        scale = np.max(np.abs(ref[q].values))
        assert np.max(np.abs(fast[q].values - ref[q].values)) < 1e-9 * scale, q


def test_compiled_step_equals_numpy_step():
    # one step from the same state: the same equations to round-off (measured 6.6e-13 in r at N = 51,
    # tension 8e-20 of 1e-5); a large amplitude so that every base row matters
    p = Params(E=0.0, mu=1e3, alpha=1.0)
    nm = Numerics(n=51, dt=DT, t_end=1.0, scheme="paper")
    motion = dict(delta=0.3, amplitude=0.3, sigma_i=5.0)
    f = make_prescribed_stepper(p, nm, **motion)
    ref = make_prescribed_stepper(p, nm, backend="numpy", **motion)
    assert type(f) is FastPrescribedStepper and type(ref) is PrescribedBaseStepper
    s = ref.initial_state()
    for _ in range(100):
        s = ref.step(s)
    a, b = f.step(s), ref.step(s)
    assert np.max(np.abs(a.r - b.r)) < 1e-11
    assert np.max(np.abs(a.tension - b.tension)) < 1e-9 * np.max(np.abs(b.tension))
    assert (a.t, a.step, a.theta, a.omega, a.P_Q, a.P_3) == (b.t, b.step, b.theta, b.omega, b.P_Q, b.P_3)
    np.testing.assert_array_equal(a.x_p, b.x_p)
    np.testing.assert_array_equal(a.U, b.U)
    da, db = f.diagnostics(a), ref.diagnostics(a)
    for k in ("theta", "F_z", "F_y", "torque_V", "tension_base"):
        assert da[k] == db[k], k
    # compiled stencil sums against the NumPy ones: equal here (measured), round-off allowed
    assert da["inextensibility_error"] == pytest.approx(db["inextensibility_error"], rel=1e-12)
    with pytest.raises(ValueError, match="backend"):
        make_prescribed_stepper(p, nm, backend="fortran", **motion)


def test_harmonic_fit_recovers_signal():
    t = np.linspace(0.0, 40.0, 4001)
    y = 0.3 * np.sin(0.5 * t + 0.7) + 0.01 * np.exp(-0.2 * t)
    C = harmonic_fit(t, y, 0.5, 10.0, decay_rate=0.2)
    # exact model: recovered to round-off (1e-10)
    assert abs(C) == pytest.approx(0.3, rel=1e-10)
    assert np.angle(1j * C) == pytest.approx(0.7, abs=1e-10)


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"sigma_i": 0.0}, "sigma_i"),
        ({"sigma_i": -1.0}, "sigma_i"),
        ({"amplitude": 0.0}, "amplitude"),
        ({"amplitude": 2.0}, "amplitude"),
        ({"delta": float("nan")}, "delta"),
        ({"delta": "x"}, "delta"),
        ({"delta": 20.0}, "delta"),
        ({"mu": -1.0}, "mu"),
        ({"n": 5}, "n"),
        ({"dt": 0.0}, "dt"),
        ({"dt": 5.0, "t_end": 100.0}, "resolve the forcing period"),  # > period/8 = 3.93
        ({"t_end": -1.0}, "t_end"),
        ({"eps": 0.9}, "eps"),
    ],
)
def test_bad_input(kwargs, word):
    args = {"delta": 0.3, "amplitude": 1e-3, "sigma_i": 0.2, "mu": 1e3, "n": 21, "dt": 5e-3, "t_end": 1.0}
    args.update(kwargs)
    pos = [args.pop(k) for k in ("delta", "amplitude", "sigma_i", "mu")]
    with pytest.raises(ParameterError, match=word):
        run_prescribed(*pos, **args)


def test_bad_case():
    with pytest.raises(ParameterError, match="1..6"):
        Case.table1(7)
    with pytest.raises(ParameterError, match="case"):
        validate_case("one")
    r = CliRunner().invoke(main, ["ehd-validate", "--case", "7", "--json"])
    assert r.exit_code == 2 and "1..6" in r.output


def test_cli_json_case4():
    r = CliRunner().invoke(main, ["ehd-validate", "--case", "4", "--n", "41", "--dt", "5e-3",
                                  "--fit-periods", "1", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)  # progress lines go to stderr, stdout is the JSON object alone
    assert "case 4 (1/1)" in r.stderr
    c = d["cases"][0]
    assert c["case"] == "case 4" and c["L"] == pytest.approx(3.951, abs=1e-3)  # eq. mL
    # case 4 at N=41: measured full-formula F_z error 0.6 % (2.0 % at N=21, O(h^2)) -> tolerance 1.5 %
    assert abs(c["F_z"]["full"]["amplitude_error"]) < 0.015
    assert set(c["torque_V"]) == {"numerical", "full", "leading-order"}
