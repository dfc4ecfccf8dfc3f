"""CLI end to end: lsa, critical, rigid-rod, design (cli/theory.py)."""

import json

import pytest
from click.testing import CliRunner

from elastoquincke.cli import main
from elastoquincke.theory import dispersion
from reference import E_CRI_ROD_ALPHA03, MU_CRI1_FULL_LSA, MU_CRI1_LEADING_ORDER


@pytest.fixture
def run():
    runner = CliRunner()

    def _run(*args):
        return runner.invoke(main, list(args))

    return _run


def _json(res):
    assert res.exit_code == 0, res.output
    return json.loads(res.output)


def test_lsa_single(run):
    out = _json(run("lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "635", "--json"))
    assert out["E"] == 1.5 and out["mu"] == 635 and out["model"] == "leading-order"
    # our leading-order value at the reference point (docs/theory.md, rel 1e-6)
    assert out["sigma_r"] == pytest.approx(0.0400835, rel=1e-5)
    assert out["sigma_i"] == pytest.approx(0.2834511, rel=1e-5)
    full = _json(run("lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "635", "--model", "full", "--json"))
    assert full["sigma_r"] == pytest.approx(dispersion.lsa_sigma(1.5, 0.3, 635, "full").real, rel=1e-9)


def test_lsa_range_and_plot(run, tmp_path):
    png = tmp_path / "sigma.png"
    out = _json(run("lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "300:900:200", "--json",
                    "--plot", str(png)))
    assert [r["mu"] for r in out["rows"]] == [300, 500, 700, 900]
    assert png.stat().st_size > 1000
    text = run("lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "300,600")
    assert text.exit_code == 0 and "sigma_r" in text.output


def test_critical(run, tmp_path):
    out = _json(run("critical", "--E", "1.5", "--alpha", "0.3", "--json"))
    assert out["mu_cri1"] == pytest.approx(MU_CRI1_LEADING_ORDER, rel=1e-4)
    out = _json(run("critical", "--E", "1.5", "--alpha", "0.3", "--model", "full", "--json"))
    assert out["mu_cri1"] == pytest.approx(MU_CRI1_FULL_LSA, rel=1e-4)
    png = tmp_path / "crit.png"
    out = _json(run("critical", "--E", "1.3,1.5", "--alpha", "0.3,0.4", "--json", "--plot", str(png)))
    assert len(out["rows"]) == 4 and png.stat().st_size > 1000


def test_critical_dispatches_through_its_model_table(run, monkeypatch):
    from elastoquincke.cli import theory as cli_theory

    monkeypatch.setitem(cli_theory.CRITICAL_MODELS, "exact", lambda E, alpha, **kw: 100.0 * E)
    out = _json(run("critical", "--E", "1.5", "--alpha", "0.3", "--model", "exact", "--json"))
    assert out["mu_cri1"] == 150.0
    assert set(cli_theory.CRITICAL_MODELS) == {"leading-order", "full", "exact"}


def test_rigid_rod(run):
    out = _json(run("rigid-rod", "--alpha", "0.3", "--json"))
    assert round(out["E_cri"], 3) == E_CRI_ROD_ALPHA03  # Appendix C table
    out = _json(run("rigid-rod", "--alpha", "0.3", "--E", "2.0", "--json"))
    assert out["omega"] > 0 and out["regime"] == "spinning"


def test_design(run):
    out = _json(run("design", "--json"))
    assert out["behaviour"] == "self-oscillating" and out["units"]["E_cri"] == "V/m"
    out = _json(run("design", "--viscosity", "3 mPa*s", "--field", "2 MV/m", "--json"))
    assert out["behaviour"] == "spinning"
    res = run("design")
    assert res.exit_code == 0 and "behaviour" in res.output


@pytest.mark.parametrize("args, name", [
    (("lsa", "--E", "1.5", "--alpha", "-0.3", "--mu", "635", "--json"), "alpha"),
    (("lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "-5", "--json"), "mu"),
    (("lsa", "--E", "x", "--alpha", "0.3", "--mu", "635"), "E"),
    (("lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "635", "--model", "bogus"), "model"),
    (("critical", "--E", "1.5", "--alpha", "0.3", "--eps", "0.9"), "eps"),
    (("critical", "--E", "1.5"), "alpha"),
    (("critical", "--E", "1.5", "--alpha", "0.3", "--model", "nope"), "model"),
    (("rigid-rod", "--alpha", "0"), "alpha"),
    (("design", "--viscosity", "3 m"), "viscosity"),
    (("design", "--field", "2 kg"), "field"),
])
def test_bad_input_exit_2(run, args, name):
    res = run(*args)
    assert res.exit_code == 2
    assert name in res.output
