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
