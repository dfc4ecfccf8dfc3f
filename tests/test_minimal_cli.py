"""``elastoquincke minimal ...`` end to end through click's CliRunner."""

from __future__ import annotations

import json

import pytest
import xarray as xr
from click.testing import CliRunner

from elastoquincke.cli import main
from reference import MINIMAL_PERIOD_MU3000


@pytest.fixture
def runner():
    return CliRunner()


def _json(result):
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout.strip().splitlines()[-1])


def test_run_json_and_netcdf(runner, tmp_path):
    out = tmp_path / "run.nc"
    r = runner.invoke(
        main,
        [
            "minimal",
            "run",
            "--E",
            "1.5",
            "--alpha",
            "0.3",
            "--mu",
            "3000",
            "--t-end",
            "4000",
            "--out",
            str(out),
            "--json",
        ],
    )
    obj = _json(r)
    for k in ("regime", "omega_amplitude", "omega1_amplitude", "omega_mean", "period"):
        assert k in obj
    assert obj["regime"] == "oscillating"
    # the μ̆ = 3000 limit cycle of tests/test_minimal_sim.py (source in tests/reference.py)
    assert obj["period"] == pytest.approx(MINIMAL_PERIOD_MU3000, rel=1e-4)
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert ds.attrs["model"] == "minimal" and ds.attrs["mu"] == 3000.0
    ds.close()


def test_lsa_json_single_and_range(runner, tmp_path):
    obj = _json(
        runner.invoke(main, ["minimal", "lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "2000", "--json"])
    )
    # Appendix D at μ̆ = 2000: σ = −0.0205625 ± 0.207640 i (corrected eq. sigma_linker)
    assert obj["sigma_r"] == pytest.approx(-0.02056246, rel=1e-6)
    assert obj["sigma_i"] == pytest.approx(0.20764004, rel=1e-6)
    png = tmp_path / "b.png"
    r = runner.invoke(
        main,
        [
            "minimal",
            "lsa",
            "--E",
            "1.5",
            "--alpha",
            "0.3",
            "--mu",
            "100:5000:50",
            "--json",
            "--plot",
            str(png),
        ],
    )
    obj = _json(r)
    assert len(obj["rows"]) == 99 and png.stat().st_size > 10_000
    r = runner.invoke(main, ["minimal", "lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "100,200"])
    assert r.exit_code == 0 and "sigma_r" in r.stdout.splitlines()[0]


def test_critical_json(runner):
    obj = _json(runner.invoke(main, ["minimal", "critical", "--E", "1.5", "--alpha", "0.3", "--json"]))
    assert obj["mu_cri0"] == pytest.approx(345, abs=1)  # §5.3
    assert obj["mu_cri1"] == pytest.approx(2513, rel=1e-3)  # §5.3
    assert "mu_cri2" not in obj


def test_diagram_small(runner, tmp_path):
    png, nc = tmp_path / "a.png", tmp_path / "a.nc"
    r = runner.invoke(
        main,
        [
            "minimal",
            "diagram",
            "--E",
            "1.5",
            "--alpha",
            "0.3",
            "--mu",
            "3000,5000",
            "--fast",
            "--workers",
            "1",
            "--no-progress",
            "--out",
            str(png),
            "--data",
            str(nc),
            "--json",
        ],
    )
    obj = _json(r)
    assert [p["regime"] for p in obj["points"]] == ["oscillating", "spinning"]
    assert png.stat().st_size > 10_000
    ds = xr.open_dataset(nc, engine="h5netcdf")
    assert list(ds["regime"].values) == ["oscillating", "spinning"]
    ds.close()


@pytest.mark.parametrize(
    "args,name",
    [
        (["run", "--E", "1.5", "--alpha", "-0.3", "--mu", "3000"], "--alpha"),
        (["run", "--E", "1.5", "--alpha", "0.3", "--mu", "0"], "--mu"),
        (["run", "--E", "1.5", "--alpha", "0.3", "--mu", "3000", "--t-end", "-5"], "--t-end"),
        (["run", "--E", "1.5", "--alpha", "0.3", "--mu", "3000", "--t-end", "nan"], "--t-end"),
        (["run", "--E", "1.5", "--alpha", "0.3", "--mu", "3000", "--t-end", "1e12"], "t_end"),
        (["run", "--E", "1.5", "--alpha", "0.3", "--mu", "3000", "--rtol", "0"], "--rtol"),
        (["run", "--E", "1.5", "--alpha", "0.3", "--mu", "3000", "--atol", "nan"], "--atol"),
        (["run", "--E", "1.5", "--alpha", "0.3", "--mu", "3000", "--method", "Euler"], "--method"),
        (["run", "--E", "1.5", "--alpha", "0.3", "--mu", "3000", "--out", "{file}/r.nc"], "--out"),
        (["run", "--E", "1.5", "--alpha", "0.3", "--mu", "3000", "--out", "{dir}"], "--out"),
        (["run", "--E", "1.5", "--alpha", "0.3", "--mu", "3000", "--out", ""], "--out"),
        (["run", "--E", "abc", "--alpha", "0.3", "--mu", "3000"], "--E"),
        (["run", "--alpha", "0.3", "--mu", "3000"], "--E"),
        (["lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "5:1:1"], "--mu"),
        (["lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "x"], "--mu"),
        (["lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "1:1e9:1"], "--mu"),
        (["lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "100", "--eps", "0.9"], "--eps"),
        (["lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "100", "--plot", "{file}/b.png"], "--plot"),
        (["lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "100", "--plot", "b.xyz"], "--plot"),
        (["lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "100", "--simulate", "-1"], "--simulate"),
        (["critical", "--E", "-1", "--alpha", "0.3"], "--E"),
        (["critical", "--E", "1.5", "--alpha", "0.3", "--secondary", "--tol", "nan"], "--tol"),
        (["critical", "--E", "1.5", "--alpha", "0.3", "--secondary", "--lo", "5000", "--hi", "4000"], "--hi"),
        (["diagram", "--E", "1.5", "--alpha", "0.3", "--workers", "0"], "--workers"),
        (["diagram", "--E", "1.5", "--alpha", "0.3", "--mu", "-5"], "--mu"),
        (["diagram", "--E", "1.5", "--alpha", "0.3", "--out", "{file}/a.png"], "--out"),
        (["diagram", "--E", "1.5", "--alpha", "0.3", "--data", "{file}/a.nc"], "--data"),
    ],
)
def test_bad_input_is_a_usage_error(runner, tmp_path, args, name):
    # issue 11: every bad value or output path is refused before anything is computed: exit code 2,
    # one "Error:" line that names the option, no traceback
    (tmp_path / "file").write_text("x")
    args = [a.replace("{file}", str(tmp_path / "file")).replace("{dir}", str(tmp_path)) for a in args]
    r = runner.invoke(main, ["minimal", *args])
    assert r.exit_code == 2, r.output
    err = [ln for ln in r.output.splitlines() if ln.startswith("Error")]
    assert len(err) == 1 and name in err[0], r.output
    assert "Traceback" not in r.output
    assert r.exception is None or isinstance(r.exception, SystemExit)


def test_critical_secondary_reports_progress_on_stderr(runner):
    # issue 11: the μ̆_cri2 bisection (about a minute) says what it does; here a short bracket of
    # short runs: the two ends, then one bisection step
    r = runner.invoke(
        main,
        ["minimal", "critical", "--E", "1.5", "--alpha", "0.3", "--secondary", "--lo", "3500", "--hi", "6000",
         "--tol", "1500", "--t-end", "1500", "--json"],
    )
    assert r.exit_code == 0, r.output
    lines = r.stderr.splitlines()
    assert lines[0].startswith("mu_cri2: bisection over [3500, 6000]")
    assert [ln.split(":")[1].strip() for ln in lines[1:]][:2] == ["mu=3500", "mu=6000"]
    assert len(lines) == 1 + 3
    obj = json.loads(r.stdout.strip().splitlines()[-1])
    assert obj["mu_cri2_bracket"] == [3500.0, 4750.0] or obj["mu_cri2_bracket"] == [4750.0, 6000.0]
