"""The run commands end to end: run → analyze → plot → animate, bad input, resume, demo settings."""

from __future__ import annotations

import json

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
    assert res.exit_code == 2 and "n (grid points" in res.output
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
