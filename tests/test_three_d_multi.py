"""Several filaments on one sphere in 3D (issue 13, "what restores the oscillation"): ``Params.clamps``,
the model ``"multi3d"`` (:mod:`elastoquincke.numerics.three_d_multi`), its files and its CLI flag.

Sources: the paper's eqs. non_elastic_force and non_elastic_torque (force and torque of each filament on
the sphere), eqs. torque-free-non and force-free-non (the balances, summed over the filaments), eq.
fila_T (inextensibility, with the β_p penalty), Appendix A (the scheme, per filament); the symmetries of
the equations (a reflection of space with P → −P maps solutions to solutions, because the dipole
equation and the torque P × E are odd and even in (P, E) jointly).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from elastoquincke import resume, simulate
from elastoquincke._json import json_safe
from elastoquincke.cli import main
from elastoquincke.io import open_run, run_attrs
from elastoquincke.numerics.registry import make_stepper, model_of
from elastoquincke.numerics.three_d import State3D, ThreeDStepper
from elastoquincke.numerics.three_d_multi import MultiFilamentStepper3D
from elastoquincke.params import Numerics, ParameterError, Params, load_toml
from elastoquincke.physics import quincke3d as q3

HALF_PI = 0.5 * math.pi
TWO = ((0.0, 0.0), (HALF_PI, HALF_PI))  # two radial filaments 90° apart, both in the body e_2–e_3 plane


def _p(**kw) -> Params:
    base = dict(E=1.5, mu=700.0, alpha=0.3, motion="3d")
    base.update(kw)
    return Params(**base)


def _nm(**kw) -> Numerics:
    base = dict(n=21, dt=5e-3, t_end=10.0, scheme="paper", theta0=0.2, eps_P=1e-2)
    base.update(kw)
    return Numerics(**base)


def _steps(stepper, st, n):
    for _ in range(n):
        st = stepper.step(st)
    return st


# ---- the parameter ------------------------------------------------------------------------------------
def test_clamps_default_leaves_params_and_files_as_before():
    """Default None: no ``clamps`` key in to_dict, the attributes of a file, or the sweep's parameter
    names (so JSON, files and point keys of every existing run are unchanged); one filament."""
    p = Params(E=1.5, mu=635.0, alpha=0.3)
    assert p.clamps is None and p.n_filaments == 1 and p.clamp_pairs == ((0.0, 0.0),)
    assert "clamps" not in p.to_dict()
    assert "clamps" not in run_attrs(p, Numerics(), "full")
    from elastoquincke.sweep import PARAM_NAMES

    assert "clamps" not in PARAM_NAMES
    assert Params(E=1.5, mu=635.0, alpha=0.3, filament=False).n_filaments == 0


def test_clamps_normalised_and_round_trips(tmp_path):
    """Any sequence of pairs becomes a tuple of float pairs; JSON and TOML give the same Params back."""
    p = _p(clamps=[[0, 0], np.array([1.5708, 1.5708])])
    assert p.clamps == ((0.0, 0.0), (1.5708, 1.5708)) and p.n_filaments == 2
    assert all(isinstance(x, float) for pair in p.clamps for x in pair)
    d = json.loads(json.dumps(json_safe(p.to_dict()), allow_nan=False))
    assert Params(**d) == p
    f = tmp_path / "two.toml"
    f.write_text('[params]\nE = 1.5\nmu = 700.0\nalpha = 0.3\nmotion = "3d"\n'
                 'clamps = [[0.0, 0.0], [1.5708, 1.5708]]\n[numerics]\nscheme = "paper"\n')
    q, _ = load_toml(f)
    assert q == p
    # the file's attributes hold the pairs exactly and read back to the same Params
    from elastoquincke.io import read_run_attrs

    a = run_attrs(p, _nm(), "multi3d")
    assert np.array_equal(a["clamps"], [0.0, 0.0, 1.5708, 1.5708])
    assert read_run_attrs(a)[0] == p


@pytest.mark.parametrize(
    "kw, what",
    [
        (dict(clamps=()), "at least one filament"),
        (dict(clamps="0,0"), "sequence of pairs"),
        (dict(clamps=((0.0,),)), r"clamps\[0\] must be a pair"),
        (dict(clamps=((0.0, 0.0), (math.nan, 0.0))), r"clamps\[1\]\[0\].*finite"),
        (dict(clamps=((0.0, 0.0), (1.0, math.inf))), r"clamps\[1\]\[1\].*finite"),
        (dict(clamps=((0.0, 0.0), (3.5, 3.5))), r"clamps\[1\]\[0\].*<= 3.14159"),
        (dict(clamps=((0.0, 0.0), (1.0, 2.7))), r"clamps\[1\]\[1\].*within pi/2"),
        (dict(clamps=((0.0, 0.0), (0.0, 0.3))), "same point"),
        (dict(clamps=((0.0, 0.0), (0.05, 0.05))), "same point"),  # 0.015 apart < 2 eps = 0.02
        (dict(clamps=TWO, motion="planar"), "needs motion='3d'"),
        (dict(clamps=TWO, hydrodynamics="rpy", motion="3d"), "hydrodynamics='local'"),
        (dict(clamps=TWO, axial_drag=True), "axial_drag=False"),
        (dict(clamps=TWO, filament=False), "filament=True"),
        (dict(clamps=TWO, clamp_angle=0.1), "replaces clamp_angle"),
        (dict(clamps=((0.3, 0.3),), motion="planar"), "need motion='3d'"),
    ],
)
def test_clamps_bad_input(kw, what):
    with pytest.raises(ParameterError, match=what):
        _p(**kw)


def test_model_variant_and_one_clamp():
    """Several pairs: the model "multi3d" (paper scheme only); one pair is the one-filament model with
    that clamp, the same stepper class and trajectory bit for bit as clamp_angle/clamp_tangent_angle."""
    assert model_of(_p(clamps=TWO)) == "multi3d"
    assert model_of(_p(clamps=((0.5, 0.1),))) == "full3d"
    assert model_of(Params(E=1.5, mu=700.0, alpha=0.3, clamps=((0.0, 0.0),))) == "full"
    for scheme in ("bdf2", "bdf2-adaptive"):
        with pytest.raises(ParameterError, match="several filaments.*scheme='paper'"):
            make_stepper(_p(clamps=TWO), Numerics(scheme=scheme))
    with pytest.raises(ParameterError, match="one filament"):
        ThreeDStepper(_p(clamps=TWO), _nm())
    nm = _nm(t_end=1.0)
    a = make_stepper(_p(clamps=((0.5, 0.1),)), nm)
    b = make_stepper(_p(clamp_angle=0.5, clamp_tangent_angle=0.1), nm)
    assert type(a) is type(b)
    sa, sb = _steps(a, a.initial_state(), 100), _steps(b, b.initial_state(), 100)
    for name in ("r", "omega", "P", "q", "tension"):
        assert np.array_equal(getattr(sa, name), getattr(sb, name)), name


# ---- the stepper ----------------------------------------------------------------------------------------
def test_one_clamp_equals_the_one_filament_scheme():
    """MultiFilamentStepper3D (Schur complement solve) with one clamp is ThreeDStepper to round-off
    (300 steps, off-centre clamp, generic 3D start; 1e-10 relative for r, q, P and of the balance scale
    Ē|P|/η̄ for Ω, as the compiled-vs-reference test of the 3D model)."""
    p = _p()
    nm = _nm(theta0=0.1)
    a = ThreeDStepper(p.replace(clamp_angle=0.5, clamp_tangent_angle=0.1), nm, eps_P_out=1e-2, phi0=0.3)
    b = MultiFilamentStepper3D(p.replace(clamps=((0.5, 0.1),)), nm, eps_P_out=1e-2, phi0=0.3)
    assert b.solver == "schur" and b.n_filaments == 1
    sa, sb = _steps(a, a.initial_state(), 300), _steps(b, b.initial_state(), 300)
    for name in ("r", "P", "q"):
        x, y = getattr(sa, name), getattr(sb, name)
        assert np.max(np.abs(x - y)) <= 1e-10 * np.max(np.abs(x)), name
    assert np.max(np.abs(sa.omega - sb.omega)) <= 1e-10 * p.E * np.linalg.norm(sa.P) / p.eta


def test_schur_solve_equals_the_sparse_lu():
    """The Schur complement on the 9 sphere unknowns and a general sparse LU of the whole system solve the
    same equations: the same trajectory to round-off (200 steps, two off-centre filaments, generic
    start; 1e-10 relative for r, P, q; Ω, a small difference of large torques, to 1e-10 of the balance
    scale Ē|P|/η̄ and U to 1e-10 of α times that, as the compiled-vs-reference test of the 3D model)."""
    p = _p(clamps=((0.2, 0.0), (1.4, 1.6)))
    nm = _nm()
    a = MultiFilamentStepper3D(p, nm, eps_P_out=1e-2, phi0=0.3)
    b = MultiFilamentStepper3D(p, nm, eps_P_out=1e-2, phi0=0.3, solver="sparse")
    sa, sb = _steps(a, a.initial_state(), 200), _steps(b, b.initial_state(), 200)
    for name in ("r", "P", "q"):
        x, y = getattr(sa, name), getattr(sb, name)
        assert np.max(np.abs(x - y)) <= 1e-10 * np.max(np.abs(x)), name
    scale = p.E * np.linalg.norm(sa.P) / p.eta
    assert np.max(np.abs(sa.omega - sb.omega)) <= 1e-10 * scale
    assert np.max(np.abs(sa.U - sb.U)) <= 1e-10 * p.alpha * scale
    with pytest.raises(ParameterError, match="solver"):
        MultiFilamentStepper3D(p, nm, solver="dense")


def _reflect(st: State3D, n: int) -> State3D:
    """z → −z with P → −P (module docstring): q → (w, −x, −y, z) (R → M R M), body dipole −M P_b,
    Ω → −M Ω (an axial vector), U, x_p, r → M(·); the two filaments trade places."""
    M = np.array([1.0, 1.0, -1.0])
    qf = np.array([1.0, -1.0, -1.0, 1.0])
    r = st.r * M
    return State3D(t=st.t, step=st.step, q=st.q * qf, q_prev=st.q_prev * qf, q_check=st.q_check * qf,
                   P=-M * st.P, omega=-M * st.omega, U=M * st.U, x_p=M * st.x_p,
                   r=np.concatenate([r[n:], r[:n]]),
                   tension=np.concatenate([st.tension[n:], st.tension[:n]]))


def test_symmetric_pair_gives_the_symmetric_solution():
    """Two off-centre filaments placed mirror-symmetrically about the body e_1–e_2 plane, (β, χ) and
    (π − β, π − χ): the reflection z → −z with P → −P maps the object onto itself (the filaments
    swapped) and the equations onto themselves, so the run from the reflected state is the reflected
    run (200 steps from a generic state, to 1e-10 relative: round-off). Listing the clamps in the other
    order gives the same motion of the sphere to round-off, the filaments' rows swapped."""
    clamps = ((0.4, 0.2), (math.pi - 0.4, math.pi - 0.2))
    p = _p(clamps=clamps)
    s = MultiFilamentStepper3D(p, _nm(), eps_P_out=0.05, phi0=0.3)
    n = s.grid.n
    st0 = _steps(s, s.initial_state(), 20)  # a generic state with q_prev ≠ q
    a = _steps(s, st0, 200)
    b = _steps(s, _reflect(st0, n), 200)
    ra = _reflect(a, n)
    for name in ("r", "P", "q", "omega", "U", "x_p"):
        x, y = getattr(ra, name), getattr(b, name)
        assert np.max(np.abs(x - y)) <= 1e-10 * max(np.max(np.abs(x)), 1e-12), name
    assert np.max(np.abs(a.omega)) > 1e-4  # not a trivial (invariant) state
    swapped = MultiFilamentStepper3D(p.replace(clamps=clamps[::-1]), _nm(), eps_P_out=0.05, phi0=0.3)
    c = _steps(swapped, swapped.initial_state(), 220)
    assert np.max(np.abs(c.omega - a.omega)) <= 1e-10 * np.max(np.abs(a.omega))
    assert np.max(np.abs(np.concatenate([c.r[n:], c.r[:n]]) - a.r)) <= 1e-10


def test_balances_and_inextensibility():
    """Generic start, two off-centre filaments: the torque balance η̄Ω = P × E + Σ_k Γ_k (eq.
    torque-free-non) and the force balance (3αμ̄/4) U = Σ_k (−r_sss + T r_s)|₀ (eq. force-free-non) hold
    to the round-off of their r_sss terms (the discrete rows of the solve); every filament is clamped
    at its own base point and tangent (r_k(0) = x_p + R b_k to O(Δt²) per step, the linearised clamp),
    and stays as inextensible as one filament alone with the same clamp and start does (eq. fila_T's
    penalty keeps the first-order scheme's error small, not zero: within 3× the worse of the two
    one-filament runs; measured 3.8e-6 against 4.6e-6 and 1.8e-6)."""
    p = _p(clamps=((0.2, 0.0), (1.4, 1.6)))
    s = MultiFilamentStepper3D(p, _nm(theta0=0.3, eps_P=0.1), eps_P_out=0.1, phi0=0.3)
    st = _steps(s, s.initial_state(), 300)
    d = s.diagnostics(st)
    scale = np.max(np.abs(st.r)) / s.grid.h**3
    assert d["torque_residual"] < 1e-14 * scale
    g, n = s.grid, s.grid.n
    F = np.zeros(3)
    for k in range(2):
        fk = s.filament(st, k)
        r_s0 = g.d1.weights[0] @ fk.r[g.d1.start[0] : g.d1.start[0] + g.d1.width]
        r_sss0 = g.d3.weights[0] @ fk.r[g.d3.start[0] : g.d3.start[0] + g.d3.width]
        F += q3.elastic_force(r_s0, r_sss0, fk.tension[0])
        b, t, _ = q3.clamp_geometry(p, k)
        assert np.linalg.norm(fk.r[0] - st.x_p - st.R @ b) < 1e-5
        assert d[f"tension_base_{k + 1}"] == fk.tension[0]
    assert np.max(np.abs(F - p.translational_drag * st.U)) < 1e-14 * scale
    assert np.max(np.abs(st.U)) > 1e-6 and np.max(np.abs(st.omega)) > 1e-4
    assert d["clamp_error"] < 1e-6
    alone = []
    for k in range(2):
        b, c = p.clamps[k]
        one = ThreeDStepper(p.replace(clamps=None, clamp_angle=b, clamp_tangent_angle=c),
                            _nm(theta0=0.3, eps_P=0.1), eps_P_out=0.1, phi0=0.3)
        alone.append(one.diagnostics(_steps(one, one.initial_state(), 300))["inextensibility_error"])
    assert d["inextensibility_error"] < 3.0 * max(alone)
    assert st.r.shape == (2 * n, 3)


# ---- through the normal loop: file, resume, Ctrl-C, blow-up, analyze, plot, CLI -----------------------
def test_simulate_file_resume_and_reading(tmp_path):
    """simulate → a netCDF file with r(t_shape, filament, s, component), the clamps attribute and one
    base tension per filament; resume from the middle is bit for bit the uninterrupted run; a run in
    memory has the same data; analyze (summarize_3d) and plot work on it."""
    p = _p(clamps=TWO)
    nm = _nm(t_end=2.0, shape_every=0.5, eps_P=0.05)
    full = simulate(p, nm.replace(eps_P_out=0.02, phi0=0.3), out=tmp_path / "a.nc", progress=True)
    assert full.status == "completed"
    ds = open_run(tmp_path / "a.nc")
    assert ds.attrs["model"] == "multi3d"
    assert ds["r"].dims == ("t_shape", "filament", "s", "component") and ds.sizes["filament"] == 2
    assert list(ds["filament"].values) == [1, 2]
    assert np.array_equal(ds.attrs["clamps"], [0.0, 0.0, HALF_PI, HALF_PI])
    assert {"tension_base_1", "tension_base_2", "clamp_error"} <= set(ds.data_vars)
    assert "tension_base" not in ds.data_vars
    # the filaments at t = 0: straight along their own clamped tangents
    r0 = ds["r"].values[0]
    assert np.linalg.norm(r0[0, -1] - r0[0, 0]) == pytest.approx(1.0, abs=1e-12)
    assert abs(float(np.dot(r0[0, -1] - r0[0, 0], r0[1, -1] - r0[1, 0]))) < 1e-12  # 90° apart
    half = simulate(p, nm.replace(eps_P_out=0.02, phi0=0.3, t_end=1.0), out=tmp_path / "b.nc")
    assert half.status == "completed"
    resume(tmp_path / "b.nc", t_end=2.0)
    db = open_run(tmp_path / "b.nc")
    for k in ("omega", "omega_y", "omega_z", "x_p", "tension_base_2", "r"):
        assert np.array_equal(ds[k].values, db[k].values), k
    mem = simulate(p, nm.replace(eps_P_out=0.02, phi0=0.3))
    assert np.array_equal(mem.dataset["r"].values, ds["r"].values)
    summary = full.summary()
    assert summary["model"] == "multi3d" and summary["max_torque_residual"] < 1e-8
    assert summary["max_inextensibility_error"] < 1e-6
    from elastoquincke.figures.runplots import animate_run, plot_run

    plot_run(ds, tmp_path / "a.png")
    animate_run(ds, tmp_path / "a.gif", max_frames=3)
    assert (tmp_path / "a.png").stat().st_size > 0 and (tmp_path / "a.gif").stat().st_size > 0


def test_interrupt_then_resume_is_bit_for_bit(tmp_path):
    """Ctrl-C (KeyboardInterrupt from a callback) stops at the last saved sample, status interrupted;
    resume continues to the same numbers as a run that was never stopped."""
    p = _p(clamps=TWO)
    nm = _nm(t_end=1.0, shape_every=0.25, eps_P_out=0.02)

    def stop(st):
        if st.t >= 0.5 - 1e-12:
            raise KeyboardInterrupt

    r = simulate(p, nm, out=tmp_path / "c.nc", callback=stop, checkpoint_every=0.0)
    assert r.status == "interrupted"
    resume(tmp_path / "c.nc")
    ref = simulate(p, nm)
    dc = open_run(tmp_path / "c.nc")
    for k in ("omega", "U_z", "tension_base_1", "r"):
        assert np.array_equal(dc[k].values, ref.dataset[k].values), k


def test_blow_up_is_reported():
    """Two opposite radial filaments (one line through the centre) at Δt = 5e-3 are the known unstable
    case of the lagged tension (module docstring of three_d_multi: inextensibility error 0.17 within
    t < 1 at N = 31, μ̄ = 800): the run stops as blown up with the usual message and keeps its samples."""
    p = _p(mu=800.0, clamps=((0.0, 0.0), (math.pi, math.pi)))
    r = simulate(p, _nm(n=31, t_end=2.0, theta0=0.1, eps_P_out=1e-2))
    assert r.status == "blown_up"
    assert "numerical blow-up" in r.message and "inextensibility error" in r.message
    assert r.dataset["t"].size > 1


def test_cli_clamps(tmp_path):
    """run --clamps "β1,χ1;β2,χ2" runs the model multi3d; bad input exits 2 with one line naming it."""
    runner = CliRunner()
    out = tmp_path / "cli.nc"
    res = runner.invoke(main, ["run", "--E", "1.5", "--mu", "700", "--alpha", "0.3", "--motion", "3d",
                               "--scheme", "paper", "--clamps", "0,0;1.5708,1.5708", "--n", "21",
                               "--t-end", "0.2", "--out", str(out), "--no-progress"])
    assert res.exit_code == 0, res.output
    ds = open_run(out)
    assert ds.attrs["model"] == "multi3d" and ds.sizes["filament"] == 2
    for bad, what in (("0,0;1.5708", "filament 2"), ("0,0;x,1", "filament 2"), ("0,0;0,0.2", "same point"),
                      ("0,0;nan,0", "filament 2")):
        res = runner.invoke(main, ["run", "--E", "1.5", "--mu", "700", "--alpha", "0.3", "--motion", "3d",
                                   "--scheme", "paper", "--clamps", bad, "--out", str(tmp_path / "x.nc")])
        assert res.exit_code == 2, (bad, res.output)
        assert what in res.output and "Traceback" not in res.output


def test_exported_toml_and_command_round_trip(tmp_path):
    """The explorer's TOML export and run command of a several-filament Params read back to the same
    Params (the TOML array of pairs; the --clamps flag)."""
    import shlex

    from elastoquincke.cli.run import params_from_flags
    from elastoquincke.explore.export import to_command, to_toml

    p, nm = _p(clamps=TWO), _nm()
    f = tmp_path / "x.toml"
    f.write_text(to_toml(p, nm))
    assert load_toml(f)[0] == p
    args = shlex.split(to_command(p, nm))
    clamps = args[args.index("--clamps") + 1]
    from elastoquincke.cli.run import _ClampList

    assert params_from_flags(None, dict(E=1.5, mu=700.0, alpha=0.3, motion="3d",
                                        clamps=_ClampList().convert(clamps, None, None)))[0] == p


# ---- convergence of the restoring run (slow) ---------------------------------------------------------
def _growth_and_period(ds, ta: float, tb: float) -> tuple[float, float]:
    """Growth rate of the envelope of Ω·n (n the principal axis of Ω over [ta, tb]; a linear fit of
    log |Ω·n| at its extrema between zero crossings) and the mean period of Ω·n (upward crossings)."""
    t = ds["t"].values
    w = (t >= ta) & (t <= tb)
    om = np.stack([ds[k].values for k in ("omega", "omega_y", "omega_z")], axis=1)[w]
    tw = t[w]
    c = om - om.mean(axis=0)
    y = om @ np.linalg.eigh(c.T @ c)[1][:, -1]
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    tc = tw[up] - y[up] * (tw[up + 1] - tw[up]) / (y[up + 1] - y[up])
    z = np.nonzero(np.sign(y[:-1]) != np.sign(y[1:]))[0]
    ext = [a + 1 + int(np.argmax(np.abs(y[a + 1 : b + 1]))) for a, b in zip(z[:-1], z[1:])]
    sigma = np.polyfit(tw[ext], np.log(np.abs(y[ext])), 1)[0]
    return float(sigma), float(np.diff(tc).mean())


@pytest.mark.slow
def test_restoring_oscillation_converges_in_n():
    """The restoring run of docs/three_d.md ("Several filaments as a parameter": μ̄ = 700, Ē = 1.5,
    α = 0.3, two radial filaments 90° apart, Δt = 5e-3, θ₀ = 0.1, ε_P = ε_out = 0.1, φ₀ = 0.3) at
    N = 21, 31, 41 to t = 150 (3 runs of 30k steps: 2.5–6 min by the load): over t = 50–150 the 3D
    oscillation grows, and its growth rate and period converge — the differences shrink from
    N = 21→31 to 31→41 (second order in h
    predicts the ratio (21⁻² − 31⁻²)/(31⁻² − 41⁻²) = 2.75; measured σ = 0.01709, 0.01909, 0.01975,
    ratio 3.0; period 18.220, 18.289, 18.327, ratio 1.8) and the N = 31→41 change is below 0.5 % in
    the period (measured 0.21 %) and 6 % in the growth rate (measured 3.3 %)."""
    p = _p(clamps=TWO)
    out = {}
    for n in (21, 31, 41):
        nm = Numerics(n=n, dt=5e-3, t_end=150.0, scheme="paper", theta0=0.1, eps_P=0.1, eps_P_out=0.1,
                      phi0=0.3, shape_every=50.0)
        r = simulate(p, nm)
        assert r.status == "completed"
        out[n] = _growth_and_period(r.dataset, 50.0, 150.0)
    (s21, p21), (s31, p31), (s41, p41) = out[21], out[31], out[41]
    assert s41 > 0.005  # it grows: the second filament restores the oscillation
    assert abs(s41 - s31) < abs(s31 - s21) and abs(p41 - p31) < abs(p31 - p21)
    assert abs(p41 - p31) < 0.005 * p41 and abs(s41 - s31) < 0.06 * s41


def test_stop_when_decided_applies_the_3d_rule_to_several_filaments():
    """``stop="decided"`` on a two-filament run: the 3D rule (the classifier on the samples so far)
    stops a run below the onset as ``stationary`` (μ̄ = 400 < μ̄_cri1 ≈ 628 of one filament at Ē = 1.5,
    and a second filament only adds drag), records why, and its end state is the rest state:
    |Ω| below the classifier's zero tolerance (the reason string states it)."""
    p = _p(mu=400.0, clamps=TWO)
    r = simulate(p, Numerics(scheme="paper", n=21, t_end=400.0, stop="decided"), progress=False)
    ds = r.dataset
    assert r.status == "completed"
    assert ds.attrs["stopped_when_decided"].startswith("stationary")
    assert 0.0 < float(ds.attrs["t_stopped"]) < 400.0
    assert float(ds["omega_magnitude"].values[-1]) < 1e-6  # the zero tolerance 1e-6·κ√(Ē²−1) = 7.9e-7
