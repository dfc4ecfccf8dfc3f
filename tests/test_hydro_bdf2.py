"""The second-order scheme with RPY hydrodynamic interactions (numerics/hydro_bdf2.py, issue 14).

bdf2 (numerics/bdf2.py: the tension in the coupled solve, BDF2 differences, a backward-Euler start)
with the interaction terms of the paper-scheme rpy stepper (numerics/hydro_stepper.py), the mobility
lagged to the extrapolation r* = 2r^k − r^{k−1}, x_p* = 2x_p^k − x_p^{k−1}.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import curve_fit

from elastoquincke import Numerics, Params, resume, simulate
from elastoquincke.numerics.bdf2 import BDF2Stepper
from elastoquincke.numerics.hydro_bdf2 import HydroBDF2Stepper
from elastoquincke.numerics.hydro_stepper import HydroPaperStepper
from elastoquincke.numerics.registry import make_stepper
from hydro_checks import check_compiled_terms_match_reference

PAPER = dict(E=1.5, alpha=0.3)  # Fig. 3 of the paper (Ē = 1.5, α = 0.3)


def _run(stepper, steps, st=None):
    st = stepper.initial_state() if st is None else st
    for _ in range(steps):
        st = stepper.step(st)
    return st


def _vec(st) -> np.ndarray:
    return np.concatenate([st.r.ravel(), [st.omega, st.theta, st.P_Q / 100.0, st.P_3 / 100.0]])


def _state(stepper_cls, n, dt, t_end=4.0, mu=1000.0, eps_P=0.2, **kw):
    p = Params(mu=mu, hydrodynamics="rpy", **PAPER)
    scheme = "paper" if stepper_cls is HydroPaperStepper else "bdf2"
    s = stepper_cls(p, Numerics(n=n, dt=dt, eps_P=eps_P, scheme=scheme), **kw)
    return _run(s, int(round(t_end / dt)))


def test_local_limit_reproduces_bdf2():
    # filament="local", coupling=False: every interaction term is zero, the same linear system as
    # BDF2Stepper (compiled, band solve with threshold pivoting) solved dense by LU: the trajectory
    # agrees to round-off. Observed after 150 steps, N = 51: 3.2e-12 in r, 1.1e-11 in θ, 3.4e-11 in Ω,
    # 7.7e-10 in T — the noise floor of this system: bdf2 itself from r^0 (1 + 1e-15) differs from
    # bdf2 by 3.9e-12, 1.1e-11, 3.5e-11, 7.8e-10. Bounds 10–30× those.
    p = Params(mu=825.0, hydrodynamics="rpy", **PAPER)
    nm = Numerics(n=51, dt=0.025, eps_P=0.1)
    ref = _run(BDF2Stepper(p.replace(hydrodynamics="local"), nm), 150)
    got = _run(HydroBDF2Stepper(p, nm, filament="local", coupling=False), 150)
    assert got.history is not None
    assert np.max(np.abs(got.r - ref.r)) < 1e-10
    assert abs(got.theta - ref.theta) < 3e-10
    assert abs(got.omega - ref.omega) < 1e-9
    assert np.max(np.abs(got.U - ref.U)) < 1e-10
    assert np.max(np.abs(got.history - ref.history)) < 1e-10
    assert np.max(np.abs(got.tension - ref.tension)) < 1e-8


@pytest.mark.parametrize("n", [21, 51])
def test_compiled_interaction_terms_match_the_numpy_reference(n):
    # The compiled pair loop (never forming 𝓜) against the NumPy reference that forms the grand
    # mobility at r* and multiplies, for each combination of terms, at a bent state with history:
    # the same matrix and right-hand side to round-off (observed ≤ 1.2e-18 of max |a|, ≤ 8e-19 of
    # max |b|; bound 1e-14).
    p = Params(mu=825.0, hydrodynamics="rpy", **PAPER)
    nm = Numerics(n=n, dt=0.025, eps_P=0.2)
    st = _run(BDF2Stepper(p.replace(hydrodynamics="local"), nm), 40)
    check_compiled_terms_match_reference(HydroBDF2Stepper, p, nm, st, 1e-14)


def test_second_order_in_dt():
    # Linear regression of log(error of the state at t = 4) on log Δt against Δt = 1.25e-3 (whose own
    # error is 1/64 of the smallest fitted one), μ̄ = 1000 from ε_P = 0.2 (a bent, nonlinear state,
    # where the lagged mobility matters), N = 31, as tests/test_bdf2.py does for bdf2: measured 2.02
    # (errors 1.36e-4, 3.35e-5, 8.27e-6, 2.03e-6).
    dts = np.array([0.08, 0.04, 0.02, 0.01])
    ref = _vec(_state(HydroBDF2Stepper, 31, 1.25e-3))
    errs = np.array([np.max(np.abs(_vec(_state(HydroBDF2Stepper, 31, dt)) - ref)) for dt in dts])
    order = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert order == pytest.approx(2.0, abs=0.15)


def test_converges_to_the_paper_scheme_rpy_limit():
    # Both interacting steppers discretise the same semi-discrete system: the Richardson-extrapolated
    # paper-scheme values (first order: 2 X(Δt/2) − X(Δt)) agree with this scheme at Δt = 5e-3 to the
    # size of the remaining errors (measured 5.7e-7, bound 5e-6; the paper scheme at Δt = 1e-3 alone
    # is 5.0e-5 off).
    a, b = _state(HydroPaperStepper, 31, 2e-3), _state(HydroPaperStepper, 31, 1e-3)
    paper_lim = 2.0 * _vec(b) - _vec(a)
    got = _vec(_state(HydroBDF2Stepper, 31, 5e-3))
    assert np.max(np.abs(got - paper_lim)) < 5e-6
    assert np.max(np.abs(got - _vec(b))) > 3 * np.max(np.abs(got - paper_lim))


def _model(t, a, sigma, omega, phi, b):
    return a * np.exp(sigma * t) * np.cos(omega * t + phi) + b


def test_growth_rate_at_the_default_time_step():
    # σ = σ_r + iσ_i at μ̄ = 600, N = 51 (Ē = 1.5, α = 0.3) from a run at bdf2's default Δt = 0.025
    # (t ≤ 40, Ω fitted on t ∈ [5, 40] by A e^{σt} cos(ωt + φ) + B, as benchmarks/step_cost_hydro.py
    # fits the paper-scheme runs), against the exact value of the interacting model: the step map of
    # stability/interactions.py, Richardson from Δt = 5e-3, 2.5e-3 (sigma_extrapolated): 0.032898 +
    # 0.341488i. Measured: 0.032796 (Δt = 0.025), 0.032826 (0.0125), 0.032673 (0.05), second order; the
    # remaining 7e-5 is the fit's own error (the paper-scheme run fit is 7e-5 below its step map's
    # log λ/Δt, docs/hydrodynamics.md). The paper scheme at its Δt = 5e-3 is 3.6e-4 off (0.03254).
    # Bound 2.5e-4 in σ_r (the fit's error plus the Δt error, 2× margin), 1e-3 in ω.
    p = Params(mu=600.0, hydrodynamics="rpy", **PAPER)
    s = make_stepper(p, Numerics(n=51))
    assert type(s) is HydroBDF2Stepper and s.dt == 0.025
    st, t, om = s.initial_state(), [], []
    for _ in range(1600):
        st = s.step(st)
        t.append(st.t)
        om.append(st.omega)
    t, om = np.array(t), np.array(om)
    keep = t >= 5.0
    tk, ok = t[keep], om[keep]
    scale = np.abs(ok).max()
    c, _ = curve_fit(_model, tk - tk[0], ok / scale, p0=[ok[0] / scale, 0.0, 2 * np.pi / 14.0, 0.0, 0.0],
                     maxfev=20000)
    assert c[1] == pytest.approx(0.032898, abs=2.5e-4)
    assert abs(c[2]) == pytest.approx(0.341488, abs=1e-3)


def test_resume_is_exact(tmp_path):
    # the state carries bdf2's history (r^{k−1}, x_p^{k−1}, P_Q^{k−1}, P_3^{k−1}): a run resumed from its
    # checkpoint equals the uninterrupted run bit for bit
    p = Params(mu=1000.0, hydrodynamics="rpy", **PAPER)
    nm = Numerics(n=21, dt=2e-2, t_end=3.0, save_every=0.1, shape_every=0.5, eps_P=0.05)
    full = simulate(p, nm)
    f = tmp_path / "half.nc"
    simulate(p, nm.replace(t_end=1.5), out=f)
    cont = resume(f, t_end=3.0)
    assert cont.status == "completed"
    for name in ("omega", "theta", "y_p", "z_p", "P_Q", "P_3", "tension_base"):
        np.testing.assert_array_equal(full.dataset[name].values, cont.dataset[name].values)
    np.testing.assert_array_equal(full.dataset.r.values, cont.dataset.r.values)


def test_default_numerics_and_torque_balance():
    # Params(hydrodynamics="rpy") runs with the default Numerics() (bdf2, Δt = 0.025); the torques of
    # the output (torque_hydro = the one that balances the step, the filament's flow included) sum to
    # zero, and the interactions change the motion against bdf2 without them
    p = Params(mu=825.0, hydrodynamics="rpy", **PAPER)
    nm = Numerics(n=21, t_end=4.0, eps_P=0.2)
    res = simulate(p, nm)
    assert res.success and res.model == "full" and "r" in res.dataset
    ds = res.dataset
    total = (ds.torque_elastic + ds.torque_electric + ds.torque_hydro).values[1:]
    assert np.max(np.abs(total)) < 1e-9 * np.max(np.abs(ds.torque_electric.values))
    local = simulate(p.replace(hydrodynamics="local"), nm).dataset
    assert np.max(np.abs(ds.omega.values - local.omega.values)) > 1e-2 * np.max(np.abs(local.omega.values))


def test_thresholds_seed_for_bdf2_runs_is_the_continuous_time_onset():
    # thresholds with interactions and the default scheme: μ̄_cri1 is seeded by the continuous-time
    # onset (root of Re σ_BE of the interacting step map at Δt = 5e-3), not by the paper scheme's own
    # onset at its Δt (565.666 at N = 21, tests/test_hydro_cli.py): the Δt → 0 value at N = 21 is
    # 565.197 (critical --model exact, tests/test_hydro_cli.py); measured 565.1991 (Brent tolerance 1e-5).
    from elastoquincke.thresholds import threshold_seeds

    values, sources = threshold_seeds({"E": 1.5, "alpha": 0.3, "n": 21, "hydrodynamics": "rpy"})
    assert values["mu_cri1"] == pytest.approx(565.197, rel=2e-5)
    assert "continuous-time" in sources["mu_cri1"]


@pytest.mark.slow
def test_limit_cycle_at_the_default_time_step():
    # The saturated oscillation at μ̄ = 825, N = 51 (Ē = 1.5, α = 0.3) from a decided run at Δt = 0.025
    # (and 0.05: stable, ten times the paper scheme's β_p·Δt limit), summarised by analysis.summarize as
    # benchmarks/hydro_numbers.py does, against this scheme's Δt-converged values (Richardson from
    # Δt = 0.0125, 0.00625, benchmarks/hydro_bdf2.py runs): amplitude 0.419555, period 31.332 (the
    # paper-scheme value at Δt = 5e-3: 0.419, docs/hydrodynamics.md). Measured at 0.025: −0.045 % and
    # +0.070 %; at 0.05: −0.18 %, +0.28 %. Bounds 1e-3 and 1.5e-3 relative (about 2× the measured).
    from elastoquincke.analysis import summarize

    p = Params(mu=825.0, hydrodynamics="rpy", **PAPER)
    got = {}
    for dt in (0.05, 0.025):
        res = simulate(p, Numerics(n=51, dt=dt, t_end=2000.0, save_every=0.1, shape_every=10.0,
                                   stop="decided"))
        s = summarize(res.dataset)
        assert s["regime"] == "oscillating"
        got[dt] = (s["omega_amplitude"] / 0.419555 - 1.0, s["period"] / 31.332 - 1.0)
    assert abs(got[0.025][0]) < 1e-3 and abs(got[0.025][1]) < 1.5e-3
    assert abs(got[0.05][0]) > abs(got[0.025][0]) and abs(got[0.05][1]) > abs(got[0.025][1])
