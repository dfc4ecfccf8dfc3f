"""The second-order scheme ``scheme="bdf2"`` (numerics/bdf2.py): order, stability, consistency, resume.

BDF2 with the tension of eq. fila_T solved together with r (its penalty implicit) and the explicit
coefficients extrapolated to second order; the first step is backward Euler. Every product is
linearised about the extrapolated state, so the scheme is second order in Δt and not limited by
β_p·Δt ≲ 0.5 like the paper's lagged-tension scheme (Appendix A).
"""

from __future__ import annotations

import numpy as np
import pytest

from elastoquincke import Numerics, Params, resume, simulate
from elastoquincke.numerics.bdf2 import BDF2Stepper
from elastoquincke.numerics.registry import make_stepper

P = Params(E=1.5, mu=1000.0, alpha=0.3)


def _state(scheme: str, n: int, dt: float, t_end: float = 4.0, p: Params = P, eps_P: float = 0.2):
    s = make_stepper(p, Numerics(n=n, dt=dt, t_end=t_end, eps_P=eps_P, scheme=scheme))
    st = s.initial_state()
    for _ in range(int(round(t_end / dt))):
        st = s.step(st)
    return st


def _vec(st) -> np.ndarray:
    return np.concatenate([st.r.ravel(), [st.omega, st.theta, st.P_Q / 100.0, st.P_3 / 100.0]])


def test_second_order_in_dt():
    dts = np.array([0.08, 0.04, 0.02, 0.01])
    ref = _vec(_state("bdf2", 31, 1.25e-3))
    errs = np.array([np.max(np.abs(_vec(_state("bdf2", 31, dt)) - ref)) for dt in dts])
    order = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    # linear regression of log(error of the state at t = 4) on log Δt, against Δt = 1.25e-3
    # (whose own error is 1/64 of the smallest one fitted): measured 2.0
    assert order == pytest.approx(2.0, abs=0.15)
    assert type(make_stepper(P, Numerics(n=31, scheme="bdf2"))) is BDF2Stepper


def test_converges_to_the_paper_scheme_limit():
    # Both schemes discretise the same semi-discrete system: Richardson-extrapolated paper values
    # (first order: 2 X(Δt/2) − X(Δt)) agree with BDF2 to the size of the remaining errors.
    a, b = _state("paper", 31, 2e-3), _state("paper", 31, 1e-3)
    paper_lim = 2.0 * _vec(b) - _vec(a)
    bdf = _vec(_state("bdf2", 31, 5e-3))
    assert np.max(np.abs(bdf - paper_lim)) < 2e-5  # measured 5e-7; paper at Δt = 1e-3 alone: 4e-5
    assert np.max(np.abs(bdf - _vec(b))) > 3 * np.max(np.abs(bdf - paper_lim))


def test_stable_beyond_the_lagged_penalty_limit():
    # β_p Δt = 5, ten times the paper scheme's limit (its collapse: test_simulator)
    r = simulate(Params(E=1.5, mu=635, alpha=0.3), Numerics(n=51, dt=5e-2, t_end=40, scheme="bdf2"))
    assert r.status == "completed"
    assert np.max(r.dataset.inextensibility_error.values) < 1e-4


def test_torque_balance_holds_to_solver_precision():
    r = simulate(P, Numerics(n=51, dt=1e-2, t_end=20, eps_P=0.1, scheme="bdf2"))
    ds = r.dataset
    total = (ds.torque_elastic + ds.torque_electric + ds.torque_hydro).values[1:]
    # eq. num_torque_free_dis (θ̌ = 2θ^k − θ^{k−1}) is a row of the coupled solve
    assert np.max(np.abs(total)) < 1e-9 * np.max(np.abs(ds.torque_electric.values))


def test_strongly_bent_spin_up_stays_inextensible():
    # μ̄ = 2000 spin-up at coarse N (explicit curvature terms in eq. fila_T made this blow up)
    for dt in (1e-3, 2e-2):
        r = simulate(Params(E=1.5, mu=2000, alpha=0.3), Numerics(n=41, dt=dt, t_end=30, eps_P=0.1,
                                                                scheme="bdf2"))
        assert r.status == "completed"
        assert np.max(r.dataset.inextensibility_error.values) < 0.045  # paper scheme: 0.043


def test_resume_is_exact(tmp_path):
    nm = Numerics(n=31, dt=2e-2, t_end=6.0, save_every=0.1, shape_every=0.5, eps_P=0.05, scheme="bdf2")
    full = simulate(P, nm)
    f = tmp_path / "half.nc"
    simulate(P, nm.replace(t_end=3.0), out=f)
    cont = resume(f, t_end=6.0)
    assert cont.status == "completed"
    for name in ("omega", "theta", "y_p", "z_p", "P_Q", "P_3", "tension_base"):
        np.testing.assert_array_equal(full.dataset[name].values, cont.dataset[name].values)
    np.testing.assert_array_equal(full.dataset.r.values, cont.dataset.r.values)


def test_runs_as_plain_python_with_the_jit_disabled():
    # NUMBA_DISABLE_JIT=1 (numba's own switch): the same kernels run uncompiled, with a one-time
    # warning; the result equals the compiled one to round-off (the compiled code may contract a*b+c)
    import json
    import os
    import subprocess
    import sys

    p, nm = Params(E=1.5, mu=635, alpha=0.3), Numerics(n=11, dt=2e-2, t_end=1.0, eps_P=0.1, scheme="bdf2")
    compiled = BDF2Stepper(p, nm)
    a = compiled.initial_state()
    for _ in range(3):
        a = compiled.step(a)
    code = (
        "import json, logging\n"
        "logging.basicConfig(level=logging.WARNING)\n"
        "from elastoquincke import Numerics, Params\n"
        "from elastoquincke.numerics.bdf2 import BDF2Stepper\n"
        "s = BDF2Stepper(Params(E=1.5, mu=635, alpha=0.3),"
        " Numerics(n=11, dt=2e-2, t_end=1.0, eps_P=0.1, scheme='bdf2'))\n"
        "b = s.initial_state()\n"
        "for _ in range(3):\n"
        "    b = s.step(b)\n"
        "print(json.dumps({'backend': s.backend, 'r': b.r.tolist(), 'omega': b.omega}))\n"
    )
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["backend"] == "python"
    assert "plain Python" in res.stderr
    np.testing.assert_allclose(np.array(out["r"]), a.r, rtol=0, atol=1e-12)
    assert out["omega"] == pytest.approx(a.omega, rel=1e-9, abs=1e-14)
