"""Swimming speed, torque balance and summarize() on synthetic result Datasets (docs/conventions.md)."""

import json
import math

import numpy as np
import pytest
import xarray as xr

from elastoquincke.analysis import (
    summarize,
    summary_to_json,
    swim_speed,
    swim_velocity,
    torque_balance,
)
from reference import KAPPA_PAPER, R_PAPER, S_PAPER

SUMMARY_KEYS = {
    "regime", "reason", "omega_amplitude", "omega_mean", "period", "growth_rate", "growth_rate_stderr",
    "frequency", "swim_speed", "status", "message", "t_end",
}


def make_dataset(t, status="completed", message="", model="full", **series):
    """A result Dataset as docs/conventions.md describes it (only the variables given)."""
    ds = xr.Dataset(
        {k: ("t", np.asarray(v, float), {"units": "1", "long_name": k}) for k, v in series.items()},
        coords={"t": ("t", t, {"units": "1", "long_name": "time"})},
    )
    ds.attrs.update(E=1.5, mu=635.0, alpha=0.3, eps=0.01, R=R_PAPER, S=S_PAPER, beta_p=100.0, filament=1,
                    kappa=KAPPA_PAPER, c=1 + 2 * math.log(0.01), eta=0.027 * 635, model=model, status=status,
                    message=message, t_end=float(t[-1]), dt=5e-3, n=201, elastoquincke_version="test")
    return ds


# ---- swimming ---------------------------------------------------------------------------------------
def test_swim_velocity_of_a_wavy_trajectory():
    U, a, b, w = 6e-3, 0.05, 0.02, 0.8
    t = np.arange(0.0, 200.0, 0.02)
    y, z = U * t + a * np.sin(w * t), b * np.cos(w * t)
    phases = 2 * math.pi / w * np.arange(10, 21)  # ten whole periods (t = 78..165), same phase
    sw = swim_velocity(t, y, z, phases)
    # sampled at the same phase the wave cancels exactly; quadratic interpolation errs
    # ~a (w h)^3 ~ 2e-7 on a displacement of 0.47: 1e-5 relative
    assert sw.speed == pytest.approx(U, rel=1e-5)
    assert sw.U_z == pytest.approx(0.0, abs=1e-8)
    assert sw.angle == pytest.approx(0.0, abs=1e-5) and sw.n_periods == 10
    # rotate the path by 2 rad: same speed, angle 2 (to the same accuracy)
    c, s = math.cos(2.0), math.sin(2.0)
    sw2 = swim_velocity(t, c * y - s * z, s * y + c * z, phases)
    assert sw2.speed == pytest.approx(U, rel=1e-5)
    assert sw2.angle == pytest.approx(2.0, abs=1e-4)
    assert sw2.direction == pytest.approx((c, s), abs=1e-4)


def test_swim_speed_of_a_spinning_object_is_zero():
    t = np.arange(0.0, 300.0, 0.02)
    om = np.full_like(t, -0.6)
    y, z = 0.1 * np.cos(-0.6 * t), 0.1 * np.sin(-0.6 * t)  # centre on a circle at the spin rate
    sw = swim_speed(t, y, z, om, regime="spinning")
    assert sw.method == "revolution" and sw.n_periods == 5
    # whole revolutions: no drift, up to interpolation error ~R (Omega h)^3 / (5 x 10.5): 1e-8
    assert sw.speed < 1e-8
    assert math.isnan(swim_speed(t, y, z, om, regime="undecided").speed)


# ---- torques ----------------------------------------------------------------------------------------
def test_torque_balance_and_opposite_sign_fraction():
    t = np.linspace(0.0, 20 * math.pi, 4001)  # ten periods of 2 pi
    phi = math.pi / 3
    el, hy = np.sin(t), -np.sin(t - phi)
    ec = -(el + hy) + 1e-10 * np.cos(3 * t)
    tb = torque_balance(t, el, ec, hy)
    assert tb.max_abs_residual == pytest.approx(1e-10, rel=1e-6)  # the residual put in
    # el*hy < 0 when sin t and sin(t - phi) share a sign: 1 - phi/pi of the time; interpolated zeros
    # err O(h^2) ~ 1e-6
    assert tb.opposite_sign_fraction == pytest.approx(1 - phi / math.pi, abs=1e-5)
    assert len(tb.opposite_sign_intervals) == 20  # two stretches per period
    a, b = tb.opposite_sign_intervals[0]
    assert a == pytest.approx(phi, abs=1e-5) and b == pytest.approx(math.pi, abs=1e-5)
    np.testing.assert_allclose(tb.total, el + ec + hy)


# ---- summarize ----------------------------------------------------------------------------------------
def stuart_landau(t, sigma=0.05, omega=1.0, beta=0.5, r0=1e-4):
    """Re z of the Stuart-Landau equation in closed form (saturated amplitude sqrt(sigma), period
    2 pi/(omega - beta sigma)); also returns the phase."""
    e = np.exp(2 * sigma * t)
    d = sigma + r0**2 * (e - 1)
    phase = omega * t - 0.5 * beta * np.log(d / sigma)
    return np.sqrt(sigma * r0**2 * e / d) * np.cos(phase), phase


def oscillating_dataset():
    t = np.arange(0.0, 600.0, 0.05)
    om, phase = stuart_landau(t)
    U = 6e-3
    y = U * t + 0.05 * np.sin(phase)  # wave locked to the oscillation phase
    z = 0.02 * np.cos(phase)
    el = 0.3 * om + 0.1 * np.gradient(om, t)
    hy = -0.027 * 635 * om
    ec = -(el + hy) + 1e-12
    return make_dataset(t, omega=om, y_p=y, z_p=z, torque_elastic=el, torque_electric=ec, torque_hydro=hy,
                        inextensibility_error=1e-4 * np.abs(np.sin(t)))


def test_summarize_oscillating_dataset():
    s = summarize(oscillating_dataset())
    assert SUMMARY_KEYS <= set(s)
    assert s["regime"] == "oscillating", s["reason"]
    # saturated Stuart-Landau, save interval 0.05: refinement errors ~1e-7
    assert s["omega_amplitude"] == pytest.approx(math.sqrt(0.05), rel=1e-5)
    assert s["period"] == pytest.approx(2 * math.pi / 0.975, rel=1e-5)
    assert abs(s["omega_mean"]) < 1e-5
    # linear phase: rate 0.05 biased < 1 % low by the 10 % amplitude cap; frequency ~omega = 1
    assert s["growth_rate"] == pytest.approx(0.05, rel=1e-2)
    assert s["frequency"] == pytest.approx(1.0, rel=1e-3)
    assert 0 < s["growth_rate_stderr"] < 1e-3
    # y sampled at the same phase (Omega maxima): the wave term cancels; interpolation ~1e-6
    assert s["swim_speed"] == pytest.approx(6e-3, rel=1e-4)
    assert s["max_torque_residual"] == pytest.approx(1e-12, rel=1e-3)
    assert s["max_inextensibility_error"] == pytest.approx(1e-4, rel=1e-3)
    assert 0 <= s["opposite_sign_fraction"] <= 1
    assert s["status"] == "completed" and s["t_end"] == pytest.approx(599.95)
    assert "omega1_amplitude" not in s  # no omega1 in a full-model dataset
    json.dumps(summary_to_json(s), allow_nan=False)  # strict JSON: NaN -> null


def test_summarize_blown_up_dataset_is_undecided_with_nans():
    ds = oscillating_dataset()
    ds.attrs.update(status="blown_up", message="inextensibility error 0.06 > 0.05 at t=599.95")
    s = summarize(ds)
    assert s["regime"] == "undecided"
    assert s["reason"] == "run blown_up: inextensibility error 0.06 > 0.05 at t=599.95"
    for k in ("omega_amplitude", "omega_mean", "period", "growth_rate", "frequency", "swim_speed"):
        assert math.isnan(s[k]), k  # never made up
    j = summary_to_json(s)
    assert j["omega_amplitude"] is None and j["status"] == "blown_up"


def test_summarize_minimal_spinning_dataset_and_netcdf_path(tmp_path):
    t = np.arange(0.0, 300.0, 0.05)
    om = -0.6 * np.tanh(t / 20)
    om1 = -0.6 * np.tanh(t / 25)
    ds = make_dataset(t, model="minimal", omega=om, omega1=om1, theta=np.cumsum(om) * 0.05,
                      theta1=np.cumsum(om1) * 0.05)
    s = summarize(ds)
    assert s["regime"] == "spinning", s["reason"]
    # spinning: Omega^mag = |mean| over the last window; tanh(13.5..15) = 1 - 4e-12
    assert s["omega_amplitude"] == pytest.approx(0.6, rel=1e-9)
    assert s["omega1_amplitude"] == pytest.approx(0.6, rel=1e-8)
    assert math.isnan(s["period"]) and math.isnan(s["swim_speed"])  # no y_p, z_p: no speed
    path = tmp_path / "run.nc"
    ds.to_netcdf(path, engine="h5netcdf")
    s2 = summarize(path)
    assert s2["regime"] == "spinning" and s2["omega_amplitude"] == s["omega_amplitude"]
    assert s2["model"] == "minimal"


def test_summarize_stationary_dataset():
    t = np.arange(0.0, 600.0, 0.05)
    om = 1e-3 * np.exp(-0.05 * t) * np.sin(1.3 * t)
    ds = make_dataset(t, omega=om, y_p=1e-4 * np.exp(-0.05 * t), z_p=np.zeros_like(t))
    s = summarize(ds)
    assert s["regime"] == "stationary", s["reason"]
    # stationary: Omega^mag is the measured residual max|Omega| of the last window, ~1e-3 e^{-27}
    assert s["omega_amplitude"] < 1e-14
    # the decaying linear phase: rate -0.05, sigma_i 1.3 (clean peaks down to 1e-12: 1e-4 relative)
    assert s["growth_rate"] == pytest.approx(-0.05, rel=1e-4)
    assert s["frequency"] == pytest.approx(1.3, rel=1e-4)
    assert s["swim_speed"] < 1e-12  # at rest
