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
    Threshold,
    _Job,
    amplitude_fit,
    find_bracket,
    refine_brackets,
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
    for k in ("mu_cri1", "mu_cri1_bracket", "mu_cri2", "mu_cri2_bracket", "mu_cri1_extrapolated", "runs"):
        assert k in d
    assert d["runs"] == 2 and d["E"] == 1.5
    assert (tmp_path / "th" / "thresholds.json").exists() and (tmp_path / "th" / "summary.csv").exists()
