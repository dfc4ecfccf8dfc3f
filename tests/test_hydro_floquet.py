"""The 3D stability tools (stability.three_d) with hydrodynamic interactions: the step map is that of
the interacting 3D paper scheme (numerics.hydro_stepper_3d), checked against the local map (the
interaction terms off), the interacting stepper itself, the planar interacting step map
(stability.interactions) and, slow, a kicked simulation of the planar beating
(docs/hydrodynamics.md, "Interactions in three dimensions")."""

from __future__ import annotations

import numpy as np
import pytest

from elastoquincke.numerics.hydro_stepper_3d import HydroThreeDStepper
from elastoquincke.numerics.three_d_fast import make_stepper_3d
from elastoquincke.params import Numerics, ParameterError, Params
from elastoquincke.physics import quincke3d as q3
from elastoquincke.stability import three_d as t3

N, DT = 11, 5e-3
P_LOCAL = Params(E=1.5, mu=700.0, alpha=0.3)
P_RPY = P_LOCAL.replace(hydrodynamics="rpy")


def _generic_state(stepper_params: Params, steps: int = 300):
    """A bent, non-planar 3D state off every symmetry (tilt 0.4, dipole and out-of-plane kicks 0.1,
    turned 0.3 about E), after ``steps`` steps of the local compiled 3D stepper."""
    s = make_stepper_3d(stepper_params, Numerics(scheme="paper", n=N, dt=DT, theta0=0.4, eps_P=0.1),
                        eps_P_out=0.1, phi0=0.3)
    st = s.initial_state()
    for _ in range(steps):
        st = s.step(st)
    return st


def test_reduced_map_with_the_interactions_off_is_the_local_map():
    """hydrodynamics='rpy' with filament='local', coupling=False: every interaction term is exactly 0
    (numerics.hydro_stepper_3d, "Local limit"), so the reduced map is the local one (compiled banded
    solve against the interacting stepper's dense LU). 200 steps from a generic 3D state. Tolerance:
    1e-12 of each coordinate's scale for b, w, P, ρ (measured ≤ 7e-14); U ≤ 1e-12 absolute (measured
    1.7e-13 with |U| ≈ 8e-4: U is the base force (−r_sss + T r_s)(0)/(3αμ̄/4), a difference of O(10)
    terms, so its round-off is that of the force balance, as in tests/test_hydro_3d.py)."""
    st = _generic_state(P_LOCAL)
    rl = t3.Reduced3DMap(P_LOCAL, N, DT, q_ref=st.q)
    ro = t3.Reduced3DMap(P_RPY, N, DT, q_ref=st.q, filament="local", coupling=False)
    assert type(ro.stepper) is HydroThreeDStepper and not ro.stepper.coupling
    z = rl.reduce(st)
    a, b = rl.advance(z, 200), ro.advance(z, 200)
    assert np.max(np.abs(a - z) / rl.scale) > 0.1  # it moved
    d = np.abs(a - b) / rl.scale
    assert np.max(np.delete(d, np.r_[rl.sl_U])) < 1e-12
    assert np.max(np.abs(a[rl.sl_U] - b[rl.sl_U])) < 1e-12
    # and with the interactions on the map is a different one
    rr = t3.Reduced3DMap(P_RPY, N, DT, q_ref=st.q)
    assert rr.stepper.coupling and rr.stepper.filament_model == "rpy"
    assert np.max(np.abs(rr.advance(z, 200) - a) / rl.scale) > 1e-3


def test_reduced_map_with_interactions_is_the_interacting_stepper():
    """Lift → step → reduce equals reducing the interacting stepper's own steps of a generic 3D state
    moved off the origin: the lagged grand mobility depends on r − x_p only and not on the spin
    about e_p, so the reduction (module docstring of stability.three_d) stays exact. Tolerance 1e-10
    of each scale, as for the local map (tests/test_stability_3d.py; measured 2.1e-12); 20 steps."""
    stp = HydroThreeDStepper(P_RPY.replace(motion="3d"), Numerics(n=N, dt=DT, scheme="paper"))
    st = _generic_state(P_LOCAL)
    shift = np.array([0.3, -0.1, 0.2])
    st.x_p = st.x_p + shift
    st.r = st.r + shift
    rm = t3.Reduced3DMap(P_RPY, N, DT, q_ref=q3.quat_from_axis_angle([1.0, 2.0, 0.5], 0.9))
    z = rm.reduce(st)
    direct = st
    for _ in range(20):
        direct = stp.step(direct)
    assert np.max(np.abs(rm.reduce(direct) - rm.advance(z, 20)) / rm.scale) < 1e-10


def test_stationary_modes_with_interactions():
    """About the straight stationary state along E with interactions (a fixed point: the force-free
    filament carries no blob forces): the Jacobian is block diagonal (mirror x → −x; coupling exactly
    0), the in-plane block's Hopf pair is the planar interacting step map's (stability.interactions,
    log λ/Δt) and the out-of-plane block repeats it (O(2) symmetry about E: a double pair, as without
    interactions, docs/three_d.md). Tolerances: 1e-12 for the coupling and the fixed point (measured
    0 and 5e-14); 1e-9 in σ (measured 6e-13 and 1.1e-12: finite-difference noise of two Jacobians)."""
    from elastoquincke.stability import interactions

    m = t3.stationary_modes(P_RPY, N, DT, 0.0)
    assert m.coupling < 1e-12
    assert m.extra["fixed_point_residual"] < 1e-12
    s_even, s_odd = m.leading("even"), m.leading("odd")
    assert abs(s_even - interactions.step_spectrum(P_RPY, N, DT).sigma_log) < 1e-9
    assert abs(s_odd - s_even) < 1e-9
    # the interactions move the Hopf pair (N = 11: σ 0.02197 + 0.16364i with, against the local one)
    s_local = t3.stationary_modes(P_LOCAL, N, DT, 0.0).leading("even")
    assert abs(s_local - s_even) > 1e-3


def test_refusals():
    # The switches of the interaction terms mean nothing for the local model; axial_drag has no
    # interacting 3D stepper; the reduction needs the radial clamp (one-line ParameterErrors).
    with pytest.raises(ParameterError, match="need hydrodynamics='rpy'"):
        t3.Reduced3DMap(P_LOCAL, N, DT, coupling=False)
    with pytest.raises(ParameterError, match="axial_drag"):
        t3.Reduced3DMap(P_RPY.replace(axial_drag=True), N, DT)
    with pytest.raises(ParameterError, match="radial clamp"):
        t3.Reduced3DMap(P_RPY.replace(motion="3d", clamp_angle=0.2), N, DT)
    with pytest.raises(ParameterError) as e:
        t3.Reduced3DMap(P_RPY, N, DT, filament="nonsense")
    assert "\n" not in str(e.value)


@pytest.mark.slow
def test_floquet_exponent_with_interactions_is_the_kicked_simulations_rate():
    """Both methods of docs/hydrodynamics.md ("Two methods: Floquet multipliers and simulation") at
    N = 15, μ̄ = 700, Δt = 5e-3. A planar interacting run from the paper's start to t = 250 (the
    beating saturated: its period settles at 24.36 by t ≈ 220), then (b) the orbit by shooting on the
    planar interacting step map and its out-of-plane multipliers from the interacting 3D step map
    (planar_floquet_3d), and (a) the interacting 3D stepper from the same planar state kicked by
    P_N = 1e-12|P|, σ_oop = least-squares slope of log max_j |x_j| while it grows from 1e-10 to 1e-3
    (benchmarks/hydro_3d.py's fit). Measured (planar run to t = 300): log|m|/T = 0.18458 (T = 24.359,
    K = 4877), σ_oop = 0.18420 over t ∈ [11, 98] after the kick (0.2 %), the growth over one whole
    period 0.1845–0.1847 in that window (≤ 0.1 %); 137 s. Tolerance 2 % for σ_oop: the fitted slope
    carries the periodic modulation of the mode's max |x| over ≈ 3.5 periods (other windows within
    [1e-11, 1e-3] give 0.1830–0.1858 here); 0.5 % for the growth over one period, where it cancels
    (N = 31: 0.2886 against 0.2886 at μ̄ = 700, docs/hydrodynamics.md). The orbit closes in 3D to the
    shooting tolerance (< 1e-7) and the rotation about E gives the neutral multiplier 1 (to 1e-3:
    differences over K ≈ 4900 steps; measured 4e-5)."""
    from elastoquincke.numerics.registry import make_stepper
    from elastoquincke.stability import periodic

    n = 15
    stp = periodic.make_fast_stepper(P_RPY, n, DT)
    st = stp.initial_state()
    k_end = int(round(250.0 / DT))
    om = np.empty(k_end)
    for k in range(k_end):
        st = stp.step(st)
        om[k] = st.omega
    x = om[k_end // 2:] - om[k_end // 2:].mean()
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    T_run = float(np.mean(np.diff(up[-4:]))) * DT
    # (b) stability: the periodic orbit and its out-of-plane Floquet multipliers
    rm = periodic.ReducedMap(P_RPY, n, DT)
    orb = periodic.shoot(P_RPY, n, rm.from_state(st), T_run, DT)
    f = t3.planar_floquet_3d(P_RPY, rm.lift(orb.z, orb.dt), orb.K, orb.dt, theta_mean=0.0)
    assert f.closure < 1e-7
    assert np.min(np.abs(f.multipliers - 1.0)) < 1e-3
    assert f.leading.imag == 0.0 and f.leading.real > 1.0
    # (a) simulation: the interacting 3D stepper from the planar state (mean tilt 6e-4), kicked
    s3 = make_stepper(P_RPY.replace(motion="3d"), Numerics(n=n, dt=DT, scheme="paper"))
    st3 = t3.planar_to_3d(st)
    st3.P[0] = 1e-12 * np.linalg.norm(st3.P)
    oop = np.empty(int(round(120.0 / DT)))
    for k in range(oop.size):
        st3 = s3.step(st3)
        oop[k] = np.max(np.abs(st3.r[:, 0]))
    ts = DT * np.arange(1, oop.size + 1)
    lin = (oop > 1e-10) & (oop < 1e-3)
    assert ts[lin][-1] - ts[lin][0] > 3 * f.period  # the fit spans several periods
    sigma_sim = float(np.polyfit(ts[lin], np.log(oop[lin]), 1)[0])
    assert sigma_sim == pytest.approx(f.exponent, rel=0.02)
    # the growth over one whole period, where the mode's periodic shape cancels (median over the
    # window): tolerance 0.5 %
    k_run = int(round(T_run / DT))  # the run's period in its own steps
    i = np.flatnonzero(lin)
    i = i[i + k_run <= i[-1]]
    per = np.median(np.log(oop[i + k_run] / oop[i])) / (k_run * DT)
    assert per == pytest.approx(f.exponent, rel=5e-3)
