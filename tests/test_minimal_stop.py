"""Stop when decided on the two-rod minimal model (``MinimalNumerics(stop="decided")``).

The rule is the full model's: :class:`elastoquincke.analysis.StopWhenDecided`, i.e. the classifier
:func:`elastoquincke.analysis.classify` that ``summarize_minimal`` uses. Physics cases, (Ē, α) =
(1.5, 0.3), docs/minimal.md §5–6: μ̆_cri1 = 2514.27 and μ̆_cri2 = 4394.02, so μ̆ = 2000 is
stationary (σ_r = −0.02056), 3000 wiggles (period 45.07) and 5000 spins (|Ω| = 0.21035). Tolerances
are the classifier's own: ``period_rtol`` = 1e-3 on the period and amplitude of a periodic state,
``spin_rtol`` = 1e-3 on a spinning Ω; the decay rate fitted on the shorter stopped run must agree to
1e-3 (as for the full model, tests/test_stop_decided.py).
"""

import math

import numpy as np
import pytest

from elastoquincke.analysis import StopWhenDecided, classify
from elastoquincke.analysis.regimes import SPIN_RTOL
from elastoquincke.analysis.signals import PERIOD_RTOL
from elastoquincke.minimal import MinimalNumerics, MinimalParams, simulate_minimal, summarize_minimal
from elastoquincke.params import ParameterError
from elastoquincke.sweep import Point

# (μ̆, t_end of the full run): long enough for the full run to be decided in its last 10 %
CASES = {"stationary": (2000.0, 1000.0), "oscillating": (3000.0, 2000.0), "spinning": (5000.0, 1000.0)}


def _pair(mu, t_end):
    p = MinimalParams(E=1.5, mu=mu, alpha=0.3)
    full = simulate_minimal(p, MinimalNumerics(t_end=t_end))
    stopped = simulate_minimal(p, MinimalNumerics(t_end=t_end, stop="decided"))
    return full, stopped


@pytest.mark.parametrize("regime", list(CASES))
def test_decided_run_gives_the_full_runs_regime_and_numbers(regime):
    mu, t_end = CASES[regime]
    full, stopped = _pair(mu, t_end)
    f, s = summarize_minimal(full.dataset), summarize_minimal(stopped.dataset)
    assert f["regime"] == s["regime"] == regime
    a = stopped.dataset.attrs
    assert stopped.status == "completed" and a["stop"] == "decided"
    assert a["stopped_when_decided"].startswith(regime + ": ")
    assert stopped.message.startswith("stopped_when_decided: " + regime)
    # it stops early (measured: t = 133 / 1063 / 437 of 1000 / 2000 / 1000) and the file ends there
    t_stop = float(a["t_stopped"])
    assert t_stop == float(stopped.dataset.t[-1]) < 0.6 * t_end
    # the samples it has are the full run's, bit for bit (the same integrator steps)
    n = stopped.dataset.t.size
    np.testing.assert_array_equal(stopped.dataset.omega.values, full.dataset.omega.values[:n])
    if regime == "oscillating":
        assert s["period"] == pytest.approx(f["period"], rel=PERIOD_RTOL)
        assert s["omega_amplitude"] == pytest.approx(f["omega_amplitude"], rel=PERIOD_RTOL)
    elif regime == "spinning":
        assert s["omega_mean"] == pytest.approx(f["omega_mean"], rel=SPIN_RTOL)
    else:
        assert s["growth_rate"] == pytest.approx(f["growth_rate"], rel=1e-3)


def test_the_rule_is_the_shared_classifier():
    # one piece of code: the decision recorded is classify() on the stopped run's own samples, with
    # Ω_QR and κ read from its attributes as summarize does
    _, stopped = _pair(*CASES["spinning"])
    ds = stopped.dataset
    rule = StopWhenDecided.from_attrs(ds.attrs)
    c = classify(ds.t.values, ds.omega.values, quincke_rate=rule.quincke_rate, kappa=rule.kappa)
    assert ds.attrs["stopped_when_decided"] == f"{c.regime}: {c.reason}"


def test_undecided_by_t_end_is_the_default_run():
    # μ̆ = 3000 at t = 300 is still growing (σ_r = 0.0129): the run reaches t_end, sample for sample
    # the default run, with no stopped_when_decided attribute
    full, stopped = _pair(3000.0, 300.0)
    assert "stopped_when_decided" not in stopped.dataset.attrs
    assert stopped.message == full.message
    np.testing.assert_array_equal(stopped.dataset.omega.values, full.dataset.omega.values)


def test_stop_is_validated_and_enters_the_sweep_key_only_when_not_default():
    with pytest.raises(ParameterError, match="stop"):
        MinimalNumerics(stop="soon")
    with pytest.raises(ParameterError, match="stop"):
        simulate_minimal(MinimalParams(E=1.5, mu=2000, alpha=0.3), stop="never")
    base = {"E": 1.5, "mu": 3000.0, "alpha": 0.3, "t_end": 100.0}
    a = Point.from_values(base, "minimal")
    b = Point.from_values({**base, "stop": "t_end"}, "minimal")
    c = Point.from_values({**base, "stop": "decided"}, "minimal")
    assert a.key == b.key != c.key
    assert c.integrator.stop == "decided" and a.integrator.stop == "t_end"


def test_a_minimal_sweep_row_records_the_stop(tmp_path):
    from elastoquincke.sweep import load_table, run_sweep

    base = {"E": 1.5, "alpha": 0.3, "t_end": 1000.0, "stop": "decided"}
    run_sweep({"mu": [2000.0, 5000.0]}, tmp_path / "sw", base=base, model="minimal", workers=1)
    t = load_table(tmp_path / "sw")
    assert list(t["regime"]) == ["stationary", "spinning"] and set(t["stop"]) == {"decided"}
    # measured: stopped at t = 133.35 and 436.65 (as the runs above)
    assert (t["t_stopped"] == t["t_reached"]).all() and (t["t_stopped"] < 500.0).all()
    assert t["stopped_when_decided"][0].startswith("stationary: ")


@pytest.mark.slow
def test_seeded_spinning_bisection_matches_the_blind_one_in_fewer_runs():
    # From a spinning start the bisection finds where steady spinning stops persisting: the fold
    # μ̆_sn = 3344.552 of the theory (docs/minimal.md §6). Seeded with the fold (runs at μ̆_sn (1 ∓ 0.5 %))
    # it needs fewer runs than the blind bisection of [3000, 4000] (measured 8 against 12; brackets
    # [3344.03, 3344.55] and [3343.75, 3344.73]), and the two brackets overlap (the same threshold).
    # These runs go to t_end (the default for a spinning start: near the fold the run lingers on the
    # ghost of the spinning state, which a decided run would take for spinning).
    from elastoquincke.thresholds import find_mu_cri2

    kw = dict(lo=3000.0, hi=4000.0, tol=1.0, t_end=6000.0, initial="spinning")
    seeded = find_mu_cri2(1.5, 0.3, **kw)
    blind = find_mu_cri2(1.5, 0.3, seed=False, **kw)
    assert seeded.seed == pytest.approx(3344.552, abs=1e-3) and math.isnan(blind.seed)
    assert max(seeded.lo, blind.lo) <= min(seeded.hi, blind.hi)
    assert seeded.hi - seeded.lo <= 1.0 and blind.hi - blind.lo <= 1.0
    assert seeded.evaluations < blind.evaluations
