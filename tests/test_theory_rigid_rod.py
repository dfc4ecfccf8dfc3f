"""Sphere + rigid rod (theory/rigid_rod.py; paper Appendix C)."""

import math

import pytest
from scipy.optimize import brentq

from elastoquincke.theory import quincke, rigid_rod
from reference import E_CRI_ROD_ALPHA03


@pytest.mark.parametrize("alpha, expected", [(0.1, 5.278), (0.3, E_CRI_ROD_ALPHA03), (0.5, 1.348),
                                             (0.7, 1.202), (0.9, 1.136)])
def test_appendix_c_table(alpha, expected):
    # Appendix C, table Ecri_rod (eps = 0.01): 3 decimals
    assert round(rigid_rod.critical_field(alpha, 0.01), 3) == expected


@pytest.mark.parametrize("alpha", [0.05, 0.1, 0.3, 0.5, 0.9, 2.0])
@pytest.mark.parametrize("eps", [1e-3, 0.01, 0.1])
def test_drag_factor_against_quadrature(alpha, eps):
    # F of Appendix C against quad of the local slender-body drag, b from the numerical force balance
    # (rel 1e-10)
    assert rigid_rod.drag_factor(alpha, eps) == pytest.approx(rigid_rod.drag_factor_quadrature(alpha, eps),
                                                              rel=1e-10)
    # printed beta_hat = A/b agrees with eq. b_rod (rel 1e-12): no typo in beta_hat
    assert rigid_rod.beta_hat(alpha, eps) == pytest.approx(alpha / rigid_rod.pivot_distance(alpha, eps),
                                                           rel=1e-12)


def test_spin_rate_from_torque_balance():
    # derived in rigid_rod's docstring: T_elec(Omega) = 8 pi mu A^3 (1+F) Omega, checked by a numerical
    # root of the dimensionless balance Omega tau_MW [1 + (Omega tau_MW)^2]^-1 E^2 = (1+F) Omega tau_MW
    # (rel 1e-10)
    alpha, eps, k = 0.3, 0.01, quincke.kappa(2.3e-7, 0.84)
    F = rigid_rod.drag_factor(alpha, eps)
    E = 2.2
    bal = lambda x: E**2 / (1 + x**2) - (1 + F)  # noqa: E731  x = Omega tau_MW
    x = brentq(bal, 1e-9, 100.0, xtol=1e-15)
    assert rigid_rod.spin_rate(E, alpha, k, eps) == pytest.approx(k * x, rel=1e-10)
    assert rigid_rod.spin_rate(1.7, alpha, k, eps) == 0.0  # below E_cri^rod = 1.803
    # F -> 0 (alpha -> infinity): the lone-sphere rate eq. non_omega_QR (rel 1e-3)
    assert rigid_rod.spin_rate(1.5, 1e3, k, eps) == pytest.approx(quincke.quincke_rate(1.5, k), rel=1e-3)


def test_pivot_lies_on_the_rod_side():
    # eq. b_rod: 0 < b < A + L for the paper's range of alpha
    for alpha in (0.1, 0.3, 0.9):
        b = rigid_rod.pivot_distance(alpha, 0.01)
        assert 0 < b < alpha + 1
    assert math.isfinite(rigid_rod.critical_field(0.3))
