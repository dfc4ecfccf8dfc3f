"""Exact stability of the 3D model from the step map of the 3D paper scheme (stability.three_d),
checked against the planar step map (stability.stepmap), the planar DAE (stability.linear), the lone
sphere (ParticleStepper3D) and the symmetries of the problem."""

from __future__ import annotations

import math

import numpy as np
import pytest

from elastoquincke.numerics.three_d import ParticleStepper3D, ThreeDStepper
from elastoquincke.params import Numerics, ParameterError, Params
from elastoquincke.physics import quincke3d as q3
from elastoquincke.stability import linear, stepmap
from elastoquincke.stability import three_d as t3

N, DT = 21, 5e-3
P700 = Params(E=1.5, mu=700.0, alpha=0.3)


def test_reduced_map_is_the_stepper_modulo_translation_and_spin_gauge():
    """Lift → step → reduce equals reducing the stepper's own step of a generic 3D state: translations
    and the spin about e_p (with the dipole's body components turned back) are exact symmetries of the
    step. Tolerance 1e-10 of each coordinate's scale: round-off of one banded solve (measured ~1e-12)."""
    nm = Numerics(n=N, dt=DT, scheme="paper", theta0=0.6, eps_P=0.05)
    stp = ThreeDStepper(P700, nm, eps_P_out=0.04, phi0=0.8)
    st = stp.initial_state()
    for _ in range(300):
        st = stp.step(st)
    st.x_p = st.x_p + np.array([0.3, -0.1, 0.2])
    st.r = st.r + np.array([0.3, -0.1, 0.2])
    rm = t3.Reduced3DMap(P700, N, DT, q_ref=q3.quat_from_axis_angle([1.0, 2.0, 0.5], 0.9), backend="numpy")
    z = rm.reduce(st)
    assert np.max(np.abs(rm.reduce(rm.lift(z)) - z) / rm.scale) < 1e-12
    direct = rm.reduce(stp.step(st))
    via_lift = rm.advance(z, 1)
    assert np.max(np.abs(direct - via_lift) / rm.scale) < 1e-10


@pytest.mark.parametrize("theta0", [0.0, 0.7, math.pi / 2])
def test_in_plane_block_is_the_planar_step_map(theta0):
    """About a planar stationary state the 3D Jacobian is block diagonal (even: planar, odd: out of
    plane) and the even block has the planar step map's eigenvalues (plus its two unit multipliers of
    x_p, which the 3D map reduces away). Source: the planar reduction of the 3D scheme (docs/three_d.md).
    Tolerance: 1e-12 for the coupling (exactly 0); 1e-6 in μ for every |μ| > 0.9 (σ_r > −21; the
    difference is the finite-difference error of the two Jacobians: measured 7e-14 at θ₀ = 0, 1.5e-7
    at θ₀ = 0.7, 2e-10 at π/2)."""
    m = t3.stationary_modes(P700, N, DT, theta0)
    assert m.coupling < 1e-12
    assert m.extra["fixed_point_residual"] < 1e-10
    planar = stepmap.step_modes(P700, N, DT, stepmap.stationary_state(P700, N, theta0)).lam
    ev = np.concatenate([m.mu_even, [1.0, 1.0]])
    big = ev[np.abs(ev) > 0.9]
    assert big.size == np.sum(np.abs(planar) > 0.9) == 7
    assert max(np.min(np.abs(planar - x)) for x in big) < 1e-6


def test_hopf_pair_against_the_planar_dae():
    """The leading in-plane eigenvalue is the planar DAE's (stability.linear) up to the scheme's O(Δt):
    σ_log = σ + σ²Δt/2 + O(Δt²) (docs/stability.md, table "step Δt=5e-3" vs "σ+σ²Δt/2"); measured
    difference 5e-6 at N = 21, μ̄ = 700 (the O(Δt) term itself is 2.6e-4). Tolerance 2e-5."""
    m = t3.stationary_modes(P700, N, DT, 0.0)
    s = linear.exact_sigma(1.5, 0.3, 700.0, n=N)
    assert abs(m.leading("even") - s) > 1e-4  # the O(Δt) difference is resolved ...
    assert abs(m.leading("even") - (s + s * s * DT / 2)) < 2e-5  # ... and accounted for


def test_double_hopf_pair_with_the_filament_along_the_field():
    """θ₀ = 0: rotations about E and reflections in planes containing it (O(2)) make the Hopf pair
    double — the odd block repeats the even block's leading pair (to round-off: measured 5e-13).
    θ₀ = 0.7 has no such symmetry and the out-of-plane leading mode differs (real, 0.454)."""
    m0 = t3.stationary_modes(P700, N, DT, 0.0)
    s_e, s_o = m0.leading("even"), m0.leading("odd")
    assert s_e.real > 0 and s_e.imag > 0.3  # past the Hopf point: unstable oscillatory pair
    assert abs(s_e - s_o) < 1e-9
    # the whole oscillatory / slow part of the spectrum is doubled: every odd multiplier with
    # |μ| > 0.5 is an even one (the odd block's extra ones are the spin about E: μ = 0)
    for mu in m0.mu_odd[np.abs(m0.mu_odd) > 0.5]:
        assert np.min(np.abs(m0.mu_even - mu)) < 1e-9
    m7 = t3.stationary_modes(P700, N, DT, 0.7)
    assert abs(m7.leading("odd") - s_e) > 0.1


def _odd_real_rate(p: Params, theta0: float) -> float:
    m = t3.stationary_modes(p, N, DT, theta0)
    mu = np.delete(m.mu_odd, np.argmin(np.abs(m.mu_odd - 1.0)))  # the neutral tilt (rest family)
    return float(np.log(mu[np.abs(mu.imag) < 1e-12].real.max()) / DT)


def test_tilted_rest_states_lose_stability_at_a_critical_tilt_independent_of_mu():
    """Every tilt θ₀ in the plane is a rest state (the planar model is invariant under rotations about
    e_x); out of the plane a real mode turns unstable beyond a critical tilt θ_c. Below the planar onset
    θ_c does not depend on μ̄: at σ = 0 the drag terms (μ̄ ∂_t r, (3αμ̄/4)U) drop out. Measured
    θ_c = 0.45896 at N = 21 (0.4598 at N = 31, 0.4602 at N = 51) for both μ̄ = 300 and 552 (to 1e-5);
    tolerance: the bracket θ_c ± 0.01, 8× the change from N = 21 to 51."""
    for mu in (300.0, 552.0):
        p = P700.replace(mu=mu)
        assert _odd_real_rate(p, 0.449) < 0.0 < _odd_real_rate(p, 0.469)
    # and it lies well inside the lone-sphere bound arcsin(1/Ē) = 0.73 (all rotations but the spin
    # about e_p blocked): the filament's partial resistance lowers it
    assert 0.469 < math.asin(1.0 / P700.E)


def _lone_sphere_step_rate(p: Params) -> float:
    """Leading rate of the lone sphere's step map (ParticleStepper3D) about rest at e_p = e_y ⊥ E:
    central differences in (P_b, rotation vectors of q and q_prev)."""
    ps = ParticleStepper3D(p.replace(filament=False), Numerics(dt=DT, scheme="paper"))
    q0 = q3.quat_from_planar(-0.5 * math.pi)
    P0 = q3.rotation_matrix(q0).T @ (-p.kappa * p.eta * q3.field_vector(p))

    def rotvec(q):
        d = q3.quat_mul(q, q3.quat_conj(q0))
        d = -d if d[0] < 0 else d
        v = np.linalg.norm(d[1:])
        return 2.0 * math.atan2(v, d[0]) * d[1:] / v if v > 0 else np.zeros(3)

    def f(x):
        st = ps.initial_state()
        st.q = q3.quat_mul(q3.quat_exp(x[3:6]), q0)
        st.q_prev = q3.quat_mul(q3.quat_exp(x[6:9]), q0)
        st.P = P0 + x[0:3]
        out = ps.step(st)
        return np.concatenate([out.P - P0, rotvec(out.q), rotvec(out.q_prev)])

    J = np.empty((9, 9))
    for k in range(9):
        e = np.zeros(9)
        e[k] = 1e-6
        J[:, k] = (f(e) - f(-e)) / 2e-6
    mu = np.linalg.eigvals(J)
    return float(np.log(np.max(np.abs(mu))) / DT)


def test_filament_perpendicular_to_the_field_is_a_lone_sphere():
    """θ₀ = π/2: the leading out-of-plane mode is the lone sphere's Quincke instability about e_p (no
    twist: the filament does not resist it), the same for every μ̄ and equal to the lone sphere's step
    map; its Δt → 0 limit is κ(Ē² − 1) (lone-sphere linear theory; Δt = 5e-3 adds σ²Δt/2 = 1.9e-3).
    Tolerances: 1e-7 (finite differences of two different steps; measured 3e-12), 3e-3."""
    lone = _lone_sphere_step_rate(P700)
    for mu in (700.0, 2000.0):
        m = t3.stationary_modes(P700.replace(mu=mu), N, DT, math.pi / 2)
        s = m.leading("odd")
        assert s.imag == 0.0
        assert s.real == pytest.approx(lone, abs=1e-7)
    assert lone == pytest.approx(P700.kappa * (P700.E**2 - 1.0), abs=3e-3)


def test_axial_spinning_is_a_stable_relative_equilibrium():
    """The simulations' end state past onset (docs/three_d.md: filament ⊥ E, straight, Ω ∥ e_p) is a
    fixed point of the reduced step at the lone sphere's discrete rate (0.785970 at Δt = 5e-3;
    κ√(Ē² − 1) = 0.787348) and is stable: leading nonneutral σ = −0.104 at N = 21 … 31, μ̄ = 1000
    (the slowest bending mode of the straight filament, ~1/μ̄), one neutral mode (rotation about E)."""
    p = P700.replace(mu=1000.0)
    a = t3.axial_spinning(p, N, DT)
    assert a.residual < 1e-10
    assert a.omega == pytest.approx(0.7859696, abs=2e-7)  # docs/three_d.md: simulation 0.78597
    assert abs(a.omega - q3.lone_sphere_rate(p)) < 2e-3  # first order in Δt (−0.27Δt)
    assert np.sum(np.abs(a.mu - 1.0) < 1e-6) == 1
    assert a.stable
    assert a.sigma_leading.real == pytest.approx(-0.104, abs=0.01)
    # straight filament along −e_p, no swimming
    z = a.z
    rm = t3.Reduced3DMap(p, N, DT, theta_ref=-0.5 * math.pi)
    rho = z[rm.sl_r].reshape(N, 3)
    assert np.max(np.abs(rho + (p.alpha + np.linspace(0, 1, N))[:, None] * rm.e_ref[None, :])) < 1e-8
    assert np.max(np.abs(z[rm.sl_U])) < 1e-10


def test_odd_monodromy_of_the_stationary_state_is_the_power_of_its_step():
    """odd_monodromy over k steps (one-sided, O(ε³) by the mirror) equals the k-th power of the odd
    one-step block (central differences): a stationary state is a periodic orbit of any period.
    Tolerance 1e-6 relative to the largest entry (finite differences)."""
    rm = t3.Reduced3DMap(P700, N, DT, theta_ref=0.3)
    z = t3._stationary_z(rm, 0.3)
    M = t3.odd_monodromy(rm, z, 20)
    J = t3.step_jacobian_3d(rm, z, cols=rm.odd)[rm.odd]
    Jk = np.linalg.matrix_power(J, 20)
    assert np.max(np.abs(M - Jk)) < 1e-6 * np.max(np.abs(Jk))


def test_bad_input():
    with pytest.raises(ParameterError, match="E > 1"):
        t3.axial_spinning(P700.replace(E=0.9), N)
    with pytest.raises(ParameterError, match="filament"):
        t3.Reduced3DMap(P700.replace(filament=False), N)


def test_whirling_bifurcates_subcritically_and_is_unstable():
    """The rotating wave (whirling about E) from the double Hopf point with the filament along E, by
    Newton with its rotation rate and μ̄ as unknowns at a fixed transverse dipole |P_⊥|/|P^∞| = amp:
    its rotation rate tends to the Hopf frequency (O(2) Hopf theory: the rotating wave is the
    eigenvector v_e + i·(v_e turned by 90°)), μ̄ *decreases* with the amplitude (subcritical, while the
    planar beating is supercritical: docs/stability.md) and it has a real unstable co-rotating
    eigenvalue (0 + O(amp²); measured 1.0e-4 at amp = 0.02, N = 21; 3.5e-4 at amp = 0.024, N = 31).
    One neutral multiplier: the rotation about E itself."""
    p = Params(E=1.5, mu=640.0, alpha=0.3)
    z, om, s_hopf = t3.whirl_guess(p, N, amp=0.005)
    w1 = t3.solve_whirl(p, N, 0.005, z, om, stability=False)
    z2, om2, _ = t3.whirl_guess(w1.params, N, amp=0.02)
    w2 = t3.solve_whirl(w1.params, N, 0.02, z2, om2)
    assert w1.residual < 1e-9 and w2.residual < 1e-9
    assert abs(abs(w1.omega_w) - s_hopf.imag) < 0.01 * s_hopf.imag
    assert w2.params.mu < w1.params.mu  # subcritical
    assert w2.tilt > w1.tilt > 0
    assert np.sum(np.abs(w2.mu_rot - 1.0) < 1e-6) >= 1
    assert not w2.stable
    assert w2.sigma_leading.imag == 0.0 and w2.sigma_leading.real > 1e-5


def _planar_orbit(p, n, t_settle, *, st0=None, crossings=None):
    """The planar beating of ``p``: a planar run (compiled paper scheme, Δt = DT) from ``st0`` (default
    the stepper's initial state) to ``t_settle``, its period from the upward crossings of Ω through its
    mean over the second half (the last ``crossings`` of them, default all), then shooting on the planar
    step map. Returns (the planar ReducedMap, the orbit)."""
    from elastoquincke.stability import periodic

    stp = periodic.make_fast_stepper(p, n, DT)
    st = stp.initial_state() if st0 is None else st0
    om = np.empty(int(round(t_settle / DT)))
    for k in range(om.size):
        st = stp.step(st)
        om[k] = st.omega
    x = om[om.size // 2 :] - om[om.size // 2 :].mean()
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    if crossings is not None:
        up = up[-crossings:]
    T_sim = float(np.mean(np.diff(up))) * DT
    rm = periodic.ReducedMap(p, n, DT)
    return rm, periodic.shoot(p, n, rm.from_state(st), T_sim, DT)


@pytest.mark.slow
def test_planar_beating_is_unstable_out_of_the_plane():
    """The planar limit cycle (shooting on the planar step map, stability.periodic), embedded in 3D with
    its mean orientation along E: the orbit closes in 3D (even block, to the shooting tolerance), the
    odd monodromy has the neutral multiplier 1 of the rotation about E (to 1e-5: finite differences
    over K ≈ 4200 steps), and a real multiplier > 1: the beating leaves the plane (N = 21, μ̄ = 700:
    measured 9.4 at N = 31, 20.8 at N = 51; docs/three_d.md "Stability in 3D")."""
    from elastoquincke.numerics.paper_numpy import PaperStepper

    p = P700
    rm, orb = _planar_orbit(p, N, 500.0, st0=PaperStepper(p, Numerics(n=N, dt=DT)).initial_state())
    f = t3.planar_floquet_3d(p, rm.lift(orb.z, orb.dt), orb.K, orb.dt, theta_mean=0.0)
    assert f.closure < 1e-7
    assert abs(f.theta_mean) < 1e-12
    assert np.min(np.abs(f.multipliers - 1.0)) < 1e-5
    assert f.leading.imag == 0.0 and f.leading.real > 2.0


def test_simulations_below_onset_agree_with_the_critical_tilt():
    """Method (a) against method (b) below the planar onset (μ̄ = 300, Ē = 1.5, N = 21, θ_c = 0.459):
    a 3D run from a rest tilt below θ_c stays at rest (tilt kept: the tilt is neutral); from above
    θ_c it ends in the axial spin at the discrete lone-sphere rate 0.785970 (the stable fixed point of
    test_axial_spinning_is_a_stable_relative_equilibrium), e_p ⊥ E: bistability of rest and axial
    spinning. Tolerances: |Ω| < 1e-6 at rest; |Ω| to 1e-5, e_p·e_z < 1e-4 when spinning (converged)."""
    from elastoquincke.numerics.three_d_fast import make_stepper_3d

    p = P700.replace(mu=300.0)
    ends = {}
    for th in (0.40, 0.55):
        stp = make_stepper_3d(p, Numerics(scheme="paper", n=N, dt=DT, theta0=th, eps_P=1e-3), eps_P_out=1e-3)
        st = stp.initial_state()
        for _ in range(int(200 / DT)):
            st = stp.step(st)
        ends[th] = st
    rest, spin = ends[0.40], ends[0.55]
    assert np.linalg.norm(rest.omega) < 1e-6
    assert math.acos(rest.e_p[2]) == pytest.approx(0.40, abs=0.01)
    assert np.linalg.norm(spin.omega) == pytest.approx(0.785970, abs=1e-5)
    assert abs(spin.e_p[2]) < 1e-4


def test_the_reduced_map_refuses_an_offset_clamp():
    # The reduction removes the spin angle about e_p, a symmetry only of the radial clamp
    # (docs/three_d.md, "What restores the oscillation"): an offset clamp must be refused, not reduced.
    from elastoquincke.stability.three_d import Reduced3DMap

    p = Params(E=1.5, mu=700.0, alpha=0.3, motion="3d", clamp_angle=0.2)
    with pytest.raises(ParameterError, match="radial clamp"):
        Reduced3DMap(p, 21)


def test_segmented_monodromy_of_a_strongly_unstable_beating_matches_the_kicked_run():
    """The out-of-plane multiplier of a strongly unstable planar beating (Ē = 1.5, μ̄ = 1000, N = 21,
    |m| ≈ 1e6 per period) by the monodromy taken over 16 pieces of the period (``segments``), against
    method (a): the 3D run from the orbit kicked out of plane by P_x = 1e-30|P|, whose growth over one
    whole period, (log x(t + T) − log x(t))/T, is the leading Floquet exponent once the subdominant
    modes have decayed (docs/three_d.md, "The branches"): 0.50698177 both (measured: 4e-11 relative;
    tolerance 1e-6). Also: 8 and 16 pieces agree to 1e-6 (measured 1e-11), and the single difference
    over the whole period (ε·|m| ≈ 0.06) is off by more than that (0.50683, 3e-4)."""
    from elastoquincke.numerics.three_d_fast import make_stepper_3d

    p = P700.replace(mu=1000.0)
    n = 21
    rm, orb = _planar_orbit(p, n, 300.0, crossings=6)
    start = rm.lift(orb.z, orb.dt)
    f16 = t3.planar_floquet_3d(p, start, orb.K, orb.dt, segments=16)
    f8 = t3.planar_floquet_3d(p, start, orb.K, orb.dt, segments=8)
    f1 = t3.planar_floquet_3d(p, start, orb.K, orb.dt)
    assert abs(f16.leading) > 1e5
    assert abs(f8.exponent - f16.exponent) < 1e-6 * f16.exponent
    assert abs(f1.exponent - f16.exponent) > 1e-6 * f16.exponent
    # method (a): the kicked 3D run from the same planar state (θ_m as the orbit's own: theta_mean=None)
    s3 = make_stepper_3d(p, Numerics(n=n, dt=orb.dt, t_end=1.0, scheme="paper"))
    st3 = t3.planar_to_3d(start)
    st3.P[0] = 1e-30 * np.linalg.norm(st3.P)
    oop = []
    while not oop or oop[-1] < 1e-3:
        st3 = s3.step(st3)
        oop.append(float(np.max(np.abs(st3.r[:, 0]))))
    oop = np.log(np.asarray(oop))
    K = orb.K
    last = (oop[-K:] - oop[-2 * K : -K]) / (K * orb.dt)  # the growth over the last whole period
    f_run = t3.planar_floquet_3d(p, start, orb.K, orb.dt, theta_mean=None, segments=16)
    assert abs(np.median(last) - f_run.exponent) < 1e-6 * f_run.exponent  # measured 4e-11 relative
    with pytest.raises(ParameterError, match="segments"):
        t3.odd_monodromy(rm=t3.Reduced3DMap(p, n, DT), z=np.zeros(3 * n + 11), k=10, segments=0)
