"""The default scheme bdf2 in 3D (issue 13, "Numerics": the default scheme and the paper scheme in 3D;
numerics/three_d_bdf2.py).

Sources: the planar bdf2 scheme (numerics/bdf2.py, tests/test_bdf2.py) which the 3D scheme must equal
in the yz-plane; the paper's eq. non_omega_QR (the lone sphere spins at κ√(Ē² − 1)); the 3D paper
scheme (numerics/three_d.py, tests/test_three_d.py), whose Δt → 0 limit is the same semi-discrete
system; the symmetry of the problem about the field axis.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from elastoquincke import Numerics, Params, simulate
from elastoquincke.io import open_run
from elastoquincke.numerics import three_d_bdf2
from elastoquincke.numerics.registry import make_stepper, scheme_info
from elastoquincke.physics import quincke3d as q3
from elastoquincke.simulation import resume

P3 = Params(E=1.5, mu=800.0, alpha=0.3, motion="3d")
#: a generic 3D start: tilted, rotated about E, dipole perturbed in and out of the plane
GENERIC = dict(eps_P=0.1, eps_P_out=0.1, theta0=0.3, phi0=0.4)


def _final(params, dt, scheme="bdf2", t_end=2.0, n=21, **ic):
    """Ω, P, r and U at t_end from a generic 3D start (one vector)."""
    nm = Numerics(n=n, dt=dt, t_end=t_end, save_every=t_end, scheme=scheme, **{**GENERIC, **ic})
    s = make_stepper(params, nm)
    st = s.initial_state()
    if hasattr(s, "advance"):
        st, _ = s.advance(st, nm.n_steps)
    else:
        for _ in range(nm.n_steps):
            st = s.step(st)
    return np.concatenate([st.omega, st.P, np.ravel(st.r) if st.r is not None else [], st.U])


def test_registered_for_both_3d_variants():
    info = scheme_info("bdf2")
    target = "elastoquincke.numerics.three_d_bdf2:build"
    assert info.builders["full3d"] == info.builders["particle3d"] == target
    nm = Numerics(n=21, t_end=1.0)  # the default scheme and Δt
    assert type(make_stepper(P3, nm)) is three_d_bdf2.ThreeDBDF2Stepper
    assert type(make_stepper(P3.replace(filament=False), nm)) is three_d_bdf2.ParticleBDF2Stepper3D
    with pytest.raises(ValueError, match="no NumPy implementation"):
        make_stepper(P3, nm, backend="numpy")


# ---- planar reduction -------------------------------------------------------------------------------
def _vec(ds, names):
    return np.stack([ds[k].values for k in names], axis=-1)


def _differences(a, b) -> dict[str, float]:
    """max over the run of |a − b| / max |a| for the planar quantities (vectors by their norm); θ and r
    absolute (θ = O(1), r of a filament of length 1)."""
    out = {}
    for name, keys in (("omega", ["omega"]), ("U", ["U_y", "U_z"]), ("P", ["P_Q", "P_3"]),
                       ("x_p", ["y_p", "z_p"])):
        va, vb = _vec(a, keys), _vec(b, keys)
        out[name] = float(np.max(np.linalg.norm(va - vb, axis=-1)) / np.max(np.linalg.norm(va, axis=-1)))
    out["theta"] = float(np.max(np.abs(np.abs(a["theta"].values) - np.abs(b["theta"].values))))
    rb = b["r"].values
    out["r"] = float(np.max(np.abs(a["r"].values - (rb[:, :, 1:] if rb.shape[-1] == 3 else rb))))
    return out


def test_started_in_the_plane_equals_the_planar_bdf2_run():
    # issue 13: started in the yz-plane the 3D model is the planar one (asked: ≤ 1e-10 relative over
    # 1000 steps). 1000 steps of the default Δt = 0.025, N = 31, μ̄ = 800 (the transient and the
    # growing oscillation, |Ω| up to 8e-3). The 3D run differs from the planar one by round-off
    # amplified through the coupled solve; the yardstick is the planar run's own response to a
    # one-ulp change of θ₀. Measured (3D vs planar / planar vs planar + 1 ulp), relative to the
    # largest value: Ω 2.5e-10 / 5.8e-10, U 2.2e-9 / 2.5e-9, x_p 4.0e-10 / 4.5e-10, P 3.8e-12 / 9e-12;
    # absolute: θ 4e-12 / 1e-11, r 3.7e-12 / 6e-12. So 1e-10 is below the planar scheme's own
    # round-off floor for Ω, U and x_p (small results of cancelling O(1) terms). Tolerances: ≤ 2× the
    # one-ulp response for every quantity, and ≤ 1e-10 for P, θ and r. Out-of-plane exactly 0.
    p = P3.replace(motion="planar")
    nm = Numerics(n=31, t_end=25.0, eps_P=0.05, theta0=0.2, save_every=0.025)
    assert nm.n_steps == 1000 and nm.dt == 0.025 and nm.scheme == "bdf2"
    a = simulate(p, nm).dataset
    ulp = simulate(p, nm.replace(theta0=math.nextafter(0.2, 1.0))).dataset
    b = simulate(P3, nm).dataset
    assert (a.attrs["model"], b.attrs["model"], b.attrs["scheme"]) == ("full", "full3d", "bdf2")
    d3, d1 = _differences(a, b), _differences(a, ulp)
    for k in d3:
        assert d3[k] <= 2.0 * d1[k] + 1e-15, (k, d3[k], d1[k])
    for k in ("P", "theta", "r"):
        assert d3[k] <= 1e-10, (k, d3[k])
    assert np.max(np.abs(a["omega"].values)) > 5e-3  # a moving state, not the rest state
    for k in ("omega_y", "omega_z", "x_p", "U_x", "P_N", "P_x", "e_p_x"):
        assert np.all(b[k].values == 0.0), k
    assert np.all(b["r"].values[:, :, 0] == 0.0)


def test_lone_sphere_in_the_plane_equals_the_planar_lone_sphere():
    # the planar lone sphere with scheme bdf2 (numerics/particle.py) and the 3D one started in the
    # plane: measured 3e-14 relative over 1000 steps; tolerance 1e-12
    p = Params(E=1.5, mu=635.0, alpha=0.3, filament=False)
    nm = Numerics(t_end=25.0, eps_P=0.1, theta0=0.2, save_every=0.025)
    a = simulate(p, nm).dataset
    b = simulate(p.replace(motion="3d"), nm).dataset
    for k in ("omega", "P_Q", "P_3"):
        rel = np.max(np.abs(a[k].values - b[k].values)) / np.max(np.abs(a[k].values))
        assert rel < 1e-12, (k, rel)
    assert np.all(b["omega_y"].values == 0.0) and np.all(b["P_N"].values == 0.0)


# ---- order and limit ----------------------------------------------------------------------------------
def test_second_order_in_dt_out_of_the_plane():
    # generic 3D start (tilt 0.3, φ₀ = 0.4, ε_P = ε_out = 0.1), μ̄ = 800, N = 21, to t = 2; error of
    # (Ω, P, r, U) at t = 2 against Δt = 1.25e-3. Measured slope 2.04 (errors 1.0e-3 … 1.5e-5 for
    # Δt = 0.04 … 0.005); BDF2 is order 2: slope within 0.15 of 2.
    dts = np.array([0.04, 0.02, 0.01, 0.005])
    ref = _final(P3, 1.25e-3)
    err = np.array([np.max(np.abs(_final(P3, dt) - ref)) for dt in dts])
    slope = np.polyfit(np.log(dts), np.log(err), 1)[0]
    assert abs(slope - 2.0) < 0.15, (slope, err)


@pytest.mark.parametrize("clamp", [{}, dict(clamp_angle=0.4, clamp_tangent_angle=0.2, axial_drag=True)],
                         ids=["radial", "offset+axial-drag"])
def test_same_limit_as_the_paper_scheme_in_3d(clamp):
    # both schemes discretise the same semi-discrete system (same N, stencils, clamp, balances): their
    # Richardson limits agree. bdf2 at Δt = 0.01, 5e-3 (order 2), paper at 1e-3, 5e-4 (order 1), t = 2,
    # N = 21, generic 3D start. Measured: limits 2.9e-7 apart (both clamps) while the bdf2 run at
    # 5e-3 is 1.6e-5 from its limit; tolerance 2e-6 (the paper limit's own O(Δt²) remainder).
    p = P3.replace(**clamp)
    b1, b2 = _final(p, 0.01), _final(p, 5e-3)
    p1, p2 = _final(p, 1e-3, "paper"), _final(p, 5e-4, "paper")
    lim_b, lim_p = (4.0 * b2 - b1) / 3.0, 2.0 * p2 - p1
    assert np.max(np.abs(lim_b - lim_p)) < 2e-6
    assert np.max(np.abs(b2 - lim_b)) > 5e-6  # the comparison resolves the scheme's own error


def test_lone_sphere_spins_at_the_quincke_rate_second_order():
    # eq. non_omega_QR: the lone sphere in 3D, from a generic dipole perturbation, spins at
    # |Ω| = κ√(Ē² − 1) = 0.787 (Ē = 1.5) about an axis ⊥ E. At t = 100 (settled), measured relative
    # errors 3.2e-4, 6.5e-5, 1.5e-5 at Δt = 0.1, 0.05, 0.025 (the default): order 2.2; tolerances
    # 3e-5 at the default Δt and a fitted order > 1.8.
    p = Params(E=1.5, mu=635.0, alpha=0.3, filament=False, motion="3d")
    assert p.quincke_rate == pytest.approx(0.787, abs=5e-4)
    errs = []
    for dt in (0.1, 0.05, 0.025):
        r = simulate(p, Numerics(dt=dt, t_end=100.0, save_every=0.1, eps_P=0.1, eps_P_out=0.1, phi0=0.4))
        assert r.summary()["regime"] == "spinning"
        om = r.state.omega
        errs.append(abs(np.linalg.norm(om) / p.quincke_rate - 1.0))
        assert abs(om[2]) < 1e-12 * np.linalg.norm(om)  # axis ⊥ E = e_z
        assert abs(om[0]) > 0.1 * np.linalg.norm(om)  # a generic axis, not the planar e_x
    assert errs[-1] < 3e-5, errs
    assert np.polyfit(np.log([0.1, 0.05, 0.025]), np.log(errs), 1)[0] > 1.8, errs


# ---- symmetry, resume, diagnostics ------------------------------------------------------------------
def test_rotating_the_start_about_the_field_axis_rotates_the_solution():
    # the problem is symmetric under rotations about E = Ē e_z, and so is the scheme: phi0 = 0.7
    # gives the phi0 = 0 solution rotated by 0.7 about e_z, to round-off (400 steps of Δt = 0.025,
    # N = 21). Measured, relative to each vector's largest entry: r 3.1e-13, P and history 5.7e-13,
    # x_p 3.0e-11, Ω 5.7e-11, U 7.7e-10, T 4.1e-8 (U ~ 4e-4 and T ~ 1e-3 are small results of
    # cancelling O(1) terms, as in the planar one-ulp experiment above); tolerances ~10× these.
    nm = Numerics(n=21, t_end=10.0, eps_P=0.05, eps_P_out=0.05, theta0=0.3)
    ang = 0.7
    a, b = make_stepper(P3, nm), make_stepper(P3, nm.replace(phi0=ang))
    sa, _ = a.advance(a.initial_state(), 400)
    sb, _ = b.advance(b.initial_state(), 400)
    ra = sa.rotated([0.0, 0.0, 1.0], ang)
    tol = {"r": 2e-12, "P": 1e-11, "history": 1e-11, "x_p": 4e-10, "omega": 1e-9, "U": 1e-8, "tension": 4e-7}
    for name, rel in tol.items():
        x, y = getattr(ra, name), getattr(sb, name)
        assert np.max(np.abs(x - y)) <= rel * np.max(np.abs(x)), name
    assert abs(abs(q3.quat_mul(ra.q, q3.quat_conj(sb.q))[0]) - 1.0) < 1e-13
    assert np.linalg.norm(sa.omega[:2]) > 1e-3 and abs(sa.omega[1]) > 1e-4  # a generic, 3D state


def test_resume_bit_for_bit(tmp_path):
    # the state carries r^{k−1}, x_p^{k−1}, P_b^{k−1} (State3D.history) and q^{k−1}; the checkpoint
    # stores them, so 0 → 2 equals 0 → 1, resume, → 2 exactly (the history too)
    nm = Numerics(n=21, t_end=2.0, save_every=0.1, shape_every=0.5, **GENERIC)
    full = simulate(P3, nm, out=tmp_path / "full.nc")
    simulate(P3, nm.replace(t_end=1.0), out=tmp_path / "half.nc")
    resumed = resume(tmp_path / "half.nc", t_end=2.0)
    assert full.state.history is not None and full.state.history.size == 3 * 21 + 6
    for name in ("q", "q_prev", "q_check", "P", "omega", "x_p", "U", "r", "tension", "history"):
        np.testing.assert_array_equal(getattr(full.state, name), getattr(resumed.state, name), err_msg=name)
    a, b = open_run(tmp_path / "full.nc"), open_run(tmp_path / "half.nc")
    assert a.attrs["scheme"] == "bdf2"
    for k in a.data_vars:
        np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)
    # the lone sphere keeps P_b^{k−1}
    p = P3.replace(filament=False)
    full = simulate(p, nm, out=tmp_path / "pf.nc")
    simulate(p, nm.replace(t_end=1.0), out=tmp_path / "ph.nc")
    resumed = resume(tmp_path / "ph.nc", t_end=2.0)
    for name in ("q", "q_prev", "P", "omega", "history"):
        np.testing.assert_array_equal(getattr(full.state, name), getattr(resumed.state, name), err_msg=name)


def test_advance_equals_steps_bit_for_bit():
    s = make_stepper(P3, Numerics(n=21, t_end=1.0, **GENERIC))
    st = s.initial_state()
    one = st
    for _ in range(7):
        one = s.step(one)
    many, done = s.advance(st, 7)
    assert done == 7 and many.step == 7
    for name in ("q", "q_prev", "q_check", "P", "omega", "x_p", "U", "r", "tension", "history"):
        np.testing.assert_array_equal(getattr(one, name), getattr(many, name), err_msg=name)


def test_a_step_depends_on_its_state_only():
    # the kernel clears only the entries of its band storage that the previous elimination left
    # non-zero (its row extents; numerics/_three_d_bdf2_kernels.py): a step from a state gives the same
    # numbers, bit for bit, from a fresh stepper, after other steps, and after a step that blew up
    nm = Numerics(n=21, t_end=1.0, **GENERIC)
    s = make_stepper(P3, nm)
    st0, _ = s.advance(s.initial_state(), 5)
    fresh = make_stepper(P3, nm)
    fresh._M[:] = 0.0
    fresh._ext[:] = -1
    ref = fresh.step(st0)
    s.advance(st0, 30)
    again = s.step(st0)
    bad = st0.copy()
    bad.r[3, 1] = np.nan
    assert not np.isfinite(s.step(bad).omega).all()
    after_blow_up = s.step(st0)
    for st in (again, after_blow_up):
        for name in ("omega", "P", "U", "r", "tension", "q"):
            np.testing.assert_array_equal(getattr(st, name), getattr(ref, name), err_msg=name)


def test_torque_balance_and_inextensibility():
    # as for the paper scheme in 3D (tests/test_three_d.py): the discrete torque balance, taken at the
    # extrapolated orientation q* with T₀^{k+1}, holds to solver precision (1e-9 of the largest torque)
    # and max | |r_s| − 1 | < 1e-3 at N = 21 (measured 2.7e-5, the paper scheme's 2.6e-5); no twist.
    # With the off-centre clamp the object spins up (|Ω| = 0.34 at t = 10) and the bent filament's
    # error at N = 21 is a property of the grid, not of Δt: 1.22e-3 here at Δt = 0.025 … 5e-3, the
    # paper scheme's 1.24e-3 / 1.23e-3 at Δt = 5e-3 / 1e-3; tolerance 1.5e-3 for that case.
    p = Params(E=1.5, mu=800.0, alpha=0.3, motion="3d")
    offset = dict(clamp_angle=0.4, clamp_tangent_angle=0.2, axial_drag=True)
    for clamp, inext in (({}, 1e-3), (offset, 1.5e-3)):
        s = make_stepper(p.replace(**clamp), Numerics(n=21, t_end=10.0, eps_P=0.05, eps_P_out=0.05,
                                                      theta0=0.5))
        st = s.initial_state()
        for _ in range(100):
            st, _ = s.advance(st, 4)
            d = s.diagnostics(st)
            scale = max(np.max(np.abs(d[k])) for k in ("torque_elastic", "torque_electric", "torque_hydro"))
            assert d["torque_residual"] <= 1e-9 * scale
            assert d["inextensibility_error"] < inext
        assert np.max(np.abs(d["torque_elastic"])) > 1e-6  # the filament is bent and loaded
        if not clamp:  # no twist: with the radial clamp the elastic torque has no component along e_p
            e_p = q3.orientation(st.q_check)
            assert abs(d["torque_elastic"] @ e_p) <= 1e-12 * np.linalg.norm(d["torque_elastic"])


# ---- the default Δt in 3D -----------------------------------------------------------------------------
@pytest.mark.slow
def test_default_dt_keeps_the_growth_rate_of_the_3d_stationary_state():
    # issue 12's accuracy target for the default Δt (σ_r at Ē = 1.5, μ̄ = 635 within 0.5 % of its
    # converged value; numerics/registry.py), here for the 3D stationary state (θ₀ = 0) from a generic
    # 3D perturbation (ε_P = ε_out = 1e-3, φ₀ = 0.3), N = 41, measured as benchmarks/work_precision.py
    # does (least-squares slope of log|peaks| of Ω_x, and of Ω_y, for 50 <= t <= 400). Converged value:
    # Richardson extrapolation (order 2) of Δt = 0.01 and 5e-3. Measured: σ_r = 0.0036766 at the
    # default Δt = 0.025 against 0.0036920, −0.42 % (the planar bdf2 run at the same N and Δt:
    # 0.0036766 as well — the out-of-plane Hopf pair is the in-plane one rotated about E); period
    # 18.7134 against 18.7063, +0.04 %. Tolerances: 0.5 % (the target) and 0.2 %.
    from elastoquincke.analysis.signals import local_peaks

    def rate_and_period(t, x):
        pk = local_peaks(t, x, kind="abs")
        sel = (pk.t >= 50.0) & (pk.t <= 400.0)
        tp, vp = pk.t[sel], pk.value[sel]
        assert tp.size > 30
        return np.polyfit(tp, np.log(np.abs(vp)), 1)[0], 2.0 * np.polyfit(np.arange(tp.size), tp, 1)[0]

    p = Params(E=1.5, mu=635.0, alpha=0.3, motion="3d")
    res = {}
    for dt in (None, 0.01, 0.005):
        ds = simulate(p, Numerics(n=41, dt=dt, t_end=420.0, eps_P=1e-3, eps_P_out=1e-3, phi0=0.3)).dataset
        t = ds["t"].values
        res[dt] = [rate_and_period(t, ds[k].values) for k in ("omega", "omega_y")]
    for i in range(2):  # Ω_x, Ω_y
        ref = (4.0 * np.array(res[0.005][i]) - np.array(res[0.01][i])) / 3.0
        sigma, period = res[None][i]
        assert abs(sigma / ref[0] - 1.0) < 5e-3, (sigma, ref)
        assert abs(period / ref[1] - 1.0) < 2e-3, (period, ref)
