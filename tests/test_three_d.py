"""The three-dimensional model (issue 13, core): planar reduction, dipole equations, lone sphere, symmetry.

Sources: the paper's §2.2 (eqs. non-PN, non-PQ, non-P3, torque-free-non, non_omega_QR) and Appendix A
(the planar scheme, :class:`elastoquincke.numerics.stepper.PaperStepper`, scheme "paper").
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from elastoquincke.numerics.stepper import PaperStepper
from elastoquincke.numerics.three_d import ParticleStepper3D, ThreeDStepper
from elastoquincke.numerics.three_d_fast import build, make_stepper_3d
from elastoquincke.params import Numerics, ParameterError, Params
from elastoquincke.physics import quincke
from elastoquincke.physics import quincke3d as q3

P_OSC = Params(E=1.5, mu=635.0, alpha=0.3)  # the paper's undulating case (Fig. 3b)


def _planar_angle(q: np.ndarray) -> float:
    """θ of an orientation that is a rotation about e_x (q = (cos θ/2, sin θ/2, 0, 0))."""
    return 2.0 * math.atan2(q[1], q[0])


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    """max |a − b| / max |b| over a whole trajectory."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


def _balance_scales(p: Params, h: float, p_max: float, r_max: float) -> dict[str, float]:
    """Size of the largest terms of the balances that fix the rates and the tension: Ω from the
    electric torque terms Ē|P|/η̄ (eq. num_torque_free_dis), U from the r_sss stencil
    |r|/(h³ · 3αμ̄/4) (eq. num_force_free), T from the penalty coefficient μ̄β_p/|c| (eq. fila_T).
    Their round-off is relative to these, not to their own (smaller) values."""
    return {
        "omega": p.E * p_max / p.eta,
        "U": r_max / (h**3 * p.translational_drag),
        "T": p.mu * p.beta_p / abs(p.c),
    }


# ---- planar reduction -----------------------------------------------------------------------------
@pytest.mark.parametrize("theta0", [0.0, 0.7])
def test_planar_reduction_equals_paper_stepper(theta0):
    """Started in the yz-plane the 3D scheme stays there and is the planar paper scheme.

    Source: issue 13 (≤ 1e-10 relative over 1000 steps). Tolerances, over the whole trajectory:

    * the state (θ, P_Q, P_3, x_p, r): 1e-10 relative to the largest value (measured ≤ 7e-12);
    * the rates Ω and U are residuals of balances whose terms are much larger than they are, so their
      round-off is relative to those terms: Ω to Ē max|P|/η̄ (the electric torque terms of eq.
      num_torque_free_dis), U to max|r|/(h³ · 3αμ̄/4) (the r_sss stencil of eq. num_force_free); 1e-10
      of that (measured ≤ 6e-13). Relative to max|Ω| the difference is ≤ 4e-10, the same
      (≈ 8e-13 absolute) as between the project's own NumPy and compiled planar steppers;
    * the tension T, the multiplier of |r_s| = 1, carries the round-off of 1 − |r_s|² times the penalty
      coefficient μ̄β_p/|c| of eq. fila_T: 1e-10 of that (measured 4e-14; ≈ 3e-10 absolute, again as
      between the NumPy and compiled planar steppers);
    * out-of-plane components: ≤ 1e-14 of the in-plane scale (exactly zero in exact arithmetic: every
      coupling to them vanishes).
    """
    nm = Numerics(n=21, dt=5e-3, scheme="paper", eps_P=0.1, theta0=theta0)
    a, b = PaperStepper(P_OSC, nm), ThreeDStepper(P_OSC, nm)
    sa, sb = a.initial_state(), b.initial_state()
    np.testing.assert_array_equal(sb.r[:, 0], 0.0)
    np.testing.assert_allclose(sb.r[:, 1:], sa.r, rtol=0, atol=1e-15)
    keys = ("omega", "PQ", "P3", "theta", "x_p", "U", "r", "T")
    rec = {k: ([], []) for k in keys}
    out, p_max, r_max = [], 0.0, 0.0
    for _ in range(1000):
        sa, sb = a.step(sa), b.step(sb)
        for key, va, vb in zip(keys, (sa.omega, sa.P_Q, sa.P_3, sa.theta, sa.x_p, sa.U, sa.r, sa.tension),
                               (sb.omega[0], sb.P[1], sb.P[2], _planar_angle(sb.q), sb.x_p[1:],
                                sb.U[1:], sb.r[:, 1:], sb.tension)):
            rec[key][0].append(np.copy(va))
            rec[key][1].append(np.copy(vb))
        out.append(
            max(abs(sb.omega[1]), abs(sb.omega[2]), abs(sb.P[0]), abs(sb.x_p[0]), abs(sb.U[0]),
                np.max(np.abs(sb.r[:, 0])), np.max(np.abs(sb.q[2:])))
        )
        p_max = max(p_max, math.hypot(sa.P_Q, sa.P_3))
        r_max = max(r_max, np.max(np.abs(sa.r)))
    for key in ("PQ", "P3", "theta", "x_p", "r"):
        va, vb = rec[key]
        assert _rel(vb, va) <= 1e-10, key
    for key, sc in _balance_scales(P_OSC, b.grid.h, p_max, r_max).items():
        va, vb = rec[key]
        assert np.max(np.abs(np.asarray(vb) - np.asarray(va))) <= 1e-10 * sc, key
    assert max(out) <= 1e-14
    # the run moved: the comparison is not between two resting states
    assert np.ptp(rec["x_p"][0]) > 1e-4


def test_lone_sphere_planar_reduction():
    """The 3D lone sphere started in the plane is the planar ParticleStepper (eqs. non-theta, num_PQ3)
    over 2000 steps: θ, P_Q, P_3 to 1e-10 relative, Ω to 1e-10 of Ē|P|/η̄; P_N = Ω_y = Ω_z = 0."""
    from elastoquincke.numerics.stepper import ParticleStepper

    p = Params(E=1.5, mu=635.0, alpha=0.3, filament=False)
    nm = Numerics(dt=5e-3, scheme="paper", eps_P=0.1, theta0=0.3)
    a, b = ParticleStepper(p, nm), ParticleStepper3D(p, nm)
    sa, sb = a.initial_state(), b.initial_state()
    worst = np.zeros(4)
    big = np.zeros(4)
    oop = 0.0
    for _ in range(2000):
        sa, sb = a.step(sa), b.step(sb)
        va = np.array([sa.theta, sa.P_Q, sa.P_3, sa.omega])
        vb = np.array([_planar_angle(sb.q), sb.P[1], sb.P[2], sb.omega[0]])
        worst = np.maximum(worst, np.abs(va - vb))
        big = np.maximum(big, np.abs(va))
        oop = max(oop, abs(sb.P[0]), abs(sb.omega[1]), abs(sb.omega[2]))
    assert big[3] > 0.5  # spun up
    assert np.all(worst[:3] <= 1e-10 * big[:3])
    assert worst[3] <= 1e-10 * p.E * np.hypot(big[1], big[2]) / p.eta
    assert oop == 0.0


def test_tension_solve_equals_planar_on_the_same_shape():
    """Step 1 (eq. fila_T) of the 3D scheme on a planar shape r(s) (x = 0) is the planar tension solve:
    1e-13 relative (round-off)."""
    nm = Numerics(n=21, dt=5e-3, scheme="paper")
    a, b = PaperStepper(P_OSC, nm), ThreeDStepper(P_OSC, nm)
    sa = a.initial_state()
    s = a.grid.s
    sa.r = np.stack([0.1 * np.sin(2.0 * s) + 0.3 * s, -0.3 - np.cos(0.4 * s) * s], axis=1)
    sa.U = np.array([1e-3, -2e-3])
    sb = b.initial_state()
    sb.r = np.column_stack([np.zeros_like(s), sa.r])
    sb.U = np.concatenate([[0.0], sa.U])
    Ta, Tb = a.solve_tension(sa), b.solve_tension(sb)
    assert np.max(np.abs(Ta)) > 1.0
    np.testing.assert_allclose(Tb, Ta, rtol=0, atol=1e-13 * np.max(np.abs(Ta)))


def test_planar_state_maps_to_3d_frame():
    """The 3D frame of a planar angle is the planar frame of physics.quincke (e_p, Q) (exact identities)."""
    for th in (0.0, 0.3, -1.2, 2.5):
        R = q3.rotation_matrix(q3.quat_from_planar(th))
        np.testing.assert_allclose(R[1:, 2], quincke.orientation(th), rtol=0, atol=1e-15)
        np.testing.assert_allclose(R[:, 1], [0.0, math.cos(th), math.sin(th)], rtol=0, atol=1e-15)
        np.testing.assert_allclose(R[:, 0], [1.0, 0.0, 0.0], rtol=0, atol=1e-15)
        pq, p3 = 0.37, -1.4
        P = R @ np.array([0.0, pq, p3])
        assert q3.electric_torque(P_OSC, P)[0] == pytest.approx(
            quincke.electric_torque(P_OSC, th, pq, p3), rel=1e-14, abs=1e-14)


def test_euler_angles_round_trip():
    """Derived Euler angles: q = R_z(φ) R_x(θ) R_z(ψ) gives back (θ, φ, ψ) (1e-12), its e_3 is the
    e_3 of euler_frame, and a planar q gives (θ, 0, 0) for θ ∈ (0, π)."""
    rng = np.random.default_rng(11)
    ez, ex = [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]
    for _ in range(20):
        th, ph, ps = rng.uniform(0.05, 3.09), rng.uniform(-3.1, 3.1), rng.uniform(-3.1, 3.1)
        q = q3.quat_mul(q3.quat_mul(q3.quat_from_axis_angle(ez, ph), q3.quat_from_axis_angle(ex, th)),
                        q3.quat_from_axis_angle(ez, ps))
        np.testing.assert_allclose(q3.euler_angles(q), (th, ph, ps), rtol=0, atol=1e-12)
        np.testing.assert_allclose(q3.orientation(q), q3.euler_frame(th, ph)[2], rtol=0, atol=1e-14)
    for th in (0.2, 1.5, 3.0):
        np.testing.assert_allclose(q3.euler_angles(q3.quat_from_planar(th)), (th, 0.0, 0.0), atol=1e-14)


# ---- dipole equations -----------------------------------------------------------------------------
def test_lab_dipole_equation_reduces_to_euler_frame_equations():
    """dP/dt = Ω × P − κ(P + κη̄E), projected on the Euler frame (N, Q, e_3), is eqs. non-PN, non-PQ,
    non-P3. The frame's time derivative is taken by complex-step differentiation of its z-x-z formulas
    (exact to round-off), independent of the relation Ω = φ_t e_z + θ_t N + ψ_t e_3 used for Ω.
    Tolerance: 1e-12 relative (round-off)."""
    rng = np.random.default_rng(3)
    p = Params(E=1.5, mu=635.0, alpha=0.3)
    h = 1e-30
    for _ in range(20):
        th0, ph0 = rng.uniform(0.2, 2.9), rng.uniform(-3, 3)
        dth, dph, dps = rng.normal(size=3)
        P = rng.normal(size=3) * 5.0
        frame = q3.euler_frame(th0, ph0)
        # (ψ does not enter the frame (N, Q, e_3), only Ω through ψ_t)
        dframe = [np.imag(e) / h for e in q3.euler_frame(th0 + dth * 1j * h, ph0 + dph * 1j * h)]
        omega = q3.angular_velocity_from_euler(th0, ph0, dth, dph, dps)
        Pdot = q3.dipole_rhs_lab(p, omega, P)
        lhs = [Pdot @ e + P @ de for e, de in zip(frame, dframe)]
        PN, PQ, P3 = (P @ e for e in frame)
        rhs = q3.dipole_rhs_euler(p, th0, dps, PN, PQ, P3)
        scale = np.max(np.abs(rhs))
        np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-12 * scale)
        # the planar restriction (φ = ψ = 0, P_N = 0) is the planar dipole_rhs
        np.testing.assert_allclose(
            q3.dipole_rhs_euler(p, th0, 0.0, 0.0, PQ, P3)[1:],
            quincke.dipole_rhs(p, th0, PQ, P3), rtol=1e-14)


def test_body_dipole_equation_is_the_lab_equation():
    """d(RᵀP)/dt with dR/dt = [Ω]× R (a rotation at constant Ω, complex-step derivative of Rodrigues'
    formula) equals the body-frame right-hand side −κ(P_b + κη̄RᵀE). Tolerance 1e-12 relative."""
    rng = np.random.default_rng(5)
    p = Params(E=1.7, mu=1000.0, alpha=0.3)
    h = 1e-30
    for _ in range(10):
        q0 = q3.quat_normalize(rng.normal(size=4))
        R0 = q3.rotation_matrix(q0)
        omega = rng.normal(size=3)
        P0 = rng.normal(size=3)
        Pdot = q3.dipole_rhs_lab(p, omega, P0)
        w = np.linalg.norm(omega)
        K = q3.skew(omega / w)
        t = 1j * h  # complex step: R(t) = G(t) R0 (Rodrigues), P(t) = P0 + t dP/dt
        G = np.eye(3) + np.sin(w * t) * K + (1 - np.cos(w * t)) * (K @ K)
        lhs = np.imag((G @ R0).T @ (P0 + t * Pdot)) / h
        rhs = q3.dipole_rhs_body(p, q0, R0.T @ P0)
        np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-12 * np.max(np.abs(rhs)))


# ---- lone sphere ------------------------------------------------------------------------------------
def _spin_up(dt: float, t_end: float = 80.0):
    p = Params(E=1.5, mu=635.0, alpha=0.3, filament=False)
    nm = Numerics(dt=dt, t_end=t_end, scheme="paper", eps_P=1e-2, theta0=0.4)
    s = make_stepper_3d(p, nm, eps_P_out=3e-2, phi0=0.9)
    assert isinstance(s, ParticleStepper3D)
    st = s.initial_state()
    for _ in range(int(round(t_end / dt)) - 100):
        st = s.step(st)
    before = np.linalg.norm(st.omega)
    for _ in range(100):
        st = s.step(st)
    return p, st, before


def test_lone_sphere_spins_at_quincke_rate_about_axis_perpendicular_to_field():
    """From a generic 3D dipole perturbation the lone sphere settles to |Ω| = κ√(Ē² − 1)
    (eq. non_omega_QR; Ē = 1.5: 0.7873) about an axis ⊥ E that is not e_x.

    Tolerance: the scheme is first order, |Ω| − Ω_QR ≈ −0.27 Δt (measured), so at Δt = 5e-3 within
    2e-3; the error halves with Δt (ratio in [1.8, 2.2]); steady to 1e-9 over the last 100 steps.
    """
    p, st, before = _spin_up(5e-3)
    w = np.linalg.norm(st.omega)
    assert p.quincke_rate == pytest.approx(0.7873, abs=1e-4)
    assert abs(w - p.quincke_rate) < 2e-3
    assert abs(w - before) < 1e-9
    assert abs(st.omega[2]) <= 1e-14 * w  # ⊥ E (the torque P × E is ⊥ E)
    assert abs(st.omega[1]) > 0.1 * w  # a genuinely 3D axis, not the planar e_x
    _, st2, _ = _spin_up(1e-2)
    ratio = (np.linalg.norm(st2.omega) - p.quincke_rate) / (w - p.quincke_rate)
    assert 1.8 < ratio < 2.2


def test_spin_about_the_filament_axis_is_the_lone_sphere():
    """No twist: with the filament ⊥ E (θ₀ = π/2) and the dipole perturbed along e_1 only, the torque
    P × E is along e_p, the straight filament turns about its own axis without moving, and the
    composite is exactly the lone sphere: the 3D stepper equals ParticleStepper3D (Ω, P_b, q to 1e-10
    relative over 2400 steps), U = 0 and r stays the straight line (1e-12)."""
    p = Params(E=1.5, mu=800.0, alpha=0.3)
    nm = Numerics(n=21, dt=5e-3, scheme="paper", eps_P=0.0, theta0=math.pi / 2)
    a = ThreeDStepper(p, nm, eps_P_out=1e-2)
    b = ParticleStepper3D(p.replace(filament=False), nm, eps_P_out=1e-2)
    sa, sb = a.initial_state(), b.initial_state()
    r0 = sa.r.copy()
    worst = {"omega": 0.0, "P": 0.0, "q": 0.0}
    for _ in range(2400):
        sa, sb = a.step(sa), b.step(sb)
        for k in worst:
            worst[k] = max(worst[k], np.max(np.abs(getattr(sa, k) - getattr(sb, k))))
    w = np.linalg.norm(sb.omega)
    assert w > 0.5  # spun up from |Ω| ~ 1e-4 to O(Ω_QR = 0.787): the comparison is not at rest
    assert worst["omega"] <= 1e-10 * w
    assert worst["P"] <= 1e-10 * np.linalg.norm(sb.P)
    assert worst["q"] <= 1e-10
    assert np.max(np.abs(sa.U)) <= 1e-12
    np.testing.assert_allclose(sa.r, r0, rtol=0, atol=1e-12)
    assert abs(abs(sa.omega @ sa.e_p) - w) <= 1e-12 * w  # about the filament axis


# ---- symmetry ---------------------------------------------------------------------------------------
def _generic_3d_run(stepper: ThreeDStepper, st, steps: int):
    for _ in range(steps):
        st = stepper.step(st)
    return st


def test_rotation_about_field_axis_rotates_the_solution():
    """Rotating the initial condition about E rotates the solution to round-off after 300 steps: the
    state (q, P_b, x_p, r) to 1e-10 relative, Ω, U, T to 1e-10 of their balance scales (as in the
    planar-reduction test); a rotation about e_x, not a symmetry, does not (control)."""
    p = Params(E=1.5, mu=800.0, alpha=0.3)
    nm = Numerics(n=21, dt=5e-3, scheme="paper", eps_P=0.05, theta0=0.5)
    s = ThreeDStepper(p, nm, eps_P_out=0.05)
    st0 = s.initial_state()
    ref = _generic_3d_run(s, st0, 300)
    assert np.max(np.abs(ref.r[:, 0])) > 1e-4  # left the plane
    ang = 1.1
    rot = _generic_3d_run(s, st0.rotated([0, 0, 1], ang), 300)
    back = ref.rotated([0, 0, 1], ang)
    for name in ("q", "x_p", "P", "r"):
        assert _rel(getattr(rot, name), getattr(back, name)) < 1e-10, name
    # rates and multiplier: relative to the terms of their balances (as in the planar-reduction test)
    sc = _balance_scales(p, s.grid.h, np.linalg.norm(ref.P), np.max(np.abs(ref.r)))
    for name, attr in (("omega", "omega"), ("U", "U"), ("T", "tension")):
        assert np.max(np.abs(getattr(rot, attr) - getattr(back, attr))) < 1e-10 * sc[name], name
    # the same through the phi0 initial condition
    s_phi = ThreeDStepper(p, nm, eps_P_out=0.05, phi0=ang)
    st_phi = s_phi.initial_state()
    np.testing.assert_allclose(st_phi.r, st0.rotated([0, 0, 1], ang).r, rtol=0, atol=1e-14)
    # control: a rotation about e_x changes the angle to the field, hence the dynamics
    other = _generic_3d_run(s, st0.rotated([1, 0, 0], ang), 300)
    assert _rel(other.omega, ref.rotated([1, 0, 0], ang).omega) > 1e-3


# ---- diagnostics ------------------------------------------------------------------------------------
def test_torque_balance_and_inextensibility_in_3d():
    """The discrete torque balance holds to solver precision (1e-9 of the largest torque) and the
    filament stays inextensible (max | |r_s| − 1 | < 1e-3 at N = 21, as in the planar scheme)."""
    p = Params(E=1.5, mu=800.0, alpha=0.3)
    nm = Numerics(n=21, dt=5e-3, scheme="paper", eps_P=0.05, theta0=0.5)
    s = ThreeDStepper(p, nm, eps_P_out=0.05)
    st = s.initial_state()
    for _ in range(400):
        st = s.step(st)
        d = s.diagnostics(st)
        scale = max(np.max(np.abs(d[k])) for k in ("torque_elastic", "torque_electric", "torque_hydro"))
        assert d["torque_residual"] <= 1e-9 * scale
        assert d["inextensibility_error"] < 1e-3
    assert np.max(np.abs(d["torque_elastic"])) > 1e-6  # the filament is bent and loaded
    # no twist: the elastic torque has no component along e_p
    e_p = q3.orientation(st.q_check)
    assert abs(d["torque_elastic"] @ e_p) <= 1e-12 * np.linalg.norm(d["torque_elastic"])


@pytest.mark.slow
def test_first_order_in_dt():
    """The paper scheme is first order in Δt in 3D: fitted order of the error in Ω and r at t = 0.4
    against a Δt/8 reference, in [0.85, 1.15]."""
    p = Params(E=1.5, mu=800.0, alpha=0.3)
    t_end = 0.4
    res = {}
    for dt in (4e-3, 2e-3, 1e-3, 1.25e-4):
        nm = Numerics(n=21, dt=dt, t_end=t_end, scheme="paper", eps_P=0.05, theta0=0.5)
        s = ThreeDStepper(p, nm, eps_P_out=0.05)
        st = s.initial_state()
        for _ in range(int(round(t_end / dt))):
            st = s.step(st)
        res[dt] = st
    ref = res[1.25e-4]
    dts = np.array([4e-3, 2e-3, 1e-3])
    for name in ("omega", "r"):
        err = [np.max(np.abs(getattr(res[d], name) - getattr(ref, name))) for d in dts]
        order = np.polyfit(np.log(dts), np.log(err), 1)[0]
        assert 0.85 < order < 1.15, (name, order)


# ---- compiled stepper ---------------------------------------------------------------------------------
def _kernels_or_skip():
    from elastoquincke.numerics import three_d_fast

    if three_d_fast.load_kernels() is None:
        pytest.skip("numba kernels unavailable (the reference stepper is used instead)")
    return three_d_fast


@pytest.mark.parametrize("planar, axial", [(False, False), (True, False), (False, True)])
def test_compiled_equals_reference(planar, axial):
    """FastThreeDStepper (numba) and ThreeDStepper (NumPy) give the same trajectory over 1000 steps,
    generic 3D and in-plane: state (q, P_b, r) to 1e-10 relative, x_p to 1e-10 of max|r| (a position,
    accumulated from U; in-plane its motion is only 8e-4), Ω, U, T to 1e-10 of their balance scales
    (as in the planar-reduction test; only the row order of the solve differs). In-plane it also stays in
    the plane (out-of-plane ≤ 1e-14). Also with the optional axial drag."""
    fast = _kernels_or_skip()
    p = Params(E=1.5, mu=800.0, alpha=0.3)
    nm = Numerics(n=21, dt=5e-3, scheme="paper", eps_P=0.05, theta0=0.5)
    out = 0.0 if planar else 0.05
    a = ThreeDStepper(p, nm, eps_P_out=out, axial_drag=axial)
    b = make_stepper_3d(p, nm, eps_P_out=out, axial_drag=axial)
    assert type(b) is fast.FastThreeDStepper
    sa, sb = a.initial_state(), b.initial_state()
    worst = {k: 0.0 for k in ("q", "P", "x_p", "r", "omega", "U", "tension")}
    big = {k: 0.0 for k in worst}
    p_max = r_max = oop = 0.0
    for _ in range(1000):
        sa, sb = a.step(sa), b.step(sb)
        for k in worst:
            worst[k] = max(worst[k], np.max(np.abs(getattr(sb, k) - getattr(sa, k))))
            big[k] = max(big[k], np.max(np.abs(getattr(sa, k))))
        p_max = max(p_max, np.linalg.norm(sa.P))
        r_max = max(r_max, np.max(np.abs(sa.r)))
        oop = max(oop, abs(sb.P[0]), np.max(np.abs(sb.r[:, 0])), abs(sb.omega[1]), abs(sb.omega[2]))
    for k in ("q", "P", "r"):
        assert worst[k] <= 1e-10 * big[k], k
    # x_p is a position like r: its round-off is relative to the size of the object, max |r|
    assert worst["x_p"] <= 1e-10 * big["r"]
    sc = _balance_scales(p, a.grid.h, p_max, r_max)
    for k, key in (("omega", "omega"), ("U", "U"), ("tension", "T")):
        assert worst[k] <= 1e-10 * sc[key], k
    if planar:
        assert oop <= 1e-14
    else:
        assert oop > 1e-4
    da, db = a.diagnostics(sa), b.diagnostics(sb)
    el_tol = 1e-10 * (np.max(np.abs(da["torque_elastic"])) + sc["omega"] * p.eta)
    np.testing.assert_allclose(db["torque_elastic"], da["torque_elastic"], rtol=0, atol=el_tol)
    assert db["inextensibility_error"] == pytest.approx(da["inextensibility_error"], rel=1e-6)


def test_axial_drag_slows_the_axial_spin_as_a_larger_drag():
    """Optional axial drag γ = μ̄ε²/2 (γ/η̄ = ε²/(2α³) = 1.85e-3 here): in the axial spin of the test
    above the drag is η̄(1 + γ/η̄), so the steady rate is κ√(Ē²/(1 + γ/η̄) − 1) (the lone-sphere balance
    with that drag). Tolerance: the change of |Ω| (exact −1.311e-3) within 1 % at Δt = 5e-3, both
    rates from the same Δt (their first-order errors cancel; measured 0.2 %)."""
    _kernels_or_skip()
    p = Params(E=1.5, mu=800.0, alpha=0.3)
    nm = Numerics(n=21, dt=5e-3, scheme="paper", eps_P=0.0, theta0=math.pi / 2)
    w = {}
    for axial in (False, True):
        s = make_stepper_3d(p, nm, eps_P_out=1e-2, axial_drag=axial)
        st = s.initial_state()
        for _ in range(16000):
            st = s.step(st)
        w[axial] = np.linalg.norm(st.omega)
        d = s.diagnostics(st)
        assert d["torque_residual"] <= 1e-9 * np.max(np.abs(d["torque_electric"]))
    delta = q3.axial_drag_coefficient(p) / p.eta
    assert delta == pytest.approx(p.eps**2 / (2 * p.alpha**3), rel=1e-14)
    exact = p.kappa * (math.sqrt(p.E**2 / (1 + delta) - 1) - math.sqrt(p.E**2 - 1))
    assert w[True] - w[False] == pytest.approx(exact, rel=1e-2)


@pytest.mark.slow
def test_beyond_onset_the_object_ends_spinning_about_its_own_axis():
    """Finding (no-twist model, Ē = 1.5, α = 0.3, μ̄ = 1000, planar beating regime): from a generic 3D
    perturbation of the rest state along the field (tilt 0.01 about e_x, dipole perturbed along e_1
    and e_2 + e_3) the object leaves the plane and settles with the filament ⊥ E, spinning about its
    own axis at the lone-sphere rate (0.7860 at Δt = 5e-3, as in the lone-sphere test), straight and
    not swimming. Tolerances: |Ω| within 1e-4 of the lone-sphere value at this Δt, |e_p·E|/Ē < 1e-6,
    |Ω × e_p| < 1e-6 |Ω|, |U| < 1e-8, max |r_ss| < 1e-6 (N = 41, t = 600)."""
    _kernels_or_skip()
    p = Params(E=1.5, mu=1000.0, alpha=0.3)
    nm = Numerics(n=41, dt=5e-3, scheme="paper", eps_P=1e-3, theta0=0.01)
    s = make_stepper_3d(p, nm, eps_P_out=1e-3)
    st = s.initial_state()
    for _ in range(120000):
        st = s.step(st)
    w = np.linalg.norm(st.omega)
    assert abs(w - 0.78597) < 1e-4
    assert abs(st.e_p[2]) < 1e-6
    assert np.linalg.norm(np.cross(st.omega, st.e_p)) < 1e-6 * w
    assert np.linalg.norm(st.U) < 1e-8
    assert np.max(np.abs(s.grid.d2.apply(st.r))) < 1e-6


def test_make_stepper_3d_choices():
    """Backend choice and the lone sphere; a bad backend is a ParameterError naming it."""
    nm = Numerics(n=21, dt=5e-3, scheme="paper")
    assert type(make_stepper_3d(P_OSC, nm, backend="numpy")) is ThreeDStepper
    assert type(make_stepper_3d(P_OSC.replace(filament=False), nm)) is ParticleStepper3D
    with pytest.raises(ParameterError, match="backend"):
        make_stepper_3d(P_OSC, nm, backend="fortran")
    # the registry builder signature function(params, numerics, backend)
    assert type(build(P_OSC, nm, "numpy")) is ThreeDStepper


def test_second_order_in_N():
    """The finite differences are second order: errors of Ω, x_p and the tip position at t = 0.5
    (Δt = 1e-3 fixed, so the time error is common) against N = 161, for N = 21, 41, 81; fitted
    order in [1.7, 2.6] (measured 1.96, 1.97, 2.32)."""
    p = Params(E=1.5, mu=800.0, alpha=0.3)
    res = {}
    for n in (21, 41, 81, 161):
        nm = Numerics(n=n, dt=1e-3, scheme="paper", eps_P=0.05, theta0=0.5)
        s = make_stepper_3d(p, nm, eps_P_out=0.05)
        st = s.initial_state()
        for _ in range(500):
            st = s.step(st)
        res[n] = st
    ref = res[161]
    hs = 1.0 / (np.array([21, 41, 81]) - 1)
    for name, get in (("omega", lambda x: x.omega), ("x_p", lambda x: x.x_p), ("tip", lambda x: x.r[-1])):
        err = [np.max(np.abs(get(res[n]) - get(ref))) for n in (21, 41, 81)]
        order = np.polyfit(np.log(hs), np.log(err), 1)[0]
        assert 1.7 < order < 2.6, (name, order)


@pytest.mark.parametrize("backend", ["numpy", None])
def test_resume_is_bit_for_bit(backend):
    """A step depends only on its State3D: continuing from a copy of the state after 50 steps gives
    the same bits as the uninterrupted run (checkpoint/resume at the stepper level)."""
    p = Params(E=1.5, mu=800.0, alpha=0.3)
    nm = Numerics(n=21, dt=5e-3, scheme="paper", eps_P=0.05, theta0=0.5)
    s = make_stepper_3d(p, nm, eps_P_out=0.05, backend=backend)
    st = s.initial_state()
    for _ in range(50):
        st = s.step(st)
    saved = st.copy()
    for _ in range(50):
        st = s.step(st)
    s2 = make_stepper_3d(p, nm, eps_P_out=0.05, backend=backend)
    st2 = saved
    for _ in range(50):
        st2 = s2.step(st2)
    for name in ("q", "q_prev", "P", "omega", "x_p", "U", "r", "tension", "q_check"):
        np.testing.assert_array_equal(getattr(st2, name), getattr(st, name), err_msg=name)


# ---- bad input ----------------------------------------------------------------------------------------
def test_bad_input():
    nm = Numerics(n=21, dt=5e-3, scheme="paper")
    with pytest.raises(ParameterError, match="eps_P_out"):
        ThreeDStepper(P_OSC, nm, eps_P_out=float("nan"))
    with pytest.raises(ParameterError, match="phi0"):
        ThreeDStepper(P_OSC, nm, phi0="a")
    with pytest.raises(ParameterError, match="eps_P_out"):
        ThreeDStepper(P_OSC, nm, eps_P_out=True)
    with pytest.raises(ParameterError, match="axial_drag"):
        ThreeDStepper(P_OSC, nm, axial_drag=1)
    with pytest.raises(ParameterError, match="scheme"):
        ThreeDStepper(P_OSC, Numerics(n=21, dt=5e-3, scheme="bdf2"))
