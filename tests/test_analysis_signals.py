"""Signal tools of elastoquincke.analysis on synthetic signals with known answers."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from elastoquincke.analysis import (
    cycle_amplitudes,
    fit_growth_rate,
    interp_quadratic,
    local_peaks,
    mean_between,
    periodic_state,
)


def stuart_landau(t, sigma=0.05, omega=1.0, beta=0.5, r0=1e-4, mean=0.0):
    """Re z of dz/dt = (sigma + i omega) z - (1 + i beta)|z|^2 z, z(0) = r0 (closed form).

    r^2 = sigma r0^2 e^{2 sigma t} / D, D = sigma + r0^2 (e^{2 sigma t} - 1), phase = omega t -
    (beta/2) log(D/sigma): linear rate sigma, frequency omega; saturated amplitude sqrt(sigma),
    frequency omega - beta sigma.
    """
    e = np.exp(2 * sigma * t)
    d = sigma + r0**2 * (e - 1)
    r = np.sqrt(sigma * r0**2 * e / d)
    phase = omega * t - 0.5 * beta * np.log(d / sigma)
    return mean + r * np.cos(phase)


# ---- local peaks ------------------------------------------------------------------------------------
def test_parabola_peak_is_exact_on_a_parabola_with_uneven_samples():
    t = np.array([0.0, 0.3, 1.1, 1.5, 2.6])
    x = 2.0 - 3.0 * (t - 1.234) ** 2
    pk = local_peaks(t, x)
    assert len(pk) == 1
    # three points determine a parabola: vertex exact up to round-off (1e-12)
    assert pk.t[0] == pytest.approx(1.234, abs=1e-12)
    assert pk.value[0] == pytest.approx(2.0, abs=1e-12)
    assert pk.index[0] == 2


def test_peaks_of_a_sine_kinds_and_ends():
    t = np.linspace(0.0, 10 * math.pi, 2001)
    x = np.sin(t)
    mx, mn, ab = local_peaks(t, x, "max"), local_peaks(t, x, "min"), local_peaks(t, x, "abs")
    # sin has maxima at pi/2 + 2 pi k (5 in [0, 10 pi]), minima at 3 pi/2 + 2 pi k (5)
    assert len(mx) == 5 and len(mn) == 5 and len(ab) == 10
    # h = 0.0157: parabola vertex error in time O(h^3), in value O(h^4): 1e-6 is loose
    np.testing.assert_allclose(mx.t, math.pi / 2 + 2 * math.pi * np.arange(5), atol=1e-6)
    np.testing.assert_allclose(mx.value, 1.0, atol=1e-6)
    np.testing.assert_allclose(mn.value, -1.0, atol=1e-6)
    # |x| peaks carry the sign of x and alternate
    assert np.all(np.sign(ab.value[1:]) == -np.sign(ab.value[:-1]))
    # the end samples are never peaks, even when they are the largest
    assert len(local_peaks(t[:50], t[:50])) == 0


def test_plateau_is_one_peak_at_its_middle_and_constant_has_none():
    t = np.arange(7.0)
    x = np.array([0.0, 1.0, 3.0, 3.0, 3.0, 1.0, 0.0])
    pk = local_peaks(t, x)
    assert len(pk) == 1 and pk.t[0] == 3.0 and pk.value[0] == 3.0  # exact: no refinement of plateaus
    assert len(local_peaks(t, np.full(7, 2.5))) == 0
    assert len(local_peaks(t, np.array([0, 1, 2, np.nan, 2, 1, 0.0]))) == 0  # NaN is never a peak


def test_quadratic_interpolation_and_mean():
    t = np.linspace(0.0, 1.0, 11)
    x = 1 + 2 * t - 3 * t**2
    tq = np.array([0.0, 0.03, 0.51, 0.99, 1.0, 1.5])
    got = interp_quadratic(t, x, tq)
    # exact on a quadratic (1e-13, round-off); outside the samples NaN
    np.testing.assert_allclose(got[:5], 1 + 2 * tq[:5] - 3 * tq[:5] ** 2, atol=1e-13)
    assert math.isnan(got[5])
    ts = np.linspace(0, 4 * math.pi, 4001)
    # trapezoid mean of sin^2 over whole periods is 1/2 to O(h^2) ~ 1e-6
    assert mean_between(ts, np.sin(ts) ** 2, 0.0, 4 * math.pi) == pytest.approx(0.5, abs=1e-6)


# ---- growth rate --------------------------------------------------------------------------------------
@pytest.mark.parametrize("sigma_r", [0.05, -0.05, 0.004])
def test_growth_rate_of_damped_or_growing_sine(sigma_r):
    sigma_i = 1.3
    t = np.arange(0.0, 400.0, 0.01)
    x = 1e-3 * np.exp(sigma_r * t) * np.sin(sigma_i * t)
    g = fit_growth_rate(t, x)
    assert g.method == "peaks"
    # exact peaks of A e^{sr t} sin(si t) lie on log a = const + sr t, spaced pi/si; the parabola
    # refinement (h = 0.01) errs ~1e-9: ask 1e-4 relative as in the brief
    assert g.rate == pytest.approx(sigma_r, rel=1e-4)
    assert g.frequency == pytest.approx(sigma_i, rel=1e-4)
    assert g.stderr < 1e-4 * abs(sigma_r)
    assert g.branch == ("growing" if sigma_r > 0 else "decaying")
    assert g.n_points >= 100 and g.t_end > g.t_start


def test_decaying_fit_stops_at_the_round_off_floor():
    t = np.arange(0.0, 1200.0, 0.02)
    clean = 1e-3 * np.exp(-0.05 * t) * np.sin(1.3 * t)
    g = fit_growth_rate(t, clean)
    # peaks fall below 1e-12 x the first one after ln(1e12)/0.05 = 553 time units
    assert 530 < g.t_end < 560
    assert g.rate == pytest.approx(-0.05, rel=1e-6)  # clean data: ~1e-11 achieved
    noisy = clean + 1e-17 * np.random.default_rng(1).standard_normal(t.size)
    gn = fit_growth_rate(t, noisy, kappa=0.7)
    # round-off-like noise (1e-17 on 1e-3) garbles peaks below ~1e-13: the fit keeps the clean run;
    # 1e-4 relative is what the brief asks
    assert gn.rate == pytest.approx(-0.05, rel=1e-4)
    assert gn.frequency == pytest.approx(1.3, rel=1e-4)
    assert gn.t_end < 560


def test_growth_rate_skips_the_dipole_transient_and_a_slow_stable_mode():
    t = np.arange(0.0, 1000.0, 0.02)
    kappa = 0.7
    # e^{-kappa t} dipole relaxation, a slowly decaying mode, and the unstable mode
    x = 1e-3 * np.exp(-kappa * t) + 1e-4 * np.exp(-0.1 * t) * np.sin(2.0 * t)
    x = x + 1e-9 * np.exp(0.03 * t) * np.sin(1.3 * t)
    x = x[t < 560]
    tt = t[t < 560]
    g = fit_growth_rate(tt, x, kappa=kappa)
    # the window starts where the unstable mode dominates (the V-shape of log peaks); 1e-3 relative
    # because the stable mode's leftover (<1e-4 of the peaks at the window start) perturbs the peaks
    assert g.rate == pytest.approx(0.03, rel=1e-3)
    assert g.frequency == pytest.approx(1.3, rel=1e-3)
    assert g.t_start > 100  # the decaying part (t < ~110) is left out


def test_growth_rate_of_stuart_landau_linear_phase():
    t = np.arange(0.0, 600.0, 0.02)
    x = stuart_landau(t)
    g = fit_growth_rate(t, x)
    # the fit stops at 10 % of the saturated amplitude where the rate is sigma (1 - 0.01): the
    # log-linear fit is biased low by < 1 %
    assert g.rate == pytest.approx(0.05, rel=1e-2)
    assert g.rate < 0.05
    # frequency at small amplitude: omega - beta r^2, within beta sigma 0.01 / omega = 2.5e-4
    assert g.frequency == pytest.approx(1.0, rel=1e-3)


def test_non_oscillatory_growth_uses_the_samples():
    t = np.arange(0.0, 400.0, 0.02)
    x = 1e-6 * np.exp(0.05 * t) / np.sqrt(1 + 1e-12 * np.exp(0.1 * t)) + 1e-5 * np.exp(-0.7 * t)
    g = fit_growth_rate(t, x, kappa=0.7)
    assert g.method == "samples" and g.frequency == 0.0
    # the samples below 10 % of saturation: rate within 1 % (saturation bias as above)
    assert g.rate == pytest.approx(0.05, rel=1e-2)


def test_growth_rate_undefined_cases():
    t = np.arange(0.0, 10.0, 0.5)
    assert math.isnan(fit_growth_rate(t[:3], t[:3]).rate)  # too few samples
    assert math.isnan(fit_growth_rate(t, np.zeros_like(t)).rate)  # nothing to fit
    assert "zero" in fit_growth_rate(t, np.zeros_like(t)).reason


@settings(max_examples=25, deadline=None)
@given(
    scale=st.floats(1e-8, 1e8),
    shift=st.floats(-1e3, 1e3),
    sigma_r=st.sampled_from([-0.08, -0.02, 0.01, 0.06]),
    sigma_i=st.floats(0.5, 2.0),
)
def test_growth_fit_invariant_to_scale_and_time_shift(scale, shift, sigma_r, sigma_i):
    t = np.arange(0.0, 300.0, 0.02)
    x = np.exp(sigma_r * t) * np.sin(sigma_i * t) + 0.5 * np.exp(-0.7 * t)
    ref = fit_growth_rate(t, x, t_skip=10.0)
    got = fit_growth_rate(t + shift, scale * x, t_skip=10.0 + shift)
    # same samples, same peaks, same window: equal up to round-off (1e-8 relative, 1e-7 in time)
    assert got.n_points == ref.n_points
    assert got.rate == pytest.approx(ref.rate, rel=1e-8)
    assert got.frequency == pytest.approx(ref.frequency, rel=1e-8)
    assert got.t_start - shift == pytest.approx(ref.t_start, abs=1e-7)
    # and the answer itself is right (the transient is gone by t = 10: e^{-7} ~ 1e-3 of 0.5 ...
    # relative to peaks >= e^{-0.8}: 1e-4 relative is safe)
    assert ref.rate == pytest.approx(sigma_r, rel=1e-4)


# ---- periodic state ---------------------------------------------------------------------------------
def test_periodic_state_of_stuart_landau_about_a_mean():
    t = np.arange(0.0, 600.0, 0.02)
    x = stuart_landau(t, mean=0.3)
    ps = periodic_state(t, x)
    assert ps.converged and ps.lag == 1
    # saturated: period 2 pi/(omega - beta sigma), amplitude sqrt(sigma), mean 0.3. By t > 450 the
    # amplitude is within e^{-2 sigma 450} ~ 1e-19 of saturation; refinement errors ~1e-8
    assert ps.period == pytest.approx(2 * math.pi / (1.0 - 0.5 * 0.05), rel=1e-6)
    assert ps.amplitude == pytest.approx(math.sqrt(0.05), rel=1e-6)
    assert ps.mean == pytest.approx(0.3, abs=1e-6)
    assert ps.t_end - ps.t_start == pytest.approx(5 * ps.period, rel=1e-12)
    assert len(ps.phase_times) == 6


def test_periodic_state_with_two_maxima_per_period():
    t = np.arange(0.0, 200.0, 0.01)
    x = np.sin(t) + 0.6 * np.sin(2 * t + 0.3)  # asymmetric: a secondary maximum each period
    assert len(local_peaks(t, x)) > 50  # two maxima per period of 2 pi
    ps = periodic_state(t, x)
    assert ps.converged and ps.lag == 2
    # exact periodicity; the vertex time errs O(h^2) f'''/f'' ~ 1e-5 at h = 0.01, over 5 periods 1e-6
    assert ps.period == pytest.approx(2 * math.pi, rel=1e-5)
    # half-range from a dense evaluation (1e-6: parabola refinement at h = 0.01)
    s = np.linspace(0, 2 * math.pi, 200001)
    dense = np.sin(s) + 0.6 * np.sin(2 * s + 0.3)
    assert ps.amplitude == pytest.approx(0.5 * (dense.max() - dense.min()), abs=1e-6)


def test_periodic_state_not_converged_while_growing():
    t = np.arange(0.0, 200.0, 0.02)
    x = 1e-3 * np.exp(0.02 * t) * np.sin(t)
    ps = periodic_state(t, x)
    assert not ps.converged and math.isnan(ps.period) and "not converged" in ps.reason
    c = cycle_amplitudes(t, x, local_peaks(t, x).t[-3:])
    assert c.size == 2 and c[1] > c[0]  # growing by e^{0.02 * 2 pi} per cycle
    assert "too few" in periodic_state(t[:300], x[:300]).reason
