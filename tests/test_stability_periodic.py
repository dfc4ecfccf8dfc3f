"""Periodic orbits of the simulator's step map (stability.periodic) against long simulations, and the
CLI commands of cli/stability.py."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from elastoquincke.cli import main
from elastoquincke.numerics.paper_numpy import PaperStepper
from elastoquincke.params import Numerics, Params
from elastoquincke.stability import periodic
from reference import MU_CRI1_EXACT_N201, SPINNING_FOLD_MU_N31


def _run(p, n, dt, t_end, st=None):
    stp = periodic.make_fast_stepper(p, n, dt)
    st = st or PaperStepper(p, Numerics(n=n, dt=dt)).initial_state()
    K = int(round(t_end / dt))
    om = np.empty(K)
    for k in range(K):
        st = stp.step(st)
        om[k] = st.omega
    return st, om


def test_reduced_map_is_equivariant():
    """Lifting at theta = 0 and reducing is exact: stepping a rotated and translated copy of a state
    gives the same reduced state (rigid motions with the lab dipole fixed are symmetries of the step)."""
    p = Params(E=1.5, mu=800.0, alpha=0.3)
    n, dt = 15, 5e-3
    st, _ = _run(p, n, dt, 5.0)
    rm = periodic.ReducedMap(p, n, dt)
    z = rm.from_state(st)
    stp = periodic.make_fast_stepper(p, n, dt)
    direct = rm.reduce(stp.step(st), dt)
    via_lift = rm.advance(z, 1, dt)
    # round-off of one banded solve with a rotated right-hand side
    assert np.max(np.abs(direct - via_lift) / rm.scale) < 1e-10


@pytest.mark.slow
def test_shooting_reproduces_the_limit_cycle_of_a_long_simulation():
    p = Params(E=1.5, mu=800.0, alpha=0.3)
    n, dt = 21, 5e-3
    # long simulation from eq. bp_perturb: the cycle attracts with multiplier ~0.04 per period
    st_early, _ = _run(p, n, dt, 250.0)  # still converging (amplitude within a few per cent)
    st, om = _run(p, n, dt, 600.0, st_early.copy())
    t = dt * np.arange(1, om.size + 1)
    last = om[t > 400]
    amp_sim = 0.5 * (last.max() - last.min())
    tt = t[t > 400]
    x = last - last.mean()
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    frac = -x[up] / (x[up + 1] - x[up])  # linear interpolation of the crossings
    T_sim = float(np.mean(np.diff(tt[up] + frac * dt)))
    rm = periodic.ReducedMap(p, n, dt)
    orb = periodic.shoot(p, n, rm.from_state(st_early), T_sim * 1.01, dt, multipliers=3)
    # same discrete dynamics: period and amplitude of the long run to 1e-3 (sampling of the run: 1e-4)
    assert orb.period == pytest.approx(T_sim, rel=1e-3)
    assert orb.omega_amplitude == pytest.approx(amp_sim, rel=1e-3)
    assert abs(orb.omega_mean) < 1e-6  # symmetric oscillation (fore-aft symmetric in theta)
    assert orb.stable  # nontrivial multipliers inside the unit circle
    assert abs(orb.drift) < 1e-6  # no net rotation per period


def test_cli_stability_json():
    r = CliRunner().invoke(main, ["stability", "--E", "1.5", "--alpha", "0.3", "--mu", "635", "--n", "51",
                                  "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    # N = 51 value of the convergence table in docs/stability.md
    assert out["sigma_r"] == pytest.approx(4.06416e-3, rel=1e-4)
    assert out["sigma_i"] == pytest.approx(0.335795, rel=1e-5)


def test_cli_critical_exact():
    r = CliRunner().invoke(main, ["critical", "--model", "exact", "--E", "1.5", "--alpha", "0.3", "--json"])
    assert r.exit_code == 0, r.output
    # N = 201, docs/stability.md
    assert json.loads(r.output)["mu_cri1"] == pytest.approx(MU_CRI1_EXACT_N201, abs=0.05)


def test_cli_continue_writes_branches(tmp_path):
    out = tmp_path / "b.nc"
    png = tmp_path / "b.png"
    r = CliRunner().invoke(main, ["continue", "--E", "1.5", "--alpha", "0.3", "--mu", "600:3000", "--branch",
                                  "stationary,spinning", "--n", "31", "--points", "6", "--out", str(out),
                                  "--plot", str(png), "--json"])
    assert r.exit_code == 0, r.output
    summary = json.loads(r.output)
    assert summary["spinning_fold_mu"] == pytest.approx(SPINNING_FOLD_MU_N31, rel=1e-4)  # N = 31
    import xarray as xr

    ds = xr.open_dataset(out, engine="h5netcdf")
    assert {"stationary_mu", "spinning_omega", "spinning_stable"} <= set(ds.variables)
    assert png.stat().st_size > 1000
    ds.close()


def test_cli_rejects_bad_branch():
    r = CliRunner().invoke(main, ["continue", "--E", "1.5", "--alpha", "0.3", "--mu", "600:3000",
                                  "--branch", "wobbly"])
    assert r.exit_code == 2
