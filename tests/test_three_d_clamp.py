"""The clamp geometry of the 3D model (issue 13, "what restores the oscillation"): ``Params.clamp_angle``
and ``Params.clamp_tangent_angle``.

Sources: the paper's eqs. non_elastic_force and non_elastic_torque (force and torque of the filament on
the sphere, here with the moment of the base force taken at the actual base point), eq. fila_pos (local
slender-body drag: μ̄ r_t = −c (I + r_s r_s)·(−r_ssss + (T r_s)_s), c < 0), eqs. torque-free-non and
force-free-non (the balances), and the rigid-body resistance of a straight rod under that local drag.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from elastoquincke.numerics.three_d import ThreeDStepper
from elastoquincke.numerics.three_d_fast import FastThreeDStepper, load_kernels
from elastoquincke.params import Numerics, ParameterError, Params
from elastoquincke.physics import quincke3d as q3

DEG = math.pi / 180.0


def _geom(beta_deg: float, chi_deg: float, **kw) -> Params:
    base = dict(E=1.5, mu=800.0, alpha=0.3, motion="3d")
    base.update(kw)
    return Params(clamp_angle=beta_deg * DEG, clamp_tangent_angle=chi_deg * DEG, **base)


def _run(stepper, n_steps):
    st = stepper.initial_state()
    prev = st
    for _ in range(n_steps):
        prev, st = st, stepper.step(st)
    return prev, st


def test_default_clamp_is_the_radial_clamp_number_for_number():
    """Default geometry: b = −α e_p, t = −e_p exactly, δb = 0, no extra terms assembled; and the general
    formulas with δb = 0 give the same trajectory bit for bit (the extra terms vanish exactly), so the
    default path is the general scheme. (That the default numbers equal the code before the clamp
    geometry existed was checked once, bit for bit, over 300 steps, reference and compiled.)"""
    p = Params(E=1.5, mu=800.0, alpha=0.3, motion="3d")
    b, t, db = q3.clamp_geometry(p)
    assert np.array_equal(b, [0.0, 0.0, -0.3]) and np.array_equal(t, [0.0, 0.0, -1.0])
    assert np.array_equal(db, np.zeros(3))
    nm = Numerics(n=21, dt=5e-3, t_end=1.0, scheme="paper", theta0=0.2, eps_P=1e-2)
    plain = ThreeDStepper(p, nm, eps_P_out=1e-2, phi0=0.4)
    forced = ThreeDStepper(p, nm, eps_P_out=1e-2, phi0=0.4)
    assert not plain.clamp_offset
    forced.clamp_offset = True  # assemble the off-centre terms, with δb = 0
    _, a = _run(plain, 200)
    _, f = _run(forced, 200)
    for name in ("r", "omega", "U", "P", "q", "tension"):
        assert np.array_equal(getattr(a, name), getattr(f, name)), name
    # the rotated tangent the default path uses is −e_p to the last bit, for any orientation
    rng = np.random.default_rng(3)
    for _ in range(20):
        R = q3.rotation_matrix(q3.quat_normalize(rng.normal(size=4)))
        assert np.array_equal(R @ t, -R[:, 2])


def test_geometry_and_initial_shape():
    """b = α(sin β e_2 − cos β e_3), t = sin χ e_2 − cos χ e_3, r(s) = b + s t at rest (θ₀ = 0)."""
    p = _geom(30.0, -10.0)
    b, t, db = q3.clamp_geometry(p)
    assert np.allclose(b, 0.3 * np.array([0.0, 0.5, -math.sqrt(3.0) / 2.0]), atol=1e-15)
    assert np.allclose(t, [0.0, math.sin(-10 * DEG), -math.cos(10 * DEG)], atol=1e-15)
    assert np.allclose(db, b - 0.3 * t, atol=1e-15)
    # the filament's line passes at α|sin(β − χ)| from the centre
    assert np.linalg.norm(np.cross(b, t)) == pytest.approx(0.3 * math.sin(40 * DEG), rel=1e-14)
    s = ThreeDStepper(p, Numerics(n=21, dt=5e-3, t_end=1.0, scheme="paper"))
    st = s.initial_state()
    assert np.allclose(st.r, b[None, :] + s.grid.s[:, None] * t[None, :], atol=1e-15)
    assert abs(np.linalg.norm(st.r[0]) - 0.3) < 1e-15  # the base is on the sphere
    # a radial clamp elsewhere (β = χ) has no offset
    radial = ThreeDStepper(_geom(25.0, 25.0), Numerics(n=21, dt=5e-3, t_end=1.0, scheme="paper"))
    assert not radial.clamp_offset


def test_torque_and_force_balance_from_the_filament_drag():
    """Independent balance check for an off-centre clamp: the filament's drag, from its own motion
    f_d = −(μ̄/|c|)(I − ½ r_s r_s)·r_t (eq. fila_pos inverted; r_t = (r^{k+1} − r^k)/Δt, trapezoid rule),
    must equal what the sphere feels: ∫ f_d ds = F^{f→p} = (3αμ̄/4) U (eq. force-free-non) and
    ∫ (r − x_p) × f_d ds = Γ^{f→p} = η̄Ω − P × E (eq. torque-free-non) — the torque about the centre,
    with the base force's moment at the actual base. Second order in h: error at N = 81 < 0.5 % of
    |Γ|, and it falls ≥ 3× from N = 41; the radial formula r_s × (r_ss − α r_sss) misses by far more."""
    p = _geom(30.0, -10.0)
    err_F, err_G, miss = [], [], None
    for n in (41, 81):
        nm = Numerics(n=n, dt=2e-3, t_end=2.0, scheme="paper", theta0=0.3, eps_P=0.2)
        s = ThreeDStepper(p, nm, eps_P_out=0.2, phi0=0.3)
        prev, st = _run(s, 500)
        g = s.grid
        rt = (st.r - prev.r) / s.dt
        rs = g.d1.apply(st.r)
        fd = -(p.mu / abs(p.c)) * (rt - 0.5 * rs * np.einsum("ij,ij->i", rs, rt)[:, None])
        w = np.full(n, g.h)
        w[[0, -1]] *= 0.5
        F_fil = w @ fd
        G_fil = w @ np.cross(st.r - st.x_p, fd)
        Rc = q3.rotation_matrix(st.q_check)
        F_sph = p.translational_drag * st.U
        G_sph = p.eta * st.omega - np.cross(Rc @ st.P, q3.field_vector(p))
        err_F.append(np.max(np.abs(F_fil - F_sph)) / np.max(np.abs(F_sph)))
        err_G.append(np.max(np.abs(G_fil - G_sph)) / np.max(np.abs(G_sph)))
        # the discrete balance holds to the round-off of its largest terms, the r_sss stencil ~ |r|/h³
        assert s.diagnostics(st)["torque_residual"] < 1e-14 * np.max(np.abs(st.r)) / g.h**3
        r_ss0 = g.d2.weights[0] @ st.r[g.d2.start[0] : g.d2.start[0] + g.d2.width]
        r_sss0 = g.d3.weights[0] @ st.r[g.d3.start[0] : g.d3.start[0] + g.d3.width]
        G_radial = q3.elastic_torque(Rc @ s.clamp_t, r_ss0, r_sss0, p.alpha)
        miss = np.max(np.abs(G_radial - s.diagnostics(st)["torque_elastic"])) / np.max(np.abs(G_sph))
    assert err_G[1] < 5e-3 and err_F[1] < 5e-3, (err_F, err_G)
    assert err_G[0] > 3.0 * err_G[1] and err_F[0] > 3.0 * err_F[1], (err_F, err_G)
    assert miss > 20.0 * err_G[1], (miss, err_G)


class _Torqued(ThreeDStepper):
    """The 3D scheme with a constant external torque L on the sphere (added to the torque balance)."""

    L = np.zeros(3)

    def _base_block(self, st, T0, qc):
        M, rhs = super()._base_block(st, T0, qc)
        rhs[3:6] += self.grid.h**3 * self.L
        return M, rhs


def _extra_resistance(p: Params, n: int = 41) -> np.ndarray:
    """K − η̄ I from the simulator: Ω after 100 steps (Δt = 1e-4, ≈ 10 relaxation times of the stiff
    filament at μ̄ = 0.1, rotation ~1e-6 rad) under a small torque along each lab axis, at rest."""
    nm = Numerics(n=n, dt=1e-4, t_end=1.0, scheme="paper", eps_P=0.0)
    mob = np.zeros((3, 3))
    ell = 1e-3 * p.eta
    for j in range(3):
        s = _Torqued(p, nm)
        s.L = ell * np.eye(3)[j]
        _, st = _run(s, 100)
        mob[:, j] = st.omega / ell
    return np.linalg.inv(mob) - p.eta * np.eye(3)


def _rigid_rod_resistance(p: Params) -> np.ndarray:
    """K − η̄ I of the sphere with a rigid straight rod r(s) = b + s t under the local drag of eq.
    fila_pos, Z = (μ̄/|c|)(I − ½ t t) per unit length, force-free (the sphere translates):
    K_f = ∫ [ρ]×ᵀ Z [ρ]× ds − [ρ̄]×ᵀ Z (ζ I + Z)⁻¹ Z [ρ̄]×, ρ̄ = b + t/2, ζ = 3αμ̄/4."""
    b, t, _ = q3.clamp_geometry(p)
    Z = p.mu / abs(p.c) * (np.eye(3) - 0.5 * np.outer(t, t))
    # ∫ [ρ]×ᵀ Z [ρ]× ds is quadratic in s: Simpson's rule is exact
    K = sum(wi * q3.skew(b + si * t).T @ Z @ q3.skew(b + si * t)
            for si, wi in ((0.0, 1 / 6), (0.5, 4 / 6), (1.0, 1 / 6)))
    rb = q3.skew(b + 0.5 * t)
    return K - rb.T @ Z @ np.linalg.solve(p.translational_drag * np.eye(3) + Z, Z) @ rb


@pytest.mark.parametrize("beta,chi", [(0.0, 0.0), (30.0, 0.0), (0.0, 30.0), (10.0, 0.0)])
def test_rigid_filament_resists_every_axis_only_off_centre(beta, chi):
    """Resistance of a stiff filament (μ̄ = 0.1: bending relaxes ~100× faster than the drag bends it)
    to rotations of the sphere about each axis, from the simulator, against the rigid-rod formula
    (:func:`_rigid_rod_resistance`; agreement 1 % on the large eigenvalues, 2 % on the smallest, the
    O(h²) quadrature of N = 41 and the filament's O(μ̄/|c|) flexibility). Radial clamp: one free axis,
    along the filament, to round-off (the no-twist model); off-centre: none — the smallest
    eigenvalue is > 0, ≈ 1.2e-2 η̄ at |β − χ| = 30°, 1.3e-3 η̄ at 10° (~ sin²)."""
    p = _geom(beta, chi, E=0.0, mu=0.1)
    K = _extra_resistance(p)
    Ka = _rigid_rod_resistance(p)
    assert np.max(np.abs(K - K.T)) < 2e-3 * np.max(np.abs(Ka))  # reciprocity (symmetric resistance)
    ev, eva = np.linalg.eigvalsh(0.5 * (K + K.T)), np.linalg.eigvalsh(Ka)
    assert np.allclose(ev[1:], eva[1:], rtol=1e-2)
    if beta == chi:
        assert abs(ev[0]) < 1e-9 * p.eta and abs(eva[0]) < 1e-12 * p.eta
        _, t, _ = q3.clamp_geometry(p)
        assert np.allclose(K @ t, 0.0, atol=1e-9 * p.eta)
    else:
        assert ev[0] == pytest.approx(eva[0], rel=2e-2)
        assert ev[0] > 1e-3 * p.eta
    if abs(beta - chi) == 30.0:
        assert eva[0] / p.eta == pytest.approx(1.17e-2, rel=1e-2)


def test_only_the_relative_tilt_matters():
    """(β, χ) and (β + γ, χ + γ) are the same object up to a relabelling of the body frame (a rotation
    about e_1): the extra resistances have the same eigenvalues (to quadrature round-off)."""
    a = np.linalg.eigvalsh(_rigid_rod_resistance(_geom(30.0, 0.0, mu=1.0)))
    b = np.linalg.eigvalsh(_rigid_rod_resistance(_geom(0.0, -30.0, mu=1.0)))
    c = np.linalg.eigvalsh(_rigid_rod_resistance(_geom(45.0, 15.0, mu=1.0)))
    assert np.allclose(a, b, rtol=1e-12) and np.allclose(a, c, rtol=1e-12)


def test_in_plane_offset_keeps_planar_motion_planar():
    """With the clamp in the body e_2–e_3 plane and a planar start (θ₀ ≠ 0, no out-of-plane dipole, φ₀ = 0)
    the mirror x → −x is a symmetry of the scheme, so the motion stays in the yz-plane to round-off:
    Ω ∥ e_x, U_x = 0, x(s) = 0, P_1 = 0 over 1000 steps (the planar model itself has only the radial
    clamp, so this invariant plane is the planar restriction of the off-centre geometry)."""
    p = _geom(30.0, 0.0)
    s = ThreeDStepper(p, Numerics(n=31, dt=5e-3, t_end=10.0, scheme="paper", theta0=0.3, eps_P=1e-2))
    st = s.initial_state()
    worst = moved = 0.0
    for _ in range(1000):
        st = s.step(st)
        worst = max(worst, abs(st.omega[1]), abs(st.omega[2]), abs(st.U[0]), abs(st.P[0]),
                    float(np.max(np.abs(st.r[:, 0]))), abs(st.q[2]), abs(st.q[3]))
        moved = max(moved, abs(st.omega[0]))
    assert worst < 1e-13
    assert moved > 1e-4  # it does move, in the plane: 9 orders above the out-of-plane round-off


@pytest.mark.skipif(load_kernels() is None, reason="numba kernels unavailable")
def test_compiled_equals_reference_off_centre():
    """Compiled and reference 3D steppers agree to round-off for an off-centre clamp (same scheme,
    different elimination order): 400 steps from a generic 3D start; q, P_b, r to 1e-10 relative, Ω
    and U to 1e-10 of their balance scales Ē|P|/η̄ and |r|/(h³ · 3αμ̄/4) (as tests/test_three_d.py:
    their round-off is relative to the largest terms of the balances that fix them)."""
    p = _geom(30.0, -10.0)
    nm = Numerics(n=31, dt=5e-3, t_end=10.0, scheme="paper", theta0=0.1, eps_P=1e-2)
    _, a = _run(ThreeDStepper(p, nm, eps_P_out=1e-2, phi0=0.3), 400)
    fs = FastThreeDStepper(p, nm, eps_P_out=1e-2, phi0=0.3)
    _, b = _run(fs, 400)
    for name in ("r", "P", "q"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.max(np.abs(x - y)) <= 1e-10 * np.max(np.abs(x)), name
    h, r_max = fs.grid.h, np.max(np.abs(a.r))
    assert np.max(np.abs(a.omega - b.omega)) <= 1e-10 * p.E * np.linalg.norm(a.P) / p.eta
    assert np.max(np.abs(a.U - b.U)) <= 1e-10 * r_max / (h**3 * p.translational_drag)
    da, db = ThreeDStepper(p, nm).diagnostics(a), fs.diagnostics(b)
    el_tol = 1e-10 * (np.max(np.abs(da["torque_elastic"])) + p.E * np.linalg.norm(a.P))
    np.testing.assert_allclose(db["torque_elastic"], da["torque_elastic"], rtol=0, atol=el_tol)
    assert db["torque_residual"] < 1e-10 and db["clamp_error"] < 1e-6


def test_rotation_about_the_field_axis_rotates_the_off_centre_solution():
    """The field-axis symmetry survives the off-centre clamp (the clamp is body-fixed): rotating the
    initial state about e_z rotates the trajectory, to round-off (1e-11 over 300 steps)."""
    p = _geom(30.0, 0.0)
    nm = Numerics(n=21, dt=5e-3, t_end=10.0, scheme="paper", theta0=0.2, eps_P=1e-2)
    s = ThreeDStepper(p, nm, eps_P_out=1e-2)
    a = s.initial_state()
    b = a.rotated([0.0, 0.0, 1.0], 0.9)
    for _ in range(300):
        a, b = s.step(a), s.step(b)
    G = q3.rotation_matrix(q3.quat_from_axis_angle([0.0, 0.0, 1.0], 0.9))
    assert np.max(np.abs(a.r @ G.T - b.r)) < 1e-11
    assert np.max(np.abs(G @ a.omega - b.omega)) < 1e-11 * max(1.0, np.max(np.abs(a.omega)))


@pytest.mark.parametrize(
    "kw, what",
    [
        (dict(clamp_angle=float("nan")), "clamp_angle"),
        (dict(clamp_angle=-0.1), "clamp_angle"),
        (dict(clamp_angle=3.5), "clamp_angle"),
        (dict(clamp_angle="x"), "clamp_angle"),
        (dict(clamp_tangent_angle=float("nan")), "clamp_tangent_angle"),
        (dict(clamp_angle=0.2, clamp_tangent_angle=0.2 + 1.6), "clamp_tangent_angle"),
        (dict(clamp_tangent_angle=-1.6), "clamp_tangent_angle"),
    ],
)
def test_bad_clamp_input(kw, what):
    with pytest.raises(ParameterError, match=what):
        Params(E=1.5, mu=800.0, alpha=0.3, motion="3d", **kw)


def test_clamp_needs_3d():
    with pytest.raises(ParameterError, match="motion='3d'"):
        Params(E=1.5, mu=800.0, alpha=0.3, clamp_angle=0.2)
    assert Params(E=1.5, mu=800.0, alpha=0.3).clamp_angle == 0.0  # default: the paper's clamp


# ---- several filaments (prototype, numerics/three_d_multi.py) ----------------------------------------
def test_multi_filament_with_one_filament_is_the_one_filament_scheme():
    """MultiFilamentStepper3D with one clamp assembles the rows of ThreeDStepper and solves them densely:
    the same trajectory to round-off (300 steps, off-centre clamp, generic 3D start; 1e-10 relative for
    r, q, P and of the balance scale Ē|P|/η̄ for Ω, as the compiled-vs-reference test)."""
    from elastoquincke.numerics.three_d_multi import MultiFilamentStepper3D

    p = Params(E=1.5, mu=800.0, alpha=0.3, motion="3d")
    nm = Numerics(n=21, dt=5e-3, t_end=10.0, scheme="paper", theta0=0.1, eps_P=1e-2)
    a = ThreeDStepper(p.replace(clamp_angle=0.5, clamp_tangent_angle=0.1), nm, eps_P_out=1e-2, phi0=0.3)
    b = MultiFilamentStepper3D(p, nm, [(0.5, 0.1)], eps_P_out=1e-2, phi0=0.3)
    _, sa = _run(a, 300)
    _, sb = _run(b, 300)
    for name in ("r", "P", "q"):
        x, y = getattr(sa, name), getattr(sb, name)
        assert np.max(np.abs(x - y)) <= 1e-10 * np.max(np.abs(x)), name
    assert np.max(np.abs(sa.omega - sb.omega)) <= 1e-10 * p.E * np.linalg.norm(sa.P) / p.eta


def test_two_filaments_balance_and_plane():
    """Two radial filaments 90° apart, both clamps in the body e_2–e_3 plane: (i) from a planar start the
    motion stays in the yz-plane to round-off (the mirror x → −x is a symmetry); (ii) from a generic start
    the torque balance η̄Ω = P × E + Γ_1 + Γ_2 holds to the round-off of its r_sss terms and both
    filaments stay inextensible and clamped (200 steps)."""
    from elastoquincke.numerics.three_d_multi import MultiFilamentStepper3D

    p = Params(E=1.5, mu=800.0, alpha=0.3, motion="3d")
    clamps = [(0.0, 0.0), (0.5 * math.pi, 0.5 * math.pi)]
    nm = Numerics(n=21, dt=5e-3, t_end=10.0, scheme="paper", theta0=0.2, eps_P=1e-2)
    s = MultiFilamentStepper3D(p, nm, clamps)
    _, st = _run(s, 200)
    assert max(abs(st.omega[1]), abs(st.omega[2]), abs(st.U[0]), float(np.max(np.abs(st.r[:, 0])))) < 1e-13
    assert abs(st.omega[0]) > 1e-5
    g = MultiFilamentStepper3D(p, nm, clamps, eps_P_out=1e-2, phi0=0.3)
    _, st = _run(g, 200)
    d = g.diagnostics(st)
    assert d["torque_residual"] < 1e-14 * np.max(np.abs(st.r)) / g.grid.h**3
    assert d["inextensibility_error"] < 1e-6 and d["clamp_error"] < 1e-8
    n = g.grid.n
    assert np.linalg.norm(st.r[0] - st.x_p) == pytest.approx(0.3, abs=1e-6)
    assert np.linalg.norm(st.r[n] - st.x_p) == pytest.approx(0.3, abs=1e-6)


def test_two_filaments_balances_from_their_drag():
    """The independent balance check of test_torque_and_force_balance_from_the_filament_drag with two
    filaments 90° apart: the drag of both filaments, from their own motion (eq. fila_pos inverted,
    trapezoid rule), sums to what the sphere feels, ∫ f_d = (3αμ̄/4) U and ∫ (r − x_p) × f_d = η̄Ω − P × E.
    Second order in h: error < 0.6 % at N = 81 and ≥ 3× smaller than at N = 41 (measured: 1.5 %, 0.39 %)."""
    from elastoquincke.numerics.three_d_multi import MultiFilamentStepper3D

    p = Params(E=1.5, mu=800.0, alpha=0.3, motion="3d")
    errs = []
    for n in (41, 81):
        nm = Numerics(n=n, dt=2e-3, t_end=2.0, scheme="paper", theta0=0.3, eps_P=0.2)
        s = MultiFilamentStepper3D(p, nm, [(0.0, 0.0), (0.5 * math.pi, 0.5 * math.pi)], eps_P_out=0.2,
                                   phi0=0.3)
        prev, st = _run(s, 300)
        F, G = np.zeros(3), np.zeros(3)
        w = np.full(n, s.grid.h)
        w[[0, -1]] *= 0.5
        for k in range(2):
            a, b = s.filament(prev, k), s.filament(st, k)
            rt = (b.r - a.r) / s.dt
            rs = s.grid.d1.apply(b.r)
            fd = -(p.mu / abs(p.c)) * (rt - 0.5 * rs * np.einsum("ij,ij->i", rs, rt)[:, None])
            F += w @ fd
            G += w @ np.cross(b.r - st.x_p, fd)
        Rc = q3.rotation_matrix(st.q_check)
        F_sph = p.translational_drag * st.U
        G_sph = p.eta * st.omega - np.cross(Rc @ st.P, q3.field_vector(p))
        errs.append((np.max(np.abs(F - F_sph)) / np.max(np.abs(F_sph)),
                     np.max(np.abs(G - G_sph)) / np.max(np.abs(G_sph))))
    assert max(errs[1]) < 6e-3, errs
    assert errs[0][0] > 3.0 * errs[1][0] and errs[0][1] > 3.0 * errs[1][1], errs
