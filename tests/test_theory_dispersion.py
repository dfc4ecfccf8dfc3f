"""Dispersion relation and onset (theory/dispersion.py; paper eqs. hsig, beta, log_xi, Appendix B, §4.3)."""

import math

import numpy as np
import pytest

from elastoquincke.params import ParameterError, Params
from elastoquincke.theory import dispersion, ehd, rigid_rod
from reference import MU_CRI1_FULL_LSA

P_REF = Params(E=1.5, mu=635, alpha=0.3)


@pytest.mark.parametrize("model", dispersion.MODELS)
def test_root_solves_relation(model):
    r = dispersion.physical_root(P_REF, model)
    assert r is not None and r.W > 0 and r.sigma_i > 0
    # polished 2-D Newton residual of eq. hsig (relative 1e-12)
    assert r.residual < 1e-12
    assert r.sigma == pytest.approx(r.sigma_hat / P_REF.mu)
    assert r.sigma_hat.imag == pytest.approx(r.W**4, rel=1e-14)  # sigma_hat_i = W^4 (§4.3)


def test_leading_order_is_printed_eq_hsig():
    # our generalised residual (filament torque from end_response) equals eq. hsig with eq. beta, eq. log_xi,
    # as printed (rel 1e-12), at the root and elsewhere
    r = dispersion.physical_root(P_REF, "leading-order")
    for X, W in [(r.sigma_hat.real, r.W), (3.0, 2.0), (-40.0, 5.0)]:
        mine = dispersion.dispersion_residual(X, W, P_REF, "leading-order")
        printed = dispersion.hsig_printed_residual(X, W, P_REF)
        scale = max(1.0, abs(printed), abs(dispersion.particle_side(X + 1j * W**4, P_REF)))
        assert abs(mine - printed) < 1e-12 * scale
    assert abs(dispersion.hsig_printed_residual(r.sigma_hat.real, r.W, P_REF)) < 1e-10


@pytest.mark.parametrize("E, mu, alpha", [(1.5, 635, 0.3), (1.3, 200, 0.5), (2.0, 50, 0.2)])
def test_appendix_b(E, mu, alpha):
    p = Params(E=E, mu=mu, alpha=alpha)
    # Appendix B (with the alpha^3 -> alpha^4 correction of its first equation, sigma_hat read as
    # sigma_hat_r) is (Re, Im) of -(sigma_hat + kappa mu) D^2 x eq. hsig (rel 1e-12 at arbitrary points)
    for X, W in [(3.0, 2.0), (-10.0, 0.7), (40.0, 4.0)]:
        c = dispersion.cleared_relation(X, W, p)
        b1, b2 = dispersion.appendix_b_polynomials(X, W, p)
        assert b1 == pytest.approx(c.real, rel=1e-12) and b2 == pytest.approx(c.imag, rel=1e-12)
    # at the root: corrected Appendix B vanishes (1e-12 of the term scale); the printed first equation does
    # not (its alpha^3 typo leaves a residual > 1e-5 of the scale)
    r = dispersion.physical_root(p, "leading-order")
    scale = abs(dispersion.cleared_relation(abs(r.sigma_hat.real) + 1.0, r.W, p))
    b1, b2 = dispersion.appendix_b_polynomials(r.sigma_hat.real, r.W, p)
    assert abs(b1) < 1e-12 * scale and abs(b2) < 1e-12 * scale
    p1, p2 = dispersion.appendix_b_polynomials(r.sigma_hat.real, r.W, p, printed=True)
    assert abs(p1) > 1e-5 * scale and p2 == b2


def test_single_oscillatory_root_survey():
    # evidence for the physical root (docs/theory.md): leading-order has exactly one root with W > 0;
    # full has one below the rigid-rod threshold E_cri^rod and none above it (Appendix C, §3: no
    # self-oscillation for E >= E_cri^rod)
    for alpha in (0.2, 0.5):
        E_rod = rigid_rod.critical_field(alpha)
        for E in (1.05, 1.3, 2.0, 3.0):
            for mu in (10.0, 1e3, 1e5):
                p = Params(E=E, mu=mu, alpha=alpha)
                assert len(dispersion.find_roots(p, "leading-order")) == 1
                assert len(dispersion.find_roots(p, "full")) == (1 if E < E_rod else 0)
    # the full model's oscillatory root disappears exactly at E_cri^rod (its L -> 0 limit is the rigid rod
    # of Appendix C: -e sigma_hat = -i F sigma_hat_i at sigma_r = 0 gives E^2 = 1 + F), checked at +-0.002
    E_rod = rigid_rod.critical_field(0.3)
    r = dispersion.find_roots(Params(E=E_rod - 0.002, mu=1e3, alpha=0.3), "full")
    assert len(r) == 1 and r[0].sigma_i < 0.02  # sigma_i -> 0 as E -> E_cri^rod
    assert dispersion.find_roots(Params(E=E_rod + 0.002, mu=1e3, alpha=0.3), "full") == []


def test_oscillatory_root_tends_to_neutral_mode_at_large_mu():
    # as mu -> infinity the filament torque / particle torque ~ mu^(-1/4) -> 0 and the root tends to the
    # neutral lone-sphere root sigma_1 = 0 from the unstable side (sigma_r, sigma_i -> 0+), not to
    # kappa (E^2 - 1) = 0.88 (leading-order; |sigma| < 1e-3 at mu = 1e5)
    s = dispersion.lsa_sigma(1.5, 0.3, 1e5, "leading-order")
    assert 0 < s.real < 1e-3 and 0 < s.imag < 1e-3


@pytest.mark.parametrize("model", dispersion.MODELS)
def test_critical_mu_is_a_zero_of_sigma_r(model):
    mu_c = dispersion.critical_mu1(1.5, 0.3, model)
    # sigma_r(mu_cri1) = 0 (abs 1e-9), negative just below, positive just above (§4.3 definition)
    assert abs(dispersion.lsa_sigma(1.5, 0.3, mu_c, model).real) < 1e-9
    assert dispersion.lsa_sigma(1.5, 0.3, 0.98 * mu_c, model).real < 0
    assert dispersion.lsa_sigma(1.5, 0.3, 1.02 * mu_c, model).real > 0
    from elastoquincke.cli.theory import CRITICAL_MODELS

    assert CRITICAL_MODELS[model](1.5, 0.3) == pytest.approx(mu_c, rel=1e-9)


def test_critical_mu_values():
    # measured by this code (docs/theory.md): leading-order 453.6, full 623.6 at (E, alpha) = (1.5, 0.3).
    # Paper §3 simulations: stationary at mu = 600, oscillating at 635, so mu_cri1 in (600, 635):
    # the full model falls inside, the paper's leading-order LSA 25 % below (rel 1e-3 on our values)
    lo = dispersion.critical_mu1(1.5, 0.3, "leading-order")
    full = dispersion.critical_mu1(1.5, 0.3, "full")
    assert lo == pytest.approx(453.62, rel=1e-3)
    assert full == pytest.approx(MU_CRI1_FULL_LSA, rel=1e-3)
    assert 600 < full < 635


def test_fig13_trends():
    # Fig. 13(b), E = 1.5, alpha = 0.3: sigma_r increases monotonically with mu across mu_cri1 and
    # sigma_i > 0 (both models, mu in [100, 900])
    mus = np.linspace(100, 900, 9)
    for model in dispersion.MODELS:
        s = dispersion.lsa_sigma_curve(1.5, 0.3, mus, model)
        assert np.all(np.diff(s.real) > 0) and np.all(s.imag > 0)
        assert s.real[0] < 0 < s.real[-1]


def test_fig14_trend():
    # Fig. 14: mu_cri1 decreases with E (alpha = 0.3, leading-order and full)
    for model in dispersion.MODELS:
        vals = [dispersion.critical_mu1(E, 0.3, model) for E in (1.2, 1.4, 1.6)]
        assert vals[0] > vals[1] > vals[2]


def test_no_crossing_gives_nan():
    # full model above the rigid-rod threshold (alpha = 0.5: E_cri^rod = 1.348): no oscillatory root
    assert math.isnan(dispersion.critical_mu1(1.5, 0.5, "full"))
    assert np.isnan(dispersion.lsa_sigma(1.5, 0.5, 100.0, "full").real)


def test_theory_does_not_import_stability_and_bad_model():
    import subprocess
    import sys

    # the critical-mu models are listed in one place (the `critical` command); theory/ stands alone
    code = ("import sys, elastoquincke.theory.dispersion, elastoquincke.theory.design; "
            "print(any(m.startswith('elastoquincke.stability') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    with pytest.raises(ParameterError, match="model"):
        dispersion.find_roots(P_REF, "nope")


def test_full_model_uses_full_force_in_beta():
    # model="full": beta from the full force eq. force-full; differs from eq. beta at moderate L
    r = dispersion.physical_root(P_REF, "full")
    assert r.beta == pytest.approx(complex(ehd.pivot_beta(r.L, 0.3, 0.01, "full")))
    assert abs(r.beta - ehd.pivot_beta_printed(r.L, 0.3, 0.01)) > 1e-3
