"""Stop when decided (``Numerics(stop="decided")``, ``--until decided``): the stopping rule is the
classifier (analysis.stopping.StopWhenDecided calls analysis.classify on the samples so far).

Physics cases: the three regimes of paper §3 at Ē = 1.5, α = 0.3 on N = 51 with the default scheme
(bdf2, Δt = 5e-3): μ̄ = 600 stationary, 825 oscillating, 2000 spinning. At N = 51 μ̄_cri1 = 625.26
and μ̄_cri2 ≈ 1118.5; at N = 201 623.75 and ≈ 1017 (docs/stability.md), so each μ̄ is in the same
regime at both N and well inside it. Tolerances are the classifier's own: ``period_rtol`` = 1e-3
(periodic state) and ``spin_rtol`` = 1e-3 (spinning convergence).
"""

import math

import numpy as np
import pytest

from elastoquincke import Numerics, Params, resume, simulate
from elastoquincke.analysis import StopWhenDecided, classify, summarize
from elastoquincke.analysis.regimes import SPIN_RTOL
from elastoquincke.analysis.signals import PERIOD_RTOL
from elastoquincke.params import ParameterError, load_toml
from reference import (
    AMPLITUDE_MU825_N51,
    PERIOD_MU825_N51,
    SIGMA_R_MU600_N51,
    SPIN_OMEGA_MU2000_N51,
)
from reference import OMEGA_QR_E15 as OMEGA_QR

# ---- the decision on synthetic signals --------------------------------------------------------------


def _feed(t, x, **kw):
    """Feed samples one by one; return (rule, time of the first decision or None)."""
    rule = StopWhenDecided(**kw)
    for a, b in zip(t, x):
        rule.add(a, b)
        if rule.check().decided:
            return rule, a
    return rule, None


def test_decaying_signal_is_decided_stationary():
    t = np.arange(0.0, 400.0, 0.05)
    x = 0.2 * np.exp(-0.05 * t) * np.cos(t)
    rule, t_stop = _feed(t, x, quincke_rate=0.787)
    assert rule.decision.regime == "stationary"
    assert t_stop is not None and t_stop < t[-1]


def test_converging_constant_is_decided_spinning():
    t = np.arange(0.0, 400.0, 0.05)
    x = 0.5 * (1.0 - np.exp(-0.2 * t))
    rule, t_stop = _feed(t, x)
    assert rule.decision.regime == "spinning" and t_stop < t[-1]
    # converged within spin_rtol: the decision is not taken before Ω is within 1e-3 of its limit
    assert abs(0.5 * math.exp(-0.2 * t_stop)) < SPIN_RTOL * 0.5


def test_periodic_signal_is_decided_oscillating_after_5_periods():
    period = 20.0
    t = np.arange(0.0, 1000.0, 0.05)
    x = 0.3 * np.sin(2 * np.pi * t / period)
    rule, t_stop = _feed(t, x)
    assert rule.decision.regime == "oscillating"
    assert 5 * period <= t_stop < 0.5 * t[-1]
    ps = rule.decision.classification.details["periodic"]
    assert ps["period"] == pytest.approx(period, rel=PERIOD_RTOL)


def test_growing_signal_stays_undecided():
    t = np.arange(0.0, 100.0, 0.05)
    x = 1e-3 * np.exp(0.05 * t) * np.sin(t)
    rule, t_stop = _feed(t, x)
    assert t_stop is None and rule.decision.regime == "undecided" and rule.evaluations > 0


def test_decision_is_the_classifier():
    # one piece of code: the decision on the samples so far is classify() on the same samples
    t = np.arange(0.0, 300.0, 0.05)
    x = 0.3 * np.sin(2 * np.pi * t / 17.0) + 0.1
    rule = StopWhenDecided(quincke_rate=0.787, kappa=0.77)
    rule.extend(t, x)
    d = rule.evaluate()
    c = classify(t, x, quincke_rate=0.787, kappa=0.77)
    assert (d.regime, d.reason) == (c.regime, c.reason)


def test_evaluation_cost_is_bounded():
    # at most one evaluation per 50 samples, and geometrically spaced: the number of evaluations
    # over n samples from t_1 grows like log(t_n / t_1) / log(1.05), far below n / 50 for long runs
    t = np.arange(0.0, 5000.0, 0.05)  # 100000 samples of a signal that never settles
    x = np.exp(1e-3 * t) * np.sin(t)
    rule = StopWhenDecided()
    for a, b in zip(t, x):
        rule.add(a, b)
        rule.check()
    assert 0 < rule.evaluations <= t.size / 50
    assert rule.evaluations <= 1 + math.log(t[-1] / 2.5) / math.log(1.05) + 1


# ---- the option ------------------------------------------------------------------------------------


def test_numerics_stop_validated():
    assert Numerics().stop == "t_end"
    assert Numerics(stop="decided").stop == "decided"
    with pytest.raises(ParameterError, match="stop .*t_end, decided.*'soon'"):
        Numerics(stop="soon")


def test_stop_read_from_toml(tmp_path):
    cfg = tmp_path / "run.toml"
    cfg.write_text('[params]\nE = 1.5\nmu = 825\nalpha = 0.3\n[numerics]\nstop = "decided"\n')
    assert load_toml(cfg)[1].stop == "decided"
    cfg.write_text('[params]\nE = 1.5\nmu = 825\nalpha = 0.3\n[numerics]\nstop = "never"\n')
    with pytest.raises(ParameterError, match="stop"):
        load_toml(cfg)


def test_undecided_run_continues_to_t_end_bit_identical():
    # 20 time units at μ̄ = 825 are the linear growth: never decided, so the run goes to t_end and is
    # bit for bit the default run
    P = Params(E=1.5, mu=825, alpha=0.3)
    a = simulate(P, Numerics(n=21, t_end=20.0))
    b = simulate(P, Numerics(n=21, t_end=20.0, stop="decided"))
    assert b.status == "completed" and "reached t_end" in b.message
    assert "stopped_when_decided" not in b.dataset.attrs
    assert float(b.dataset.t[-1]) == pytest.approx(20.0)
    np.testing.assert_array_equal(a.dataset.omega.values, b.dataset.omega.values)
    assert b.dataset.attrs["stop"] == "decided" and a.dataset.attrs["stop"] == "t_end"


# ---- the three regimes of §3 -----------------------------------------------------------------------


def _stopped(mu, t_end, tmp_path=None):
    out = None if tmp_path is None else tmp_path / f"mu{mu:g}.nc"
    r = simulate(Params(E=1.5, mu=mu, alpha=0.3), Numerics(n=51, t_end=t_end, stop="decided"), out=out)
    assert r.status == "completed"
    attrs = r.dataset.attrs
    t_stop = float(attrs["t_stopped"])
    print(f"mu = {mu:g}: stopped at t = {t_stop:g} of t_end = {t_end:g} (ratio {t_stop / t_end:.3f}): "
          f"{attrs['stopped_when_decided']}")
    assert r.message.startswith("stopped_when_decided: ")
    assert t_stop == pytest.approx(float(r.dataset.t[-1])) and t_stop < t_end
    return r, summarize(r.dataset)


def test_stationary_mu600_stops_early(tmp_path):
    r, s = _stopped(600, 300.0, tmp_path)  # the file path: attributes through the netCDF writer
    assert s["regime"] == "stationary" and r.dataset.attrs["stopped_when_decided"].startswith("stationary")
    # σ_r of the full run (reference, t_end = 300); the fit's relative standard error is 1e-7, the
    # shorter window must agree to 1e-3
    assert s["growth_rate"] == pytest.approx(SIGMA_R_MU600_N51, rel=1e-3)


def test_spinning_mu2000_stops_early():
    _, s = _stopped(2000, 300.0)
    assert s["regime"] == "spinning"
    # Ω within the classifier's spinning convergence tolerance of the full run's
    assert abs(s["omega_amplitude"]) == pytest.approx(SPIN_OMEGA_MU2000_N51, rel=SPIN_RTOL)


def test_oscillating_mu825_stops_early():
    _, s = _stopped(825, 800.0)
    assert s["regime"] == "oscillating"
    # amplitude and period within the classifier's periodic tolerance of the full run's
    assert s["period"] == pytest.approx(PERIOD_MU825_N51, rel=PERIOD_RTOL)
    assert s["omega_amplitude"] == pytest.approx(AMPLITUDE_MU825_N51, rel=PERIOD_RTOL)


@pytest.mark.slow
@pytest.mark.parametrize("mu, t_end", [(600, 300.0), (825, 800.0), (2000, 300.0)])
def test_stopped_equals_full_run(mu, t_end):
    # the full run and the stopped one side by side (source of the reference numbers above)
    full = summarize(simulate(Params(E=1.5, mu=mu, alpha=0.3), Numerics(n=51, t_end=t_end)).dataset)
    _, s = _stopped(mu, t_end)
    assert s["regime"] == full["regime"] != "undecided"
    if full["regime"] == "oscillating":
        assert s["period"] == pytest.approx(full["period"], rel=PERIOD_RTOL)
        assert s["omega_amplitude"] == pytest.approx(full["omega_amplitude"], rel=PERIOD_RTOL)
    elif full["regime"] == "spinning":
        assert s["omega_amplitude"] == pytest.approx(full["omega_amplitude"], rel=SPIN_RTOL)
    else:
        assert s["growth_rate"] == pytest.approx(full["growth_rate"], rel=1e-3)


def test_interrupted_decided_run_resumes_to_the_same_stop(tmp_path):
    # resume feeds the rule the run's history and replays its evaluation schedule: the resumed run
    # stops at the same t, with the same samples, as the uninterrupted one (bit for bit)
    P, N = Params(E=1.5, mu=2000, alpha=0.3), Numerics(n=51, t_end=300.0, stop="decided")
    whole = simulate(P, N, out=tmp_path / "whole.nc")
    part = simulate(P, N, out=tmp_path / "part.nc", stop_wall_time=0.0)  # stops at the first checkpoint
    assert part.status == "interrupted" and float(part.dataset.t[-1]) < 10.0
    done = resume(tmp_path / "part.nc")
    assert done.status == "completed" and done.message == whole.message
    assert done.dataset.attrs["t_stopped"] == whole.dataset.attrs["t_stopped"]
    np.testing.assert_array_equal(done.dataset.omega.values, whole.dataset.omega.values)
    # a run that stopped when decided has nothing left to do
    again = resume(tmp_path / "whole.nc")
    assert again.message.startswith("nothing to do")


# ---- three dimensions (Params(motion="3d"); the rule is analysis.three_d.classify_3d) -----------------
#
# Physics cases at Ē = 1.5, α = 0.3, N = 21, paper scheme (the only 3D scheme without bdf2), Δt = 5e-3,
# from the generic 3D start of figures/fig3d.py (θ₀ = 0.01, ε_P = ε_out = 1e-3, φ₀ = 0.3) unless said:
# μ̄ = 500 below onset (stationary), μ̄ = 1000 past it (axial spinning; docs/three_d.md), and a 3D run
# started in the yz-plane at μ̄ = 825 (the planar beating, which stays planar exactly). Measured
# (2 loaded cores): μ̄ = 500 stops at t = 53 of 600, μ̄ = 1000 at 155.5 of 1500, μ̄ = 825 at 324.5 of 800.

START_3D = dict(theta0=0.01, eps_P=1e-3, eps_P_out=1e-3, phi0=0.3)
#: The stationary state's leading σ_r of the exact 3D step map, stability.three_d.stationary_modes at
#: N = 21, Δt = 5e-3, θ₀ = 0, μ̄ = 500 (the double pair: odd and even blocks agree to 2e-13).
SIGMA_R_3D_MU500_N21 = -0.0706119399
#: The axial spinning's rate at Δt = 5e-3, independent of N (the filament is straight): the lone
#: sphere's κ√(Ē² − 1) = 0.787 up to the scheme's O(Δt) error (docs/three_d.md; tests/test_fig3d.py).
AXIAL_RATE_DT5EM3 = 0.785970


def _numerics_3d(t_end, stop="decided", **ic):
    return Numerics(scheme="paper", n=21, dt=5e-3, t_end=t_end, stop=stop, **(ic or START_3D))


def _stopped_3d(mu, t_end, out=None, **ic):
    from elastoquincke.analysis.three_d import summarize_3d

    r = simulate(Params(E=1.5, mu=mu, alpha=0.3, motion="3d"), _numerics_3d(t_end, **ic), out=out)
    assert r.status == "completed", r.message
    attrs = r.dataset.attrs
    t_stop = float(attrs["t_stopped"])
    print(f"3D mu = {mu:g}: stopped at t = {t_stop:g} of {t_end:g}: {attrs['stopped_when_decided']}")
    assert r.message.startswith("stopped_when_decided: ") and t_stop < t_end
    s = summarize(r.dataset)
    assert s == summarize_3d(r.dataset)  # the 3D summariser
    # the recorded decision is the summary's regime and reason: one classifier
    assert attrs["stopped_when_decided"] == f"{s['regime']}: {s['reason']}"
    return r, s


def _ds3(t, omega, e_p):
    import xarray as xr

    v = {}
    for i, c in enumerate("xyz"):
        v["omega" if c == "x" else f"omega_{c}"] = ("t", omega[:, i])
        v[f"e_p_{c}"] = ("t", e_p[:, i])
        v[f"{c}_p"] = ("t", np.zeros(t.size))
    return xr.Dataset(v, coords={"t": t}, attrs=dict(model="full3d", E=1.5, kappa=0.704, status="completed"))


def _beating_leaving_its_plane(t, t_sat, growth=0.026):
    """Planar beating in the yz-plane (period 20, Ω = 0.3 cos ωt e_x) with an out-of-plane part δ(t) in Ω_y
    and e_p_x growing at ``growth`` (the beating's out-of-plane Floquet exponent at μ̄ = 650,
    figures/fig3d.py BEATING_FLOQUET: ×1.65 per period) from 1e-6 until ``t_sat``, then constant."""
    w = 2 * math.pi / 20.0
    d = 1e-6 * np.exp(growth * np.minimum(t, t_sat))
    ang = 0.3 / w * np.sin(w * t)
    om = np.stack([0.3 * np.cos(w * t), d * np.cos(w * t + 0.5), np.zeros_like(t)], axis=1)
    ep = np.stack([d * np.sin(w * t), np.sin(ang), np.cos(ang)], axis=1)
    return om, ep / np.linalg.norm(ep, axis=1)[:, None]


def _feed_3d(t, om, ep, **kw):
    from elastoquincke.analysis.stopping import StopWhenDecided3D

    rule, reasons = StopWhenDecided3D(**kw), []
    for a, w, e in zip(t, om, ep):
        rule.add(a, w, e)
        d = rule.check()
        if rule.evaluations > len(reasons):
            reasons.append((a, d.reason))
        if d.decided:
            return rule, a, reasons
    return rule, None, reasons


def test_3d_decision_is_the_3d_classifier():
    # one piece of code: the 3D rule's decision is classify_3d on the same samples, which is what
    # summarize (summarize_3d) gives the same samples as a dataset
    from elastoquincke.analysis.stopping import StopWhenDecided3D
    from elastoquincke.analysis.three_d import classify_3d

    t = np.arange(0.0, 400.0, 0.05)
    om, ep = _beating_leaving_its_plane(t, t_sat=100.0)
    rule = StopWhenDecided3D(quincke_rate=0.787, kappa=0.704)
    rule.extend(t, om, e_p=ep)
    d = rule.evaluate()
    c = classify_3d(t, om, ep, quincke_rate=0.787, kappa=0.704)
    s = summarize(_ds3(t, om, ep))
    assert (d.regime, d.reason) == (c["regime"], c["reason"]) == (s["regime"], s["reason"])
    assert d.regime == "oscillating" and d.decided  # δ saturated at 1.4e-5: planar to PLANAR_TOL


def test_3d_beating_still_leaving_its_plane_is_not_decided():
    # |Ω| and Ω·n repeat to second order in the out-of-plane part δ, so the periodic test passes while
    # δ grows (×1.65 per period): the rule must wait until out_of_plane is settled over two windows of
    # 5 periods of |Ω| (period_rtol; |Ω| has half the beating's period), i.e. until t_sat + 10 × 10, and
    # say why before. δ saturates at 2.4e-3: the settled state is a (weakly) 3D oscillation
    t = np.arange(0.0, 1200.0, 0.05)
    t_sat = 300.0
    om, ep = _beating_leaving_its_plane(t, t_sat)
    rule, t_stop, reasons = _feed_3d(t, om, ep, quincke_rate=0.787, kappa=0.704)
    assert rule.decision.regime == "oscillating-3d", rule.decision.reason
    assert t_stop >= t_sat + 10 * 10.0
    # the guard is what held it: before t_sat the periodic test alone had passed
    held = [a for a, why in reasons if "out of the plane still growing" in why]
    assert held and min(held) < t_sat, reasons[-5:]


def test_3d_rule_needs_e_p_and_skips_non_settling_regimes():
    from elastoquincke.analysis.stopping import DECIDABLE_3D, StopWhenDecided3D

    with pytest.raises(ValueError, match="e_p"):
        StopWhenDecided3D().add(0.0, [0.0, 0.0, 0.0])
    # quasi-periodic (two incommensurate lines) is a regime of the summary, not a reason to stop
    assert "quasi-periodic" not in DECIDABLE_3D and "irregular" not in DECIDABLE_3D
    t = np.arange(0.0, 400.0, 0.05)
    wx = 0.5 + 0.1 * np.sin(t) + 0.07 * np.sin(math.sqrt(2.0) * t)
    om = np.stack([wx, 0 * t, 0 * t], axis=1)
    ep = np.tile([0.0, 0.0, 1.0], (t.size, 1))
    rule, t_stop, _ = _feed_3d(t, om, ep)
    assert t_stop is None and summarize(_ds3(t, om, ep))["regime"] == "quasi-periodic"


def test_3d_stationary_below_onset_stops_with_the_exact_decay_rate(tmp_path):
    from elastoquincke.analysis.regimes import classify

    r, s = _stopped_3d(500.0, 600.0, out=tmp_path / "s.nc")  # the netCDF writer path
    assert s["regime"] == "stationary"
    ds = r.dataset
    mag = np.linalg.norm(np.stack([ds.omega.values, ds.omega_y.values, ds.omega_z.values], 1), axis=1)
    c = classify(ds.t.values, mag, quincke_rate=OMEGA_QR, kappa=float(ds.attrs["kappa"]))
    # σ_r fitted on the stopped run against the exact step-map eigenvalue; the fit's standard error is
    # 1e-7, so 1e-3 relative is the classifier's own decay tolerance (as for the planar μ̄ = 600 case)
    assert c.details["growth_rate"] == pytest.approx(SIGMA_R_3D_MU500_N21, rel=1e-3)


def test_3d_axial_spinning_stops_at_the_converged_rate():
    _, s = _stopped_3d(1000.0, 1500.0)
    assert s["regime"] == "axial-spinning"
    # |Ω| within the classifier's spinning tolerance of the settled rate (the full run, t = 1500:
    # 0.7859696); measured 4e-7 relative
    assert s["omega_magnitude_mean"] == pytest.approx(AXIAL_RATE_DT5EM3, rel=SPIN_RTOL)
    assert s["out_of_plane"] == pytest.approx(1.0, abs=1e-3) and s["axial_alignment"] > 1 - 1e-3


def test_3d_run_started_in_the_plane_stops_as_the_planar_run():
    # started in the yz-plane (ε_out = 0, φ₀ = 0) the 3D run is the planar one to round-off
    # (tests/test_three_d_run.py): stopped when decided it has the regime, period and amplitude of the
    # planar model's full run within the classifier's periodic tolerance
    ic = dict(theta0=0.0, eps_P=1e-3)
    _, s = _stopped_3d(825.0, 800.0, **ic)
    planar = summarize(simulate(Params(E=1.5, mu=825.0, alpha=0.3),
                                Numerics(scheme="paper", n=21, dt=5e-3, t_end=800.0, **ic)).dataset)
    assert s["regime"] == planar["regime"] == "oscillating" and s["out_of_plane"] <= 1e-7
    assert s["period"] == pytest.approx(planar["period"], rel=PERIOD_RTOL)
    assert s["omega_amplitude"] == pytest.approx(planar["omega_amplitude"], rel=PERIOD_RTOL)
    assert s["swim_speed"] == pytest.approx(planar["swim_speed"], rel=10 * PERIOD_RTOL)


@pytest.mark.slow
@pytest.mark.parametrize("mu, t_end, ic", [(500.0, 600.0, None), (1000.0, 1500.0, None),
                                           (825.0, 800.0, dict(theta0=0.0, eps_P=1e-3))])
def test_3d_stopped_equals_full_run(mu, t_end, ic):
    # side by side with the full-length 3D run (the source of the numbers above)
    full = summarize(simulate(Params(E=1.5, mu=mu, alpha=0.3, motion="3d"),
                              _numerics_3d(t_end, stop="t_end", **(ic or {}))).dataset)
    _, s = _stopped_3d(mu, t_end, **(ic or {}))
    assert s["regime"] == full["regime"] != "undecided"
    if full["regime"] == "oscillating":
        assert s["period"] == pytest.approx(full["period"], rel=PERIOD_RTOL)
        assert s["omega_amplitude"] == pytest.approx(full["omega_amplitude"], rel=PERIOD_RTOL)
    elif full["regime"] == "axial-spinning":
        assert s["omega_magnitude_mean"] == pytest.approx(full["omega_magnitude_mean"], rel=SPIN_RTOL)


def test_3d_interrupted_decided_run_resumes_to_the_same_stop(tmp_path):
    # resume feeds the 3D rule the run's history (Ω and e_p read from the file) and replays its
    # evaluation schedule: it stops where the uninterrupted run stops, bit for bit
    P = Params(E=1.5, mu=500.0, alpha=0.3, motion="3d")
    whole = simulate(P, _numerics_3d(600.0), out=tmp_path / "whole.nc")
    part = simulate(P, _numerics_3d(600.0), out=tmp_path / "part.nc", stop_wall_time=0.0)
    assert part.status == "interrupted" and float(part.dataset.t[-1]) < 10.0
    done = resume(tmp_path / "part.nc")
    assert done.status == "completed" and done.message == whole.message
    assert done.dataset.attrs["t_stopped"] == whole.dataset.attrs["t_stopped"]
    for k in ("omega", "omega_y", "omega_z", "e_p_x"):
        np.testing.assert_array_equal(done.dataset[k].values, whole.dataset[k].values)
    assert resume(tmp_path / "whole.nc").message.startswith("nothing to do")


# ---- stop when the growth rate is known (stop="growth") ---------------------------------------------
# Physics cases: Ē = 1.5, α = 0.3, N = 41, the paper scheme at Δt = 5e-3 (the numerics of Figs. 13–14 at
# a smaller N), μ̄ = μ̄_cri1 ∓ 5 with μ̄_cri1 = 626.148 the exact value of the discretised model at N = 41
# (elastoquincke.stability.linear.critical_mu1): |σ_r| ≈ 2e-3, the near-threshold runs of a Fig. 14
# search, which stop="decided" runs to t_end. Measured (this file's full-length runs, t_end = 1000):
# below σ_r = -2.41934e-3 (stopped at t = 90: -2.41936e-3), above +1.81353e-3 (stopped at t = 580:
# +1.81354e-3), relative differences 1e-5 and 6e-6; the tolerance 1e-3 is 1/50 of the halves'
# agreement GROWTH_RTOL = 5 % that the rule asks for.

from elastoquincke.analysis import StopWhenGrowthKnown, fit_growth_rate  # noqa: E402
from elastoquincke.analysis.stopping import GROWTH_MIN_PEAKS, growth_known  # noqa: E402
from elastoquincke.thresholds import critical_mu1_from_growth, side_growth  # noqa: E402

GROWTH_REL = 1e-3
N_GROWTH = 41


def _feed_growth(t, x, **kw):
    rule = StopWhenGrowthKnown(**kw)
    for a, b in zip(t, x):
        rule.add(a, b)
        if rule.check().decided:
            return rule, a
    return rule, None


def test_growth_rule_stops_a_slow_growth_at_its_rate():
    # Ω = A e^{σt} sin(ωt), σ = 2e-3: undecided by the classifier for t ≤ 1000 (still growing), known
    # to the growth rule once the fit has its e-fold (t ≈ 1/σ = 500); σ exact to the fit's round-off
    t = np.arange(0.0, 1000.0, 0.05)
    x = 1e-4 * np.exp(2e-3 * t) * np.sin(0.34 * t)
    assert _feed(t, x)[1] is None
    rule, t_stop = _feed_growth(t, x, quincke_rate=OMEGA_QR)
    assert t_stop is not None and 500.0 <= t_stop < 0.7 * t[-1]
    assert rule.decision.by == "growth" and rule.decision.summary().startswith("growth rate known: ")
    assert rule.growth_fit.rate == pytest.approx(2e-3, rel=GROWTH_REL)


def test_growth_rule_waits_for_the_fast_mode_to_die():
    # a faster decaying mode (σ = -0.05, 3× the amplitude) on the slow one (σ = -2e-3): their beating
    # makes the halves disagree until the fast mode has died (measured: stop at t = 191, σ_r -2.0011e-3),
    # so the accepted rate is the slow one (1e-3 relative). (A fast mode that alone dominates the
    # first GROWTH_MIN_PEAKS peaks cannot be told from a slow one by any rule on the samples so far:
    # the transient skip 10/κ of the fit and the near-threshold physics runs below are the guard.)
    t = np.arange(0.0, 1000.0, 0.05)
    x = 1e-4 * np.exp(-2e-3 * t) * np.sin(0.34 * t) + 3e-4 * np.exp(-0.05 * t) * np.sin(0.5 * t)
    rule, t_stop = _feed_growth(t, x, quincke_rate=OMEGA_QR)
    assert t_stop is not None and 100.0 < t_stop < 0.5 * t[-1]
    assert rule.growth_fit.rate == pytest.approx(-2e-3, rel=GROWTH_REL)
    assert rule.growth_fit.n_points >= GROWTH_MIN_PEAKS


def test_growth_rule_is_the_summary_fit():
    # one piece of code: the accepted rate is fit_growth_rate on the same samples, and growth_known
    # refuses a fit that is not linear any more (amplitude cap) or too short
    t = np.arange(0.0, 300.0, 0.05)
    x = 1e-4 * np.exp(-5e-3 * t) * np.sin(0.34 * t)
    rule, t_stop = _feed_growth(t, x, quincke_rate=OMEGA_QR)
    k = t <= t_stop
    gf = fit_growth_rate(t[k], x[k])
    assert rule.growth_fit.rate == gf.rate and rule.growth_fit.stderr == gf.stderr
    assert growth_known(gf, quincke_rate=OMEGA_QR)[0]
    assert not growth_known(gf, quincke_rate=OMEGA_QR, amp_max=1e-6)[0]
    assert not growth_known(gf, quincke_rate=OMEGA_QR, min_peaks=gf.n_points + 1)[0]


def test_growth_rule_stops_a_growth_too_slow_to_be_fitted_by_t_end():
    # σ = 3e-4: by t_end = 1000 the peaks grow by 0.3 of an e-fold, too little for fit_growth_rate (NaN
    # on the whole series, checked); the rule stops once the slow growth is measured (halves agree),
    # with the same NaN. With t_end = 5000 (1.5 e-folds reachable) it does not stop for that reason.
    t = np.arange(0.0, 1000.0, 0.05)
    x = 1e-4 * np.exp(3e-4 * t) * np.sin(0.34 * t)
    assert math.isnan(fit_growth_rate(t, x).rate)
    rule, t_stop = _feed_growth(t, x, quincke_rate=OMEGA_QR, t_end=1000.0)
    assert t_stop is not None and t_stop < 0.3 * t[-1]
    assert "too slow to be fitted" in rule.decision.reason and math.isnan(rule.growth_fit.rate)
    k = t <= t_stop
    assert math.isnan(fit_growth_rate(t[k], x[k]).rate)  # what the stopped run's summary reports
    assert _feed_growth(t, x, quincke_rate=OMEGA_QR, t_end=5000.0)[1] is None


def test_growth_stop_validated():
    assert Numerics(stop="growth").stop == "growth"
    with pytest.raises(ParameterError, match="stop='growth'.*planar"):
        simulate(Params(E=1.5, mu=600, alpha=0.3, motion="3d"), Numerics(n=21, t_end=1.0, stop="growth"))


def _growth_numerics(stop, t_end=1000.0):
    return Numerics(n=N_GROWTH, dt=5e-3, t_end=t_end, save_every=0.05, shape_every=10.0, scheme="paper",
                    stop=stop)


@pytest.fixture(scope="module")
def mu_cri1_n41():
    from elastoquincke.stability.linear import critical_mu1

    return float(critical_mu1(1.5, 0.3, n=N_GROWTH))


@pytest.mark.parametrize("dmu, side", [(-5.0, "below"), (5.0, "above")])
def test_growth_stopped_equals_full_run_near_threshold(mu_cri1_n41, dmu, side, tmp_path):
    P = Params(E=1.5, mu=mu_cri1_n41 + dmu, alpha=0.3)
    full = summarize(simulate(P, _growth_numerics("t_end")).dataset)
    r = simulate(P, _growth_numerics("growth"), out=tmp_path / "g.nc")  # attributes through the file
    s = summarize(r.dataset)
    t_stop = float(r.dataset.attrs["t_stopped"])
    print(f"mu = {P.mu:.3f}: stopped at t = {t_stop:g}; sigma_r {s['growth_rate']:.6g} vs full "
          f"{full['growth_rate']:.6g}: {r.dataset.attrs['stopped_when_decided']}")
    assert r.dataset.attrs["stopped_when_decided"].startswith("growth rate known: ")
    assert t_stop < 0.6 * 1000.0 and t_stop == pytest.approx(float(r.dataset.t[-1]))
    assert s["growth_rate"] == pytest.approx(full["growth_rate"], rel=GROWTH_REL)
    assert s["frequency"] == pytest.approx(full["frequency"], rel=GROWTH_REL)
    row = {"status": "completed", **s}
    assert side_growth(row) == side_growth({"status": "completed", **full}) == side
    # a run stopped when its growth rate is known has nothing left to do
    from elastoquincke import resume

    assert resume(tmp_path / "g.nc").message.startswith("nothing to do")


def test_growth_stopped_run_unfittable_by_t_end_like_the_full_run(mu_cri1_n41):
    # μ̄ = 627.5 at N = 41: σ_r ≈ +3e-4 (between the measured 626.148: -2.86e-4 and 633.975: +2.99e-3,
    # slow-test bracket below), 0.3 e-folds by t_end = 1000: the full run ends unfitted (NaN, unplaced);
    # the growth-stopped one ends unfitted too, early
    P = Params(E=1.5, mu=627.5, alpha=0.3)
    full = summarize(simulate(P, _growth_numerics("t_end")).dataset)
    r = simulate(P, _growth_numerics("growth"))
    s = summarize(r.dataset)
    print(r.dataset.attrs.get("stopped_when_decided"), full["growth_rate"], s["growth_rate"])
    assert math.isnan(full["growth_rate"]) and math.isnan(s["growth_rate"])
    assert side_growth({"status": "completed", **s}) is None is side_growth({"status": "completed", **full})
    assert "too slow to be fitted" in r.dataset.attrs["stopped_when_decided"]
    assert float(r.dataset.attrs["t_stopped"]) < 0.3 * 1000.0


@pytest.mark.slow
def test_growth_bracket_equals_decided_bracket(mu_cri1_n41, tmp_path):
    # the μ̄_cri1 of critical_mu1_from_growth with stop="growth" against stop="decided" (same grid, blind:
    # no seed, 3 refinement rounds): the same bracket, the interpolated values within mu_tol
    mc, tol = mu_cri1_n41, 1.0
    base = dict(E=1.5, alpha=0.3, n=N_GROWTH, dt=5e-3, t_end=1000.0, save_every=0.05, shape_every=10.0,
                scheme="paper")
    mus = [round(mc * f, 3) for f in (0.95, 1.05)]
    out, rows_of = {}, {}
    for stop in ("decided", "growth"):
        th, rows = critical_mu1_from_growth(mus, base=base, store=tmp_path / stop, rounds=3, mu_tol=tol,
                                            seed=False, stop=stop)
        out[stop], rows_of[stop] = th, rows
        print(stop, th.bracket, th.value, [(r["mu"], r["growth_rate"], r["t_reached"]) for r in rows])
    # measured: both (626.148, 633.975), values 626.83293 / 626.83297; 4150 vs 840 time units simulated
    assert out["growth"].bracket == out["decided"].bracket
    lo, hi = out["growth"].bracket
    assert lo <= out["growth"].value <= hi
    assert abs(out["growth"].value - out["decided"].value) <= tol
    # the simulated threshold is the exact one of the discretised model up to the paper scheme's Δt
    # error (measured +0.11 % at Δt = 5e-3): within 0.5 %
    assert out["growth"].value == pytest.approx(mc, rel=5e-3)
    steps = {k: sum(r["t_reached"] for r in rows_of[k]) for k in rows_of}
    assert steps["growth"] < 0.5 * steps["decided"]


def test_interrupted_growth_run_resumes_to_the_same_stop(mu_cri1_n41, tmp_path):
    # the growth rule is replayed on the resumed run's history like the decided one: same stop, bit for bit
    P, N = Params(E=1.5, mu=mu_cri1_n41 - 20.0, alpha=0.3), _growth_numerics("growth", t_end=300.0)
    whole = simulate(P, N, out=tmp_path / "whole.nc")
    part = simulate(P, N, out=tmp_path / "part.nc", stop_wall_time=0.0)
    assert part.status == "interrupted" and float(part.dataset.t[-1]) < 20.0
    done = resume(tmp_path / "part.nc")
    assert done.status == "completed" and done.message == whole.message
    assert "growth rate known" in done.message
    assert done.dataset.attrs["t_stopped"] == whole.dataset.attrs["t_stopped"] < 300.0
    np.testing.assert_array_equal(done.dataset.omega.values, whole.dataset.omega.values)
