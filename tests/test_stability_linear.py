"""Exact linear stability of the discretised full model (elastoquincke.stability.dae / linear / stepmap)."""

from __future__ import annotations

import numpy as np
import pytest

from elastoquincke.params import Params
from elastoquincke.stability import linear, stepmap
from elastoquincke.stability.dae import CorotatingDAE, LabDAE
from reference import MU_CRI1_EXACT_N201

P635 = Params(E=1.5, mu=635.0, alpha=0.3)


@pytest.mark.parametrize("cls", [LabDAE, CorotatingDAE])
def test_equilibrium_is_a_steady_state(cls):
    dae = cls(P635, 21)
    q = dae.equilibrium(0.4) if cls is LabDAE else dae.equilibrium()
    # straight, aligned state (eq. base-dipole, T = U = Omega = 0) solves F(q) = 0; round-off of the
    # 1/h^2 tension rows and h^4-scaled D4 rows: 1e-9
    assert np.max(np.abs(dae.residual(q))) < 1e-9


@pytest.mark.parametrize("cls", [LabDAE, CorotatingDAE])
def test_coloured_jacobian_equals_dense_complex_step(cls):
    dae = cls(P635, 13)
    rng = np.random.default_rng(3)
    q = (dae.equilibrium(0.2) if cls is LabDAE else dae.equilibrium()) + 0.05 * rng.standard_normal(dae.size)
    J = dae.jacobian(q).toarray()
    Jd = dae.jacobian_dense_check(q)
    # same complex-step derivatives, only grouped: identical to round-off
    assert np.max(np.abs(J - Jd)) <= 1e-12 * np.max(np.abs(Jd))


def test_lab_and_corotating_spectra_agree_and_neutral_modes():
    lab = linear.stationary_spectrum(P635, 31)
    cor = linear.stationary_spectrum(P635, 31, frame="corotating")
    # the lab DAE = co-rotating DAE + (theta, x_p) kinematics: same physical spectrum (2N-6 values)
    assert lab.physical.size == cor.physical.size == 2 * 31 - 6
    a, b = np.sort_complex(lab.physical), np.sort_complex(cor.physical)
    assert np.max(np.abs(a - b) / np.maximum(1.0, np.abs(a))) < 1e-8  # dense LAPACK round-off
    # three neutral modes (2 translations + rotation): |sigma| at round-off, eigenvectors in the
    # exact null space (cosine 1 - 1e-9)
    assert lab.neutral.size == 3
    assert np.max(np.abs(lab.neutral)) < 1e-8
    assert lab.neutral_alignment > 1 - 1e-9


def test_sigma_independent_of_theta_hat():
    s0 = linear.stationary_spectrum(P635, 21, theta_hat=0.0).sigma
    s1 = linear.stationary_spectrum(P635, 21, theta_hat=1.1).sigma
    # the equilibrium family is a rotation of one state: the spectrum cannot depend on theta_hat
    assert abs(s0 - s1) < 1e-9


def test_tracking_matches_dense_spectrum():
    dense = linear.stationary_spectrum(P635, 51).sigma
    tracked, _ = linear.leading_eigenvalue(P635, 51, guess=dense * (1 + 1e-3))
    # Newton on the eigenpair converges to the dense eigenvalue (round-off of both: 1e-9)
    assert abs(tracked - dense) < 1e-9


def test_lone_sphere_gives_quincke_rate_exactly():
    p = Params(E=1.5, mu=635.0, alpha=0.3, filament=False)
    spec = linear.stationary_spectrum(p)
    # eq. linear_qr with zero filament torque: sigma = kappa (E^2 - 1) exactly, and -kappa; one neutral mode
    assert spec.sigma.real == pytest.approx(p.kappa * (p.E**2 - 1), rel=1e-13)
    assert spec.sigma.imag == 0.0
    assert sorted(spec.physical.real) == pytest.approx([-p.kappa, p.kappa * (p.E**2 - 1)], rel=1e-13)
    assert abs(spec.neutral[0]) < 1e-12


def test_large_sphere_limit_approaches_quincke_rate():
    # with the filament the lone-sphere rate is only a limit: the filament's rotational drag relative to
    # the sphere's is O(1/alpha): |sigma - kappa(E^2-1)| ~ 0.09/alpha (measured 0.0092 at 10, 0.0009 at 100)
    qr = P635.kappa * (1.5**2 - 1)
    errs = [abs(linear.stationary_spectrum(Params(E=1.5, mu=635, alpha=a), 21).sigma - qr)
            for a in (10.0, 100.0)]
    assert errs[0] < 0.02 and errs[1] < 0.002
    assert errs[0] / errs[1] == pytest.approx(10.0, rel=0.15)  # first order in 1/alpha


def test_step_map_eigenvalue_converges_to_dae_eigenvalue():
    """The simulator's step, linearised by finite differences (PaperStepper, N = 13), against the DAE.

    Its amplification factor is lambda = 1/(1 - sigma dt) + O(dt^3) here (backward Euler; the lagged
    tension/tangent/velocity/theta_check enter at higher order about the stationary state), so
    sigma_BE = (1 - 1/lambda)/dt converges at second order, and the simulation's observed rate
    log(lambda)/dt = sigma + sigma^2 dt/2 + O(dt^2).
    """
    n = 13
    sigma, _ = linear.leading_eigenvalue(P635, n)
    errs = []
    for dt in (2e-3, 1e-3):
        lam, be, lg = stepmap.step_modes(P635, n, dt).nearest(sigma)
        errs.append(abs(be - sigma))
        # log(lambda)/dt against the backward-Euler prediction log(1/(1 - sigma dt))/dt: O(dt^2)
        pred = np.log(1.0 / (1.0 - sigma * dt)) / dt
        assert abs(lg - pred) < 2e-6
    assert errs[1] < 3e-7  # measured 1.9e-7 at dt = 1e-3
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.2)  # second order in dt


def test_step_map_neutral_modes():
    m = stepmap.step_modes(P635, 11, 2e-3)
    # translations and rotation are exact symmetries of the discrete step: three eigenvalues 1
    close = np.sort(np.abs(m.lam - 1.0))[:3]
    assert np.all(close < 1e-7)


def test_critical_mu_and_its_convergence():
    info = {}
    mu51 = linear.critical_mu1(1.5, 0.3, 51, info=info)
    sig, _ = linear.leading_eigenvalue(Params(E=1.5, mu=mu51, alpha=0.3), 51)
    # sigma_r = 0 at mu_cri1 (root-finder tolerance 1e-7 relative in mu: |sigma_r| < 1e-8)
    assert abs(sig.real) < 1e-8
    # the crossing is a Hopf point (a complex pair, sigma_i > 0) and info reports the tracked eigenvalue
    # there (within the root tolerance, rel 1e-4); the coarse estimate (N = 41) lies inside the +-5 %
    # bracket that step 2 of critical_mu1 starts from (its docstring)
    assert info["sigma_i"] > 0.1
    assert info["sigma_i"] == pytest.approx(abs(sig.imag), rel=1e-4)
    assert abs(info["mu_coarse"] / mu51 - 1.0) < 0.05
    # between 51 and 201 points mu_cri1 moves by < 1 % (docs/stability.md: 625.26, 624.06, 623.75)
    mu201 = linear.critical_mu1(1.5, 0.3, 201)
    assert mu201 == pytest.approx(MU_CRI1_EXACT_N201, abs=0.05)  # N = 201 value of docs/stability.md
    assert abs(mu51 - mu201) / mu201 < 0.01


def test_exact_model_of_the_critical_command():
    from elastoquincke.cli.theory import CRITICAL_MODELS

    # `critical --model exact` is the exact discretised stability at its default N = 201
    # (docs/stability.md: mu_cri1 = 623.75 at E = 1.5, alpha = 0.3)
    assert CRITICAL_MODELS["exact"](1.5, 0.3) == pytest.approx(MU_CRI1_EXACT_N201, abs=0.05)
