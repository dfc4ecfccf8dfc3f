"""Regime classification (elastoquincke.analysis.classify) on synthetic Ω(t) with known regimes."""

import math

import numpy as np
import pytest

from elastoquincke.analysis import REGIMES, classify
from reference import OMEGA_QR_E15 as OMEGA_QR


def stuart_landau(t, sigma=0.05, omega=1.0, beta=0.5, r0=1e-4, mean=0.0):
    """Re z of dz/dt = (sigma + i omega) z - (1 + i beta)|z|^2 z, z(0) = r0, in closed form
    (saturated amplitude sqrt(sigma), period 2 pi/(omega - beta sigma))."""
    e = np.exp(2 * sigma * t)
    d = sigma + r0**2 * (e - 1)
    return mean + np.sqrt(sigma * r0**2 * e / d) * np.cos(omega * t - 0.5 * beta * np.log(d / sigma))

T = np.arange(0.0, 600.0, 0.02)


def test_regime_names_match_the_conventions():
    assert REGIMES == ("stationary", "oscillating", "spinning", "undecided")


def test_stuart_landau_is_oscillating():
    c = classify(T, stuart_landau(T), quincke_rate=OMEGA_QR, kappa=0.7)
    assert c.regime == "oscillating", c.reason
    # saturated: amplitude sqrt(0.05), period 2 pi / (1 - 0.5 * 0.05); refinement errors ~1e-8
    assert c.details["periodic"]["amplitude"] == pytest.approx(math.sqrt(0.05), rel=1e-6)
    assert c.details["periodic"]["period"] == pytest.approx(2 * math.pi / 0.975, rel=1e-6)


def test_oscillation_about_a_nonzero_mean_is_oscillating_not_spinning():
    c = classify(T, stuart_landau(T, mean=-0.6), quincke_rate=OMEGA_QR)
    assert c.regime == "oscillating", c.reason
    assert c.details["periodic"]["mean"] == pytest.approx(-0.6, abs=1e-6)  # whole-period mean, O(h^2)


def test_exponential_decay_is_stationary():
    om = 1e-3 * np.exp(-0.05 * T) * np.sin(1.3 * T)
    c = classify(T, om, quincke_rate=OMEGA_QR)
    assert c.regime == "stationary", c.reason
    # e^{-0.05 * 540} ~ 2e-12: below 1e-6 Omega_QR over the last 10 %
    assert c.details["last_window_max_abs"] < 1e-6 * OMEGA_QR


def test_slow_decay_not_yet_below_tolerance_is_stationary_by_the_decay_rule():
    om = 1e-3 * np.exp(-0.01 * T) * np.sin(1.3 * T)  # last window |omega| ~ 5e-6 > 1e-6 Omega_QR
    c = classify(T, om, quincke_rate=OMEGA_QR)
    assert c.regime == "stationary" and c.reason.startswith("decaying"), c.reason
    assert c.details["growth_rate"] == pytest.approx(-0.01, rel=1e-4)  # clean exponential decay


def test_very_slow_decay_is_undecided():
    om = 1e-3 * np.exp(-0.002 * T) * np.sin(1.3 * T)  # fell only to e^{-1.2} = 0.3 of its maximum
    c = classify(T, om, quincke_rate=OMEGA_QR)
    assert c.regime == "undecided" and "run longer" in c.reason and "decaying" in c.reason, c.reason


def test_tanh_approach_is_spinning():
    c = classify(T, -0.6 * np.tanh(T / 20), quincke_rate=OMEGA_QR)
    assert c.regime == "spinning", c.reason


def test_spiral_into_a_constant_is_spinning():
    om = -0.6 * np.tanh(T / 20) + 0.01 * np.exp(-0.02 * T) * np.sin(T)
    c = classify(T, om, quincke_rate=OMEGA_QR)
    # last window: oscillation 2 x 1e-2 e^{-10.8} ~ 4e-7 of 0.6: below the 1e-3 spin tolerance, decaying
    assert c.regime == "spinning", c.reason


@pytest.mark.parametrize(
    "om",
    [
        1e-6 * np.exp(0.02 * T) * np.sin(T),  # growing exponentially to the end
        stuart_landau(T, sigma=0.01),  # saturating, but not yet (amplitude 0.036 of 0.1)
        1e-9 * np.exp(0.03 * T),  # monotone growth (spinning onset), truncated
    ],
    ids=["exponential", "slow-stuart-landau", "monotone"],
)
def test_still_growing_is_undecided_run_longer(om):
    c = classify(T, om, quincke_rate=OMEGA_QR)
    assert c.regime == "undecided"
    assert c.reason.startswith("still growing") and "run longer" in c.reason, c.reason


def test_unconverged_beating_is_undecided():
    om = 0.1 * np.sin(T) + 0.01 * np.sin(1.1 * T)  # quasi-periodic: peaks never repeat
    c = classify(T, om, quincke_rate=OMEGA_QR)
    assert c.regime == "undecided" and "run longer" in c.reason, c.reason


def test_too_few_periods_is_undecided():
    t = np.arange(0.0, 20.0, 0.02)
    c = classify(t, 0.1 * np.sin(t), quincke_rate=OMEGA_QR)
    assert c.regime == "undecided" and "too few" in c.reason, c.reason


def test_status_not_completed_is_never_classified():
    om = stuart_landau(T)  # would be oscillating
    c = classify(T, om, status="blown_up", message="inextensibility error 0.07 > 0.05 at t=123")
    assert c.regime == "undecided"
    assert c.reason == "run blown_up: inextensibility error 0.07 > 0.05 at t=123"
    assert classify(T, om, status="interrupted").reason == "run interrupted"


def test_bad_data_is_undecided():
    assert "too few samples" in classify(T[:5], T[:5]).reason
    om = stuart_landau(T)
    om[-10:] = np.nan
    c = classify(T, om)
    assert c.regime == "undecided" and c.reason.startswith("run blown up"), c.reason
