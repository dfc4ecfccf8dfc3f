"""The lone Quincke sphere (``Params(filament=False)``) honours the time scheme (issue 11, item 6).

Equations: eqs. non-theta and num_PQ3 without filament; the steady spin rate is |Ω| = κ√(Ē²−1)
(eq. non_omega_QR, :func:`elastoquincke.theory.quincke.quincke_rate`). ``scheme="paper"`` is the
Appendix A step (backward Euler, first order), ``scheme="bdf2"`` the second-order BDF step of
``numerics/particle.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from elastoquincke import Numerics, Params, resume, simulate
from elastoquincke.numerics.particle import ParticleStepper
from elastoquincke.numerics.registry import make_stepper
from elastoquincke.physics import quincke
from elastoquincke.theory.quincke import quincke_rate

P = Params(E=1.5, mu=635, alpha=0.3, filament=False)
EPS_P = 1e-3
DTS = np.array([2e-2, 1e-2, 5e-3])


def _omega(scheme: str, dt: float, t_end: float) -> float:
    s = make_stepper(P, Numerics(dt=dt, t_end=t_end, eps_P=EPS_P, scheme=scheme))
    st = s.initial_state()
    for _ in range(int(round(t_end / dt))):
        st = s.step(st)
    return st.omega


def _reference_omega(t_end: float) -> float:
    """Ω(t_end) of the same ODEs (eq. non-theta: ηΩ = Ē(cos θ P_Q − sin θ P_3); eq. num_PQ3 in
    continuous time: Ṗ_Q = −κ(P_Q + κηĒ sin θ), Ṗ_3 = −κ(P_3 + κηĒ cos θ); θ̇ = Ω), integrated by
    DOP853 at rtol 1e-13 — far below the smallest scheme error tested here (1.6e-5)."""
    k, eta, E = P.kappa, P.eta, P.E

    def rhs(t, y):
        th, pq, p3 = y
        om = E * (math.cos(th) * pq - math.sin(th) * p3) / eta
        return [om, -k * (pq + k * eta * E * math.sin(th)), -k * (p3 + k * eta * E * math.cos(th))]

    pq0, p30 = quincke.initial_dipole(P, 0.0, EPS_P)
    sol = solve_ivp(rhs, (0.0, t_end), [0.0, pq0, p30], method="DOP853", rtol=1e-13, atol=1e-14)
    th, pq, p3 = sol.y[:, -1]
    return E * (math.cos(th) * pq - math.sin(th) * p3) / eta


def _order(errs: np.ndarray) -> float:
    return float(np.polyfit(np.log(DTS), np.log(np.abs(errs)), 1)[0])


@pytest.mark.parametrize("scheme, order", [("paper", 1.0), ("bdf2", 2.0)])
def test_spin_up_converges_at_the_order_of_the_scheme(scheme, order):
    # Ω at t = 20, during the spin-up (Ω overshoots the steady rate), against the ODE reference;
    # measured errors: paper -6.0e-3, -3.1e-3, -1.6e-3; bdf2 2.5e-4, 6.3e-5, 1.6e-5 for the three Δt.
    # Tolerance on the fitted order: 0.15 (measured 0.96 and 1.99).
    ref = _reference_omega(20.0)
    errs = np.array([_omega(scheme, dt, 20.0) - ref for dt in DTS])
    assert _order(errs) == pytest.approx(order, abs=0.15)


@pytest.mark.parametrize("scheme, order", [("paper", 1.0), ("bdf2", 2.0)])
def test_steady_spin_rate_converges_at_the_order_of_the_scheme(scheme, order):
    # |Ω(t = 60)| (steady) against κ√(Ē²−1) of eq. non_omega_QR; measured errors: paper -5.4e-3,
    # -2.7e-3, -1.4e-3; bdf2 -7.2e-6, -1.7e-6, -4.0e-7 (fitted orders 0.99, 2.08). Tolerance: 0.15.
    exact = quincke_rate(P.E, P.kappa)
    errs = np.array([abs(_omega(scheme, dt, 60.0)) - exact for dt in DTS])
    assert _order(errs) == pytest.approx(order, abs=0.15)
    if scheme == "bdf2":  # second order also in size: 1e-5 relative at Δt = 5e-3 (measured 5e-7)
        assert abs(errs[-1]) < 1e-5 * exact


def test_paper_step_is_the_appendix_a_step():
    # The first-order step by hand (backward Euler for eq. num_PQ3 with sin/cos θ^{k+1} linearised
    # about θ^k, torque balance eq. non-theta at θ̌ = 2θ^k − θ^{k−1}); the stepper must give it exactly.
    dt = 1e-2
    s = ParticleStepper(P, Numerics(dt=dt, t_end=1.0, eps_P=0.1, scheme="paper"))
    st = s.step(s.initial_state())
    new = s.step(st)
    k, eta, E = P.kappa, P.eta, P.E
    g = k * k * eta * E
    th, thc = st.theta, 2 * st.theta - st.theta_prev
    A = np.array([[g * dt * dt * math.cos(th), 1 + k * dt, 0], [-g * dt * dt * math.sin(th), 0, 1 + k * dt],
                  [eta, -E * math.cos(thc), E * math.sin(thc)]])
    b = np.array([st.P_Q - g * dt * math.sin(th), st.P_3 - g * dt * math.cos(th), 0])
    om, pq, p3 = np.linalg.solve(A, b)
    assert new.omega == pytest.approx(om, rel=1e-14)
    assert new.P_Q == pytest.approx(pq, rel=1e-14) and new.P_3 == pytest.approx(p3, rel=1e-14)
    assert new.theta == pytest.approx(th + dt * om, rel=1e-14)
    assert new.history is None


def test_bdf2_first_step_is_the_paper_step_then_history_is_kept():
    nm = Numerics(dt=1e-2, t_end=1.0, eps_P=0.1, scheme="bdf2")
    b, p = ParticleStepper(P, nm), ParticleStepper(P, nm.replace(scheme="paper"))
    s0 = b.initial_state()
    b1, p1 = b.step(s0), p.step(s0)
    assert (b1.omega, b1.theta, b1.P_Q, b1.P_3) == (p1.omega, p1.theta, p1.P_Q, p1.P_3)
    np.testing.assert_array_equal(b1.history, [s0.P_Q, s0.P_3])
    b2 = b.step(b1)
    assert b2.omega != p.step(p1).omega  # the second step is BDF2, not backward Euler


def test_bdf2_lone_sphere_resumes_bit_for_bit(tmp_path):
    nm = Numerics(dt=1e-2, t_end=6.0, save_every=0.5, eps_P=0.1, scheme="bdf2")
    full = simulate(P, nm)
    f = tmp_path / "half.nc"
    simulate(P, nm.replace(t_end=3.0), out=f)
    cont = resume(f, t_end=6.0)
    assert cont.status == "completed"
    assert full.dataset.attrs["scheme"] == "bdf2"
    for name in ("omega", "theta", "P_Q", "P_3"):
        np.testing.assert_array_equal(full.dataset[name].values, cont.dataset[name].values)
