"""The one result type (elastoquincke.result.Result) and its one summary per model (issue 10).

Real runs here are short (N = 51, t ≤ 300, a few seconds each); the synthetic datasets have known
answers.
"""

import dataclasses
import math

import numpy as np
import pytest
import xarray as xr

from elastoquincke import Numerics, Params, Result, simulate, simulate_minimal
from elastoquincke.analysis import (
    SUMMARISERS,
    classify,
    fit_growth_rate_between,
    parabola_vertex,
    summarize,
    summarize_minimal,
    summarize_planar,
)
from reference import OMEGA_QR_E15 as OMEGA_QR
from reference import SIGMA_R_MU600_N51


def _ds(t, model="full", **series):
    return xr.Dataset({k: ("t", np.asarray(v, float)) for k, v in series.items()}, coords={"t": t},
                      attrs={"model": model, "E": 1.5, "kappa": 0.704, "status": "completed",
                             "message": "reached t_end", "t_end": float(t[-1])})


# ---- Result ------------------------------------------------------------------------------------
def test_result_is_frozen_and_checks_its_status():
    t = np.arange(0.0, 10.0, 0.1)
    r = Result(_ds(t, omega=np.zeros_like(t)), "completed", "reached t_end = 10")
    assert r.success and r.model == "full"
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.status = "blown_up"  # type: ignore[misc]
    with pytest.raises(ValueError, match="status must be one of completed, blown_up, interrupted"):
        Result(r.dataset, "finished", "")
    assert "status='completed'" in repr(r) and "model='full'" in repr(r)


def test_result_summary_uses_the_results_status():
    t = np.arange(0.0, 600.0, 0.05)
    om = 1e-3 * np.exp(-0.05 * t) * np.sin(1.3 * t)
    r = Result(_ds(t, omega=om), "interrupted", "stopped by SIGTERM at t = 599.95")
    s = r.summary()
    assert s["status"] == "interrupted" and s["regime"] == "undecided"
    assert s["reason"] == "run interrupted: stopped by SIGTERM at t = 599.95"
    assert r.dataset.attrs["status"] == "completed"  # the dataset itself is left alone


def test_summary_dispatches_on_the_model_attribute():
    assert SUMMARISERS["full"] is summarize_planar and SUMMARISERS["particle"] is summarize_planar
    assert SUMMARISERS["minimal"] is summarize_minimal
    t = np.arange(0.0, 300.0, 0.05)
    om, om1 = -0.6 * np.tanh(t / 20), 0.01 * np.exp(-t / 10)
    full = summarize(_ds(t, omega=om, omega1=om1))
    mini = summarize(_ds(t, "minimal", omega=om, omega1=om1))
    assert "omega_magnitude" not in full
    # minimal: Ω^mag of Fig. 16a = max |Ω| over the last 10 %; tanh(13.5) = 1 - 4e-12
    assert mini["omega_magnitude"] == pytest.approx(0.6, rel=1e-10)
    assert mini["omega1_magnitude"] == pytest.approx(0.01 * math.exp(-27.0), rel=1e-12)
    assert {k: v for k, v in mini.items() if not k.endswith("_magnitude")} == {**full, "model": "minimal"}
    with pytest.raises(ValueError, match="no summary for model 'three-d'"):
        summarize(_ds(t, "three-d", omega=om))


def test_summary_of_a_prescribed_run():
    sig = 0.4
    t = np.arange(0.0, 100.0, 0.01)
    ds = _ds(t, "prescribed", theta=0.1 * np.sin(sig * t), F_z=2.0 * np.sin(sig * t + 0.3) + 0.1,
             inextensibility_error=1e-5 * (1 + np.sin(t) ** 2))
    ds.attrs["sigma_i"] = sig
    s = summarize(ds)
    # over the last whole period 2π/σ_i; sampled extremes within (σ_i h)²/2 = 8e-6 relative
    assert s["F_z_amplitude"] == pytest.approx(2.0, rel=1e-5)
    assert s["F_z_mean"] == pytest.approx(0.1, abs=1e-6)  # trapezoid over a period, O(h^2)
    assert s["theta_amplitude"] == pytest.approx(0.1, rel=1e-5)
    assert s["max_inextensibility_error"] == pytest.approx(2e-5, rel=1e-6)
    assert s["status"] == "completed" and s["model"] == "prescribed"


# ---- planar runs ---------------------------------------------------------------------------------
def test_lone_sphere_spins_at_the_quincke_rate():
    r = simulate(Params(E=1.5, mu=600, alpha=0.3, filament=False), Numerics(dt=5e-3, t_end=100))
    assert isinstance(r, Result) and r.model == "particle"
    s = r.summary()
    assert s == summarize(r.dataset)
    assert s["regime"] == "spinning", s["reason"]
    # Ω_QR = κ √(Ē² - 1) (eq. non_omega_QR); measured 5e-7 below it (backward Euler, dt = 5e-3)
    assert s["omega_amplitude"] == pytest.approx(OMEGA_QR, rel=1e-5)


def test_decaying_run_at_mu600_is_stationary_with_its_rate():
    """Issue 10 bug: μ̄ = 600, Ē = 1.5, α = 0.3 to t = 300 was 'undecided: still decaying: run
    longer' although σ_r is fitted cleanly. Measured (N = 51): σ_r = -0.01114 ± 1e-9 over
    t = 17.8 … 291 (3.0 e-folds); last-window |Ω| 1.4e-2 of its maximum (N = 201: -0.01048)."""
    r = simulate(Params(E=1.5, mu=600, alpha=0.3), Numerics(n=51, t_end=300))
    s = r.summary()
    assert s["regime"] == "stationary", s["reason"]
    assert s["reason"].startswith("decaying: growth rate -0.0111")
    # the fit is clean (stderr 1e-9); 1e-3 allows for round-off in the fit window only
    assert s["growth_rate"] == pytest.approx(SIGMA_R_MU600_N51, rel=1e-3)
    assert s["growth_rate_stderr"] < 1e-6


def test_clean_decay_that_has_not_fallen_100_fold_is_stationary():
    # fails before the fix: e^{-0.0105·270} = 0.06 > 1e-2 was required of the last window
    t = np.arange(0.0, 300.0, 0.05)
    c = classify(t, 2e-4 * np.exp(-0.0105 * t) * np.sin(1.3 * t), quincke_rate=OMEGA_QR, kappa=0.704)
    assert c.regime == "stationary" and c.reason.startswith("decaying: growth rate -0.0105"), c.reason


def test_decay_towards_a_nonzero_constant_is_not_stationary():
    t = np.arange(0.0, 300.0, 0.05)
    c = classify(t, -0.6 + 0.1 * np.exp(-0.0105 * t) * np.sin(1.3 * t), quincke_rate=OMEGA_QR)
    assert c.regime == "undecided" and "run longer" in c.reason, c.reason


# ---- the minimal model ---------------------------------------------------------------------------
def test_minimal_run_has_one_summary():
    r = simulate_minimal(Params(E=1.5, mu=5000.0, alpha=0.3), t_end=1500.0, save_every=0.1)
    s = r.summary()
    assert s == summarize(r.dataset) == summarize_minimal(r.dataset)
    # μ̆ = 5000 > μ̆_cri2: spinning (§5.3, Fig. 16a); Ω^mag is |Ω| there
    assert s["regime"] == "spinning", s["reason"]
    assert s["omega_magnitude"] == pytest.approx(s["omega_amplitude"], rel=1e-9)


# ---- the shared fits -------------------------------------------------------------------------------
def test_fit_growth_rate_between_on_a_damped_sine():
    t = np.arange(0.0, 200.0, 0.05)
    x = np.exp(-0.02 * t) * np.cos(0.9 * t + 0.4)
    g = fit_growth_rate_between(t, x, 10.0, 150.0)
    # the maxima of e^{σt} cos(ωt) are equally spaced (2π/ω) with ratio e^{2πσ/ω}: exact rate and
    # frequency up to the parabola refinement, O(h^3) in value
    assert g.method == "peaks" and g.n_points == 20
    assert g.rate == pytest.approx(-0.02, rel=1e-6)
    assert g.frequency == pytest.approx(0.9, rel=1e-6)
    assert 10.0 <= g.t_start and g.t_end <= 150.0
    few = fit_growth_rate_between(t, x, 10.0, 15.0)
    assert math.isnan(few.rate) and few.n_points == 1 and "only 1 peaks" in few.reason


def test_parabola_vertex_is_exact_for_a_parabola():
    x = np.array([0.0, 0.7, 1.9])
    y = 3.0 - 2.0 * (x - 0.8) ** 2
    xv, yv = parabola_vertex(x, y, 1)
    assert float(xv) == pytest.approx(0.8, rel=1e-13) and float(yv) == pytest.approx(3.0, rel=1e-13)
