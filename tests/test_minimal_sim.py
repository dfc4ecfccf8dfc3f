"""Simulations of the two-rod minimal model (paper §5.3, Fig. 16)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from elastoquincke._version import __version__
from elastoquincke.minimal import (
    MinimalNumerics,
    MinimalParams,
    classify_minimal,
    cycle_metrics,
    fit_linear_mode,
    simulate_minimal,
    simulated_growth_rate,
    summarize_minimal,
)
from elastoquincke.params import ParameterError, Params
from elastoquincke.theory import minimal_lsa as lsa
from elastoquincke.thresholds import find_mu_cri2
from reference import MINIMAL_MU_CRI1 as MU_CRI1
from reference import MINIMAL_MU_CRI2

E, ALPHA = 1.5, 0.3


def P(mu, **kw):
    return Params(E=E, mu=mu, alpha=ALPHA, **kw)


@pytest.fixture(scope="module")
def cycle_run():
    return simulate_minimal(P(3000.0), t_end=4000.0)


def test_dataset_layout_and_netcdf(cycle_run, tmp_path):
    ds = cycle_run.dataset
    assert cycle_run.status == "completed"
    for v in (
        "omega",
        "theta",
        "omega1",
        "theta1",
        "y_p",
        "z_p",
        "U_y",
        "U_z",
        "P_Q",
        "P_3",
        "torque_electric",
        "torque_hydro",
        "torque_elastic",
    ):
        assert v in ds and ds[v].dims == ("t",)
        assert ds[v].attrs["units"] == "1" and ds[v].attrs["long_name"]
    assert ds.attrs["model"] == "minimal" and ds.attrs["elastoquincke_version"] == __version__
    for k in (
        "E",
        "mu",
        "alpha",
        "eps",
        "R",
        "S",
        "beta_p",
        "filament",
        "kappa",
        "c",
        "eta",
        "status",
        "message",
        "t_end",
        "method",
        "rtol",
        "atol",
    ):
        assert k in ds.attrs
    assert ds.attrs["eta"] == pytest.approx(ALPHA**3 * 3000.0)
    t = ds["t"].values
    assert t[0] == 0 and t[-1] == pytest.approx(4000.0) and np.allclose(np.diff(t), 0.05)
    # torque balance on the particle (eq. torque_linker split at the sphere): sums to zero
    tot = ds["torque_electric"] + ds["torque_hydro"] + ds["torque_elastic"]
    assert float(np.abs(tot).max()) < 1e-9
    # Ω = dθ/dt on the output grid (4th-order differences of the saved θ)
    th = ds["theta"].values
    d = (th[:-4] - 8 * th[1:-3] + 8 * th[3:-1] - th[4:]) / (12 * 0.05)
    assert np.allclose(d, ds["omega"].values[2:-2], atol=1e-6)
    path = tmp_path / "m.nc"
    cycle_run.to_netcdf(path)
    back = xr.open_dataset(path, engine="h5netcdf")
    assert back.attrs["model"] == "minimal"
    assert np.allclose(back["omega1"].values, ds["omega1"].values)
    back.close()


def test_bad_input_names_the_parameter():
    p = P(3000.0)
    for kw, name in [
        (dict(t_end=0.0), "t_end"),
        (dict(t_end=math.inf), "t_end"),
        (dict(t_end=math.nan), "t_end"),
        (dict(t_end=10.0, save_every=20.0), "save_every"),
        (dict(t_end=10.0, method="Euler"), "method"),
        (dict(t_end=10.0, rtol=0.0), "rtol"),
        (dict(t_end=10.0, rtol=2.0), "rtol"),
        (dict(t_end=10.0, atol=-1.0), "atol"),
        (dict(t_end=10.0, theta0=math.nan), "theta0"),
        (dict(t_end=10.0, initial="sideways"), "initial"),
        (dict(t_end=10.0, initial=[1.0, 2.0]), "initial"),
        (dict(t_end=10.0, initial={"theta": 0.0}), "theta1"),
        (dict(t_end=10.0, max_step=0.0), "max_step"),
    ]:
        with pytest.raises(ParameterError, match=name):
            simulate_minimal(p, **kw)
    with pytest.raises(ParameterError, match="alpha"):
        Params(E=1.5, mu=3000.0, alpha=-0.3)
    with pytest.raises(ParameterError, match="spinning"):
        simulate_minimal(P(3000.0), t_end=10.0, initial="spinning")  # below the fold μ̆_sn ≈ 3345


def test_paper_initial_state_without_kick_stays_put():
    # θ = θ₁ = 0 with P = P^∞ (§5.1) and ε_P = 0: P_Q = 0 exactly, nothing drives a rotation
    r = simulate_minimal(P(3000.0), t_end=200.0, eps_P=0.0)
    assert float(np.abs(r.dataset["omega"]).max()) == 0.0
    # the dipole relaxes to the base state of eq. base-dipole
    p = P(3000.0)
    assert float(r.dataset["P_3"][-1]) == pytest.approx(-p.kappa * p.eta * p.E, rel=1e-10)


@pytest.mark.parametrize("mu", [MU_CRI1 - 20.0, MU_CRI1 + 20.0])
def test_decay_below_and_growth_above_cri1(mu):
    # §5.3: stationary below μ̆_cri1, unstable above; the sign of the fitted σ_r changes there
    f = simulated_growth_rate(P(mu))
    assert np.sign(f["sigma_r"]) == np.sign(mu - MU_CRI1)
    assert f["sigma_r"] == pytest.approx(f["lsa_sigma_r"], rel=1e-2)  # Fig. 16b: LSA vs simulation


@pytest.mark.parametrize("mu", [2300.0, 2700.0])
def test_growth_rate_and_frequency_agree_with_lsa(mu):
    # Fig. 16b: "theoretical and numerical values almost lie on top of each other"; required < 1 %,
    # measured ~1e-4 (σ_r) and ~1e-5 (σ_i).
    f = simulated_growth_rate(P(mu))
    assert f["sigma_r"] == pytest.approx(f["lsa_sigma_r"], rel=1e-2)
    assert f["sigma_i"] == pytest.approx(f["lsa_sigma_i"], rel=1e-2)
    assert f["sigma_r"] == pytest.approx(f["lsa_sigma_r"], rel=1e-3)  # our measured precision


def test_three_regimes():
    # §5.3 / Fig. 16a: stationary below μ̆_cri1, wiggling between μ̆_cri1 and μ̆_cri2, spinning above
    r = simulate_minimal(P(2000.0), t_end=1500.0, save_every=0.1)
    assert classify_minimal(r.dataset)[0] == "stationary"
    assert float(np.abs(r.dataset["omega"][-100:]).max()) < 1e-7
    r = simulate_minimal(P(3500.0), t_end=3000.0, save_every=0.1)
    assert classify_minimal(r.dataset)[0] == "oscillating"
    assert summarize_minimal(r.dataset)["regime"] == "oscillating"
    r = simulate_minimal(P(5000.0), t_end=3000.0, save_every=0.1)
    ds = r.dataset
    assert classify_minimal(ds)[0] == "spinning"
    assert summarize_minimal(ds)["regime"] == "spinning"
    # spinning: θ₁ time-independent and Ω constant, equal to the fixed point of the reduced system
    st = lsa.spinning_state(P(5000.0))
    tail = ds.isel(t=slice(-2000, None))
    assert float(tail["theta1"].std()) < 1e-9 and float(np.abs(tail["omega1"]).max()) < 1e-9
    assert float(tail["omega"].mean()) == pytest.approx(st.Omega, rel=1e-8)
    assert float(tail["theta1"].mean()) == pytest.approx(st.theta1, rel=1e-8)


def test_limit_cycle_same_with_two_integrators(cycle_run):
    # requirement: the same limit cycle from two integrators agrees to 1e-6 (period and amplitude);
    # DOP853 (explicit RK, default) vs LSODA (Adams/BDF multistep), measured ~2e-9.
    a = cycle_metrics(cycle_run.dataset)
    b = cycle_metrics(simulate_minimal(P(3000.0), t_end=4000.0, method="LSODA").dataset)
    assert a["period_spread"] < 1e-6  # converged limit cycle
    for k in ("period", "omega_amplitude", "omega1_amplitude"):
        assert b[k] == pytest.approx(a[k], rel=1e-6)


def test_supercritical_hopf_amplitude_squared_linear():
    # Hopf at μ̆_cri1 is supercritical (Stuart–Landau): A² = b δ + c δ² + …, δ = μ̆ − μ̆_cri1, with
    # b > 0 and no offset. Fit a + b δ + c δ² to δ = 25, 50, 100, 150: the zero of A² lies at
    # μ̆_cri1 (LSA) within 1 (measured 0.16), the curvature is small (|c| 150 < 0.15 b; measured
    # 0.10 b) and the three smallest δ lie on a straight line (R² > 0.999; measured 0.9998).
    d = np.array([25.0, 50.0, 100.0, 150.0])
    A2 = []
    for di in d:
        p = P(MU_CRI1 + di)
        sr = lsa.leading_growth_rate(p).real
        # start near the cycle (bent rods, θ₁ amplitude ≈ 0.047 √δ) to shorten the transient
        init = {"theta": 0.0, "theta1": 0.047 * math.sqrt(di), "P_Q": 0.0, "P_3": -p.kappa * p.eta * p.E}
        r = simulate_minimal(p, t_end=7.0 / sr, initial=init, save_every=0.1)
        m = cycle_metrics(r.dataset, frac=0.1)
        assert m["period_spread"] < 1e-4  # converged limit cycle
        A2.append(m["omega_amplitude"] ** 2)
    A2 = np.array(A2)
    c, b, a = np.polyfit(d, A2, 2)
    assert b > 0
    assert abs(a / b) < 1.0
    assert abs(c) * 150 < 0.15 * b
    slope, icpt = np.polyfit(d[:3], A2[:3], 1)
    resid = A2[:3] - (slope * d[:3] + icpt)
    assert 1 - np.sum(resid**2) / np.sum((A2[:3] - A2[:3].mean()) ** 2) > 0.999


def test_fit_linear_mode_on_a_synthetic_signal():
    t = np.arange(0, 400, 0.05)
    ds = xr.Dataset({"omega": ("t", 1e-3 * np.exp(-0.01 * t) * np.cos(0.2 * t + 0.3))}, coords={"t": t})
    f = fit_linear_mode(ds, t_start=10.0)
    assert f["sigma_r"] == pytest.approx(-0.01, rel=1e-6)
    assert f["sigma_i"] == pytest.approx(0.2, rel=1e-6)


@pytest.mark.slow
def test_mu_cri2_bisection_and_hysteresis():
    # §5.3: μ̆_cri2 ≈ 4300 (paper). We find 4394.02 (bisection bracket width 0.01 in docs/minimal.md);
    # here a coarse bisection (tol 2) must bracket it. Hysteresis: at μ̆ = 4000 the paper's initial
    # state ends wiggling, a steadily spinning start stays spinning (bistable for μ̆_sn < μ̆ < μ̆_cri2).
    r = find_mu_cri2(E, ALPHA, lo=4300.0, hi=4500.0, tol=2.0, t_end=6000.0)
    assert r.lo <= MINIMAL_MU_CRI2 <= r.hi and r.hi - r.lo <= 2.0
    assert r.mu_cri2 == pytest.approx(4300, rel=0.03)  # the paper's value, to its rounding
    a = simulate_minimal(P(4000.0), t_end=5000.0, save_every=0.1)
    b = simulate_minimal(P(4000.0), t_end=1000.0, save_every=0.1, initial="spinning")
    assert classify_minimal(a.dataset)[0] == "oscillating"
    assert classify_minimal(b.dataset)[0] == "spinning"


@pytest.mark.slow
def test_period_diverges_logarithmically_at_cri2():
    # heteroclinic (saddle-loop) signature: T = a − b ln(μ̆_cri2 − μ̆) with b = 2/λ_u of the saddle
    # spinning state (two saddle passages per period). Measured b = 33.06 vs 2/λ_u = 33.15 (0.3 %).
    mu_c = MINIMAL_MU_CRI2
    delta = np.array([10.0, 1.0, 0.1])
    T = []
    for dlt in delta:
        r = simulate_minimal(P(mu_c - dlt), t_end=8000.0, save_every=0.05)
        T.append(cycle_metrics(r.dataset, frac=0.4)["period"])
    b = -np.polyfit(np.log(delta), T, 1)[0]
    saddle = [s for s in lsa.spinning_states(P(mu_c)) if not s.stable][0]
    lam_u = float(np.max(saddle.eigenvalues.real))
    assert b == pytest.approx(2 / lam_u, rel=0.05)
    # a square-root law T ∝ δ^(-1/2) would make T(0.1)/T(10) = 10; it is ~1.8
    assert T[2] / T[0] < 2.0


# ---- run control: settings object, old call form, interruption, one summary ---------------------------
def test_settings_object_and_keyword_form_give_the_same_run():
    # MinimalNumerics is the validated settings object; the older keywords build the same one
    nm = MinimalNumerics(t_end=50.0, save_every=0.1, method="LSODA", rtol=1e-9, atol=1e-9)
    a = simulate_minimal(P(3000.0), nm)
    b = simulate_minimal(P(3000.0), t_end=50.0, save_every=0.1, method="LSODA", rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(a.dataset["omega"].values, b.dataset["omega"].values)
    assert a.dataset.attrs["method"] == "LSODA" and a.dataset.attrs["rtol"] == 1e-9
    with pytest.raises(ParameterError, match="rtol"):
        MinimalNumerics(rtol=float("nan"))
    with pytest.raises(ParameterError, match="t_end"):
        MinimalNumerics(t_end=1e12)  # 2e13 samples: refused with the limit, not computed
    with pytest.raises(ParameterError, match="unknown setting"):
        simulate_minimal(P(3000.0), t_end=10.0, rtoll=1e-3)


def test_ctrl_c_gives_interrupted_with_the_samples_so_far(monkeypatch):
    # a KeyboardInterrupt (Ctrl-C, or SIGTERM turned into one by the CLI) between two integrator steps
    # ends the run as "interrupted"; every sample computed before is kept and equals the whole run's.
    from elastoquincke.physics import minimal as phys

    whole = simulate_minimal(P(3000.0), t_end=100.0)
    calls = {"n": 0}
    rhs = phys.rhs

    def interrupting_rhs(t, y, params):
        calls["n"] += 1
        if calls["n"] == 300:  # a run to t = 100 needs about 800 evaluations
            raise KeyboardInterrupt
        return rhs(t, y, params)

    monkeypatch.setattr(phys, "rhs", interrupting_rhs)
    cut = simulate_minimal(P(3000.0), t_end=100.0)
    assert cut.status == "interrupted" and "interrupted at t =" in cut.message
    n = cut.dataset.sizes["t"]
    assert 1 < n < whole.dataset.sizes["t"]
    np.testing.assert_array_equal(cut.dataset["omega"].values, whole.dataset["omega"].values[:n])
    assert cut.dataset.attrs["status"] == "interrupted"


def test_result_summary_is_the_sweep_summary(cycle_run):
    # one minimal run, one summary: Result.summary() is summarize_minimal (what a sweep stores), which is
    # analysis.summarize plus the magnitudes of Fig. 16a
    from elastoquincke.analysis import summarize

    s = cycle_run.summary()
    assert s == summarize_minimal(cycle_run.dataset)
    base = summarize(cycle_run.dataset)
    assert {k: s[k] for k in base} == base
    assert s["regime"] == "oscillating" and classify_minimal(cycle_run.dataset)[0] == "oscillating"
    w = cycle_run.dataset["omega"].values[cycle_run.dataset["t"].values >= 3600.0]
    assert s["omega_magnitude"] == float(np.max(np.abs(w)))


def test_minimal_params_are_validated_like_params():
    # MinimalParams holds the six groups the minimal model reads; Params validates them (same messages)
    mp = MinimalParams(E=1.5, mu=3000, alpha=0.3)
    assert mp.as_params() == P(3000.0) and mp.eta == pytest.approx(ALPHA**3 * 3000.0)
    a = simulate_minimal(mp, t_end=20.0)
    b = simulate_minimal(P(3000.0), t_end=20.0)
    np.testing.assert_array_equal(a.dataset["omega"].values, b.dataset["omega"].values)
    for kw, name in [(dict(alpha=-0.3), "alpha"), (dict(mu=math.nan), "mu"), (dict(eps=0.9), "eps")]:
        with pytest.raises(ParameterError, match=name):
            MinimalParams(**{"E": 1.5, "mu": 3000.0, "alpha": 0.3, **kw})
