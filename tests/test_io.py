"""Self-describing results, checkpoint/resume round trips and killed runs."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

from elastoquincke import Numerics, Params, __version__, resume, simulate
from elastoquincke.io import VARIABLES, open_run, parts_dir

P = Params(E=1.5, mu=1000, alpha=0.3)
NM = Numerics(n=31, dt=5e-3, t_end=6, save_every=0.05, shape_every=0.5, eps_P=0.05)


def test_dataset_is_self_describing(tmp_path):
    r = simulate(P, NM, out=tmp_path / "a.nc")
    ds = xr.open_dataset(tmp_path / "a.nc", engine="h5netcdf")
    for name in ("omega", "theta", "y_p", "z_p", "P_Q", "P_3", "torque_elastic", "torque_electric",
                 "torque_hydro", "tension_base", "inextensibility_error", "r"):
        assert name in ds, name
        assert ds[name].attrs["units"] == "1"
        assert ds[name].attrs["long_name"] == VARIABLES[name]
    for key in ("E", "mu", "alpha", "eps", "R", "S", "beta_p", "n", "dt", "t_end", "eps_P", "theta0",
                "kappa", "c", "eta"):
        assert key in ds.attrs, key
    assert ds.attrs["elastoquincke_version"] == __version__
    assert ds.attrs["status"] == "completed" == r.status
    assert ds.r.dims == ("t_shape", "s", "component")
    assert ds.t_shape.size == 13  # t = 0, 0.5, …, 6
    ds.close()


def test_memory_and_file_runs_agree(tmp_path):
    a = simulate(P, NM)
    b = simulate(P, NM, out=tmp_path / "b.nc")
    np.testing.assert_array_equal(a.dataset.omega.values, b.dataset.omega.values)
    np.testing.assert_array_equal(a.dataset.r.values, b.dataset.r.values)


def test_resume_round_trip_is_exact(tmp_path):
    # 0 → T equals 0 → T/2, resume, → T, bit for bit (the checkpoint stores the exact state)
    full = simulate(P, NM)
    f = tmp_path / "half.nc"
    simulate(P, NM.replace(t_end=3.0), out=f)
    cont = resume(f, t_end=6.0)
    assert cont.status == "completed"
    for name in ("omega", "theta", "y_p", "z_p", "P_Q", "P_3", "tension_base"):
        np.testing.assert_array_equal(full.dataset[name].values, cont.dataset[name].values)
    np.testing.assert_array_equal(full.dataset.r.values, cont.dataset.r.values)


def test_wall_time_limit_interrupts_and_resumes(tmp_path):
    f = tmp_path / "w.nc"
    r = simulate(P, NM.replace(t_end=20), out=f, stop_wall_time=0.0)
    assert r.status == "interrupted" and "resume" in r.message
    done = resume(f)
    ref = simulate(P, NM.replace(t_end=20))
    np.testing.assert_array_equal(ref.dataset.omega.values, done.dataset.omega.values)


def test_killed_run_keeps_what_it_wrote_and_resumes(tmp_path):
    f = tmp_path / "killed.nc"
    t_end = 1e5  # far longer than the test waits: the run is always killed mid-way
    cmd = [sys.executable, "-m", "elastoquincke.cli", "run", "--E", "1.5", "--mu", "1000", "--alpha", "0.3",
           "--n", "31", "--dt", "5e-3", "--t-end", str(t_end), "--eps-P", "0.05", "--shape-every", "0.5",
           "--out", str(f), "--no-progress", "--checkpoint-every", "0.2"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while len(list(parts_dir(f).glob("part-*"))) < 4 and time.monotonic() < deadline:
            assert proc.poll() is None, "the run stopped by itself"
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not f.exists() and parts_dir(f).exists()  # only whole part files so far
    ds = open_run(f)  # reads the parts of a run that never finished
    assert ds.attrs["status"] == "interrupted" and ds.attrs["partial"] == 1  # killed: never finished
    assert np.all(np.diff(ds.t.values) > 0)
    t_written = float(ds.t.values[-1])
    assert t_written > 0.0  # checkpoints were written while it ran
    t_stop = round(t_written + 2.0, 6)
    done = resume(f, t_end=t_stop)
    ref = simulate(P, NM.replace(t_end=t_stop))
    np.testing.assert_array_equal(ref.dataset.omega.values, done.dataset.omega.values)
    np.testing.assert_array_equal(ref.dataset.r.values, done.dataset.r.values)
    assert f.exists() and not parts_dir(f).exists()  # merged into one file at the end


def test_resume_errors(tmp_path):
    from elastoquincke import ParameterError

    with pytest.raises(ParameterError, match="does not exist"):
        resume(tmp_path / "nope.nc")
