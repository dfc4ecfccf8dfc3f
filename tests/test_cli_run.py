"""The run commands end to end: run → analyze → plot → animate, bad input, resume, demo settings."""

from __future__ import annotations

import json
import os

import numpy as np
from click.testing import CliRunner
from PIL import Image

from elastoquincke.cli import main
from elastoquincke.io import open_run

ARGS = ["--E", "1.5", "--mu", "1000", "--alpha", "0.3", "--n", "31", "--t-end", "8", "--eps-P", "0.05"]


def test_run_analyze_plot_animate(tmp_path):
    runner = CliRunner()
    out = tmp_path / "r.nc"
    res = runner.invoke(main, ["run", *ARGS, "--out", str(out), "--no-progress", "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout.strip().splitlines()[-1])
    assert summary["status"] == "completed"
    assert summary["max_torque_residual"] < 1e-9  # torque balance holds in the file, too
    res = runner.invoke(main, ["analyze", str(out), "--json"])
    assert res.exit_code == 0, res.output
    js = json.loads(res.stdout)
    for key in ("regime", "omega_amplitude", "omega_mean", "period", "growth_rate", "swim_speed",
                "max_inextensibility_error", "max_torque_residual"):
        assert key in js
    assert js["regime"] in ("stationary", "oscillating", "spinning", "undecided")
    res = runner.invoke(main, ["plot", str(out), "--out", str(tmp_path / "r.png")])
    assert res.exit_code == 0, res.output
    with Image.open(tmp_path / "r.png") as im:
        assert im.size[0] > 500
    res = runner.invoke(main, ["animate", str(out), "--out", str(tmp_path / "r.gif"), "--max-frames", "8"])
    assert res.exit_code == 0, res.output
    with Image.open(tmp_path / "r.gif") as im:
        assert im.n_frames == 8


def test_resume_from_cli(tmp_path):
    runner = CliRunner()
    out = tmp_path / "r.nc"
    assert runner.invoke(main, ["run", *ARGS[:-4], "--t-end", "4", "--eps-P", "0.05", "--out", str(out),
                                "--no-progress"]).exit_code == 0
    res = runner.invoke(main, ["run", "--resume", str(out), "--t-end", "8", "--no-progress"])
    assert res.exit_code == 0, res.output
    full = tmp_path / "full.nc"
    assert runner.invoke(main, ["run", *ARGS, "--out", str(full), "--no-progress"]).exit_code == 0
    np.testing.assert_array_equal(open_run(out).omega.values, open_run(full).omega.values)
    res = runner.invoke(main, ["run", "--resume", str(out), "--mu", "3"])
    assert res.exit_code == 2 and "only --t-end" in res.output


def test_bad_input_exit_code_2_with_message(tmp_path):
    runner = CliRunner()
    res = runner.invoke(main, ["run", "--E", "1.5", "--mu", "635", "--alpha", "-0.3", "--out",
                               str(tmp_path / "x.nc")])
    assert res.exit_code == 2
    assert "alpha (sphere radius / filament length) must be > 0, got -0.3" in res.output
    res = runner.invoke(main, ["run", "--E", "1.5", "--mu", "635"])
    assert res.exit_code == 2 and "--alpha" in res.output
    res = runner.invoke(main, ["run", "--E", "1.5", "--mu", "635", "--alpha", "0.3", "--n", "4"])
    assert res.exit_code == 2 and "'--n'" in res.output and ">=9" in res.output
    res = runner.invoke(main, ["analyze", str(tmp_path / "missing.nc")])
    assert res.exit_code == 2 and "does not exist" in res.output
    bad = tmp_path / "bad.toml"
    bad.write_text("[params]\nE = 1.5\nmu = 635\nalpha = 0.3\ncolour = 1\n")
    res = runner.invoke(main, ["run", "--config", str(bad)])
    assert res.exit_code == 2 and "colour" in res.output


def test_config_file(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[params]\nE = 1.5\nmu = 1000\nalpha = 0.3\n[numerics]\nn = 21\nt_end = 2\n")
    out = tmp_path / "c.nc"
    res = CliRunner().invoke(main, ["run", "--config", str(cfg), "--dt", "2.5e-3", "--out", str(out),
                                    "--no-progress"])
    assert res.exit_code == 0, res.output
    ds = open_run(out)
    assert (ds.attrs["n"], ds.attrs["dt"], ds.attrs["mu"]) == (21, 2.5e-3, 1000.0)


def test_blown_up_run_exit_code_3(tmp_path):
    res = CliRunner().invoke(main, ["run", "--E", "1.5", "--mu", "635", "--alpha", "0.3", "--n", "31",
                                    "--dt", "1e-2", "--t-end", "10", "--out", str(tmp_path / "b.nc"),
                                    "--scheme", "paper", "--no-progress"])
    assert res.exit_code == 3
    assert "beta_p*dt" in res.output
    assert open_run(tmp_path / "b.nc").attrs["status"] == "blown_up"


def test_demo_command_writes_result_figure_and_summary(tmp_path, monkeypatch):
    # The README's main job, shortened (t_end) so that the test stays fast; the real demo runs to 500.
    from elastoquincke.cli import run as run_module

    monkeypatch.setitem(run_module.DEMO, "t_end", 5.0)
    res = CliRunner().invoke(main, ["demo", "--out", str(tmp_path / "d"), "--no-progress"])
    assert res.exit_code == 0, res.output
    for name in ("demo.nc", "demo.png", "summary.json"):
        assert (tmp_path / "d" / name).stat().st_size > 0
    assert json.loads((tmp_path / "d" / "summary.json").read_text())["status"] == "completed"


def _one_line_error(res, option: str) -> None:
    """Exit code 2, no traceback, and one ``Error:`` line that names the option."""
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    assert res.exception is None or isinstance(res.exception, SystemExit)
    errors = [ln for ln in res.output.splitlines() if ln.startswith("Error:")]
    assert len(errors) == 1 and option in errors[0], res.output


def test_bad_values_of_every_run_option(tmp_path):
    good = ["--E", "1.5", "--mu", "635", "--alpha", "0.3", "--n", "21", "--t-end", "1", "--no-progress"]
    afile = tmp_path / "afile"
    afile.write_text("x")
    locked = tmp_path / "ro"
    locked.mkdir()
    locked.chmod(0o500)
    cases = [
        (["--checkpoint-every", "nan"], "--checkpoint-every"),
        (["--checkpoint-every", "0"], "--checkpoint-every"),
        (["--checkpoint-every", "-1"], "--checkpoint-every"),
        (["--out", ""], "--out"),
        (["--out", str(afile / "x.nc")], "--out"),
        (["--out", str(tmp_path)], "--out"),
        (["--dt", "nan"], "--dt"),
        (["--dt", "-1"], "--dt"),
        (["--t-end", "inf"], "--t-end"),
        (["--E", "nan"], "--E"),
        (["--E", "1e300"], "E (field strength"),
        (["--save-every", "0.0123"], "--save-every"),
        (["--shape-every", "0.123"], "--shape-every"),
        (["--n", "1000000"], "--n"),
        (["--max-inextensibility-error", "0"], "--max-inextensibility-error"),
        (["--scheme", "rk4"], "scheme"),
        (["--eps", "0"], "--eps"),
        (["--eps", "0.7"], "eps (filament slenderness"),
        (["--R", "-1"], "--R"),
        (["--S", "nan"], "--S"),
        (["--S", "1"], "S (permittivity ratio"),
        (["--beta-p", "-1"], "--beta-p"),
        (["--eps-P", "inf"], "--eps-P"),
        (["--theta0", "nan"], "--theta0"),
        (["--mu", "-5"], "mu (elasto-electro-viscous"),
        (["--config", str(tmp_path / "none.toml")], "does not exist"),
    ]
    if os.geteuid() != 0:  # root writes anywhere
        cases.append((["--out", str(locked / "x.nc")], "--out"))
    runner = CliRunner()
    for extra, option in cases:
        res = runner.invoke(main, ["run", *good, "--out", str(tmp_path / "ok.nc"), *extra])
        _one_line_error(res, option)
    assert not (tmp_path / "ok.nc").exists()  # every check came before computing
    locked.chmod(0o700)


def test_bad_input_of_the_reading_commands(tmp_path):
    import xarray as xr

    table = tmp_path / "summary.nc"
    xr.Dataset({"mu": ("point", [600.0, 635.0])}).to_netcdf(table, engine="h5netcdf")
    runner = CliRunner()
    for cmd in (["analyze", str(table)], ["plot", str(table), "--out", str(tmp_path / "a.png")],
                ["animate", str(table), "--out", str(tmp_path / "a.gif")]):
        res = runner.invoke(main, cmd)
        _one_line_error(res, "not an elastoquincke run file")
    run = tmp_path / "r.nc"
    res = runner.invoke(main, ["run", *ARGS, "--t-end", "1", "--out", str(run), "--no-progress"])
    assert res.exit_code == 0, res.output
    _one_line_error(runner.invoke(main, ["plot", str(run), "--out", str(tmp_path / "g.xyz")]), "--out")
    _one_line_error(runner.invoke(main, ["animate", str(run), "--fps", "0"]), "--fps")
    _one_line_error(runner.invoke(main, ["animate", str(run), "--max-frames", "0"]), "--max-frames")
    _one_line_error(runner.invoke(main, ["animate", str(run), "--out", str(tmp_path / "a.mp4")]), "--out")
    _one_line_error(runner.invoke(main, ["demo", "--out", ""]), "--out")
    _one_line_error(runner.invoke(main, ["run", "--resume", str(tmp_path / "none.nc")]), "does not exist")
    _one_line_error(runner.invoke(main, ["demo", "--out", str(run)]), "--out")
    empty = tmp_path / "empty.toml"
    empty.write_text("")
    res = runner.invoke(main, ["run", "--config", str(empty), "--out", str(tmp_path / "e.nc")])
    _one_line_error(res, "missing required parameter(s) E, mu, alpha")


def test_help_and_output_of_run_and_analyze(tmp_path, monkeypatch):
    import re

    from elastoquincke.cli import run as run_module

    runner = CliRunner()
    text = runner.invoke(main, ["run", "--help"]).output
    assert "Appendix A scheme)" not in text and "bdf2" in text
    assert "--max-inextensibility-error" in text and "--overwrite" in text
    assert text.count("[required]") == 3
    monkeypatch.setattr(run_module, "_kernels_cached", lambda scheme: False)
    out = tmp_path / "r.nc"
    res = runner.invoke(main, ["run", *ARGS, "--t-end", "2", "--out", str(out), "--no-progress",
                               "--max-inextensibility-error", "0.04"])
    assert res.exit_code == 0, res.output
    assert "compiling kernels (first use only)" in res.stderr
    assert open_run(out).attrs["max_inextensibility_error"] == 0.04
    res = runner.invoke(main, ["analyze", str(out)])
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert len({ln.index("  ", len(ln) - len(ln.lstrip())) for ln in lines}) == 1  # one column of values
    assert not re.search(r"\d\.\d{7,}", res.stdout)  # 6 significant digits, not 16


def test_a_long_run_is_announced_with_its_cost(capsys):
    from elastoquincke import Numerics, Params
    from elastoquincke.cli.run import check_run_size

    check_run_size(Params(E=1.5, mu=635, alpha=0.3), Numerics(n=201, dt=5e-3, t_end=1e12))
    err = capsys.readouterr().err
    assert "2e+14 time steps on 201 grid points" in err and "years of computing" in err
    check_run_size(Params(E=1.5, mu=635, alpha=0.3), Numerics(n=31, t_end=10))  # short: nothing said
    assert capsys.readouterr().err == ""


def test_run_imports_no_dataset_or_theory_library(tmp_path):
    # issue 12.1 (start-up): a `run` writes its file with h5py/h5netcdf and builds no xarray Dataset
    # (xarray pulls pandas, dask and pint: about 1 s of imports), nor plots or theory
    import subprocess
    import sys

    out = tmp_path / "r.nc"
    code = (
        "import sys\n"
        "from elastoquincke.cli import main\n"
        f"try:\n    main(['run', *{ARGS!r}, '--t-end', '0.05', '--out', {str(out)!r}, '--no-progress'])\n"
        "except SystemExit as e:\n    assert not e.code, e.code\n"
        "print(sorted({m.split('.')[0] for m in sys.modules} | set(m for m in sys.modules\n"
        "       if m.startswith('elastoquincke.'))))\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = set(eval(res.stdout.strip().splitlines()[-1]))  # noqa: S307 - our own printout
    heavy = {"xarray", "pandas", "dask", "pint", "matplotlib", "elastoquincke.theory",
             "elastoquincke.analysis", "elastoquincke.figures", "elastoquincke.stability"}
    assert not loaded & heavy, sorted(loaded & heavy)
    assert {"h5py", "elastoquincke.simulation"} <= loaded  # the check sees what a run imports
    assert open_run(out).attrs["status"] == "completed"
