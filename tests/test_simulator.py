"""Physics and numerics of the coupled particle–filament simulator (paper §2–3, Appendix A).

Tests of properties of the paper's scheme (first order in Δt, the β_p·Δt collapse, pinned values)
use ``scheme="paper"``; the physics tests run with the default scheme.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from elastoquincke import Numerics, Params, simulate
from elastoquincke.numerics.stepper import make_stepper
from reference import E_CRI_ROD_ALPHA03

E, ALPHA = 1.5, 0.3


def _peaks(t, x):
    i = np.nonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]))[0] + 1
    return t[i], x[i]


def _growth_rate(ds, t0, t1):
    """Log-linear fit of the local peaks of Ω in [t0, t1] (the paper's Fig. 4a inset)."""
    tp, op = _peaks(ds.t.values, ds.omega.values)
    sel = (tp >= t0) & (tp <= t1)
    slope, _ = np.polyfit(tp[sel], np.log(op[sel]), 1)
    return slope, np.mean(np.diff(tp[sel]))


# ---- the lone Quincke sphere ---------------------------------------------------------------------


def _lone_rate(dt):
    p = Params(E=E, mu=635, alpha=ALPHA, filament=False)
    r = simulate(p, Numerics(dt=dt, t_end=60, save_every=0.5, scheme="paper"))
    return abs(float(r.dataset.omega.values[-1])), p.quincke_rate


def test_lone_particle_spins_at_quincke_rate():
    omega, exact = _lone_rate(2.5e-3)
    # Appendix C, eq. non_omega_QR: Ē = 1.5 → κ√(Ē²−1) = 0.787; backward Euler is O(Δt): at
    # Δt = 2.5e-3 the measured error is 9e-4 relative, so 2e-3 relative is the tolerance.
    assert exact == pytest.approx(0.7873, abs=1e-4)
    assert omega == pytest.approx(exact, rel=2e-3)


def test_lone_particle_first_order_in_dt():
    dts = np.array([1e-2, 5e-3, 2.5e-3])
    errs = np.array([abs(_lone_rate(dt)[0] - _lone_rate(dt)[1]) for dt in dts])
    order = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    # Appendix A: backward Euler with the small-angle linearisation eq. theta_small is first order.
    assert order == pytest.approx(1.0, abs=0.1)


# ---- rigid limit (small mu): the rigid-rod threshold of Appendix C ----------------------------------


@pytest.mark.parametrize("field, spins", [(1.7, False), (2.0, True)])
def test_rigid_limit_threshold(field, spins):
    r = simulate(Params(E=field, mu=1.0, alpha=ALPHA), Numerics(n=31, dt=5e-3, t_end=150, eps_P=1e-2))
    om = r.dataset.omega.values
    assert r.status == "completed"
    if spins:
        # Appendix C table: α = 0.3 → Ē_cri^rod = 1.803 < 2.0, so the stiff object spins; the rigid-rod
        # rate κ√(Ē²/(1+F) − 1) = 0.338 (1+F = 1.803²); 1% allows the N = 31 / Δt = 5e-3 error.
        rod_rate = Params(E=field, mu=1, alpha=ALPHA).kappa * math.sqrt(field**2 / E_CRI_ROD_ALPHA03**2 - 1.0)
        assert abs(om[-1]) == pytest.approx(rod_rate, rel=1e-2)
        assert np.std(om[-200:]) < 1e-6 * abs(om[-1])  # steady
    else:
        # Ē = 1.7 < 1.803: stationary, the initial kick decays by orders of magnitude
        assert abs(om[-1]) < 1e-3 * np.max(np.abs(om))


# ---- the three regimes at Ē = 1.5, α = 0.3 (§3) -----------------------------------------------------


def test_mu600_decays_mu635_grows():
    rates = {}
    for mu in (600.0, 635.0):
        r = simulate(Params(E=E, mu=mu, alpha=ALPHA), Numerics(n=101, dt=5e-3, t_end=200))
        rates[mu] = _growth_rate(r.dataset, 15, 200)
    # §3 / Fig. 6b: μ̄_cri1 lies between 600 and 635, so μ̄ = 600 decays and μ̄ = 635 grows, both in an
    # oscillatory way (period ≈ 18.7 measured at N = 201; Fig. 4a).
    assert rates[600.0][0] < -1e-3
    assert rates[635.0][0] > 1e-3
    assert rates[635.0][1] == pytest.approx(18.7, rel=0.03)


def test_mu2000_spins_steadily():
    r = simulate(Params(E=E, mu=2000, alpha=ALPHA), Numerics(n=101, dt=5e-3, t_end=160, scheme="paper"))
    om = r.dataset.omega.values
    # §3: μ̄ = 2000 spins steadily with Ω "around −0.6" (the sign depends on the initial kick). We get
    # |Ω| = 0.530 at N = 101, 0.5386 at N = 201, 0.5404 at N = 401 (Δt = 5e-3), i.e. ≈ 0.541 converged:
    # about 10% below the paper's rounded "around 0.6". The test pins our N = 101 value to 1e-3.
    assert abs(om[-1]) == pytest.approx(0.5303, abs=1e-3)
    assert np.ptp(om[-400:]) < 1e-5  # steady spinning


@pytest.mark.slow
def test_mu635_saturates_at_amplitude_0p1():
    r = simulate(Params(E=E, mu=635, alpha=ALPHA), Numerics(n=201, dt=5e-3, t_end=2000))
    om = r.dataset.omega.values[-4000:]
    amp = 0.5 * np.ptp(om)
    # §3: μ̄ = 635 "reaches a time-periodic state with a constant amplitude of approximately 0.1"
    assert amp == pytest.approx(0.1, rel=0.3)


# ---- conservation ---------------------------------------------------------------------------------


def test_torque_balance_to_solver_precision():
    r = simulate(Params(E=E, mu=1000, alpha=ALPHA), Numerics(n=51, dt=5e-3, t_end=20, eps_P=0.1))
    ds = r.dataset
    total = ds.torque_elastic + ds.torque_electric + ds.torque_hydro
    scale = np.max(np.abs(ds.torque_electric.values))
    # Fig. 9: elastic + electric + hydrodynamic = 0; the discrete balance eq. num_torque_free_dis is
    # one row of the linear solve, so it holds to round-off (1e-10 of the torque scale).
    assert np.max(np.abs(total.values)) < 1e-10 * scale


def _inextensibility(n):
    # spin-up at μ̄ = 2000: the filament bends strongly (the largest error is near t ≈ 25)
    r = simulate(Params(E=E, mu=2000, alpha=ALPHA), Numerics(n=n, dt=5e-3, t_end=30, eps_P=0.1))
    assert r.status == "completed"
    return float(np.max(r.dataset.inextensibility_error.values))


def test_inextensibility_small_and_falling_with_n():
    ns = np.array([41, 81, 161])
    errs = np.array([_inextensibility(n) for n in ns])
    order = -np.polyfit(np.log(ns - 1), np.log(errs), 1)[0]
    # eq. fila_T with the penalty β_p keeps |r_s| = 1 up to the discretisation error of the
    # second-order stencils: measured 0.038 (N = 51), 0.0127 (N = 101) at this strongly bent state, so
    # below 1% at N = 161 and falling like h^2 (order within 0.5 of 2).
    assert errs[-1] < 1e-2
    assert order == pytest.approx(2.0, abs=0.5)


# ---- convergence order ----------------------------------------------------------------------------


def _state_at(n, dt, t_end=4.0):
    p = Params(E=E, mu=1000, alpha=ALPHA)
    stepper = make_stepper(p, Numerics(n=n, dt=dt, t_end=t_end, eps_P=0.2, scheme="paper"))
    st = stepper.initial_state()
    for _ in range(int(round(t_end / dt))):
        st = stepper.step(st)
    return st


def _observed_order(values, ratio=2.0):
    """Order p from successive differences of a sequence refined by ``ratio`` each time:
    |v_k − v_{k+1}| ∝ step_k^p, fitted by least squares (needs no exact reference)."""
    diffs = np.abs(np.diff(values))
    k = np.arange(diffs.size)
    return -np.polyfit(k * np.log(ratio), np.log(diffs), 1)[0]


def test_first_order_in_dt():
    omegas = [_state_at(31, dt).omega for dt in (4e-3, 2e-3, 1e-3, 5e-4)]
    # Appendix A: backward Euler with lagged tension is first order in Δt.
    assert _observed_order(omegas) == pytest.approx(1.0, abs=0.1)


def test_second_order_in_n():
    omegas = [_state_at(n, 1e-3).omega for n in (21, 41, 81, 161)]
    # fd.Grid: second-order stencils everywhere, so the error falls like h² (h halves each time).
    assert _observed_order(omegas) == pytest.approx(2.0, abs=0.25)


# ---- failure is reported, not hidden ----------------------------------------------------------------


def test_collapse_is_reported_and_data_kept():
    r = simulate(Params(E=E, mu=635, alpha=ALPHA), Numerics(n=51, dt=1e-2, t_end=20, scheme="paper"))
    # Known hazard (issue): β_p·Δt = 1 collapses the lagged-tension scheme.
    assert r.status == "blown_up"
    assert "beta_p*dt" in r.message and "reduce dt" in r.message
    ds = r.dataset
    assert ds.t.size > 1 and np.all(np.isfinite(ds.omega.values))
    assert np.all(ds.inextensibility_error.values <= 0.05)


@pytest.mark.slow
def test_mu825_swims_near_the_papers_optimum():
    r = simulate(Params(E=E, mu=825, alpha=ALPHA), Numerics(n=101, dt=5e-3, t_end=500, eps_P=0.05))
    s = r.summary()
    # Fig. 7b: the swimming speed peaks at 𝒰_opt ≈ 6e-3 near μ̄_opt ≈ 825 (Ē = 1.5). Measured here
    # (N = 101): oscillating, Ω amplitude 0.324, period 29.6, 𝒰 = 5.64e-3; 20% allows the N = 101 error
    # and the reading of the paper's figure.
    assert s["regime"] == "oscillating"
    assert s["swim_speed"] == pytest.approx(6e-3, rel=0.2)


# ---- the run loop: many steps per call between saved samples (advance) --------------------------------


class _NoAdvance:
    """The same stepper seen without ``advance``: the run falls back to ``step`` in a plain loop."""

    def __init__(self, inner):
        self._inner = inner

    def __getattr__(self, name):
        if name == "advance":
            raise AttributeError(name)
        return getattr(self._inner, name)


def _run_with(monkeypatch, wrap, params, numerics):
    import elastoquincke.simulation as sim

    real = sim.make_stepper
    monkeypatch.setattr(sim, "make_stepper", lambda p, n: wrap(real(p, n)))
    try:
        return simulate(params, numerics)
    finally:
        monkeypatch.setattr(sim, "make_stepper", real)


@pytest.mark.parametrize("scheme", ["bdf2", "paper"])
def test_advance_and_the_plain_loop_give_identical_runs(monkeypatch, scheme):
    # save_every = 10 steps, shape_every = 50, t_end not on the save grid (the last chunk is shorter)
    p = Params(E=E, mu=825, alpha=ALPHA)
    num = Numerics(n=41, dt=5e-3, t_end=1.2375, save_every=0.05, shape_every=0.25, scheme=scheme)
    calls = []

    def counting(stepper):
        assert hasattr(stepper, "advance"), "the compiled steppers take many steps per call"
        real = stepper.advance

        def advance(st, n):
            calls.append(n)
            return real(st, n)

        stepper.advance = advance
        return stepper

    a = _run_with(monkeypatch, counting, p, num)
    b = _run_with(monkeypatch, _NoAdvance, p, num)
    assert a.status == b.status == "completed"
    assert calls[:3] == [10, 10, 10] and sum(calls) == num.n_steps
    for name in a.dataset.variables:
        # bit for bit: advance takes the same steps in compiled code (no tolerance)
        np.testing.assert_array_equal(a.dataset[name].values, b.dataset[name].values, err_msg=name)
    for key in ("r", "tension", "x_p", "U", "history"):
        x, y = getattr(a.state, key), getattr(b.state, key)
        assert (x is None and y is None) or np.array_equal(x, y), key
    assert (a.state.t, a.state.theta, a.state.omega) == (b.state.t, b.state.theta, b.state.omega)


class _NaNAfter:
    """A stepper whose Ω becomes NaN from step ``k`` on; ``advance`` (optional) follows the compiled
    steppers' contract: stop after the first non-finite step and return it with the steps taken."""

    def __init__(self, inner, k, with_advance):
        self._inner, self._k = inner, k
        if with_advance:
            self.advance = self._advance

    def __getattr__(self, name):
        if name == "advance":  # only the one set in __init__, never the inner stepper's
            raise AttributeError(name)
        return getattr(self._inner, name)

    def step(self, st):
        new = self._inner.step(st)
        if new.step >= self._k:
            new.omega = math.nan
        return new

    def _advance(self, st, n):
        done = 0
        while done < n:
            st, done = self.step(st), done + 1
            if not math.isfinite(st.omega):
                break
        return st, done


@pytest.mark.parametrize("with_advance", [True, False])
def test_non_finite_step_is_reported_at_its_own_time(monkeypatch, with_advance):
    p = Params(E=E, mu=825, alpha=ALPHA)
    num = Numerics(n=21, dt=5e-3, t_end=1.0, save_every=0.05, shape_every=0.25)
    r = _run_with(monkeypatch, lambda s: _NaNAfter(s, 37, with_advance), p, num)
    assert r.status == "blown_up"
    assert "blow-up at t = 0.185:" in r.message  # step 37, between the samples at steps 30 and 40
    np.testing.assert_allclose(r.dataset.t.values, np.arange(4) * 0.05, rtol=0, atol=1e-12)
    assert r.state.step == 30
