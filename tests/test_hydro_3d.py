"""The 3D paper scheme with RPY hydrodynamic interactions (numerics/hydro_stepper_3d.py, issue 14).

Sources: the planar interacting stepper (numerics/hydro_stepper.py, tests/test_hydro_stepper.py) and
the 3D paper scheme (numerics/three_d.py, tests/test_three_d.py), whose equations this one combines
(docs/hydrodynamics.md, "Interactions in three dimensions").
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from elastoquincke.errors import ParameterError
from elastoquincke.numerics.hydro_stepper import HydroPaperStepper, trapezoid_weights
from elastoquincke.numerics.hydro_stepper_3d import HydroThreeDStepper
from elastoquincke.numerics.registry import make_stepper, model_of
from elastoquincke.numerics.three_d import ParticleStepper3D, ThreeDStepper
from elastoquincke.params import Numerics, Params
from hydro_checks import check_planar_reduction
from hydro_checks import rel as _rel
from hydro_checks import run as _run
from hydro_checks import scales as _scales

P3 = dict(E=1.5, alpha=0.3, motion="3d", hydrodynamics="rpy")  # Fig. 3 of the paper, in 3D


# ---- interactions off: the 3D paper scheme ----------------------------------------------------------
@pytest.mark.parametrize("clamp", [(0.0, 0.0), (0.4, 0.2)])
def test_interactions_off_is_the_3d_paper_stepper(clamp):
    """filament="local", coupling=False: every interaction term is zero and the stepper is
    ThreeDStepper (model full3d) solved dense instead of banded — the same trajectory to round-off over
    200 steps of a generic 3D run (radial and off-centre clamp). Tolerances: q, P_b, r to 1e-12
    relative (measured ≤ 1.6e-13); the rates Ω, U, T to 1e-12 of their balance scales (measured ≤ 7e-14;
    as in test_three_d.py); x_p, the time integral of U, whose round-off is relative to U's balance
    scale and not to the small x_p, to 1e-10 relative (measured 1.5e-11, 2.4e-11)."""
    p = Params(mu=825.0, clamp_angle=clamp[0], clamp_tangent_angle=clamp[1], **P3)
    nm = Numerics(n=21, dt=5e-3, scheme="paper", eps_P=0.05, theta0=0.5)
    ref = _run(ThreeDStepper(p, nm, eps_P_out=0.05), 200)
    got = _run(HydroThreeDStepper(p, nm, eps_P_out=0.05, filament="local", coupling=False), 200)
    assert np.max(np.abs(ref.r[:, 0])) > 1e-4  # out of the plane
    for name in ("q", "P", "r"):
        assert _rel(getattr(got, name), getattr(ref, name)) < 1e-12, name
    assert _rel(got.x_p, ref.x_p) < 1e-10
    sc = _scales(p, 1 / 20, np.linalg.norm(ref.P), np.max(np.abs(ref.r)))
    for name, attr in (("omega", "omega"), ("U", "U"), ("T", "tension")):
        assert np.max(np.abs(getattr(got, attr) - getattr(ref, attr))) < 1e-12 * sc[name], name


@pytest.mark.parametrize("clamp", [(0.0, 0.0), (0.4, 0.2)])
def test_compiled_interaction_terms_match_the_numpy_reference(clamp):
    """The compiled 3×3 pair pass and sphere rows (numerics/_hydro_step_kernels_3d.py) against the
    NumPy reference that forms the grand mobility (compiled=False), at a generic 3D bent state rotated
    off every axis: the same matrix and right-hand side to round-off (bound 1e-14 of max |a|; measured
    ≤ 2e-16), for each combination of terms; the terms are there (they change a by > 10 %; measured
    58 %–250 % of max |a|)."""
    p = Params(mu=635.0, clamp_angle=clamp[0], clamp_tangent_angle=clamp[1], **P3)
    nm = Numerics(n=21, dt=5e-3, scheme="paper", eps_P=0.05, theta0=0.5)
    st = _run(ThreeDStepper(p, nm, eps_P_out=0.05), 60).rotated([0.3, 0.5, 0.8], 0.7)
    base = HydroThreeDStepper(p, nm)
    tension = base.solve_tension(st)
    ab, rhs0, _ = base.assemble(st, tension)
    a0 = base.dense_matrix(ab)
    for filament, coupling in (("rpy", True), ("rpy", False), ("local", True)):
        s = HydroThreeDStepper(p, nm, filament=filament, coupling=coupling)
        got, ref, rg, rr = a0.copy(), a0.copy(), rhs0.copy(), rhs0.copy()
        s.add_interactions(got, rg, st, tension, compiled=True)
        s.add_interactions(ref, rr, st, tension, compiled=False)
        assert np.max(np.abs(ref - a0)) > 0.1 * np.max(np.abs(a0))
        assert np.max(np.abs(got - ref)) < 1e-14 * np.max(np.abs(ref))
        assert np.max(np.abs(rg - rr)) <= 1e-14 * np.max(np.abs(rr))


# ---- planar reduction ---------------------------------------------------------------------------------
@pytest.mark.parametrize("start", [dict(), dict(eps_P=0.1, theta0=0.7)])
def test_planar_reduction_equals_the_planar_interacting_stepper(start):
    """Started in the yz-plane (the paper's initial condition, and a larger tilted start) the 3D
    interacting step is the planar HydroPaperStepper term by term. Over 1000 steps at μ̄ = 825, N = 21:
    θ, P_Q, P_3, r to 1e-10 relative (issue 13's bound for the local planar reduction; measured
    ≤ 6.2e-13); Ω, U, T to 1e-10 of their balance scales (measured ≤ 5.8e-13); x_p, the time integral of
    U whose round-off is that of U (1e-12 absolute) while x_p itself is only 3e-5 … 3e-4 here, to 1e-12
    absolute (measured 8.6e-14, 5.4e-14); the out-of-plane components (Ω_y, Ω_z, P_N, x, U_x, q_y, q_z)
    exactly zero — every coupling to them vanishes: RPY blocks of in-plane separations keep x apart,
    the rotlet of in-plane forces is along x.
    """
    p = Params(mu=825.0, **P3)
    nm = Numerics(n=21, dt=5e-3, scheme="paper", **start)
    a, b = HydroPaperStepper(p.replace(motion="planar"), nm), HydroThreeDStepper(p, nm)
    rec = check_planar_reduction(p, a, b, 1000, rel_tol=1e-10, xp_tol=1e-12)
    assert np.ptp(np.asarray(rec["x_p"])) > 1e-6  # the run moved (swims with the interactions)


# ---- symmetry -----------------------------------------------------------------------------------------
def test_rotation_about_the_field_axis_rotates_the_solution():
    """Rotating a generic 3D start about E rotates the solution to round-off after 300 steps (the
    grand mobility is rotation-covariant): q, P_b, x_p, r to 1e-10 relative, Ω, U, T to 1e-10 of their
    balance scales (as test_three_d.py; measured ≤ 9e-12 relative, ≤ 3.2e-13 of the scales); a rotation
    about e_x (not a symmetry) does not (control)."""
    p = Params(mu=800.0, **P3)
    nm = Numerics(n=21, dt=5e-3, scheme="paper", eps_P=0.05, theta0=0.5)
    s = HydroThreeDStepper(p, nm, eps_P_out=0.05)
    st0 = s.initial_state()
    ref = _run(s, 300, st0)
    assert np.max(np.abs(ref.r[:, 0])) > 1e-4
    ang = 1.1
    rot = _run(s, 300, st0.rotated([0, 0, 1], ang))
    back = ref.rotated([0, 0, 1], ang)
    for name in ("q", "x_p", "P", "r"):
        assert _rel(getattr(rot, name), getattr(back, name)) < 1e-10, name
    sc = _scales(p, s.grid.h, np.linalg.norm(ref.P), np.max(np.abs(ref.r)))
    for name, attr in (("omega", "omega"), ("U", "U"), ("T", "tension")):
        assert np.max(np.abs(getattr(rot, attr) - getattr(back, attr))) < 1e-10 * sc[name], name
    other = _run(s, 300, st0.rotated([1, 0, 0], ang))
    assert _rel(other.omega, ref.rotated([1, 0, 0], ang).omega) > 1e-3


# ---- limits and identities only the 3D code has ------------------------------------------------------
def test_axial_spin_is_the_lone_sphere_with_interactions():
    """Filament ⊥ E (θ₀ = π/2), dipole perturbed along e_1 only: the torque P × E is along e_p and the
    composite spins about the filament's axis. Every interaction term vanishes there exactly in the
    continuum — the rotlet h T × r̂ of a torque along the axis is zero on the axis, the straight
    force-free filament carries no blob forces — so the interacting 3D stepper is the lone sphere
    (ParticleStepper3D; eq. non_omega_QR, |Ω| → κ√(Ē² − 1)): Ω, P_b, q to 1e-10 relative over 2400
    steps while |Ω| grows from 1e-4 to 0.75 (measured ≤ 6e-15, 8e-14, 2e-15), U = 0 (1e-12; measured
    1.2e-13) and r the straight line to 1e-11 (measured 2.1e-12: the round-off of the cross product of
    nearly parallel vectors in the rotlet moves it; the local model keeps it to 1e-12), Ω ∥ e_p (as
    test_three_d.py's local case). A 3D-only state: in the plane the sphere cannot spin about e_p."""
    p = Params(mu=800.0, **P3)
    nm = Numerics(n=21, dt=5e-3, scheme="paper", eps_P=0.0, theta0=math.pi / 2)
    a = HydroThreeDStepper(p, nm, eps_P_out=1e-2)
    b = ParticleStepper3D(p.replace(filament=False, hydrodynamics="local"), nm, eps_P_out=1e-2)
    sa, sb = a.initial_state(), b.initial_state()
    r0 = sa.r.copy()
    worst = {"omega": 0.0, "P": 0.0, "q": 0.0}
    for _ in range(2400):
        sa, sb = a.step(sa), b.step(sb)
        for k in worst:
            worst[k] = max(worst[k], np.max(np.abs(getattr(sa, k) - getattr(sb, k))))
    w = np.linalg.norm(sb.omega)
    assert w > 0.5
    assert worst["omega"] <= 1e-10 * w
    assert worst["P"] <= 1e-10 * np.linalg.norm(sb.P)
    assert worst["q"] <= 1e-10
    assert np.max(np.abs(sa.U)) <= 1e-12
    np.testing.assert_allclose(sa.r, r0, rtol=0, atol=1e-11)
    assert abs(abs(sa.omega @ sa.e_p) - w) <= 1e-12 * w


def _bent_state_3d(stepper, n, alpha=0.3):
    """A bent non-planar shape clamped radially (r(0) = x_p − α e_p, r_s(0) = −e_p, r_ss(1) = r_sss(1) =
    0) on a sphere turned off every axis and displaced, and a tension with T(1) = 0 (the 3D version of
    tests/test_hydro_stepper.py's _bent_state)."""
    s = np.linspace(0.0, 1.0, n)
    g = s**2 / 2 - s**3 / 3 + s**4 / 12
    k = s**3 - s**4 + 0.3 * s**5
    st = stepper.initial_state()
    st.q = st.q_prev = st.q_check = np.array([1.0, 0.0, 0.0, 0.0])  # e_p = e_z
    st.P = np.zeros(3)  # only the elastic torque
    st.r = np.stack([0.2 * k, 0.3 * g, -(alpha + s)], 1)
    st = st.rotated([0.3, -0.5, 0.8], 0.9)
    shift = np.array([0.05, -0.02, 0.1])
    st.x_p, st.r = st.x_p + shift, st.r + shift
    return st, 2.0 * (1.0 - s**2)


@pytest.mark.parametrize("which", ["force", "torque"])
def test_sphere_loads_balance_the_filament_forces_in_3d(which):
    """The coupling reads F_p, T_p (the sphere's force and torque on the fluid, 3-vectors) off the
    paper's force and torque rows of the 3D step matrix. For any shape ∫ f ds = −F_p (f = n_s,
    n = T r_s − r_sss, n(1) = 0) and ∫ (r − x_p) × f ds = −T_p^elastic (by parts, with the clamp's
    moment arm α ť at the base): the identities that fix the signs of all six coupling rows. Discretely
    they hold to O(h²) (second-order stencils, trapezoid rule): the error of every component falls by
    ≥ 3 per halving of h (observed ≈ 4). The shape is non-planar and the sphere turned off every axis
    and displaced, so that every component and the lever arm r − x_p are tested."""
    errs = []
    for n in (21, 41, 81):
        p = Params(mu=600.0, **P3)
        stepper = HydroThreeDStepper(p, Numerics(n=n, dt=5e-3, scheme="paper"))
        st, tension = _bent_state_3d(stepper, n)
        ab, rhs, _ = stepper.assemble(st, tension)
        a = stepper.dense_matrix(ab)
        f_p, f_0, t_p, t_0 = stepper.sphere_loads(a, rhs)
        u = np.zeros(stepper.n_unknowns)
        u[9:] = st.r.ravel()
        fn = stepper.force_density(tension)
        f = np.stack([fn @ st.r[:, k] for k in range(3)], 1)
        w = trapezoid_weights(n)
        if which == "force":
            errs.append(np.max(np.abs(f_p @ u + f_0 + w @ f)))
        else:
            arm = st.r - st.x_p
            errs.append(np.max(np.abs(t_p @ u + t_0 + w @ np.cross(arm, f))))
    assert errs[0] > errs[1] * 3 > errs[2] * 9, errs


# ---- registry, run, resume ------------------------------------------------------------------------------
def test_registry_and_refusals():
    p = Params(mu=600.0, **P3)
    assert model_of(p) == "full3d-rpy"
    s = make_stepper(p, Numerics(n=21, scheme="paper", eps_P_out=1e-3, phi0=0.3))
    assert isinstance(s, HydroThreeDStepper) and s.model == "full3d" and s.coupling
    assert s.eps_P_out == 1e-3 and s.phi0 == 0.3
    with pytest.raises(ParameterError, match="rpy"):  # no adaptive scheme with interactions
        make_stepper(p, Numerics(n=21, scheme="bdf2-adaptive"))
    with pytest.raises(ParameterError, match="axial_drag"):
        make_stepper(p.replace(axial_drag=True), Numerics(n=21, scheme="paper"))
    with pytest.raises(ParameterError, match="motion='3d'"):
        HydroThreeDStepper(p.replace(motion="planar"), Numerics(n=21, scheme="paper"))


def test_simulate_and_resume_bit_for_bit(tmp_path):
    """A checkpointed 3D run with interactions continued by resume ends in the same bits as the
    uninterrupted run (the step depends on its State3D only)."""
    from elastoquincke.io import load_state
    from elastoquincke.simulation import resume, simulate

    p = Params(mu=825.0, **P3)
    nm = Numerics(n=11, dt=5e-3, t_end=0.5, save_every=0.05, scheme="paper", eps_P_out=1e-2, phi0=0.3)
    full = simulate(p, nm.replace(t_end=1.0), out=tmp_path / "full.nc")
    assert full.success and full.model == "full3d"
    half = simulate(p, nm, out=tmp_path / "half.nc")
    assert half.success
    resume(tmp_path / "half.nc", t_end=1.0)
    a, _ = load_state(tmp_path / "full.nc")
    b, _ = load_state(tmp_path / "half.nc")
    assert a.step == b.step == 200
    for name in ("q", "q_prev", "P", "omega", "x_p", "U", "r", "tension", "q_check"):
        np.testing.assert_array_equal(getattr(b, name), getattr(a, name), err_msg=name)
    assert np.max(np.abs(a.r[:, 0])) > 0  # a 3D state


def test_cli_run_3d_with_interactions(tmp_path):
    from click.testing import CliRunner

    from elastoquincke.cli import main

    r = CliRunner().invoke(main, ["run", "--E", "1.5", "--mu", "825", "--alpha", "0.3", "--motion", "3d",
                                  "--hydrodynamics", "rpy", "--scheme", "paper", "--n", "11", "--t-end",
                                  "0.05", "--out", str(tmp_path / "r.nc"), "--no-progress"])
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(main, ["run", "--E", "1.5", "--mu", "825", "--alpha", "0.3", "--motion", "3d",
                                  "--hydrodynamics", "rpy", "--scheme", "bdf2", "--n", "11", "--t-end",
                                  "0.05", "--out", str(tmp_path / "b.nc"), "--no-progress"])
    assert r.exit_code == 0, r.output  # bdf2 in 3D with interactions: numerics/hydro_bdf2_3d.py


@pytest.mark.slow
def test_beyond_onset_it_ends_spinning_about_its_own_axis_with_interactions():
    """From the 3D figure's start (tilt θ₀ = 0.01, ε_P = ε_out = 1e-3, φ₀ = 0.3) at μ̄ = 825 the
    interacting object, like the local one (docs/three_d.md, "First results"), leaves the planar
    beating and ends in the axial spin, which with interactions is the lone sphere (the test above):
    regime ``axial-spinning`` by summarize_3d, |Ω| = κ√(Ē² − 1) = 0.78735 up to the scheme's −0.27Δt
    (docs/three_d.md; within 2e-3), Ω ∥ e_p. N = 21, Δt = 5e-3, stop when decided (t ≈ 150; about
    30 s). docs/hydrodynamics.md has the same at N = 31 and μ̄ = 700, 1000."""
    from elastoquincke.analysis.three_d import summarize_3d
    from elastoquincke.figures.fig3d import START
    from elastoquincke.simulation import simulate

    p = Params(mu=825.0, **P3)
    res = simulate(p, Numerics(n=21, dt=5e-3, t_end=600.0, save_every=0.1, scheme="paper",
                               stop="decided", **START))
    s = summarize_3d(res.dataset)
    assert s["regime"] == "axial-spinning", s["reason"]
    assert abs(s["omega_magnitude_mean"] - p.quincke_rate) < 2e-3
    assert s["axial_alignment"] > 1 - 1e-3
