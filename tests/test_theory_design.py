"""Physical-units front end (theory/design.py)."""

import math

import pytest

from elastoquincke.params import ParameterError
from elastoquincke.theory import design as dz
from elastoquincke.theory import dispersion, quincke

EPS0 = 8.8541878128e-12


def test_example_groups_by_hand():
    ex = dz.example_inputs()
    r = dz.design(**ex)
    mu, sig_s, eps_s = 3e-3, 1e-8, 2.0 * EPS0
    # §2: R, S, tau_s, kappa, E_cri (eq. Ecri), D = pi a^4 Y/4, mu = 8 pi mu L^4/(D tau_s) (eq. barmu)
    # (rel 1e-12)
    assert r.R == pytest.approx(2.3e-7, rel=1e-12) and r.S == pytest.approx(0.84, rel=1e-12)
    assert r.tau_s == pytest.approx(eps_s / sig_s, rel=1e-12)
    assert r.tau_MW == pytest.approx(r.tau_s / r.kappa, rel=1e-12)
    E_cri = math.sqrt(2 * sig_s * mu * (2.3e-7 + 2) ** 2 / (3 * eps_s**2 * (0.84 - 2.3e-7)))
    assert r.E_cri == pytest.approx(E_cri, rel=1e-12)
    assert r.E == pytest.approx(0.8e6 / E_cri, rel=1e-12)
    D = math.pi * (1e-7) ** 4 * 5e6 / 4
    assert r.D == pytest.approx(D, rel=1e-12)
    assert r.mu == pytest.approx(8 * math.pi * mu * (1e-5) ** 4 / (D * eps_s / sig_s), rel=1e-12)
    assert r.alpha == pytest.approx(0.3) and r.eps == pytest.approx(0.01)
    assert r.behaviour == "self-oscillating" and r.regime == "oscillating"
    assert "mu_cri2" in r.note
    assert r.mu_cri1 == pytest.approx(dispersion.critical_mu1(r.E, r.alpha, "full", R=r.R, S=r.S), rel=1e-9)


def test_behaviours():
    ex = dz.example_inputs()
    assert dz.design(**{**ex, "field": "0.5 MV/m"}).behaviour == "stationary"  # E < 1
    assert dz.design(**{**ex, "field": "2 MV/m"}).behaviour == "spinning"  # E >= E_cri_rod = 1.80
    stiff = dz.design(**{**ex, "youngs_modulus": "50 MPa"})  # mu ~ 110 < mu_cri1
    assert stiff.behaviour == "stationary" and stiff.sigma_r < 0


def test_relative_and_absolute_permittivity_agree():
    ex = dz.example_inputs()
    a = dz.design(**ex)
    b = dz.design(**{**ex, "solvent_permittivity": f"{2.0 * EPS0} F/m",
                     "particle_permittivity": "14.875 pF/m"})
    assert b.S == pytest.approx(a.S, rel=1e-4) and b.tau_s == pytest.approx(a.tau_s, rel=1e-12)


@pytest.mark.parametrize("name, bad, expected", [
    ("viscosity", "3 m", "Pa*s"),
    ("field", "2 MPa", "V/m"),
    ("sphere_radius", "3 s", "m"),
    ("solvent_permittivity", "3 V", "relative permittivity"),
    ("youngs_modulus", "5 furlongs", "youngs_modulus"),
    ("filament_length", "-10 um", "positive"),
])
def test_mismatched_units_are_clear(name, bad, expected):
    ex = dz.example_inputs()
    with pytest.raises(ParameterError) as info:
        dz.design(**{**ex, name: bad})
    assert name in str(info.value) and expected in str(info.value)


def test_quincke_consistency():
    r = dz.design(**dz.example_inputs())
    assert r.kappa == pytest.approx(quincke.kappa(r.R, r.S))
