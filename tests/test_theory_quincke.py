"""Quincke rotation of a lone sphere (theory/quincke.py; paper eqs. Ecri, kappa, linear_qr, non_omega_QR)."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from elastoquincke.params import Params
from elastoquincke.theory import dispersion, quincke

R_PAPER, S_PAPER = 2.3e-7, 0.84


def test_kappa_and_mw_time():
    # eq. kappa: kappa = (R+2)/(S+2); tau_MW = tau_s/kappa (exact up to round-off)
    assert quincke.kappa(R_PAPER, S_PAPER) == pytest.approx((2 + 2.3e-7) / 2.84, rel=1e-15)
    assert quincke.maxwell_wagner_time(2.0, R_PAPER, S_PAPER) == pytest.approx(2.0 * 2.84 / (2 + 2.3e-7))
    assert quincke.kappa(R_PAPER, S_PAPER) == pytest.approx(Params(E=1, mu=1, alpha=0.3).kappa, rel=1e-15)


def test_lone_sphere_spin_rate():
    # eq. non_omega_QR at E = 1.5 with the paper's R, S: Omega_QR = 0.787 (3 decimals)
    k = quincke.kappa(R_PAPER, S_PAPER)
    assert round(quincke.quincke_rate(1.5, k), 3) == 0.787
    assert quincke.quincke_rate(0.9, k) == 0.0  # no rotation below threshold
    assert quincke.quincke_rate(1.5, k) == pytest.approx(Params(E=1.5, mu=1, alpha=0.3).quincke_rate)


def _electric_torque(Omega, E, eps_s, sig_s, R, S, A):
    """eq. torque_qr_sphere (SI)."""
    tau_mw = quincke.maxwell_wagner_time(eps_s / sig_s, R, S)
    return (6 * math.pi * eps_s * A**3 * E**2 * (1 - R / S) * tau_mw * Omega
            / ((1 + 2 / S) * (1 + R / 2) * (1 + (Omega * tau_mw) ** 2)))


def test_critical_field_and_rate_from_dimensional_torque_balance():
    # Appendix C: E_cri (eq. app_ecri) and Omega_QR (eq. non_omega_QR) follow from
    # T_elec(Omega) = 8 pi mu A^3 Omega; checked by a numerical root of the SI balance (rel 1e-9).
    mu, sig_s, eps_s, A = 3e-3, 1e-8, 2.0 * 8.854e-12, 3e-6
    R, S = 0.05, 0.6
    E_cri = quincke.critical_field(mu, sig_s, eps_s, R, S)
    tau_s = eps_s / sig_s
    # slightly below threshold: only Omega = 0; slightly above: a nonzero root
    for Ebar in (1.2, 2.0):
        E = Ebar * E_cri
        def bal(w, E=E):
            return _electric_torque(w, E, eps_s, sig_s, R, S, A) - 8 * math.pi * mu * A**3 * w

        w = brentq(bal, 1e-6 / tau_s, 1e3 / tau_s, xtol=1e-14 / tau_s, rtol=1e-13)
        assert w * tau_s == pytest.approx(quincke.quincke_rate(Ebar, quincke.kappa(R, S)), rel=1e-9)
    # at E = E_cri the small-Omega slope of the balance vanishes (threshold definition)
    E = E_cri
    slope = (_electric_torque(1e-9, E, eps_s, sig_s, R, S, A) - 8 * math.pi * mu * A**3 * 1e-9) / 1e-9
    assert abs(slope) < 1e-9 * 8 * math.pi * mu * A**3
    assert quincke.critical_field(mu, sig_s, eps_s, 0.9, 0.6) == math.inf  # R > S: no Quincke rotation


def test_dispersion_without_filament():
    # eq. linear_qr with Gamma = 0: roots sigma_1 = 0, sigma_2 = kappa (E^2 - 1) (exact)
    k = quincke.kappa(R_PAPER, S_PAPER)
    s1, s2 = quincke.quincke_growth_rates(1.5, k)
    assert s1 == 0.0 and s2 == pytest.approx(k * 1.25)
    assert abs(quincke.particle_response(s2, 1.5, k)) < 1e-15
    p = Params(E=1.5, mu=635, alpha=0.3)
    # the particle term of eq. hsig vanishes at sigma_hat = mu * kappa (E^2 - 1)
    assert abs(dispersion.particle_side(p.mu * s2, p)) < 1e-12
    # the filament torque vanishes as W -> 0, so (kappa mu (E^2-1), W -> 0) solves eq. hsig: the spurious
    # root; find_roots must not report it (only the oscillatory root, sigma_i of order 0.1-1)
    for model in dispersion.MODELS:
        res = dispersion.dispersion_residual(p.mu * s2, 1e-4, p, model)
        assert abs(res) < 1e-3
        roots = dispersion.find_roots(p, model)
        assert len(roots) == 1 and roots[0].sigma_i > 0.1


def test_particle_response_vectorised():
    k = 0.7
    s = np.array([0.1 + 0.2j, 1.0])
    out = quincke.particle_response(s, 1.5, k)
    assert out.shape == (2,)
    assert out[1] == pytest.approx(1.0 * (1.0 - k * 1.25) / (1.0 + k))
