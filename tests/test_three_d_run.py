"""The 3D model wired into the package (issue 13, "Choice" and "Output"): Params/Numerics options, the
registry, simulate/resume and the file, analyze, the CLI.

Sources: the paper's §2.2 (eqs. non-PN, non-PQ, non-P3, non_omega_QR), Appendix A (the planar scheme
"paper") and Appendix C (rigid rod: critical field Ē_cri^rod = 1.803 at α = 0.3, table Ecri_rod).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from elastoquincke import Numerics, Params, simulate
from elastoquincke.analysis import summarize
from elastoquincke.cli import main
from elastoquincke.io import open_run, series_names
from elastoquincke.numerics.registry import make_stepper, model_of
from elastoquincke.params import ParameterError, check_compatible
from elastoquincke.simulation import resume
from elastoquincke.sweep.points import point_key
from elastoquincke.theory import rigid_rod
from reference import E_CRI_ROD_ALPHA03

P_OSC = Params(E=1.5, mu=635.0, alpha=0.3)
NM = Numerics(scheme="paper", n=21, dt=2e-3, t_end=1.0, save_every=0.1, shape_every=0.5)


# ---- options and their validation ---------------------------------------------------------------------
def test_motion_and_3d_options_validated():
    assert P_OSC.motion == "planar" and P_OSC.axial_drag is False
    assert Numerics().eps_P_out == 0.0 and Numerics().phi0 == 0.0
    with pytest.raises(ParameterError, match=r"motion .* planar, 3d, got '4d'"):
        P_OSC.replace(motion="4d")
    with pytest.raises(ParameterError, match="axial_drag"):
        P_OSC.replace(motion="3d", axial_drag=1)
    with pytest.raises(ParameterError, match="axial_drag=True needs motion='3d'"):
        P_OSC.replace(axial_drag=True)
    for name in ("eps_P_out", "phi0"):
        with pytest.raises(ParameterError, match=f"{name} .* must be finite, got nan"):
            Numerics(**{name: float("nan")})
        with pytest.raises(ParameterError, match=name):  # never silently ignored by a planar run
            check_compatible(P_OSC, Numerics(scheme="paper", **{name: 0.1}))


def test_registry_model_variants_and_scheme_error():
    p3 = P_OSC.replace(motion="3d")
    assert (model_of(P_OSC), model_of(P_OSC.replace(filament=False))) == ("full", "particle")
    assert (model_of(p3), model_of(p3.replace(filament=False))) == ("full3d", "particle3d")
    st = make_stepper(p3, NM.replace(eps_P_out=1e-3, phi0=0.2))
    assert (st.model, st.motion, st.eps_P_out, st.phi0) == ("full3d", "3d", 1e-3, 0.2)
    assert make_stepper(p3.replace(axial_drag=True), NM).axial_drag is True
    assert make_stepper(p3.replace(filament=False), NM).model == "particle3d"
    # the default scheme bdf2 has a 3D stepper too (numerics/three_d_bdf2.py, tests/test_three_d_bdf2.py)
    assert type(make_stepper(p3, NM.replace(scheme="bdf2"))).__name__ == "ThreeDBDF2Stepper"
    # bdf2-adaptive has none: an explicit error, never a silent switch of scheme
    with pytest.raises(ParameterError, match=r"motion='3d' is implemented for scheme='bdf2' or 'paper' "
                                             r"only; pass scheme='bdf2' \(got scheme='bdf2-adaptive'\)"):
        simulate(p3, NM.replace(scheme="bdf2-adaptive"))
    # the registry names what is implemented (params.check_compatible), as simulate does
    with pytest.raises(ParameterError, match=r"motion='3d' is implemented for scheme='bdf2' or 'paper' only"):
        make_stepper(p3, NM.replace(scheme="bdf2-adaptive"))
    # stop="decided" is the run's (the 3D classifier, tests/test_stop_decided.py): the stepper builds
    assert make_stepper(p3, NM.replace(stop="decided")).model == "full3d"


def test_planar_keys_and_file_layout_unchanged(tmp_path):
    # B's rule (sweep/points.py): fields added after store version 1 enter a key only when not default
    nm = Numerics(n=31, dt=5e-3, t_end=1.0)
    assert point_key(P_OSC, nm) == point_key(P_OSC.replace(motion="planar"), nm.replace(eps_P_out=0.0))
    assert point_key(P_OSC, nm) != point_key(P_OSC.replace(motion="3d"), nm)
    assert series_names("full") == ["omega", "theta", "y_p", "z_p", "U_y", "U_z", "P_Q", "P_3",
                                    "torque_elastic", "torque_electric", "torque_hydro", "tension_base",
                                    "inextensibility_error"]
    ds = simulate(P_OSC, nm.replace(scheme="paper"), out=tmp_path / "p.nc").dataset
    assert list(ds["component"].values) == ["y", "z"] and ds["r"].shape[-1] == 2
    assert ds["omega"].attrs["long_name"] == "particle rotation rate Omega = d theta/dt"


def test_planar_run_identical_with_motion_planar_explicit():
    nm = Numerics(scheme="paper", n=31, dt=5e-3, t_end=1.0, eps_P=0.05, theta0=0.2)
    a = simulate(P_OSC, nm).dataset
    b = simulate(Params(E=1.5, mu=635.0, alpha=0.3, motion="planar", axial_drag=False),
                 nm.replace(eps_P_out=0.0, phi0=0.0)).dataset
    for k in a.data_vars:
        np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)


# ---- simulate in 3D -------------------------------------------------------------------------------------
def test_3d_run_in_the_plane_equals_the_planar_run():
    # issue 13: started in the yz-plane the 3D model is the planar one; here through simulate and the
    # file's variables (names and signs of the mapping: omega = Ω_x, P_Q, P_3 body components, theta the
    # Euler angle = |θ|). Over these 1000 steps the measured difference is 1.7e-10 relative in Ω
    # (round-off through the coupled solve); 1e-9 is the tolerance. Out-of-plane components stay 0.
    nm = Numerics(scheme="paper", n=31, dt=5e-3, t_end=5.0, eps_P=0.05, theta0=0.2)
    a = simulate(P_OSC, nm).dataset
    b = simulate(P_OSC.replace(motion="3d"), nm).dataset
    assert b.attrs["model"] == "full3d" and a.attrs["model"] == "full"
    for k in ("omega", "P_Q", "P_3", "torque_electric", "torque_hydro", "y_p"):
        rel = np.max(np.abs(a[k].values - b[k].values)) / np.max(np.abs(a[k].values))
        assert rel < 1e-9, (k, rel)
    assert np.max(np.abs(np.abs(a["theta"].values) - b["theta"].values)) < 1e-9
    assert np.max(np.abs(a["r"].values - b["r"].values[:, :, 1:])) < 1e-9
    for k in ("omega_y", "omega_z", "x_p", "U_x", "P_N", "P_x", "e_p_x"):
        assert np.all(b[k].values == 0.0), k
    assert summarize(b)["out_of_plane"] < 1e-12


def test_3d_file_resume_bit_for_bit_and_analyze_json(tmp_path):
    p3 = P_OSC.replace(motion="3d")
    nm = NM.replace(t_end=2.0, eps_P_out=1e-2, phi0=0.3)
    full = simulate(p3, nm, out=tmp_path / "full.nc")
    simulate(p3, nm.replace(t_end=1.0), out=tmp_path / "half.nc")
    resumed = resume(tmp_path / "half.nc", t_end=2.0)
    a, b = open_run(tmp_path / "full.nc"), open_run(tmp_path / "half.nc")
    assert set(a.data_vars) == set(series_names("full3d")) | {"r"}
    assert list(a["component"].values) == ["x", "y", "z"] and a["r"].shape == (5, 21, 3)
    assert a.attrs["motion"] == "3d" and a.attrs["eps_P_out"] == 1e-2 and a.attrs["phi0"] == 0.3
    for k in a.data_vars:
        assert a[k].attrs["units"] == "1" and a[k].attrs["long_name"], k
        np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)
    for name in ("q", "q_prev", "q_check", "P", "omega", "x_p", "U", "r", "tension"):
        np.testing.assert_array_equal(getattr(full.state, name), getattr(resumed.state, name), err_msg=name)
    # the vector series are the state's 3-vectors
    st = full.state
    np.testing.assert_array_equal([a[k].values[-1] for k in ("omega", "omega_y", "omega_z")], st.omega)
    np.testing.assert_array_equal([a[k].values[-1] for k in ("x_p", "y_p", "z_p")], st.x_p)
    np.testing.assert_allclose([a[k].values[-1] for k in ("P_x", "P_y", "P_z")], st.P_lab, rtol=0, atol=0)
    res = CliRunner().invoke(main, ["analyze", str(tmp_path / "full.nc"), "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.output)
    for key in ("regime", "reason", "omega_magnitude_mean", "omega_amplitude", "period", "swim_velocity",
                "swim_speed", "out_of_plane"):
        assert key in s, key
    assert s["model"] == "full3d" and len(s["swim_velocity"]) == 3


def test_cli_run_3d_flags(tmp_path):
    out = tmp_path / "c.nc"
    base = ["run", "--E", "1.5", "--mu", "635", "--alpha", "0.3", "--n", "21", "--dt", "2e-3", "--t-end",
            "0.1", "--save-every", "0.01", "--out", str(out), "--no-progress"]
    r = CliRunner().invoke(main, base + ["--motion", "3d", "--scheme", "paper", "--eps-P-out", "1e-3",
                                         "--phi0", "0.5", "--axial-drag"])
    assert r.exit_code == 0, r.output
    ds = open_run(out)
    assert (ds.attrs["motion"], ds.attrs["axial_drag"], ds.attrs["eps_P_out"], ds.attrs["phi0"]) == \
        ("3d", 1, 1e-3, 0.5)
    for extra, msg in ((["--motion", "4d"], "'4d' is not one of"),
                       (["--motion", "3d", "--scheme", "bdf2-adaptive"],
                        "motion='3d' is implemented for scheme='bdf2' or 'paper' only"),
                       (["--motion", "3d", "--scheme", "paper", "--eps-P-out", "nan"], "finite"),
                       (["--scheme", "paper", "--phi0", "0.5"], "phi0 (3D initial condition) must be 0")):
        r = CliRunner().invoke(main, base + ["--overwrite"] + extra)
        assert r.exit_code == 2 and msg in r.output and "Traceback" not in r.output, (extra, r.output)


# ---- physics through simulate ---------------------------------------------------------------------------
def test_lone_sphere_3d_spins_at_quincke_rate_perpendicular_to_E():
    # issue 13 / eq. non_omega_QR: from a generic 3D dipole perturbation the lone sphere spins at
    # |Ω| = κ√(Ē² − 1) = 0.787 (Ē = 1.5) about an axis ⊥ E. Backward Euler is O(Δt): measured error
    # 1.4e-3 relative at Δt = 4e-3 (7.0e-4 at 2e-3), so 3e-3 relative is the tolerance at Δt = 5e-3.
    p = Params(E=1.5, mu=635.0, alpha=0.3, filament=False, motion="3d")
    r = simulate(p, Numerics(scheme="paper", dt=5e-3, t_end=30.0, save_every=0.1, eps_P=0.1,
                             eps_P_out=0.1, phi0=0.4))
    s = r.summary()
    assert s["model"] == "particle3d" and s["regime"] == "spinning", s["reason"]
    assert s["omega_magnitude_mean"] == pytest.approx(p.quincke_rate, rel=3e-3)
    om = r.state.omega
    assert abs(om[2]) < 1e-12 * np.linalg.norm(om)  # axis ⊥ E = e_z
    assert abs(om[0]) > 0.1 * np.linalg.norm(om)  # a generic axis, not the planar e_x
    assert s["swim_speed"] == 0.0


@pytest.mark.parametrize("field", [1.7, 2.0])
def test_rigid_limit_threshold_in_3d(field):
    # Appendix C: with a stiff filament (μ̄ = 1) along E the stationary state loses stability at
    # Ē_cri^rod = 1.803 (α = 0.3) — in 3D too, from a generic 3D perturbation (eps_P_out, phi0).
    # Below: the kick decays (stationary). Above: the object leaves the stationary state; without
    # twist (axial_drag off) it ends spinning about the filament axis at the lone-sphere rate
    # κ√(Ē² − 1) (the filament resists no rotation about its own axis; docs/three_d.md), 0.3 % being
    # the O(Δt) error of the scheme at Δt = 5e-3 (measured 1.8e-3).
    assert rigid_rod.critical_field(0.3) == pytest.approx(E_CRI_ROD_ALPHA03, abs=1e-3)
    p = Params(E=field, mu=1.0, alpha=0.3, motion="3d")
    r = simulate(p, Numerics(scheme="paper", n=31, dt=5e-3, t_end=150.0, eps_P=1e-2, eps_P_out=1e-2,
                             phi0=0.7))
    s = r.summary()
    assert r.status == "completed"
    if field < E_CRI_ROD_ALPHA03:
        assert s["regime"] == "stationary", s["reason"]
    else:
        assert s["regime"] == "axial-spinning", s["reason"]
        assert s["omega_magnitude_mean"] == pytest.approx(p.quincke_rate, rel=3e-3)
        assert s["out_of_plane"] == pytest.approx(1.0, abs=1e-6)


def test_out_of_plane_measure():
    from elastoquincke.analysis.three_d import out_of_plane

    t = np.linspace(0, 10, 200)
    # planar beating in the plane normal to n = (cos 0.3, sin 0.3, 0): Ω ∥ n, e_p in the plane
    n = np.array([math.cos(0.3), math.sin(0.3), 0.0])
    m = np.cross([0, 0, 1.0], n)
    ang = 0.5 * np.sin(t)
    e_p = np.outer(np.cos(ang), [0, 0, 1.0]) + np.outer(np.sin(ang), m)
    omega = np.outer(0.5 * np.cos(t), n)
    assert out_of_plane(omega, e_p) < 1e-12
    # spinning about a filament ⊥ E: 1; whirling (e_p circling E, Ω ∥ E): between 1 and √2
    assert out_of_plane(np.tile(n, (5, 1)), np.tile(n, (5, 1))) == pytest.approx(1.0)
    e_w = np.stack([0.3 * np.cos(t), 0.3 * np.sin(t), np.full_like(t, math.sqrt(1 - 0.09))], axis=1)
    w = out_of_plane(np.tile([0, 0, 1.0], (t.size, 1)), e_w)
    assert 1.0 < w < math.sqrt(2.0)


def test_plot_and_animate_a_3d_run(tmp_path):
    from PIL import Image

    path = tmp_path / "v.nc"
    simulate(P_OSC.replace(motion="3d"), NM.replace(eps_P_out=0.1, eps_P=0.1, theta0=0.3, shape_every=0.2),
             out=path)
    runner = CliRunner()
    r = runner.invoke(main, ["plot", str(path), "--out", str(tmp_path / "v.png")])
    assert r.exit_code == 0, r.output
    assert Image.open(tmp_path / "v.png").size[0] > 500
    r = runner.invoke(main, ["animate", str(path), "--out", str(tmp_path / "v.gif"), "--no-progress",
                             "--max-frames", "4"])
    assert r.exit_code == 0, r.output
    assert Image.open(tmp_path / "v.gif").n_frames == 4


# ---- the 3D regimes on constructed signals (analysis/three_d.py; definitions in docs/three_d.md) -------
def _ds3(t, omega, e_p, x_p=None):
    import xarray as xr

    x_p = np.zeros_like(omega) if x_p is None else x_p
    v = {}
    for i, c in enumerate("xyz"):
        v["omega" if c == "x" else f"omega_{c}"] = ("t", omega[:, i])
        v[f"e_p_{c}"] = ("t", e_p[:, i])
        v[f"{c}_p"] = ("t", x_p[:, i])
    return xr.Dataset(v, coords={"t": t}, attrs=dict(model="full3d", E=1.5, kappa=0.704, status="completed"))


def test_3d_regimes_on_constructed_signals():
    t = np.arange(0.0, 400.0, 0.05)
    one, zero = np.ones_like(t), np.zeros_like(t)
    ez = np.tile([0.0, 0.0, 1.0], (t.size, 1))
    # whirling: rigid rotation about E at 0.3, e_p tilted by asin(0.4) circling the field axis
    ep = np.stack([0.4 * np.cos(0.3 * t), 0.4 * np.sin(0.3 * t), math.sqrt(0.84) * one], axis=1)
    s = summarize(_ds3(t, np.stack([zero, zero, 0.3 * one], axis=1), ep))
    assert s["regime"] == "whirling" and s["period"] == pytest.approx(2 * math.pi / 0.3)
    assert 1.0 < s["out_of_plane"] < math.sqrt(2.0)
    # spinning about the filament axis, which lies perpendicular to E
    n = np.tile([0.6, 0.8, 0.0], (t.size, 1))
    assert summarize(_ds3(t, 0.78 * n, n))["regime"] == "axial-spinning"
    # planar beating (Ω = A cos ωt e_x, e_p in the yz-plane) swimming along y at 1e-3
    w = 2 * math.pi / 29.6
    ang = 0.3 / w * np.sin(w * t)
    s = summarize(_ds3(t, np.stack([0.3 * np.cos(w * t), zero, zero], axis=1),
                       np.stack([zero, np.sin(ang), np.cos(ang)], axis=1),
                       np.stack([zero, 1e-3 * t + 0.01 * np.sin(w * t), zero], axis=1)))
    assert s["regime"] == "oscillating" and s["out_of_plane"] < 1e-12
    assert s["period"] == pytest.approx(29.6, rel=1e-6)
    assert s["omega_amplitude"] == pytest.approx(0.3, rel=1e-3)
    # over whole periods the beating term 0.01 sin ωt of y_p cancels: to the peak-time error O(h²)
    np.testing.assert_allclose(s["swim_velocity"], [0.0, 1e-3, 0.0], atol=1e-8)
    # two incommensurate frequencies: quasi-periodic; smoothed noise: irregular; growing: undecided
    wx = 0.5 + 0.1 * np.sin(t) + 0.07 * np.sin(math.sqrt(2.0) * t)
    assert summarize(_ds3(t, np.stack([wx, zero, zero], axis=1), ez))["regime"] == "quasi-periodic"
    x = np.convolve(np.random.default_rng(1).standard_normal(t.size + 200), np.hanning(40), "same")[:t.size]
    assert summarize(_ds3(t, np.stack([0.5 + 0.05 * x, zero, zero], axis=1), ez))["regime"] == "irregular"
    g = 0.5 + 0.1 * np.exp(0.005 * t) * np.sin(t)
    s = summarize(_ds3(t, np.stack([g, zero, zero], axis=1), ez))
    assert s["regime"] == "undecided" and "growing" in s["reason"]
