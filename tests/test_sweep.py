"""Sweeps: grids and keys, failed points, kill/restart of the CLI, local pool vs a Dask LocalCluster.

Every run here is tiny (N = 21, t_end of a few time units, dt = 5e-3): the tests check the bookkeeping
of :mod:`elastoquincke.sweep`, not the physics.
"""

from __future__ import annotations

import collections
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from elastoquincke.cli import main
from elastoquincke.params import ParameterError
from elastoquincke.sweep import (
    TABLE_COLUMNS,
    Point,
    Store,
    decimate_indices,
    grid,
    load_manifest,
    load_table,
    point_key,
    run_sweep,
)

TINY = {"alpha": 0.3, "n": 21, "dt": 5e-3, "t_end": 2.0}


def _log(out: Path) -> list[dict]:
    path = out / "log.jsonl"
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


# ---- grids and keys ---------------------------------------------------------------------------------
def test_grid_is_the_product_in_canonical_order():
    pts = grid({"mu": [600, 635], "E": [1.2, 1.5]}, {"alpha": 0.3})
    # E comes before mu in the canonical axis order, and the last axis varies fastest
    assert [(p.params.E, p.params.mu) for p in pts] == [(1.2, 600), (1.2, 635), (1.5, 600), (1.5, 635)]
    # a value given twice is one point
    assert len(grid({"mu": [600, 600.0]}, {"E": 1.5, "alpha": 0.3})) == 1


def test_keys_are_stable_and_canonical():
    # a range of 0.1 steps gives 0.30000000000000004; after canonical rounding it is the point 0.3
    a = Point.from_values({"E": 1.5, "mu": 635, "alpha": 0.1 * 3})
    b = Point.from_values({"E": 1.5, "mu": 635.0, "alpha": 0.3})
    assert a.params.alpha == 0.3 and a.key == b.key
    # the key depends on every parameter, numerics included
    c = Point.from_values({"E": 1.5, "mu": 635, "alpha": 0.3, "dt": 2.5e-3})
    assert c.key != b.key
    # readable prefix + digest: the same parameters always name the same file
    assert b.key.startswith("E1.5_mu635_alpha0.3_")
    assert b.key == point_key(b.params, b.numerics)


def test_bad_axes_are_usage_errors():
    with pytest.raises(ParameterError, match="unknown parameter"):
        grid({"muu": [1]}, {"E": 1.5, "alpha": 0.3, "mu": 1})
    with pytest.raises(ParameterError, match="missing"):
        grid({"mu": [600]}, {"alpha": 0.3})
    with pytest.raises(ParameterError, match="alpha"):
        grid({"mu": [600]}, {"E": 1.5, "alpha": -1})


def test_decimation_keeps_extremes_and_ends():
    t = np.linspace(0, 200, 40001)
    x = np.sin(t) * np.exp(t / 100)
    idx = decimate_indices(x, 1000)
    assert idx.size <= 1000  # the budget is respected
    assert idx[0] == 0 and idx[-1] == x.size - 1  # first and last samples are kept
    # the global extremes survive (min/max per bin), unlike plain striding
    assert x.argmax() in idx and x.argmin() in idx
    assert np.all(np.diff(idx) > 0)  # in time order


# ---- failures and restarts ---------------------------------------------------------------------------
def test_failed_point_is_recorded_and_the_sweep_goes_on(tmp_path):
    out = tmp_path / "sw"
    # with the paper's lagged-tension scheme, beta_p*dt = 1 at dt = 1e-2 collapses the filament (simulator
    # blow-up, Appendix A: stable for beta_p*dt <~ 0.5); dt = 5e-3 is fine
    res = run_sweep(
        {"dt": [1e-2, 5e-3]},
        out,
        base={"E": 1.5, "mu": 600.0, "scheme": "paper", **{k: v for k, v in TINY.items() if k != "dt"}},
        workers=1,
    )
    tab = res.table.set_index("dt")
    assert tab.loc[0.01, "status"] == "failed"  # recorded as failed ...
    assert "blow-up" in tab.loc[0.01, "message"]  # ... with the simulator's message
    assert tab.loc[0.01, "run_status"] == "blown_up"
    assert tab.loc[0.005, "status"] == "completed"  # and the other point still ran
    assert res.failed == 1 and res.computed == 2
    # the table has the documented columns, named as the CLI names the parameters
    assert list(load_table(out).columns) == list(TABLE_COLUMNS)
    # a restart recomputes nothing, failed points included
    again = run_sweep(
        {"dt": [1e-2, 5e-3]},
        out,
        base={"E": 1.5, "mu": 600.0, "alpha": 0.3, "n": 21, "t_end": 2.0, "scheme": "paper"},
        workers=1,
    )
    assert again.computed == 0 and again.cached == 2
    assert len(_log(out)) == 2
    # unless asked to retry the failed ones (only those)
    retry = run_sweep(
        {"dt": [1e-2, 5e-3]},
        out,
        base={"E": 1.5, "mu": 600.0, "alpha": 0.3, "n": 21, "t_end": 2.0, "scheme": "paper"},
        workers=1,
        retry_failed=True,
    )
    assert retry.computed == 1 and retry.cached == 1


def test_cli_sweep_survives_sigkill_and_computes_each_point_once(tmp_path):
    out = tmp_path / "sw"
    cmd = [
        sys.executable,
        "-m",
        "elastoquincke.cli",
        "sweep",
        "--E",
        "1.5",
        "--mu",
        "500:750:50",
        "--alpha",
        "0.3",
        "--n",
        "21",
        "--dt",
        "5e-3",
        "--t-end",
        "4",
        "--workers",
        "2",
        "--no-progress",
        "--out",
        str(out),
        # stream every run to DIR/partial with checkpoints (by default only long runs do), so that the
        # point being computed when the driver dies continues from its checkpoint after the restart
        "--stream-min-steps",
        "0",
    ]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    points_dir = out / "points"
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline:
            if points_dir.exists() and any(points_dir.glob("*.nc")):
                break
            if proc.poll() is not None:
                pytest.fail(
                    f"the sweep ended before it could be killed: {proc.stderr.read().decode()[-2000:]}"
                )
            time.sleep(0.05)
        else:
            pytest.fail("no point finished within 120 s")
        proc.send_signal(signal.SIGKILL)  # kill -9 of the driver, mid-sweep
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.stderr.close()
    done_before = len(list(points_dir.glob("*.nc")))
    # the kill came mid-sweep: some, not all, of the 6 points were finished
    assert 1 <= done_before < 6
    # restart with the same command
    res = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    keys = [p["key"] for p in load_manifest(out)["points"]]
    assert len(keys) == 6
    computed = collections.Counter(r["key"] for r in _log(out) if r["event"] == "computed")
    # every point was computed exactly once over the two invocations: the restart recomputed none
    assert set(computed) == set(keys) and max(computed.values()) == 1
    # the restart reports the points it found finished
    assert "already done" in res.stderr
    tab = load_table(out)
    assert len(tab) == 6 and (tab["status"] == "completed").all()  # the final table is complete
    # each point file carries the run id of the one computation the log recorded
    store = Store(out)
    ids = {r["key"]: r["run_id"] for r in _log(out)}
    for k in keys:
        assert store.read_row(k)["run_id"] == ids[k]
    # no unfinished run left behind (neither merged files nor part directories)
    assert not list((out / "partial").glob("*.nc")) and not list((out / "partial").glob("*.parts"))


# ---- where points run -----------------------------------------------------------------------------------
def _comparable(df):
    # wall time is the only column that legitimately differs between two runs of the same points
    return df.drop(columns=["wall_time_s"]).reset_index(drop=True)


def test_dask_localcluster_gives_the_same_table_as_the_local_pool(tmp_path):
    distributed = pytest.importorskip("distributed")
    axes = [
        "--E",
        "1.5",
        "--mu",
        "600,2000",
        "--alpha",
        "0.3",
        "--n",
        "21",
        "--dt",
        "5e-3,1e-2",
        "--t-end",
        "2",
        "--scheme",
        "paper",  # dt = 1e-2 blows up with the paper's scheme: failed points must match too
    ]
    runner = CliRunner()
    local = runner.invoke(
        main, ["sweep", *axes, "--workers", "2", "--no-progress", "--out", str(tmp_path / "pool")]
    )
    assert local.exit_code == 0, local.output
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, protocol="tcp", dashboard_address=None
    ) as cluster:
        assert cluster.scheduler_address.startswith("tcp://")
        remote = runner.invoke(
            main,
            [
                "sweep",
                *axes,
                "--scheduler",
                cluster.scheduler_address,
                "--no-progress",
                "--json",
                "--out",
                str(tmp_path / "dask"),
            ],
        )
    assert remote.exit_code == 0, remote.output
    info = json.loads(remote.stdout.strip().splitlines()[-1])
    assert info["computed"] == 4 and "dask" in info["runner"]  # the cluster computed the points itself
    a, b = load_table(tmp_path / "pool"), load_table(tmp_path / "dask")
    # the same points in the same order with the same results (the simulator is deterministic)
    assert a["key"].tolist() == b["key"].tolist()
    import pandas as pd

    pd.testing.assert_frame_equal(_comparable(a), _comparable(b))
    assert (a["status"] == "failed").sum() == 2  # dt = 1e-2 blows up on both


def test_cli_sweep_continues_from_the_manifest_alone(tmp_path):
    out = tmp_path / "sw"
    runner = CliRunner()
    r = runner.invoke(
        main,
        [
            "sweep",
            "--E",
            "1.5",
            "--mu",
            "600",
            "--alpha",
            "0.3",
            "--n",
            "21",
            "--t-end",
            "1",
            "--workers",
            "1",
            "--no-progress",
            "--out",
            str(out),
        ],
    )
    assert r.exit_code == 0, r.output
    r2 = runner.invoke(main, ["sweep", "--out", str(out), "--workers", "1", "--no-progress", "--json"])
    assert r2.exit_code == 0, r2.output
    info = json.loads(r2.stdout.strip().splitlines()[-1])
    # `sweep --out DIR` alone re-reads DIR/manifest.json and finds the point done
    assert info["n_points"] == 1 and info["cached"] == 1 and info["computed"] == 0
    # a bad range is a usage error naming the flag
    r3 = runner.invoke(
        main, ["sweep", "--E", "1.5", "--mu", "900:600:10", "--alpha", "0.3", "--out", str(out)]
    )
    assert r3.exit_code == 2 and "--mu" in r3.output


def test_point_file_keeps_a_decimated_series_and_the_summary(tmp_path):
    out = tmp_path / "sw"
    res = run_sweep(
        {"mu": [2000.0]}, out, base={"E": 1.5, **TINY, "t_end": 3.0}, workers=1, series_samples=50
    )
    key = res.table["key"][0]
    ds = Store(out).open_point(key)
    # small files: at most series_samples samples of omega and the trajectory
    assert ds.sizes["t"] <= 50 and {"omega", "y_p", "z_p"} <= set(ds.data_vars)
    assert ds["t"].values[-1] == pytest.approx(3.0)  # the last sample is kept
    assert ds.attrs["summary"]["status"] == "completed"  # the whole summary is stored with the point
    assert not (out / "runs" / f"{key}.nc").exists()  # --no-keep-runs is the default
    assert math.isclose(ds.attrs["mu"], 2000.0)


def test_an_interrupted_point_continues_from_its_checkpoint(tmp_path):
    from elastoquincke.simulation import simulate
    from elastoquincke.sweep import run_points

    p = Point.from_values({"E": 1.5, "mu": 2000.0, **TINY, "t_end": 3.0})
    store = Store(tmp_path / "sw").ensure()
    # a run cut short after its first checkpoint, as a killed worker leaves it in partial/
    cut = simulate(
        p.params, p.numerics, out=store.partial_path(p.key), stop_wall_time=0.0, checkpoint_every=0.0
    )
    assert cut.status == "interrupted" and cut.dataset["t"].values[-1] < 3.0
    rows = run_points([p], store, workers=1, keep_runs=True, stream_min_steps=0)
    assert rows[p.key]["status"] == "completed"
    whole = simulate(p.params, p.numerics)
    kept = store.open_run(p.key)
    # continued from the checkpoint, the run is the uninterrupted one sample for sample (resume is exact)
    np.testing.assert_array_equal(kept["t"].values, whole.dataset["t"].values)
    np.testing.assert_array_equal(kept["omega"].values, whole.dataset["omega"].values)
    assert not list((store.partial_dir).glob("*.parts"))  # and its partial files are gone


# ---- minimal-model points ------------------------------------------------------------------------------
MINI = {"E": 1.5, "alpha": 0.3, "t_end": 60.0, "save_every": 0.1}


def test_minimal_keys_hash_the_integrator_and_full_keys_are_unchanged():
    # bug (issue 10): the key of a minimal point hashed n, dt and scheme but not the integrator's method,
    # rtol, atol, so a changed integrator default silently reused stale points
    a = Point.from_values({**MINI, "mu": 3000.0}, model="minimal")
    b = Point.from_values({**MINI, "mu": 3000.0, "rtol": 1e-8}, model="minimal")
    c = Point.from_values({**MINI, "mu": 3000.0, "method": "LSODA"}, model="minimal")
    d = Point.from_values({**MINI, "mu": 3000.0, "atol": 1e-8}, model="minimal")
    assert len({a.key, b.key, c.key, d.key}) == 4
    assert a.key.startswith("minimal_E1.5_mu3000_alpha0.3_")
    # the defaults are the simulator's: giving them explicitly is the same point
    same = Point.from_values({**MINI, "mu": 3000.0, "rtol": 1e-10, "method": "DOP853"}, "minimal")
    assert same.key == a.key
    # fields the two-rod model does not read (grid, time step, scheme) do not split a point
    assert Point.from_values({**MINI, "mu": 3000.0, "dt": 1e-3, "n": 51}, "minimal").key == a.key
    # the keys of full-model points are those of the first store version (existing caches stay valid;
    # dt given: since issue 12 the default Δt is the scheme's, 0.025 for bdf2, so a point that leaves
    # it out is a new point with a new key, while one at the old default 5e-3 keeps its key)
    full = Point.from_values({"E": 1.5, "mu": 635, "alpha": 0.3, "dt": 5e-3})
    assert full.key == "E1.5_mu635_alpha0.3_a89d886dc3381fcd"
    assert Point.from_values({"E": 1.5, "mu": 635, "alpha": 0.3}).key != full.key
    with pytest.raises(ParameterError, match="unknown parameter"):
        Point.from_values({"E": 1.5, "mu": 635, "alpha": 0.3, "method": "LSODA"})  # full model: no method
    with pytest.raises(ParameterError, match="rtol"):
        Point.from_values({**MINI, "mu": 3000.0, "rtol": 2.0}, model="minimal")


def test_minimal_sweep_runs_caches_and_stores_the_result_summary(tmp_path):
    from elastoquincke.minimal import simulate_minimal

    out = tmp_path / "mini"
    axes = {"mu": [2000.0, 3000.0], "rtol": [1e-10, 1e-8]}
    res = run_sweep(axes, out, base=MINI, model="minimal", workers=1)
    assert res.computed == 4 and res.failed == 0 and res.n_points == 4
    assert set(res.table["model"]) == {"minimal"}
    # the table: the documented columns, with the integrator's after the parameters (rtol and atol,
    # also fields of Numerics, in their place among the parameters, holding the integrator's values)
    cols = list(TABLE_COLUMNS)
    i = cols.index("model")
    extra = [c for c in ("method", "rtol", "atol", "max_step") if c not in cols]
    assert list(res.table.columns) == cols[:i] + extra + cols[i:]
    assert list(load_table(out)["rtol"]) == [1e-10, 1e-8, 1e-10, 1e-8]
    # the stored summary of a point is Result.summary() of the same run (one summarizer)
    p = res.points[1]
    assert (p.params.mu, p.integrator.rtol) == (2000.0, 1e-8)
    run = simulate_minimal(p.params, p.integrator)
    stored = Store(out).summary(p.key)
    expect = run.summary()
    assert stored.keys() == expect.keys()
    for k, v in expect.items():
        if isinstance(v, float) and math.isnan(v):
            assert math.isnan(stored[k]), k
        else:
            assert stored[k] == v, k
    assert run.dataset.attrs["rtol"] == 1e-8
    # restart: nothing is computed again; a changed integrator setting is a new point
    again = run_sweep(axes, out, base=MINI, model="minimal", workers=1)
    assert again.computed == 0 and again.cached == 4
    more = run_sweep({"mu": [3000.0], "method": ["LSODA"]}, out, base=MINI, model="minimal", workers=1)
    assert more.computed == 1
    # and the sweep continues from its manifest with the same keys
    from elastoquincke.sweep import resume_sweep

    back = resume_sweep(out, workers=1)
    assert back.computed == 0 and list(back.table["key"]) == list(more.table["key"])


def test_grids_too_large_are_refused_before_computing(tmp_path):
    from elastoquincke.sweep import MAX_POINTS

    with pytest.raises(ParameterError, match=f"at most {MAX_POINTS}"):
        grid({"mu": list(range(1, 1001)), "E": [1.0 + 0.001 * k for k in range(1000)]}, {"alpha": 0.3})


@pytest.mark.parametrize(
    "args,name",
    [
        (["--mu", "1:1e9:1"], "--mu"),  # 10^9 points: refused with the limit
        (["--mu", "nan"], "--mu"),
        (["--mu", "600", "--dt", "-1"], "dt"),
        (["--mu", "600", "--t-end", "nan"], "--t-end"),
        (["--mu", "600", "--workers", "0"], "--workers"),
        (["--mu", "600", "--series-samples", "-3"], "--series-samples"),
        (["--mu", "600", "--rtol", "1e-8"], "--rtol"),  # an integrator flag without --model minimal
        (["--mu", "600", "--model", "minimal", "--rtol", "5"], "rtol"),
        (["--mu", "600", "--out", "{file}/sweep"], "--out"),  # a folder under a file
        (["--mu", "600", "--out", ""], "--out"),
    ],
)
def test_cli_sweep_bad_input_is_one_line_exit_2(tmp_path, args, name):
    (tmp_path / "file").write_text("x")
    args = [a.replace("{file}", str(tmp_path / "file")) for a in args]
    out = ["--out", str(tmp_path / "sw")] if "--out" not in args else []
    r = CliRunner().invoke(main, ["sweep", "--E", "1.5", "--alpha", "0.3", *out, *args, "--no-progress"])
    assert r.exit_code == 2, r.output
    err = [ln for ln in r.output.splitlines() if ln.startswith("Error")]
    assert len(err) == 1 and name in err[0] and "Traceback" not in r.output
    assert not (tmp_path / "sw" / "manifest.json").exists()  # nothing was started


def test_cli_sweep_out_must_be_a_writable_folder(tmp_path):
    f = tmp_path / "a-file"
    f.write_text("x")
    r = CliRunner().invoke(main, ["sweep", "--E", "1.5", "--mu", "600", "--alpha", "0.3", "--out", str(f)])
    assert r.exit_code == 2 and "--out" in r.output and "not a directory" in r.output
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        if os.access(ro, os.W_OK):  # running as root: permissions are not enforced
            pytest.skip("cannot make a read-only folder here")
        r = CliRunner().invoke(
            main, ["thresholds", "--E", "1.5", "--mu", "600,700", "--alpha", "0.3", "--out", str(ro / "x")]
        )
        assert r.exit_code == 2 and "--out" in r.output and "not writable" in r.output
    finally:
        ro.chmod(0o700)


def test_interruption_message_says_how_to_continue_a_sweep():
    from elastoquincke.cli.sweep import _interrupted_message

    msg = _interrupted_message(KeyboardInterrupt("point x was interrupted"), "sw", "points", "sweep")
    assert "--resume" not in msg and "run the same `elastoquincke sweep` command again" in msg
    assert "terminated by signal" in _interrupted_message(
        KeyboardInterrupt("terminated by signal"), "sw", "points", "sweep"
    )
