"""Thresholds from sweeps: brackets between regimes, their refinement, the (Ω^mag)² fit, the CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from elastoquincke.cli import main
from elastoquincke.sweep import Point
from elastoquincke.thresholds import (
    SEED_DELTA,
    Threshold,
    _Job,
    _with_stop,
    amplitude_fit,
    critical_mu1_from_growth,
    find_bracket,
    refine_brackets,
    seed_brackets,
    side_cri1,
    side_cri2,
)

CRI1, CRI2 = 617.3, 1500.0


def _row(mu: float) -> dict:
    """A synthetic run: stationary below CRI1, oscillating with (Ω^mag)² = 1e-4 (μ − CRI1) up to CRI2,
    spinning above; undecided runs near CRI1 carry the sign of their growth rate."""
    if mu < CRI1:
        reg, amp, gr = (
            ("stationary", 0.0, -1e-3 * (CRI1 - mu)) if mu < CRI1 - 5 else ("undecided", math.nan, -1e-4)
        )
    elif mu < CRI2:
        reg, amp, gr = "oscillating", math.sqrt(1e-4 * (mu - CRI1)), 1e-4 * (mu - CRI1)
    else:
        reg, amp, gr = "spinning", 0.6, math.nan
    return {
        "mu": mu,
        "regime": reg,
        "omega_amplitude": amp,
        "growth_rate": gr,
        "growth_rate_stderr": 1e-6,
        "status": "completed",
    }


def test_sides_follow_the_regimes():
    assert side_cri1(_row(500)) == "below" and side_cri1(_row(700)) == "above"
    assert side_cri1(_row(2000)) == "above"  # spinning is above the Hopf onset too
    # an undecided run near the onset is placed by the sign of its growth rate
    assert _row(615)["regime"] == "undecided" and side_cri1(_row(615)) == "below"
    assert side_cri2(_row(700)) == "below" and side_cri2(_row(2000)) == "above"
    assert side_cri2(_row(615)) is None  # undecided runs are not placed for mu_cri2
    assert side_cri1({**_row(700), "status": "failed"}) is None  # failed runs are never placed


def test_find_bracket_takes_neighbours_of_different_side():
    rows = [_row(m) for m in (300, 500, 700, 1000, 2000, 3000)]
    lo, hi, note = find_bracket(rows, "mu", side_cri1)
    assert (lo["mu"], hi["mu"]) == (500, 700) and note == ""
    lo, hi, _ = find_bracket(rows, "mu", side_cri2)
    assert (lo["mu"], hi["mu"]) == (1000, 2000)
    lo, hi, note = find_bracket([_row(m) for m in (700, 800)], "mu", side_cri1)
    assert lo is None and "below mu=700" in note  # every point above: the threshold is below the grid


def test_refinement_shrinks_both_brackets_to_the_tolerance():
    rows = {float(m): _row(m) for m in (300, 500, 700, 1000, 2000, 3000)}
    calls = []

    def run(points):
        calls.append(len(points))
        return {p.params.mu: _row(p.params.mu) for p in points}

    make = lambda m: Point.from_values({"E": 1.5, "alpha": 0.3, "mu": m})  # noqa: E731
    jobs = []
    for name, side in (("mu_cri1", side_cri1), ("mu_cri2", side_cri2)):
        lo, hi, _ = find_bracket(list(rows.values()), "mu", side)
        jobs.append(_Job(Threshold(name), side, lo, hi))
    refine_brackets(jobs, rows, make, run, rounds=20, per_round=3, tol=1.0)
    b1 = (jobs[0].lo_row["mu"], jobs[0].hi_row["mu"])
    b2 = (jobs[1].lo_row["mu"], jobs[1].hi_row["mu"])
    # the brackets still contain the true thresholds and are now narrower than the tolerance
    assert b1[0] < CRI1 <= b1[1] and b1[1] - b1[0] <= 1.0
    assert b2[0] < CRI2 <= b2[1] and b2[1] - b2[0] <= 1.0
    # both brackets are refined in the same rounds (3 runs each per round, batched together)
    assert calls[0] == 6


def _search(seeds, grid=(300, 500, 700, 1000, 2000, 3000), tol=1.0, per_round=1):
    """Seeded (``seeds``) or blind (``{}``) search on the synthetic runs; returns (jobs, runs made)."""
    rows = {float(m): _row(m) for m in grid}
    made = []

    def run(points):
        made.extend(p.params.mu for p in points)
        return {p.params.mu: _row(p.params.mu) for p in points}

    make = lambda m: Point.from_values({"E": 1.5, "alpha": 0.3, "mu": m})  # noqa: E731
    jobs = []
    for name, side in (("mu_cri1", side_cri1), ("mu_cri2", side_cri2)):
        lo, hi, _ = find_bracket(list(rows.values()), "mu", side)
        jobs.append(_Job(Threshold(name), side, lo, hi))
    seed_brackets(jobs, seeds, rows, make, run)
    refine_brackets(jobs, rows, make, run, rounds=30, per_round=per_round, tol=tol)
    return jobs, made


def _bracket(job):
    return job.lo_row["mu"], job.hi_row["mu"]


def test_seeded_search_brackets_the_same_thresholds_in_fewer_runs_synthetic():
    blind, n_blind = _search({})
    # seeds 0.1 % off the true thresholds (as the exact values are off the simulations' own)
    seeded, n_seeded = _search({"mu_cri1": CRI1 * 1.001, "mu_cri2": CRI2 * 0.999})
    for b, s, true in zip(blind, seeded, (CRI1, CRI2)):
        lo, hi = _bracket(s)
        assert lo < true <= hi and hi - lo <= 1.0
        assert max(lo, _bracket(b)[0]) <= min(hi, _bracket(b)[1])  # the same threshold
    assert [s.th.seed_runs for s in seeded] == [2, 2]  # one try each: μ_seed (1 ∓ 0.5 %)
    assert len(n_seeded) < len(n_blind)  # measured: 11 runs against 18
    # a seed far off (5 %): both first runs fall above, each next try is 4× wider, below only
    off, n_off = _search({"mu_cri1": CRI1 * 1.05})
    lo, hi = _bracket(off[0])
    assert lo < CRI1 <= hi and hi - lo <= 1.0
    v = CRI1 * 1.05
    assert off[0].th.seed_runs == 4 and n_off[:4] == pytest.approx(
        [v * (1 - SEED_DELTA), v * (1 + SEED_DELTA), v * (1 - 4 * SEED_DELTA), v * (1 - 16 * SEED_DELTA)])


def test_seeded_search_without_a_grid_and_a_seed_outside_the_grid_bracket():
    # no grid: the two seed runs alone give the bracket
    jobs, made = _search({"mu_cri1": CRI1 * 1.001}, grid=())
    assert len(made) - jobs[0].th.rounds == 2 and _bracket(jobs[0])[0] < CRI1 <= _bracket(jobs[0])[1]
    # a seed outside the grid's bracket is not used (refined blind, with a note)
    jobs, _ = _search({"mu_cri2": 900.0})
    assert jobs[1].th.seed_runs == 0 and "outside the bracket" in jobs[1].th.note


def test_stop_enters_the_base_only_when_not_default():
    base = {"E": 1.5, "alpha": 0.3, "mu": 700.0}
    assert "stop" not in _with_stop(base, "t_end") and _with_stop(base, "decided")["stop"] == "decided"
    assert _with_stop({**base, "stop": "t_end"}, "decided")["stop"] == "t_end"  # base wins
    key = Point.from_values(base).key
    assert Point.from_values(_with_stop(base, "t_end")).key == key != Point.from_values(
        _with_stop(base, "decided")).key


def test_seeded_growth_search_matches_the_blind_one_in_fewer_runs(tmp_path):
    # Simulations at N = 21 (bdf2, Δt = 0.01, t = 300; the fast figures' sweep numerics), Ē = 1.5,
    # α = 0.3. The seed is the exact μ̄_cri1 = 633.41 of the discretised model at N = 21
    # (stability.linear.critical_mu1). Within about 1 % of μ̄_cri1 a growing run of t = 300 grows by
    # less than a factor e and its σ_r cannot be fitted, so the tolerance (26) and the seed half-width
    # (2 %) keep both searches out of that band: the blind search bisects [400, 1000] five times.
    base = dict(E=1.5, alpha=0.3, n=21, dt=1e-2, t_end=300.0, save_every=0.05, shape_every=10.0)
    kw = dict(base=base, rounds=12, mu_tol=26.0, seed_delta=0.02)
    blind, rows_b = critical_mu1_from_growth([400.0, 1000.0], store=tmp_path / "b", seed=False, **kw)
    seeded, rows_s = critical_mu1_from_growth([400.0, 1000.0], store=tmp_path / "s", **kw)
    assert seeded.seed == pytest.approx(633.41, abs=0.01) and "exact stability" in seeded.seed_source
    (lo, hi), (blo, bhi) = seeded.bracket, blind.bracket
    assert hi - lo <= 26.0 and bhi - blo <= 26.0 and max(lo, blo) <= min(hi, bhi)
    assert len(rows_s) < len(rows_b)  # measured: 4 runs against 7
    assert seeded.seed_runs == 2 and seeded.rounds == 0
    # both interpolated values agree with the exact one to 0.1 % (measured 633.66, 633.55)
    assert seeded.value == pytest.approx(633.41, rel=1e-3) and blind.value == pytest.approx(633.41, rel=1e-3)
    # every run stopped when decided where it could, and its row says so
    by_mu = {r["mu"]: r for r in rows_s}
    assert by_mu[400.0]["stop"] == "decided" and by_mu[400.0]["stopped_when_decided"].startswith("stationary")
    assert by_mu[400.0]["t_stopped"] == by_mu[400.0]["t_reached"] < 300.0
    near = by_mu[seeded.bracket[0]]
    assert near["stopped_when_decided"] == "" and math.isnan(near["t_stopped"]) and near["t_reached"] == 300.0
    # without a grid the two seeded runs (cached now) are the whole search; the seed is cached too
    assert len(list((tmp_path / "s" / "seeds").glob("*.json"))) == 1
    alone, rows_a = critical_mu1_from_growth([], store=tmp_path / "s", **kw)
    assert alone.bracket == seeded.bracket and len(rows_a) == 2 and alone.seed == seeded.seed


def test_amplitude_fit_recovers_the_hopf_point():
    rows = [_row(m) for m in np.linspace(620, 700, 6)]
    fit = amplitude_fit(rows, lo=625.0)
    # (Ω^mag)² is exactly linear here, so the extrapolated onset is CRI1 to round-off, with R² = 1
    assert fit.mu_c == pytest.approx(CRI1, rel=1e-9)
    assert fit.r2 == pytest.approx(1.0, abs=1e-12)
    assert fit.n_points == 5  # only points above lo count (620 is left out)
    assert amplitude_fit(rows[:1], lo=0.0) is None  # one point is no line


def test_cli_thresholds_prints_the_brackets(tmp_path):
    r = CliRunner().invoke(
        main,
        [
            "thresholds",
            "--E",
            "1.5",
            "--alpha",
            "0.3",
            "--mu",
            "600,2000",
            "--n",
            "21",
            "--t-end",
            "1",
            "--rounds",
            "0",
            "--fit-points",
            "0",
            "--blind",
            "--workers",
            "1",
            "--no-progress",
            "--json",
            "--out",
            str(tmp_path / "th"),
        ],
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout.strip().splitlines()[-1])
    # the documented keys are there (runs this short decide nothing: the values may be null)
    for k in ("mu_cri1", "mu_cri1_bracket", "mu_cri2", "mu_cri2_bracket", "mu_cri1_extrapolated", "runs",
              "mu_cri1_seed", "mu_cri2_seed_runs"):
        assert k in d
    assert d["runs"] == 2 and d["E"] == 1.5
    assert (tmp_path / "th" / "thresholds.json").exists() and (tmp_path / "th" / "summary.csv").exists()
