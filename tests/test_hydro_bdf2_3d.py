"""The second-order scheme in 3D with RPY hydrodynamic interactions (numerics/hydro_bdf2_3d.py).

Sources: the 3D bdf2 scheme (numerics/three_d_bdf2.py, tests/test_three_d_bdf2.py), the planar bdf2
scheme with interactions (numerics/hydro_bdf2.py, tests/test_hydro_bdf2.py) and the 3D paper scheme
with interactions (numerics/hydro_stepper_3d.py, tests/test_hydro_3d.py), whose equations this one
combines (docs/hydrodynamics.md, "Interactions in three dimensions").
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from elastoquincke.errors import ParameterError
from elastoquincke.numerics.hydro_bdf2 import HydroBDF2Stepper
from elastoquincke.numerics.hydro_bdf2_3d import HydroThreeDBDF2Stepper
from elastoquincke.numerics.registry import make_stepper, model_of
from elastoquincke.numerics.three_d_bdf2 import ThreeDBDF2Stepper
from elastoquincke.params import Numerics, Params
from hydro_checks import check_compiled_terms_match_reference, check_planar_reduction
from hydro_checks import rel as _rel
from hydro_checks import run as _run
from hydro_checks import scales as _scales

P3 = dict(E=1.5, alpha=0.3, motion="3d", hydrodynamics="rpy")  # Fig. 3 of the paper, in 3D


# ---- interactions off: the local 3D bdf2 --------------------------------------------------------------
@pytest.mark.parametrize("clamp", [(0.0, 0.0), (0.4, 0.2)])
def test_interactions_off_is_the_3d_bdf2_stepper(clamp):
    """filament="local", coupling=False: every interaction term is zero and the stepper is
    ThreeDBDF2Stepper (model full3d, band solve with threshold pivoting) solved dense by LU — the same
    trajectory to round-off over 200 steps of a generic 3D run at the default Δt = 0.025 (radial and
    off-centre clamp). q, P_b, r and the history to 1e-11 relative (measured ≤ 3.8e-13), Ω, U, T to
    1e-11 of their balance scales (measured ≤ 4.5e-13), x_p (≈ 3e-3, the time integral of U, whose
    round-off is that of U) to 1e-11 absolute (measured ≤ 1.3e-13); the bounds of
    tests/test_hydro_3d.py's local limit, ×10 for the dense LU against bdf2's pivoted band solve."""
    p = Params(mu=825.0, clamp_angle=clamp[0], clamp_tangent_angle=clamp[1], **P3)
    nm = Numerics(n=21, dt=0.025, eps_P=0.05, theta0=0.5)
    ref = _run(ThreeDBDF2Stepper(p.replace(hydrodynamics="local"), nm, eps_P_out=0.05), 200)
    got = _run(HydroThreeDBDF2Stepper(p, nm, eps_P_out=0.05, filament="local", coupling=False), 200)
    assert np.max(np.abs(ref.r[:, 0])) > 1e-4  # out of the plane
    assert got.history is not None
    for name in ("q", "P", "r", "history"):
        assert _rel(getattr(got, name), getattr(ref, name)) < 1e-11, name
    assert np.max(np.abs(got.x_p - ref.x_p)) < 1e-11
    sc = _scales(p, 1 / 20, np.linalg.norm(ref.P), np.max(np.abs(ref.r)))
    for name, attr in (("omega", "omega"), ("U", "U"), ("T", "tension")):
        assert np.max(np.abs(getattr(got, attr) - getattr(ref, attr))) < 1e-11 * sc[name], name


@pytest.mark.parametrize("clamp", [(0.0, 0.0), (0.4, 0.2)])
def test_compiled_interaction_terms_match_the_numpy_reference(clamp):
    """The compiled 3×3 pair pass (numerics/_hydro_bdf2_kernels_3d.py) and sphere rows against the
    NumPy reference that forms the grand mobility at r* (compiled=False), at a generic 3D state with
    history rotated off every axis, for each combination of terms: the same matrix and right-hand side
    to round-off (bound 1e-14 of max |a|, |b|, as tests/test_hydro_bdf2.py; measured ≤ 7.7e-18 of
    max |a|, ≤ 2.2e-18 of max |b|); the terms are there (they change a by 2 %–10 % of max |a|)."""
    p = Params(mu=635.0, clamp_angle=clamp[0], clamp_tangent_angle=clamp[1], **P3)
    nm = Numerics(n=21, dt=0.025, eps_P=0.05, theta0=0.5)
    loc = ThreeDBDF2Stepper(p.replace(hydrodynamics="local"), nm, eps_P_out=0.05)
    st = _run(loc, 30).rotated([0.3, 0.5, 0.8], 0.7)
    check_compiled_terms_match_reference(HydroThreeDBDF2Stepper, p, nm, st, 1e-14)


# ---- planar reduction ---------------------------------------------------------------------------------
@pytest.mark.parametrize("start", [dict(), dict(eps_P=0.1, theta0=0.7)])
def test_planar_reduction_equals_the_planar_bdf2_rpy_stepper(start):
    """From the paper's planar start (Numerics' defaults) and a larger tilted one, the 3D interacting
    bdf2 step is the planar HydroBDF2Stepper term by term: over 400 steps at μ̄ = 825, N = 21,
    Δt = 0.025 (t = 10): θ, P_Q, P_3, r to 1e-10 relative (the bound of tests/test_hydro_3d.py's planar
    reduction; measured ≤ 1.7e-11), Ω, U, T to 1e-10 of their balance scales (measured ≤ 1.2e-11 in Ω,
    1.5e-12 in U, 1.7e-10 in T, absolute), x_p to 1e-11 absolute (measured 2.7e-13, 1.0e-12; x_p is
    only 4e-5 … 4e-4 here); the out-of-plane components (Ω_y, Ω_z, P_N, x, x_p, U_x, q_y, q_z)
    exactly zero."""
    p = Params(mu=825.0, **P3)
    nm = Numerics(n=21, dt=0.025, **start)
    a, b = HydroBDF2Stepper(p.replace(motion="planar"), nm), HydroThreeDBDF2Stepper(p, nm)
    rec = check_planar_reduction(p, a, b, 400, rel_tol=1e-10, xp_tol=1e-11)
    assert np.max(np.abs(rec["theta"])) > 1e-4  # the run left its start


# ---- order, symmetry ------------------------------------------------------------------------------------
def test_second_order_in_dt():
    """From a generic 3D start (θ₀ = 0.5, ε_P = ε_out = 0.05, φ₀ = 0.3; μ̄ = 825, N = 21) the state at
    t = 2 (q, P_b/|P_b|, r, Ω; max |x| = 0.18 out of the plane) at Δt = 0.04, 0.02, 0.01, 0.005: the
    successive differences fall by ≈ 4 per halving (second order; each ratio within [3.5, 4.5];
    measured 6.29e-6, 1.53e-6, 3.77e-7: ratios 4.12, 4.06)."""
    p = Params(mu=825.0, **P3)

    def vec(dt):
        s = HydroThreeDBDF2Stepper(p, Numerics(n=21, dt=dt, eps_P=0.05, theta0=0.5), eps_P_out=0.05,
                                   phi0=0.3)
        st = _run(s, int(round(2.0 / dt)))
        return np.concatenate([st.q, st.P / np.linalg.norm(st.P), st.r.ravel(), st.omega])

    v = [vec(dt) for dt in (0.04, 0.02, 0.01, 0.005)]
    d = [np.max(np.abs(v[i + 1] - v[i])) for i in range(3)]
    ratios = [d[0] / d[1], d[1] / d[2]]
    assert all(3.5 <= x <= 4.5 for x in ratios), (d, ratios)


def test_rotation_about_the_field_axis_rotates_the_solution():
    """Rotating a generic 3D start about E rotates the solution to round-off after 200 steps at
    Δt = 0.025 (the grand mobility is rotation-covariant; the bounds of tests/test_hydro_3d.py): q, P_b,
    r to 1e-10 relative (measured ≤ 3.4e-13), Ω, U, T to 1e-10 of their balance scales (measured
    ≤ 1.2e-12), x_p (≈ 2e-3) to 1e-11 absolute (measured 1.2e-13); a rotation about e_x (not a
    symmetry) does not (control: Ω differs by 13× its size)."""
    p = Params(mu=800.0, **P3)
    nm = Numerics(n=21, dt=0.025, eps_P=0.05, theta0=0.5)
    s = HydroThreeDBDF2Stepper(p, nm, eps_P_out=0.05)
    st0 = s.initial_state()
    ref = _run(s, 200, st0)
    assert np.max(np.abs(ref.r[:, 0])) > 1e-4
    ang = 1.1
    rot = _run(s, 200, st0.rotated([0, 0, 1], ang))
    back = ref.rotated([0, 0, 1], ang)
    for name in ("q", "P", "r"):
        assert _rel(getattr(rot, name), getattr(back, name)) < 1e-10, name
    assert np.max(np.abs(rot.x_p - back.x_p)) < 1e-11
    sc = _scales(p, s.grid.h, np.linalg.norm(ref.P), np.max(np.abs(ref.r)))
    for name, attr in (("omega", "omega"), ("U", "U"), ("T", "tension")):
        assert np.max(np.abs(getattr(rot, attr) - getattr(back, attr))) < 1e-10 * sc[name], name
    other = _run(s, 200, st0.rotated([1, 0, 0], ang))
    assert _rel(other.omega, ref.rotated([1, 0, 0], ang).omega) > 1e-3


# ---- registry, run, resume ------------------------------------------------------------------------------
def test_registry_default_scheme_and_refusals():
    p = Params(mu=600.0, **P3)
    assert model_of(p) == "full3d-rpy"
    s = make_stepper(p, Numerics(n=21, eps_P_out=1e-3, phi0=0.3))  # the default scheme, bdf2
    assert isinstance(s, HydroThreeDBDF2Stepper) and s.model == "full3d" and s.coupling
    assert s.eps_P_out == 1e-3 and s.phi0 == 0.3 and s.filament_model == "rpy"
    with pytest.raises(ParameterError, match="rpy"):  # no adaptive scheme with interactions
        make_stepper(p, Numerics(n=21, scheme="bdf2-adaptive"))
    with pytest.raises(ParameterError, match="axial_drag"):
        make_stepper(p.replace(axial_drag=True), Numerics(n=21))
    with pytest.raises(ParameterError, match="motion='3d'"):
        HydroThreeDBDF2Stepper(p.replace(motion="planar"), Numerics(n=21))
    with pytest.raises(ParameterError, match="filament"):
        HydroThreeDBDF2Stepper(p, Numerics(n=21), filament="blob")


def test_simulate_and_resume_bit_for_bit(tmp_path):
    """A checkpointed 3D bdf2 run with interactions continued by resume ends in the same bits as the
    uninterrupted run (the state carries its BDF history, as the local 3D bdf2's)."""
    from elastoquincke.io import load_state
    from elastoquincke.simulation import resume, simulate

    p = Params(mu=825.0, **P3)
    nm = Numerics(n=11, dt=0.025, t_end=1.0, save_every=0.1, eps_P_out=1e-2, phi0=0.3)
    full = simulate(p, nm.replace(t_end=2.0), out=tmp_path / "full.nc")
    assert full.success and full.model == "full3d"
    half = simulate(p, nm, out=tmp_path / "half.nc")
    assert half.success
    resume(tmp_path / "half.nc", t_end=2.0)
    a, _ = load_state(tmp_path / "full.nc")
    b, _ = load_state(tmp_path / "half.nc")
    assert a.step == b.step == 80
    for name in ("q", "q_prev", "P", "omega", "x_p", "U", "r", "tension", "q_check", "history"):
        np.testing.assert_array_equal(getattr(b, name), getattr(a, name), err_msg=name)
    assert np.max(np.abs(a.r[:, 0])) > 0  # a 3D state


@pytest.mark.slow
def test_decided_run_from_the_3d_figure_start_ends_in_the_axial_spin():
    """From the 3D figure's start (figures/fig3d.py START: θ₀ = 0.01, ε_P = ε_out = 1e-3, φ₀ = 0.3) at
    μ̄ = 825, N = 31, the default Δt = 0.025, stop when decided: the end state of the paper scheme at
    Δt = 5e-3 (docs/hydrodynamics.md, "Interactions in three dimensions": axial-spinning, decided at
    t = 150) — regime ``axial-spinning`` by summarize_3d, Ω ∥ e_p, and |Ω| the lone sphere's
    κ√(Ē² − 1) = 0.787348 to 1e-4 (second order: measured 0.787336; the paper scheme's −0.27Δt puts it
    at 0.785969). About 6 CPU s."""
    from elastoquincke.analysis.three_d import summarize_3d
    from elastoquincke.figures.fig3d import START
    from elastoquincke.simulation import simulate

    p = Params(mu=825.0, **P3)
    nm = Numerics(n=31, t_end=400.0, save_every=0.1, shape_every=10.0, stop="decided", **START)
    res = simulate(p, nm)
    s = summarize_3d(res.dataset)
    assert s["regime"] == "axial-spinning", s["reason"]
    assert float(res.dataset["t"].values[-1]) < 400.0  # decided
    assert abs(s["omega_magnitude_mean"] - p.kappa * math.sqrt(p.E**2 - 1.0)) < 1e-4
    assert s["axial_alignment"] > 1.0 - 1e-6
