"""Exact linear stability with hydrodynamic interactions (elastoquincke.stability.interactions): the
linearised step of the interacting stepper about the stationary state, against the local model's
exact stability (interactions off), against the simulator's own growth fits (interactions on), and
its convergence in dt."""

import math

import numpy as np
import pytest

from elastoquincke.errors import ParameterError
from elastoquincke.params import Params
from elastoquincke.stability import interactions, linear

P600 = Params(E=1.5, mu=600.0, alpha=0.3, hydrodynamics="rpy")
OFF = {"filament": "local", "coupling": False}


def test_interactions_off_gives_the_local_exact_sigma_at_second_order_in_dt():
    """With every interaction term off the stepper is the paper's scheme; its step map's sigma_BE
    equals the DAE eigenvalue of stability.linear up to O(dt^2) (stability/stepmap.py docstring,
    tests/test_stability_linear.py). Measured at N = 21: |error| 4.8e-6 (dt = 5e-3; 1.0e-7 in sigma_r)
    and 1.2e-6 (2.5e-3), ratio 4.00."""
    n = 21
    exact, _ = linear.leading_eigenvalue(Params(E=1.5, mu=600.0, alpha=0.3), n)
    errs = []
    for dt in (5e-3, 2.5e-3):
        s = interactions.step_spectrum(P600, n, dt, **OFF)
        assert (s.filament, s.coupling) == ("local", False)
        errs.append(abs(s.sigma - exact))
    assert errs[0] < 1e-5
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.1)  # second order in dt


def test_neutral_modes_are_removed_by_eigenvector():
    """Translations along e_y, e_z and the rigid rotation are symmetries of the interacting step (the
    RPY tensor depends on relative positions only): three eigenvalues 1 (to the difference step's
    accuracy, 1e-6 here) whose eigenvectors lie in the exact null space (cosine 1 to 1e-6)."""
    s = interactions.step_spectrum(P600, 21, 5e-3)
    assert np.all(np.abs(s.neutral - 1.0) < 1e-6)
    assert s.neutral_alignment > 1.0 - 1e-6
    # the leading slow mode is the Hopf pair (sigma_i ~ 0.32 at N = 21), not a neutral one
    assert s.sigma_i > 0.3


def test_sigma_converges_at_second_order_in_dt_with_interactions():
    """sigma_BE of the interacting step map at dt = 1e-2, 5e-3, 2.5e-3 (N = 21): successive differences
    5.4e-6, 1.3e-6 in sigma_r, ratio 4.00 (measured; the mobility is lagged, but it multiplies forces
    that vanish at the stationary state, so the linearisation is that of the implicit step)."""
    s = [interactions.step_spectrum(P600, 21, dt).sigma for dt in (1e-2, 5e-3, 2.5e-3)]
    ratio = (s[0] - s[1]) / (s[1] - s[2])
    assert abs(ratio - 4.0) < 0.2
    rich = interactions.sigma_extrapolated(P600, 21, 5e-3)
    assert rich["sigma_dt"] == s[1] and rich["sigma_dt2"] == s[2]
    assert abs(rich["sigma"] - s[2]) < abs(s[1] - s[2])


def test_step_map_rate_matches_the_simulated_growth_rate():
    """log(lambda)/dt is what a run at dt measures. Source: docs/hydrodynamics.md, growth fits of
    HydroPaperStepper runs (N = 51, dt = 5e-3, fit on t in [5, 40]): sigma = -0.0228 (mu = 500),
    +0.0325 (600), omega = 0.374 / 0.341. Measured here -0.02257 / +0.03261, omega 0.3743 / 0.3415;
    tolerance 1e-3 in sigma (the fits' last digit and their transient) and 0.5 % in omega."""
    for mu, fit_s, fit_w in ((500.0, -0.0228, 0.374), (600.0, 0.0325, 0.341)):
        s = interactions.step_spectrum(P600.replace(mu=mu), 51, 5e-3)
        assert abs(s.sigma_log.real - fit_s) < 1e-3
        assert abs(s.sigma_log.imag) == pytest.approx(fit_w, rel=5e-3)


def test_critical_mu_with_interactions_off_is_the_local_exact_value():
    """interactions.critical_mu1 with the terms off against linear.critical_mu1 (the local model's
    exact DAE stability), N = 21: 633.41228 vs 633.41238 measured; tolerance 2e-5 relative (the
    root tolerance 1e-5 of both Brent searches)."""
    info = {}
    mu = interactions.critical_mu1(1.5, 0.3, 21, info=info, **OFF)
    assert mu == pytest.approx(linear.critical_mu1(1.5, 0.3, 21), rel=2e-5)
    # the simulator's own onset at dt (|lambda| = 1) lies above the continuous-time one: Re log(lambda)
    # /dt = sigma_r - sigma_i^2 dt/2 + ..., i.e. +0.68 at N = 21 (sigma_i 0.337, d sigma_r/d mu ~ 4e-4)
    assert 0.3 < info["mu_sim_dt"] - mu < 1.2
    assert info["sigma_i"] > 0.3


def test_interacting_exact_stability_refuses_other_models():
    with pytest.raises(ParameterError, match="planar"):
        interactions.step_spectrum(P600.replace(motion="3d"), 21)


@pytest.mark.slow
def test_spurious_eigenvalues_are_rejected_at_n101():
    """At N = 101 the difference Jacobian has a spurious real eigenvalue 1.74 (|log| < 1: without the
    check against a second difference step it would be 'leading', sigma_BE = 85). With the check the
    leading mode is the Hopf pair: sigma = 0.01026 + 0.3604i at mu = 550 (measured; the N = 101 growth
    fit of docs/hydrodynamics.md gives +0.0098 for log(lambda)/dt, tolerance 1e-3)."""
    s = interactions.step_spectrum(P600.replace(mu=550.0), 101, 5e-3)
    assert s.sigma_i == pytest.approx(0.3604, abs=2e-3)
    assert abs(s.sigma_log.real - 0.0098) < 1e-3
    assert all(abs(math.log(abs(z))) < 1e-2 for z in s.slow[:2])
