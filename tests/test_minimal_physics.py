"""Two-rod minimal model (paper §5): the printed velocity equations against the dimensional model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from elastoquincke.params import Params
from elastoquincke.physics import minimal as phys
from elastoquincke.physics import quincke


@pytest.fixture
def params():
    return Params(E=1.5, mu=3000.0, alpha=0.3)


def _random_states(n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-3, 3, (n, 2)), rng.normal(0, 80, (n, 2))


@pytest.mark.parametrize("alpha,mu", [(0.3, 3000.0), (0.1, 50.0), (0.8, 1e5)])
def test_printed_velocity_equations_equal_rft_construction(alpha, mu):
    # eq. non_model_vel (as printed) vs the 4x4 system built from local RFT (eq. local) integrated
    # along both rods + eqs. torque_rod2, torque_linker, linker_force: same (Ω, Ω₁, U_y, U_z) to
    # round-off (rel. 1e-11) -> the printed equations have no typo.
    p = Params(E=1.5, mu=mu, alpha=alpha)
    angles, dip = _random_states(20)
    for (th, th1), (pq, p3) in zip(angles, dip):
        v1 = phys.velocities(th, th1, pq, p3, p)
        M, r = phys.resistive_force_system(th, th1, pq, p3, p)
        v2 = np.linalg.solve(M, r)
        assert np.allclose(v1, v2, rtol=1e-11, atol=1e-13 * np.abs(v2).max())


def _printed_forces(th, th1, Om, Om1, Uy, Uz, A, ell):
    """F₁^hydro, Γ₁^hydro|P, F₂^hydro, Γ₂^hydro|J₁ of §5 with 2πμ/c = 1 (so (μ̆/c)/4 per 2πμℓ/c)."""
    ct, st = math.cos(th), math.sin(th)
    ph = th + th1
    F1 = ell * np.array(
        [
            2 * Om * (2 * A + ell) * ct + Uy * math.cos(2 * th) + 3 * Uy + Uz * math.sin(2 * th),
            2 * Om * (2 * A + ell) * st + Uy * math.sin(2 * th) - Uz * math.cos(2 * th) + 3 * Uz,
        ]
    )
    G1 = (2 * ell / 3) * (
        2 * Om * (3 * A**2 + 3 * A * ell + ell**2) + 3 * Uy * (2 * A + ell) * ct + 3 * Uz * (2 * A + ell) * st
    )
    F2 = ell * np.array(
        [
            Om * (A + ell) * math.cos(th + 2 * th1)
            + 3 * Om * (A + ell) * ct
            + 2 * ell * (Om + Om1) * math.cos(ph)
            + Uy * math.cos(2 * ph)
            + 3 * Uy
            + Uz * math.sin(2 * ph),
            Om * (A + ell) * math.sin(th + 2 * th1)
            + 3 * Om * (A + ell) * st
            + 2 * ell * (Om + Om1) * math.sin(ph)
            + Uy * math.sin(2 * ph)
            - Uz * math.cos(2 * ph)
            + 3 * Uz,
        ]
    )
    G2 = (2 * ell**2 / 3) * (
        3 * Om * (A + ell) * math.cos(th1)
        + 2 * ell * (Om + Om1)
        + 3 * Uy * math.cos(ph)
        + 3 * Uz * math.sin(ph)
    )
    return F1, G1, F2, G2


def test_printed_rod_forces_and_torques_equal_quadrature():
    # §5: the four printed hydrodynamic force/torque expressions vs Gauss-Legendre quadrature of
    # f = (8πμ/c)(I - tt/2)·u along the rods (exact for these polynomials): agree to 1e-12.
    rng = np.random.default_rng(3)
    for _ in range(20):
        th, th1 = rng.uniform(-3, 3, 2)
        Om, Om1, Uy, Uz = rng.normal(size=4)
        alpha = rng.uniform(0.05, 1.0)
        got = phys.rod_forces_torques(th, th1, Om, Om1, Uy, Uz, alpha)  # in units of 8πμ/c
        want = _printed_forces(th, th1, Om, Om1, Uy, Uz, alpha, 0.5)  # in units of 2πμ/c
        for g, w in zip(got, want):  # 8πμ/c = 4 × (2πμ/c)
            assert np.allclose(4 * np.asarray(g), np.asarray(w), rtol=1e-12, atol=1e-12)


def test_batch_equals_single(params):
    angles, dip = _random_states(30, seed=1)
    V = phys.velocities_batch(angles[:, 0], angles[:, 1], dip[:, 0], dip[:, 1], params)
    for k in range(30):
        v = phys.velocities(angles[k, 0], angles[k, 1], dip[k, 0], dip[k, 1], params)
        assert np.allclose(V[k], v, rtol=1e-12, atol=1e-15)


def test_rotational_invariance_of_the_mechanics(params):
    # Ω and Ω₁ depend on θ only through the electric torque Ē(P_Q cos θ − P_3 sin θ) = Ē P_y (lab
    # frame): rotating the body with the lab dipole fixed leaves them unchanged (basis of reduced_rhs).
    th1, Py, Pz = -0.7, 12.0, -60.0
    ref = phys.velocities(0.0, th1, Py, Pz, params)
    for th in (0.3, 1.7, -2.5):
        pq, p3 = phys.lab_to_body(th, Py, Pz)
        v = phys.velocities(th, th1, pq, p3, params)
        assert np.allclose(v[:2], ref[:2], rtol=1e-12)
        # the velocity U rotates with the body
        c, s = math.cos(th), math.sin(th)
        assert np.allclose(v[2:], [c * ref[2] - s * ref[3], s * ref[2] + c * ref[3]], rtol=1e-10, atol=1e-15)


def test_reduced_system_matches_full_rhs(params):
    th, th1, pq, p3 = 0.9, -0.4, 5.0, -70.0
    y = np.array([th, th1, pq, p3, 0.0, 0.0])
    f = phys.rhs(0.0, y, params)
    Py, Pz = phys.body_to_lab(th, pq, p3)
    z = phys.reduced_rhs(0.0, np.array([th1, Py, Pz]), params)
    # d/dt of the lab dipole from the body-frame rates: P_lab = R(θ) P_body
    dPy, dPz = phys.body_to_lab(th, f[2], f[3])
    Om = f[0]
    dPy += Om * (-pq * math.sin(th) - p3 * math.cos(th))
    dPz += Om * (pq * math.cos(th) - p3 * math.sin(th))
    assert np.allclose(z, [f[1], dPy, dPz], rtol=1e-12)


def test_torques_balance_and_dipole(params):
    # eq. torque_linker: electric + sphere drag + torque of rod 1 = 0 (by construction, checked here);
    # dipole rates = eq. non_P_model; initial dipole = the full model's (eq. bp_perturb).
    th, Om, pq, p3 = 0.4, 0.05, 3.0, -80.0
    tq = phys.torques(th, Om, pq, p3, params)
    assert abs(sum(float(v) for v in tq.values())) < 1e-12
    assert tq["torque_hydro"] == pytest.approx(-params.eta * Om)
    dq, d3 = phys.dipole_rates(th, pq, p3, params)
    k, eta, E = params.kappa, params.eta, params.E
    assert dq == pytest.approx(-k * (pq + k * eta * E * math.sin(th)))
    assert d3 == pytest.approx(-k * (p3 + k * eta * E * math.cos(th)))
    assert phys.initial_dipole(params, 0.2, 1e-3) == quincke.initial_dipole(params, 0.2, 1e-3)
    # §5.1 initial values (eps_P = 0): η̄κ²Ē sinθ/(κ − (R−1)/(S−1)), same with cosθ
    amp = eta * k**2 * E / (k - (params.R - 1) / (params.S - 1))
    assert phys.initial_dipole(params, 0.2, 0.0) == pytest.approx((amp * math.sin(0.2), amp * math.cos(0.2)))


def test_stationary_state_is_an_equilibrium(params):
    for th in (0.0, 0.8):
        pq, p3 = phys.steady_dipole(th, params)
        f = phys.rhs(0.0, np.array([th, 0.0, pq, p3, 1.0, 2.0]), params)
        assert np.max(np.abs(f)) < 1e-12


def test_jacobian_structure(params):
    y = np.array([0.3, -0.2, 4.0, -70.0, 5.0, -1.0])
    J = phys.rhs_jacobian(0.0, y, params)
    assert np.all(J[:, 4:] == 0)
    h = 1e-6
    e = np.zeros(6)
    e[1] = h
    fd = (phys.rhs(0, y + e, params) - phys.rhs(0, y - e, params)) / (2 * h)
    assert np.allclose(J[:, 1], fd, rtol=1e-6, atol=1e-9)
