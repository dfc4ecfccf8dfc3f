"""The paper's scheme with RPY hydrodynamic interactions (numerics/hydro_stepper.py, issue 14)."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from elastoquincke.numerics.hydro_stepper import HydroPaperStepper, trapezoid_weights
from elastoquincke.numerics.paper_numpy import PaperStepper
from elastoquincke.numerics.registry import make_stepper, model_of
from elastoquincke.numerics.state import State
from elastoquincke.params import Numerics, ParameterError, Params
from elastoquincke.physics.hydro import rod_drag_factor

PAPER = dict(E=1.5, alpha=0.3)  # Fig. 3 of the paper (Ē = 1.5, α = 0.3)


def _run(stepper, steps):
    st = stepper.initial_state()
    for _ in range(steps):
        st = stepper.step(st)
    return st


def test_local_limit_reproduces_the_paper_stepper():
    # With filament="local", coupling=False every interaction term is zero: the same linear system as
    # PaperStepper, solved dense instead of banded, so the trajectory agrees to round-off (observed
    # 7e-13 after 200 steps; 1e-10 allows for the different pivoting) over 150 steps at the paper's Δt.
    p = Params(mu=825.0, hydrodynamics="rpy", **PAPER)
    nm = Numerics(n=51, dt=5e-3, scheme="paper")
    ref = _run(PaperStepper(p, nm), 150)
    got = _run(HydroPaperStepper(p, nm, filament="local", coupling=False), 150)
    assert np.max(np.abs(got.r - ref.r)) < 1e-10
    assert abs(got.theta - ref.theta) < 1e-12
    assert abs(got.omega - ref.omega) < 1e-10
    assert np.max(np.abs(got.U - ref.U)) < 1e-10
    # T comes from fourth derivatives of r: round-off of r times 1/h⁴ ≈ 6e6 (observed 5e-10)
    assert np.max(np.abs(got.tension - ref.tension)) < 1e-8


@pytest.mark.parametrize("n", [21, 51])
def test_compiled_interaction_terms_match_the_numpy_reference(n):
    # The step adds the filament's self-interaction with a numba kernel that never forms the grand
    # mobility (pairwise RPY blocks on the banded f, each pair once) and the coupling from O(N) rows of
    # 𝓜; the NumPy reference (compiled=False) forms 𝓜 and multiplies. Same matrix to round-off
    # (observed ≤ 3e-16 of max |a|; bound 1e-14), for each combination of terms, at a bent state.
    p = Params(mu=635.0, hydrodynamics="rpy", **PAPER)
    nm = Numerics(n=n, dt=5e-3, scheme="paper")
    st = _run(PaperStepper(p, nm), 60)
    for filament, coupling in (("rpy", True), ("rpy", False), ("local", True)):
        s = HydroPaperStepper(p, nm, filament=filament, coupling=coupling)
        tension = s.solve_tension(st)
        a0 = s.dense_matrix(s.assemble(st, tension)[0])
        got, ref = a0.copy(), a0.copy()
        s.add_interactions(got, st, tension, compiled=True)
        s.add_interactions(ref, st, tension, compiled=False)
        assert np.max(np.abs(ref - a0)) > 1e-3 * np.max(np.abs(a0))  # the terms are there
        assert np.max(np.abs(got - ref)) < 1e-14 * np.max(np.abs(ref))
    # the pieces the fast path uses, against their definitions
    s = HydroPaperStepper(p, nm)
    mg = s.mobility(st)
    rows = s.sphere_mobility_rows(st)
    assert np.max(np.abs(rows - mg[np.r_[s._sp, s._rx]][:, s._ft])) < 1e-15 * np.abs(mg).max()
    assert np.max(np.abs(rows - mg[np.ix_(s._ft, np.r_[s._sp, s._rx])].T)) < 1e-15 * np.abs(mg).max()
    tension = s.solve_tension(st)
    g = s.grid
    ts = g.d1.apply(tension)
    dense = (ts[:, None] * g.d1.matrix().toarray() + tension[:, None] * g.d2.matrix().toarray()
             - g.d4.matrix().toarray())
    assert np.array_equal(s.force_density(tension).toarray(), dense)


@pytest.mark.parametrize("filament, coupling", [("rpy", False), ("local", True), ("rpy", True)])
def test_each_interaction_changes_the_motion(filament, coupling):
    # Each term is switched on by its flag: after 100 steps the shape differs from the local model by
    # far more than round-off (observed 4e-6 to 8e-6 at N = 51 after 200 steps; bound 1e-7).
    p = Params(mu=825.0, hydrodynamics="rpy", **PAPER)
    nm = Numerics(n=51, dt=5e-3, scheme="paper")
    ref = _run(PaperStepper(p, nm), 100)
    got = _run(HydroPaperStepper(p, nm, filament=filament, coupling=coupling), 100)
    assert np.max(np.abs(got.r - ref.r)) > 1e-7


def _bent_state(n, alpha=0.3):
    """A bent shape with r_s(0) = -e_z (θ = 0), y_ss(1) = y_sss(1) = 0, and a tension with T(1) = 0."""
    s = np.linspace(0.0, 1.0, n)
    y = 0.3 * (s**2 / 2 - s**3 / 3 + s**4 / 12)
    r = np.stack([y, -(alpha + s)], 1)
    st = State(t=0.0, step=0, theta=0.0, theta_prev=0.0, P_Q=0.0, P_3=0.0, r=r,
               tension=np.zeros(n))
    return st, 2.0 * (1.0 - s**2)


@pytest.mark.parametrize("which", ["force", "torque"])
def test_sphere_loads_balance_the_filament_forces(which):
    # The coupling uses F_p, T_p (the sphere's force and torque on the fluid, from the paper's rows)
    # and the blob forces w_j f_j. For any shape, ∫ f ds = −n(0) = −F_p (f = n_s, n = T r_s − r_sss,
    # n(1) = 0) and ∫ (r − x_p) × f ds = −T_p^elastic (integration by parts): the continuum identities
    # that fix the signs of the coupling. Discretely they hold to O(h²) (second-order stencils,
    # trapezoid rule): the error must fall by ≥ 3 per halving of h (observed ≈ 4).
    errs = []
    for n in (21, 41, 81):
        p = Params(mu=600.0, hydrodynamics="rpy", **PAPER)
        stepper = HydroPaperStepper(p, Numerics(n=n, dt=5e-3, scheme="paper"))
        st, tension = _bent_state(n)
        a = stepper.dense_matrix(stepper.assemble(st, tension)[0])
        f_p, t_p = stepper.sphere_loads(a)
        u = np.zeros(stepper.n_unknowns)
        u[5:] = st.r.ravel()  # P_Q = P_3 = 0: only the elastic torque
        fn = stepper.force_density(tension)
        f = np.stack([fn @ st.r[:, 0], fn @ st.r[:, 1]], 1)
        w = trapezoid_weights(n)
        if which == "force":
            errs.append(np.max(np.abs(f_p @ u + w @ f)))
        else:
            arm = st.r - st.x_p
            errs.append(abs(t_p @ u + w @ (arm[:, 0] * f[:, 1] - arm[:, 1] * f[:, 0])))
    assert errs[0] > errs[1] * 3 > errs[2] * 9, errs


def test_rigid_limit_coupling_matches_the_blob_resistance():
    # Stiff filament (μ̄ = 0.05) above the rigid-rod threshold (Ē = 3, α = 0.3): the sphere + straight
    # filament spins at κ√(Ē²/(1 + F) − 1) (Appendix C's torque balance), 1 + F its force-free rotational
    # resistance. With the sphere–filament coupling on, the stepper's spin rate over the local one must
    # equal the same ratio from the blob model's rigid resistance (physics.hydro.rod_drag_factor,
    # validated against exact results in test_hydro.py): observed 1.5e-4 at N = 21, Δt = 2e-2, t = 40
    # (finite-difference and Δt errors largely cancel in the ratio); bound 1e-3. The coupling's own
    # effect on the ratio is 5.4 %, so a wrong sign or a missing block fails this.
    p = Params(E=3.0, mu=0.05, alpha=0.3, beta_p=10.0, hydrodynamics="rpy")
    nm = Numerics(n=21, dt=2e-2, scheme="paper")
    om = {cp: _run(HydroPaperStepper(p, nm, filament="local", coupling=cp), 2000).omega
          for cp in (False, True)}
    pred = {cp: math.sqrt(p.E**2 / rod_drag_factor(0.3, 0.01, 21, filament="local", coupling=cp) - 1.0)
            for cp in om}
    assert abs(pred[True] / pred[False] - 1.0) > 0.05
    assert (om[True] / om[False]) / (pred[True] / pred[False]) == pytest.approx(1.0, abs=1e-3)


def test_stable_at_the_paper_time_step():
    # Δt = 5e-3, N = 51 (the paper's numerics), μ̄ = 600: below the local μ̄_cri1 = 625.3 (N = 51), above
    # the interacting one, so Ω grows, slowly (σ ≈ 0.033, the same at Δt/2: docs/hydrodynamics.md). A
    # numerical instability would grow at the grid scale within a few steps; instead Ω stays at its
    # initial size (2e-4) over t = 5 and the filament inextensible (observed |r_s| − 1 ≈ 1e-10; the
    # penalty β_p corrects the stretching of the nonlocal velocity).
    p = Params(mu=600.0, hydrodynamics="rpy", **PAPER)
    stepper = make_stepper(p, Numerics(n=51, dt=5e-3, scheme="paper"))
    assert isinstance(stepper, HydroPaperStepper)
    st = _run(stepper, 1000)
    assert abs(st.omega) < 1e-3
    assert stepper.diagnostics(st)["inextensibility_error"] < 1e-7


def test_converges_at_first_order_in_dt():
    # The scheme is backward Euler with the mobility lagged (first order, Appendix A): Ω(t) at
    # Δt = 5e-3, 2.5e-3, 1.25e-3 (μ̄ = 825, N = 21, t ≤ 4, sampled every 0.5) must show successive
    # differences shrinking by ≈ 2 (observed 1.98; bounds 1.7–2.3) and small (observed 1.1e-3 of
    # max |Ω|; bound 5e-3) — what an unstable or inconsistent treatment of the interactions would not.
    p = Params(mu=825.0, hydrodynamics="rpy", **PAPER)
    om = []
    for dt in (5e-3, 2.5e-3, 1.25e-3):
        s = HydroPaperStepper(p, Numerics(n=21, dt=dt, scheme="paper"))
        st, k, out = s.initial_state(), int(round(0.5 / dt)), []
        for i in range(int(round(4.0 / dt))):
            st = s.step(st)
            if (i + 1) % k == 0:
                out.append(st.omega)
        om.append(np.array(out))
    e1, e2 = np.abs(om[0] - om[1]).max(), np.abs(om[1] - om[2]).max()
    assert 1.7 < e1 / e2 < 2.3
    assert e1 < 5e-3 * np.abs(om[2]).max()


def test_params_and_registry():
    assert Params(E=1.5, mu=600.0, alpha=0.3).hydrodynamics == "local"
    with pytest.raises(ParameterError, match=r"hydrodynamics .* must be one of local, rpy, got 'slender'"):
        Params(E=1.5, mu=600.0, alpha=0.3, hydrodynamics="slender")
    p = Params(mu=600.0, hydrodynamics="rpy", **PAPER)
    assert model_of(p) == "full-rpy"
    assert model_of(Params(mu=600.0, **PAPER)) == "full"
    # scheme="bdf2" (the default) has its own interacting stepper (tests/test_hydro_bdf2.py)
    assert type(make_stepper(p, Numerics(n=21))).__name__ == "HydroBDF2Stepper"
    for other in (dict(filament=False),):  # motion="3d": tests/test_hydro_3d.py
        q = Params(mu=600.0, hydrodynamics="rpy", **PAPER, **other)
        with pytest.raises(ParameterError, match="hydrodynamics='rpy' needs filament=True"):
            make_stepper(q, Numerics(n=21, scheme="paper"))


def test_simulate_runs_with_interactions():
    from elastoquincke.simulation import simulate

    res = simulate(Params(mu=600.0, hydrodynamics="rpy", **PAPER),
                   Numerics(n=21, dt=5e-3, t_end=0.1, scheme="paper"))
    assert res.success
    assert res.model == "full" and "r" in res.dataset  # shapes written as for the paper's planar model


def test_sweep_keys_unchanged_by_the_default():
    # Adding the field must not change the key of any existing point (sweep store): it enters a key
    # only when it is not the default, for the full and the minimal model.
    from elastoquincke.sweep.points import _keyed, point_key

    p, nm = Params(mu=600.0, **PAPER), Numerics(n=21)
    assert "hydrodynamics" not in _keyed(p)
    assert _keyed(Params(mu=600.0, hydrodynamics="rpy", **PAPER))["hydrodynamics"] == "rpy"
    assert point_key(p, nm) != point_key(Params(mu=600.0, hydrodynamics="rpy", **PAPER), nm)
    assert point_key(p, nm, model="minimal") != point_key(
        Params(mu=600.0, hydrodynamics="rpy", **PAPER), nm, model="minimal")


def test_cli_rigid_rod_with_interactions():
    from elastoquincke.cli import main
    from elastoquincke.physics.hydro import rod_critical_field
    from elastoquincke.theory import rigid_rod

    r = CliRunner().invoke(main, ["rigid-rod", "--alpha", "0.3", "--hydrodynamics", "rpy", "--blobs", "101",
                                  "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert out["E_cri"] == pytest.approx(rod_critical_field(0.3, 0.01, 101), rel=1e-12)
    assert out["E_cri_local"] == pytest.approx(rigid_rod.critical_field(0.3, 0.01), rel=1e-12)
    assert out["E_cri"] > out["E_cri_local"]  # docs/hydrodynamics.md: +1.9 % at α = 0.3
    r = CliRunner().invoke(main, ["rigid-rod", "--alpha", "0.3", "--E", "2", "--hydrodynamics", "rpy",
                                  "--json"])
    om = json.loads(r.output)["omega"]
    p = Params(E=2.0, mu=1.0, alpha=0.3)
    assert om == pytest.approx(p.kappa * math.sqrt(4.0 / rod_critical_field(0.3, 0.01, 201) ** 2 - 1.0))
    for bad in (["--hydrodynamics", "slender"], ["--hydrodynamics", "rpy", "--blobs", "2"]):
        r = CliRunner().invoke(main, ["rigid-rod", "--alpha", "0.3", *bad])
        assert r.exit_code == 2 and "Traceback" not in r.output
