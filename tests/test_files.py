"""File guarantees of runs (docs/simulator.md, "Files"): one writer per run, killed runs readable,
nothing replaced unless asked, resume of finished / blown-up / partial runs, clean temporary files."""

from __future__ import annotations

import errno
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from elastoquincke import Numerics, ParameterError, Params, resume, simulate
from elastoquincke._files import RunLock, atomic_path, lock_path
from elastoquincke.cli import main
from elastoquincke.io import open_run, parts_dir

P = Params(E=1.5, mu=1000, alpha=0.3)
NM = Numerics(n=31, dt=5e-3, t_end=4, save_every=0.05, shape_every=0.5, eps_P=0.05)
CLI_RUN = [sys.executable, "-m", "elastoquincke.cli", "run", "--E", "1.5", "--alpha", "0.3", "--n", "31",
           "--eps-P", "0.05", "--dt", "5e-3", "--no-progress", "--checkpoint-every", "0.2"]  # as NM


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _listing(d: Path) -> list[str]:
    return sorted(str(p.relative_to(d)) for p in d.rglob("*"))


def _start(out: Path, *extra: str, mu: str = "1000", t_end: str = "1e5") -> subprocess.Popen:
    cmd = [*CLI_RUN, "--mu", mu, "--t-end", t_end, "--out", str(out), *extra]
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _wait_for_parts(proc: subprocess.Popen, out: Path, n: int) -> None:
    deadline = time.monotonic() + 90
    while len(list(parts_dir(out).glob("part-*.h5"))) < n:
        assert proc.poll() is None, f"the run stopped by itself: {proc.stderr.read()}"
        assert time.monotonic() < deadline, "no checkpoints written"
        time.sleep(0.05)


@pytest.fixture(scope="module")
def killed(tmp_path_factory) -> Path:
    """A CLI run killed with SIGKILL after a few checkpoints: only its parts are left."""
    out = tmp_path_factory.mktemp("killed") / "k.nc"
    proc = _start(out)
    try:
        _wait_for_parts(proc, out, 4)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not out.exists() and parts_dir(out).is_dir()
    return out


# ---- 1. one writer per run -------------------------------------------------------------------------


def test_second_writer_is_refused_and_touches_nothing(tmp_path):
    out = tmp_path / "dup.nc"
    first = _start(out, mu="635", t_end="1000")
    try:
        _wait_for_parts(first, out, 2)
        second = subprocess.run([*CLI_RUN, "--mu", "825", "--t-end", "1000", "--out", str(out)],
                                capture_output=True, text=True, timeout=120)
        assert second.returncode == 2, second.stderr
        assert "being written by another run" in second.stderr and "Traceback" not in second.stderr
        assert first.wait(timeout=180) == 0, first.stderr.read()
    finally:
        if first.poll() is None:
            first.kill()
    ds = open_run(out)
    assert ds.attrs["status"] == "completed" and ds.attrs["mu"] == 635.0
    t = ds.t.values
    assert t[0] == 0.0 and t[-1] == pytest.approx(1000.0) and np.all(np.diff(t) > 0)
    np.testing.assert_allclose(np.diff(t), 0.05, rtol=1e-9)  # no gap, nothing of another run mixed in
    assert not lock_path(out).exists() and not parts_dir(out).exists()


def test_simulate_refuses_an_output_that_another_process_owns(tmp_path):
    out = tmp_path / "owned.nc"
    simulate(P, NM, out=out)
    before = _digest(out)
    with RunLock(out):  # another writer (flock conflicts between open files, even in one process)
        with pytest.raises(ParameterError, match="being written by another run"):
            simulate(P, NM, out=out, overwrite=True)
        with pytest.raises(ParameterError, match="being written by another run"):
            resume(out, t_end=8)
    assert _digest(out) == before


# ---- 2. a killed run is read, said to be partial, and analysed ---------------------------------------


def test_killed_run_reads_as_interrupted_partial(killed):
    ds = open_run(killed)
    assert ds.attrs["status"] == "interrupted" and ds.attrs["partial"] == 1
    assert ds.attrs["t_reached"] == pytest.approx(float(ds.t.values[-1])) and ds.attrs["t_reached"] > 0
    assert "killed" in ds.attrs["message"] and "resume" in ds.attrs["message"]


def test_killed_run_analyze_plot_animate_from_cli(killed, tmp_path):
    runner = CliRunner()
    res = runner.invoke(main, ["analyze", str(killed), "--json"])
    assert res.exit_code == 0, res.output
    js = json.loads(res.stdout)
    assert js["status"] == "interrupted" and js["partial"] is True
    assert js["t_reached"] == pytest.approx(js["t_end"])
    # its samples are analysed (not "undecided: run interrupted"), and the reason says up to when
    assert not js["reason"].startswith("run interrupted") and "samples up to t =" in js["reason"]
    assert js["max_torque_residual"] < 1e-9  # the torque balance of the kept samples
    assert "partial" in res.stderr
    res = runner.invoke(main, ["plot", str(killed), "--out", str(tmp_path / "k.png")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "k.png").stat().st_size > 0
    res = runner.invoke(main, ["animate", str(killed), "--out", str(tmp_path / "k.gif"), "--max-frames", "3",
                               "--no-progress"])
    assert res.exit_code == 0, res.output


# ---- 3. resuming a finished or blown-up run -------------------------------------------------------------


def test_resume_of_a_finished_run_is_nothing_to_do_and_touches_nothing(tmp_path):
    out = tmp_path / "fin.nc"
    simulate(P, NM, out=out)
    before, listing = _digest(out), _listing(tmp_path)
    for t_end in (None, NM.t_end):
        r = resume(out, t_end=t_end)
        assert r.status == "completed" and r.message.startswith("nothing to do")
        assert r.dataset.t.values[-1] == pytest.approx(NM.t_end)
    res = CliRunner().invoke(main, ["run", "--resume", str(out), "--no-progress"])
    assert res.exit_code == 0, res.output
    assert "nothing to do" in res.output
    assert _digest(out) == before and _listing(tmp_path) == listing  # no .tmp, no .parts, no .lock


def test_resume_of_a_blown_up_run_is_refused_with_what_to_change(tmp_path):
    out = tmp_path / "b.nc"
    r = simulate(Params(E=1.5, mu=635, alpha=0.3), Numerics(n=31, dt=1e-2, t_end=10, scheme="paper"), out=out)
    assert r.status == "blown_up"
    before = _digest(out)
    with pytest.raises(ParameterError, match="blew up .*dt"):
        resume(out, t_end=20)
    assert _digest(out) == before and not parts_dir(out).exists()


# ---- 4. nothing is replaced unless asked -------------------------------------------------------------


def test_existing_run_is_not_replaced_without_overwrite(tmp_path):
    out = tmp_path / "a.nc"
    simulate(P, NM, out=out)
    before = _digest(out)
    with pytest.raises(ParameterError, match=r"overwrite=True.*resume"):
        simulate(P.replace(mu=900), NM, out=out)
    assert _digest(out) == before
    res = CliRunner().invoke(main, ["run", "--E", "1.5", "--mu", "900", "--alpha", "0.3", "--n", "31",
                                    "--t-end", "2", "--out", str(out), "--no-progress"])
    assert res.exit_code == 2 and "--overwrite" in res.output and "--resume" in res.output
    assert _digest(out) == before
    r = simulate(P.replace(mu=900), NM, out=out, overwrite=True)
    assert r.status == "completed" and open_run(out).attrs["mu"] == 900.0


def test_parts_of_a_killed_run_are_not_discarded_without_overwrite(killed):
    listing = _listing(parts_dir(killed))
    with pytest.raises(ParameterError, match="already holds a run"):
        simulate(P, NM, out=killed)
    assert _listing(parts_dir(killed)) == listing


# ---- 5. --resume keeps metadata true ------------------------------------------------------------------


def test_resume_rejects_another_out_and_an_earlier_t_end(tmp_path):
    out = tmp_path / "r.nc"
    simulate(P, NM, out=out)
    before = _digest(out)
    runner = CliRunner()
    res = runner.invoke(main, ["run", "--resume", str(out), "--t-end", "8", "--out", str(tmp_path / "o.nc")])
    assert res.exit_code == 2 and "--out" in res.output and "--resume" in res.output
    res = runner.invoke(main, ["run", "--resume", str(out), "--t-end", "1"])
    assert res.exit_code == 2 and "t_end" in res.output and "already reached" in res.output
    with pytest.raises(ParameterError, match="already reached"):
        resume(out, t_end=2.0)
    assert _digest(out) == before and not (tmp_path / "o.nc").exists()


# ---- 6. a failed part write leaves no temporary file -------------------------------------------------


def test_full_disk_leaves_no_partial_tmp_file(tmp_path, monkeypatch):
    from elastoquincke import io

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(io, "_save_state_h5py", full)
    out = tmp_path / "full.nc"
    with pytest.raises(OSError, match="No space left"):
        simulate(P, NM, out=out)
    assert not [p for p in tmp_path.rglob("*") if p.name.endswith(".tmp")]
    assert not lock_path(out).exists()  # the lock is released, too


def test_atomic_path_removes_its_temporary_on_error(tmp_path):
    target = tmp_path / "x.txt"
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError
    assert list(tmp_path.iterdir()) == []


# ---- 7. wall_time_s is in the file ---------------------------------------------------------------------


def test_wall_time_is_recorded_in_the_file(tmp_path):
    out = tmp_path / "w.nc"
    r = simulate(P, NM, out=out)
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert float(ds.attrs["wall_time_s"]) == pytest.approx(r.wall_time) and r.wall_time > 0
    r2 = resume(out, t_end=6.0)
    with xr.open_dataset(out, engine="h5netcdf") as ds:  # summed over the segments of a resumed run
        assert float(ds.attrs["wall_time_s"]) == pytest.approx(r.wall_time + r2.wall_time)


# ---- callback, SIGTERM ---------------------------------------------------------------------------------


def test_callback_sees_every_saved_sample():
    seen = []
    r = simulate(P, NM, callback=lambda st: seen.append((st.t, st.omega)))
    t, om = np.array(seen).T
    np.testing.assert_array_equal(t, r.dataset.t.values[1:])  # every sample after the initial one
    np.testing.assert_array_equal(om, r.dataset.omega.values[1:])
    with pytest.raises(ParameterError, match="callback"):
        simulate(P, NM, callback=3)


def test_sigterm_ends_a_cli_run_cleanly_and_it_resumes(tmp_path):
    out = tmp_path / "term.nc"
    proc = _start(out)
    try:
        _wait_for_parts(proc, out, 2)
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=60) == 130
    finally:
        if proc.poll() is None:
            proc.kill()
    assert "interrupted" in proc.stderr.read()
    ds = open_run(out)
    assert out.exists() and not parts_dir(out).exists() and not lock_path(out).exists()
    assert ds.attrs["status"] == "interrupted" and "partial" not in ds.attrs
    t_stop = round(float(ds.t.values[-1]) + 1.0, 6)
    done = resume(out, t_end=t_stop)
    ref = simulate(P, NM.replace(t_end=t_stop))
    np.testing.assert_array_equal(ref.dataset.omega.values, done.dataset.omega.values)


def test_file_states_the_real_sample_spacing():
    # save_every = 0.0123 is 2.46 steps of 5e-3: rounded to 2 steps, and the file says 0.01
    r = simulate(P, NM.replace(t_end=0.5, save_every=0.0123, shape_every=0.1))
    assert r.dataset.attrs["save_every"] == 0.0123
    assert r.dataset.attrs["save_spacing"] == pytest.approx(0.01)
    np.testing.assert_allclose(np.diff(r.dataset.t.values), r.dataset.attrs["save_spacing"], rtol=1e-9)
    np.testing.assert_allclose(np.diff(r.dataset.t_shape.values), r.dataset.attrs["shape_spacing"], rtol=1e-9)


@pytest.mark.parametrize("bad", [float("nan"), -1.0, float("inf"), "often"])
def test_checkpoint_every_must_be_a_finite_nonnegative_number(tmp_path, bad):
    with pytest.raises(ParameterError, match="checkpoint_every"):
        simulate(P, NM, out=tmp_path / "c.nc", checkpoint_every=bad)
    assert list(tmp_path.iterdir()) == []  # refused before anything was touched
