"""Steady spinning as a relative equilibrium (stability.spinning) and the step map's own version
(stability.periodic.discrete_spinning), checked against the simulator."""

from __future__ import annotations

import math

import numpy as np
import pytest

from elastoquincke.params import Params
from elastoquincke.stability import periodic, spinning
from reference import SPINNING_FOLD_MU_N31

N = 41
P2000 = Params(E=1.5, mu=2000.0, alpha=0.3)


@pytest.fixture(scope="module")
def spin():
    return spinning.solve_spinning(P2000, N)


def _z(st):
    d = st.dae
    q = st.q
    return np.concatenate([q[: 2 * st.n], [q[d.index[k]] for k in ("P_y", "P_z", "omega", "u_y", "u_z")]])


def test_spinning_state_solves_the_corotating_dae(spin):
    dae = spin.dae
    # Newton converged: residual at the round-off floor of the 1/h^2 tension rows (T ~ 1e2)
    assert np.max(np.abs(dae.residual(spin.q))) < 1e-7
    assert spin.omega == pytest.approx(0.45721, abs=2e-5)  # N = 41 (N = 201: 0.53966, docs/stability.md)
    assert spin.stable  # leading eigenvalue -0.336 +- 0.515i at N = 41
    # dipole fixed in the lab frame at the Quincke value for this Omega (eqs. non-PQ/non-P3, lab frame)
    Py, Pz = spinning.quincke_dipole(P2000, spin.omega)
    assert spin.q[dae.index["P_y"]] == pytest.approx(Py, rel=1e-9)
    assert spin.q[dae.index["P_z"]] == pytest.approx(Pz, rel=1e-9)
    # mirror image y -> -y spins the other way and is a solution too
    assert np.max(np.abs(dae.residual(dae.reflect(spin.q)))) < 1e-7


def test_discrete_spinning_converges_to_the_relative_equilibrium(spin):
    """The simulator's spinning state (fixed point of the reduced step) tends to the DAE's at first
    order in dt (backward Euler): Omega(dt) - Omega = C dt, measured C = -0.080."""
    z0 = _z(spin)
    om = {dt: periodic.discrete_spinning(P2000, N, z0, dt).omega for dt in (4e-3, 2e-3)}
    e1, e2 = om[4e-3] - spin.omega, om[2e-3] - spin.omega
    assert e1 / e2 == pytest.approx(2.0, rel=0.02)  # first order
    assert abs(2 * om[2e-3] - om[4e-3] - spin.omega) < 2e-6  # Richardson: O(dt^2) remainder (7e-7 measured)
    assert abs(e1) / spin.omega < 1e-3  # dt = 4e-3: 0.07 % (dt = 5e-3, N = 201: 0.19 % against 0.5386)


def test_simulation_converges_to_the_discrete_spinning_state(spin):
    dt = 4e-3
    ds = periodic.discrete_spinning(P2000, N, _z(spin), dt)
    assert ds.stable
    stp = periodic.make_fast_stepper(P2000, N, dt)
    st = spin.lab_state(theta=0.3, x_p=(0.1, -0.2), dt=dt)
    st.P_Q *= 1.01  # perturb the dipole by 1 %
    for _ in range(int(30 / dt)):
        st = stp.step(st)
    # decays like exp(-0.335 t): after t = 30 the simulated Omega is the fixed point's to ~1e-6
    assert st.omega == pytest.approx(ds.omega, rel=1e-5)
    assert st.omega == pytest.approx(spin.omega, rel=1e-3)  # and the DAE's within the dt error


def test_spinning_branch_folds_with_a_zero_eigenvalue():
    start = spinning.solve_spinning(Params(E=1.5, mu=1500.0, alpha=0.3), 31)
    br = spinning.spinning_branch(start, 500.0, 3000.0, direction=-1, max_steps=40, ds=0.1)
    folds = [p for p in br.special if p.kind == "fold"]
    assert len(folds) == 1
    f = folds[0]
    # saddle-node: a real eigenvalue through zero at the fold (located by Brent on d mu/ds: |sigma| < 1e-6)
    assert abs(f.info["eig"][0]) < 1e-6
    # N = 31 (CLI run, docs/stability.md)
    assert f.info["mu"] == pytest.approx(SPINNING_FOLD_MU_N31, rel=1e-4)
    # beyond the fold the branch is unstable (one real positive eigenvalue)
    after = [p for p in br.points if p.tangent[-1] > 0 and p.info["mu"] > 1.05 * f.info["mu"]]
    assert after and all(p.info["eig"][0].real > 0 and p.info["eig"][0].imag == 0 for p in after)


def test_minimal_model_tools_against_appendix_d():
    from elastoquincke.stability import minimal as mn
    from elastoquincke.theory import minimal_lsa

    p = Params(E=1.5, mu=3000.0, alpha=0.3)
    ev = mn.stationary_eigenvalues(p)
    closed = minimal_lsa.growth_rates(p, "closed")
    # numerical 3x3 Jacobian of the reduced system vs corrected eq. sigma_linker (FD error 1e-9)
    assert ev[0] == pytest.approx(closed[0], abs=1e-8)
    assert ev[-1] == pytest.approx(-p.kappa, abs=1e-8)  # the decoupled dipole mode
    # Hopf point: Appendix D / §5.3 gives 2513; closed form 2514.2685
    assert mn.critical_mu1(1.5, 0.3) == pytest.approx(minimal_lsa.critical_mu1(1.5, 0.3), rel=1e-9)
    # fold of the spinning branch from our pseudo-arclength code vs the closed-form parametrisation
    br = mn.spinning_branch(1.5, 0.3, 2e4, 500.0, 1e5)
    folds = [s for s in br.special if s.kind == "fold"]
    ref = minimal_lsa.spinning_fold(1.5, 0.3)
    assert folds[0].info["mu"] == pytest.approx(ref.mu, rel=1e-9)
    assert folds[0].info["omega"] == pytest.approx(ref.Omega, rel=1e-6)


def test_minimal_model_limit_cycle_against_integration():
    from scipy.integrate import solve_ivp

    from elastoquincke.stability import minimal as mn

    p = Params(E=1.5, mu=2900.0, alpha=0.3)
    z = mn.stationary_point(p) + np.array([0.01, 0.5, 0.0])
    sol = solve_ivp(lambda t, y: mn._f(y, p), (0, 2500), z, method="DOP853", rtol=1e-10, atol=1e-12,
                    dense_output=True)
    tt = np.linspace(2000, 2500, 40001)
    Y = sol.sol(tt)
    up = np.flatnonzero((Y[1, :-1] < 0) & (Y[1, 1:] >= 0))
    T_sim = float(np.mean(np.diff(tt[up])))
    orb = mn.shoot(p, Y[:, up[0]], T_sim * 1.01)
    # period from crossings of a long integration (time grid 0.0125, averaged over cycles): 1e-4
    assert orb.period == pytest.approx(T_sim, rel=1e-4)
    assert orb.stable
    assert math.isclose(abs(orb.multipliers[np.argmin(abs(orb.multipliers - 1))]), 1.0, rel_tol=1e-5)
