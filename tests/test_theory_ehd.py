"""Elastohydrodynamic filament model (theory/ehd.py; paper §4.2, eqs. mL, z0_xi, force-torque-full/simple)."""

import numpy as np
import pytest

from elastoquincke.theory import ehd

CASES = [(0.3, 0.3), (0.7, 0.25), (1.25, 0.3), (2.0, 0.8), (3.0, 0.1), (5.0, 0.3), (8.0, -0.2)]


@pytest.mark.parametrize("L, delta", CASES)
def test_printed_coefficients_match_numerical_solve(L, delta):
    # the four printed c_i of §4.2 against the numerical 4x4 solve (rel 1e-10 of max |c|)
    printed = ehd.printed_coefficients(L, delta)
    numeric = ehd.solve_coefficients(L, delta)
    assert np.max(np.abs(printed - numeric)) < 1e-10 * np.max(np.abs(numeric))


@pytest.mark.parametrize("L, delta", [(0.7, 0.3), (2.0, 0.25), (4.0, 0.5)])
def test_h_satisfies_ode_and_bcs(L, delta):
    # linearised eq. fila_pos, mu z_t = c z_ssss with z ~ exp(i sigma_i t): h_ssss = -i L^4 h (eq. mL);
    # checked with a 5-point finite-difference 4th derivative of h(s) (rel 1e-4)
    s = np.linspace(0.2, 0.8, 7)
    d = 5e-3
    h = lambda x: ehd.h_profile(x, L, delta)  # noqa: E731
    h4 = (h(s - 2 * d) - 4 * h(s - d) + 6 * h(s) - 4 * h(s + d) + h(s + 2 * d)) / d**4
    assert np.max(np.abs(h4 + 1j * L**4 * h(s))) < 1e-4 * L**4 * np.max(np.abs(h(s)))
    # BCs of §4.2: h(0) = 1, h_s(0) = 1/delta, h_ss(1) = h_sss(1) = 0 (1e-12)
    assert abs(ehd.h_profile(0.0, L, delta) - 1) < 1e-12
    assert abs(ehd.h_profile(0.0, L, delta, 1) - 1 / delta) < 1e-12 / abs(delta)
    assert abs(ehd.h_profile(1.0, L, delta, 2)) < 1e-12 * L**2
    assert abs(ehd.h_profile(1.0, L, delta, 3)) < 1e-12 * L**3


@pytest.mark.parametrize("L, delta", [(0.4, 0.3), (1.2, 0.3), (2.5, 0.8), (5.0, 0.3)])
def test_full_force_torque_against_bvp_and_finite_differences(L, delta):
    alpha = 0.3
    full = np.array(ehd.force_torque(L, delta, alpha, "full"))
    printed = np.array(ehd.force_torque_printed_full(L, delta, alpha))
    # eq. force-torque-full (with its (1+i) factors) equals F = -z_sss(0), Gamma = z_ss(0) - alpha z_sss(0)
    # from the exact h (rel 1e-10)
    assert np.max(np.abs(printed - full)) < 1e-10 * np.max(np.abs(full))
    # independent: scipy solve_bvp of g'''' = -i L^4 g, g = delta*h (rel 1e-6)
    bvp = np.array(ehd.force_torque_bvp(L, delta, alpha, tol=1e-8))
    assert np.max(np.abs(bvp - full)) < 1e-6 * np.max(np.abs(full))
    # independent: one-sided finite differences of z = delta*h at s = 0 (rel 1e-5)
    ds = 1e-2
    s = ds * np.arange(9)
    z = delta * ehd.h_profile(s, L, delta)
    # 2nd and 3rd derivatives at s=0 from a degree-8 interpolating polynomial through 9 points
    coef = np.polyfit(s, z.real, 8) + 1j * np.polyfit(s, z.imag, 8)
    z2, z3 = 2 * coef[-3], 6 * coef[-4]
    fd = np.array([-z3, z2 - delta * z3, z2 - alpha * z3])
    assert np.max(np.abs(fd - full)) < 1e-5 * np.max(np.abs(full))


def test_conjugated_full_forms_are_wrong():
    # evidence for the (1+i) of eq. force-torque-full: flipping it to (1-i) (as in the leading-order forms)
    # disagrees with the exact h by O(1)
    L, delta, alpha = 3.0, 0.3, 0.3
    full = np.array(ehd.force_torque(L, delta, alpha, "full"))
    lx = ehd.log_xi(L)
    X = lambda q: ehd.xi_power(q, L)  # noqa: E731
    lam = X(2j) + 4 * X(1 + 1j) + X(2 + 2j) + X(2) + 1
    lam1 = -X(2j) - 1j * X(2 + 2j) + X(2) + 1j
    lam2 = (X(2j) - 1) * (X(2) - 1)
    F_conj = lx**2 * ((1 - 1j) * lam1 * delta * lx - 1j * lam2) / lam
    assert abs(F_conj - full[0]) > 0.3 * abs(full[0])


def test_leading_order_is_large_L_limit():
    # eq. force-torque-simple -> eq. force-torque-full as L grows (paper: valid for L >= 3);
    # relative error decreases monotonically and is < 1e-3 at L = 10
    delta, alpha = 0.25, 0.3
    errs = []
    for L in (2.0, 3.0, 5.0, 10.0):
        full = np.array(ehd.force_torque(L, delta, alpha, "full"))
        lo = np.array(ehd.force_torque_leading_order(L, delta, alpha))
        assert np.allclose(lo, ehd.force_torque(L, delta, alpha, "leading-order"), rtol=1e-13)
        errs.append(np.max(np.abs(lo - full) / np.abs(full)))
    assert all(a > b for a, b in zip(errs, errs[1:]))
    assert errs[-1] < 1e-3


def test_rigid_limit_is_rod_drag():
    # L -> 0: the filament is a rigid rod rotating about V; Gamma|_V = -i L^4 [(1+delta)^3 - delta^3]/3
    # per Theta exp(i sigma_i t) (local drag mu z_t / c, eq. local) (rel 1e-6 at L = 0.01)
    L, delta = 0.01, 0.3
    _, GV, _ = ehd.force_torque(L, delta, 0.3, "full")
    assert GV == pytest.approx(-1j * L**4 * ((1 + delta) ** 3 - delta**3) / 3, rel=1e-6)


def test_series_and_exponential_branches_agree():
    # end_response switches from a power series to the scaled exponential solve at L = 1.5 (rel 1e-12)
    Ls = np.array([1.0, 1.4, 1.6, 2.0])
    a = np.array(ehd._series_response(Ls))
    b = np.array(ehd._exponential_response(Ls))
    assert np.max(np.abs(a - b) / np.abs(b)) < 1e-12


def test_no_overflow_at_large_L():
    out = ehd.force_torque(np.array([50.0, 400.0, 2000.0]), 0.3, 0.3, "full")
    assert all(np.all(np.isfinite(v)) for v in out)
    assert np.all(np.isfinite(ehd.force_torque_printed_full(np.array([400.0, 2000.0]), 0.3, 0.3)))


@pytest.mark.parametrize("L", [0.8, 2.0, 4.0])
def test_force_free_beta(L):
    alpha, eps = 0.3, 0.01
    # eq. beta (printed) equals the force-free root built from eq. force-simple + eq. force_par (rel 1e-12)
    printed = ehd.pivot_beta_printed(L, alpha, eps)
    assert ehd.pivot_beta(L, alpha, eps, "leading-order") == pytest.approx(printed, rel=1e-12)
    # and the full beta makes F_z + (3i/4) alpha beta sigma_hat_i vanish with the full force (1e-12)
    beta = ehd.pivot_beta(L, alpha, eps, "full")
    F, _, _ = ehd.force_torque(L, alpha - beta, alpha, "full")
    sigma_hat_i = -(1 + 2 * np.log(eps)) * L**4
    assert abs(F + 0.75j * alpha * beta * sigma_hat_i) < 1e-12 * abs(F)


def test_length_scale():
    # eq. mL: L^4 = mu sigma_i / (-1 - 2 log eps)
    assert ehd.length_scale(1000, 0.2, 0.01) ** 4 == pytest.approx(200 / (-1 - 2 * np.log(0.01)))
    # xi^q is exp(q z0 L), not a principal power: xi^(2+2i) for L = 3 (rel 1e-14)
    assert ehd.xi_power(2 + 2j, 3.0) == pytest.approx(np.exp((2 + 2j) * ehd.Z0 * 3.0), rel=1e-14)


@pytest.mark.parametrize("model", ehd.MODELS)
def test_filament_torque_is_dissipative(model):
    # energy: the force-free particle drives the filament and the Stokes drag, so the filament torque
    # about P, G = Gamma_x / (Theta e^{i sigma_i t}), has Im G < 0 (it opposes the angular velocity);
    # also Re G < 0 — which makes the root near sigma_1 = 0 unstable at large mu (docs/theory.md).
    # Checked on L in [1e-3, 300], alpha in [0.05, 2]: Im G < -0.3 |G|; Re G < 0 for L > 0.05
    L = np.geomspace(1e-3, 300, 3000)
    for alpha in (0.05, 0.3, 0.9, 2.0):
        G = ehd.particle_torque(L, alpha, 0.01, model)
        assert np.all(G.imag < -0.3 * np.abs(G))
        assert np.all(G.real[L > 0.05] < 0)  # Re G ~ L^8 below, sign at round-off level
