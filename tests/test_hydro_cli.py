"""--hydrodynamics on stability, critical --model exact, sweep, thresholds and figure 7 (issue 14):
what each computes with interactions, the one-line refusals of what is not implemented (exit 2), and
sweep cache keys that never serve an interacting point from a local entry."""

import json

import pandas as pd
import pytest
from click.testing import CliRunner

from elastoquincke.cli import main
from elastoquincke.params import Numerics, Params
from elastoquincke.stability import interactions
from elastoquincke.sweep import Point, point_key, run_sweep


@pytest.fixture
def run():
    runner = CliRunner()

    def _run(*args):
        return runner.invoke(main, [str(a) for a in args])

    return _run


def _json(res):
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)  # the sweep reports progress on stderr


def _refused(res, *words):
    """Exit 2 with one error line (no traceback) that names ``words``."""
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    errors = [ln for ln in res.output.splitlines() if ln.startswith("Error:")]
    assert len(errors) == 1, res.output
    for w in words:
        assert w in errors[0], errors[0]


def test_stability_with_interactions_is_the_extrapolated_step_map(run):
    """stability --hydrodynamics rpy prints the Richardson extrapolation of sigma_BE at dt, dt/2 of
    interactions.step_spectrum (same function, so to round-off) and log|lambda|/dt at dt."""
    out = _json(run("stability", "--E", 1.5, "--alpha", 0.3, "--mu", 600, "--n", 21,
                    "--hydrodynamics", "rpy", "--spectrum", 2, "--json"))
    ref = interactions.sigma_extrapolated(Params(E=1.5, mu=600.0, alpha=0.3, hydrodynamics="rpy"), 21, 5e-3)
    assert out["hydrodynamics"] == "rpy" and out["n"] == 21 and out["dt"] == 5e-3
    assert out["sigma_r"] == pytest.approx(ref["sigma"].real, abs=1e-12)
    assert out["sigma_i"] == pytest.approx(abs(ref["sigma"].imag), abs=1e-12)
    assert out["sigma_r_dt"] == pytest.approx(ref["sigma_dt"].real, abs=1e-12)
    assert out["growing"] is True  # mu = 600 is above the interacting onset (565 at N = 21)
    assert len(out["spectrum"]) == 2


def test_stability_refusals(run):
    _refused(run("stability", "--E", 1.5, "--alpha", 0.3, "--mu", 600, "--n", 21, "--hydrodynamics", "rpy",
                 "--frame", "corotating"), "--frame")


def test_critical_refusals(run):
    _refused(run("critical", "--E", 1.5, "--alpha", 0.3, "--hydrodynamics", "rpy"), "--model exact")
    _refused(run("critical", "--E", 1.5, "--alpha", 0.3, "--model", "full", "--n", 21), "--n")


def test_critical_exact_local_on_a_small_grid(run):
    """--n reaches the exact model: N = 21 gives stability.linear.critical_mu1 at N = 21 (633.412)."""
    out = _json(run("critical", "--E", 1.5, "--alpha", 0.3, "--model", "exact", "--n", 21, "--json"))
    assert out["hydrodynamics"] == "local"
    assert out["mu_cri1"] == pytest.approx(633.4124, rel=1e-5)


@pytest.mark.slow
def test_critical_exact_with_interactions(run):
    """critical --model exact --hydrodynamics rpy, N = 21: the zero of the interacting step map's sigma_r,
    565.197 (measured; docs/hydrodynamics.md gives the converged values), below the local 633.412."""
    out = _json(run("critical", "--E", 1.5, "--alpha", 0.3, "--model", "exact", "--n", 21,
                    "--hydrodynamics", "rpy", "--json"))
    assert out["hydrodynamics"] == "rpy"
    assert out["mu_cri1"] == pytest.approx(565.197, rel=2e-5)


def test_sweep_refuses_what_is_not_implemented(run, tmp_path):
    out = tmp_path / "sw"
    # (rpy with --scheme bdf2 is implemented: numerics/hydro_bdf2.py; bdf2-adaptive has none)
    _refused(run("sweep", "--E", 1.5, "--mu", 600, "--alpha", 0.3, "--hydrodynamics", "rpy", "--scheme",
                 "bdf2-adaptive", "--out", out, "--workers", 1, "--no-progress"), "scheme='bdf2-adaptive'",
             "paper")
    _refused(run("sweep", "--E", 1.5, "--mu", 600, "--alpha", 0.3, "--hydrodynamics", "rpy", "--model",
                 "minimal", "--out", out, "--workers", 1, "--no-progress"), "minimal")
    _refused(run("thresholds", "--E", 1.5, "--alpha", 0.3, "--mu", "500,700", "--hydrodynamics", "rpy",
                 "--scheme", "bdf2-adaptive", "--workers", 1, "--no-progress", "--out", tmp_path / "th"),
             "scheme='bdf2-adaptive'")
    _refused(run("figure", "3", "--hydrodynamics", "rpy", "--out", tmp_path), "figure 7")


def test_sweep_refuses_interactions_in_3d_before_running(tmp_path):
    """A grid point that no stepper implements (rpy with motion='3d' and scheme='bdf2-adaptive') is
    refused before any point runs (ParameterError from the registry's check_compatible), not recorded
    as a failed point."""
    from elastoquincke.errors import ParameterError

    pts = [Point(Params(E=1.5, mu=600.0, alpha=0.3, motion="3d", hydrodynamics="rpy"),
                 Numerics(n=11, dt=5e-3, t_end=0.1, scheme="bdf2-adaptive"))]
    with pytest.raises(ParameterError, match="rpy"):
        run_sweep(None, tmp_path / "sw3d", points=pts, workers=1)
    assert not (tmp_path / "sw3d" / "points").exists() or not any((tmp_path / "sw3d" / "points").iterdir())


def test_interacting_point_is_never_served_from_a_local_cache_entry(run, tmp_path):
    """The key hashes hydrodynamics (a non-default field enters the key), so a store that holds the
    local point computes the interacting one; and --hydrodynamics rpy without --scheme runs the default
    scheme bdf2 (numerics/hydro_bdf2.py)."""
    num = Numerics(n=11, dt=5e-3, t_end=0.1, scheme="paper")
    p_local = Params(E=1.5, mu=600.0, alpha=0.3)
    assert point_key(p_local, num) != point_key(p_local.replace(hydrodynamics="rpy"), num)
    out = tmp_path / "sw"
    common = ["--E", 1.5, "--mu", 600, "--alpha", 0.3, "--n", 11, "--t-end", 0.1, "--out", out,
              "--workers", 1, "--no-progress", "--json"]
    first = _json(run("sweep", "--scheme", "paper", *common))
    assert (first["computed"], first["cached"]) == (1, 0)
    second = _json(run("sweep", "--scheme", "paper", "--hydrodynamics", "rpy", *common))
    assert (second["computed"], second["cached"]) == (1, 0)  # not the local entry
    again = _json(run("sweep", "--scheme", "paper", "--hydrodynamics", "rpy", *common))
    assert (again["computed"], again["cached"]) == (0, 1)  # its own entry
    bdf = _json(run("sweep", "--hydrodynamics", "rpy", *common))
    assert (bdf["computed"], bdf["cached"]) == (1, 0)  # the default scheme: not the paper entry
    assert set(pd.read_csv(bdf["table"])["scheme"]) == {"bdf2"}
    # the same through the API: the two points have different rows (the motion differs)
    pts = [Point(p_local, num), Point(p_local.replace(hydrodynamics="rpy"), num)]
    res = run_sweep(None, tmp_path / "api", points=pts, store=out, workers=1)
    assert (res.computed, res.cached) == (0, 2)
    tab = res.table.set_index("hydrodynamics")
    assert tab.loc["rpy", "scheme"] == "paper"
    assert tab.loc["rpy", "omega_mean"] != tab.loc["local", "omega_mean"]


def test_interacting_thresholds_seed_from_the_interacting_step_map():
    """thresholds with hydrodynamics='rpy': mu_cri1 seeded by the interacting stepper's own onset
    (|lambda| = 1 at the runs' dt; N = 21: 565.666, measured, the Brent tolerance 1e-5), mu_cri2
    unseeded, and the sources say so."""
    from elastoquincke.thresholds import threshold_seeds

    values, sources = threshold_seeds({"E": 1.5, "alpha": 0.3, "n": 21, "hydrodynamics": "rpy",
                                       "scheme": "paper"})
    assert values["mu_cri1"] == pytest.approx(565.666, rel=2e-5)
    assert "with interactions" in sources["mu_cri1"] and "N = 21" in sources["mu_cri1"]
    assert "mu_cri2" not in values and "unseeded" in sources["mu_cri2"]


def test_figure7_interacting_context_forces_the_paper_scheme():
    """figure 7 --hydrodynamics rpy: every run of the figure carries hydrodynamics='rpy', scheme='paper'
    and dt <= 5e-3 (the fast sweeps' 1e-2 is beyond the paper scheme's beta_p*dt <= 0.5), in sweep
    folders of their own."""
    from elastoquincke.figures import fig7
    from elastoquincke.figures.cache import context

    with context(fast=True, workers=1) as ctx:
        ictx = fig7._Interacting(ctx, "rpy")
        for kind in ("single", "sweep"):
            num = ictx.numerics(kind)
            assert num["hydrodynamics"] == "rpy" and num["scheme"] == "paper" and num["dt"] <= 5e-3
            assert ctx.numerics(kind).get("hydrodynamics", "local") == "local"  # the local context unchanged
        assert ictx.mode == "fast-rpy" and ictx.store is ctx.store
        p = Point.from_values({"E": 1.5, "mu": 635.0, "alpha": 0.3, **ictx.numerics("sweep")})
        assert p.params.hydrodynamics == "rpy"
    with pytest.raises(Exception, match="hydrodynamics"):
        fig7.make(".", hydrodynamics="nonlocal")
