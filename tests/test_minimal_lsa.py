"""Linear stability of the minimal model (Appendix D) and its steadily spinning states."""

from __future__ import annotations

import numpy as np
import pytest

from elastoquincke.params import ParameterError, Params
from elastoquincke.physics import minimal as phys
from elastoquincke.theory import minimal_lsa as lsa
from reference import MINIMAL_MU_CRI1

CASES = [
    (1.5, 0.3, 200.0),
    (1.5, 0.3, 1000.0),
    (1.5, 0.3, 2514.0),
    (1.5, 0.3, 3000.0),
    (2.0, 0.1, 700.0),
    (1.2, 0.6, 5e4),
    (0.8, 0.3, 3000.0),
]


@pytest.mark.parametrize("E,alpha,mu", CASES)
def test_closed_form_equals_pencil_equals_jacobian(E, alpha, mu):
    # corrected eq. sigma_linker vs generalised eigenvalues of eq. linker_normal: round-off of the
    # closed form, which cancels large terms (Σ ~ 1e20 at μ̆ = 5e4): 1e-7
    # relative to |σ|; vs central-difference Jacobian of our RHS: FD error (1e-6 relative).
    p = Params(E=E, mu=mu, alpha=alpha)
    closed = lsa.growth_rates(p, "closed")
    pencil = lsa.growth_rates(p, "pencil")
    jac = lsa.growth_rates(p, "jacobian")
    scale = np.abs(closed).max()
    assert np.allclose(closed, pencil, rtol=0, atol=1e-7 * scale)
    assert np.allclose(closed, jac, rtol=0, atol=1e-6 * scale)


@pytest.mark.parametrize("E,alpha,mu", CASES)
def test_printed_sigma_linker_is_too_large_by_two_mu(E, alpha, mu):
    # Typo in eq. sigma_linker: the printed σ± equal 2μ̆ × the eigenvalues of eq. linker_normal.
    p = Params(E=E, mu=mu, alpha=alpha)
    printed = lsa._order(np.array(lsa.sigma_printed(p)) / (2 * mu)) * (2 * mu)
    pencil = lsa.growth_rates(p, "pencil")
    assert np.allclose(printed / (2 * mu), pencil, rtol=0, atol=1e-7 * np.abs(pencil).max())


@pytest.mark.parametrize("theta_hat", [0.0, 0.7, -2.0])
def test_trivial_modes_identified_and_excluded(theta_hat):
    # neutral mode σ = 0 and decoupled dipole mode σ = -κ (Appendix D), both routes, any θ̂.
    p = Params(E=1.5, mu=2000.0, alpha=0.3)
    for modes in (lsa.normal_mode_eigenvalues(p, theta_hat), lsa.jacobian_eigenvalues(p, theta_hat)):
        assert modes.all.size == 4  # rank-4 pencil / 4x4 Jacobian
        assert abs(modes.neutral) < 1e-8
        assert modes.dipole == pytest.approx(-p.kappa, abs=1e-8)
        assert np.allclose(modes.growth, lsa.growth_rates(p, "closed"), atol=1e-8)


def test_critical_values_paper():
    # §5.3, (Ē, α) = (1.5, 0.3): μ̆_cri0 ≈ 345 (3 digits), μ̆_cri1 ≈ 2513 (paper rounding; we get
    # 2514.27, within 0.1 %).
    c0 = lsa.critical_mu0(1.5, 0.3)
    c1 = lsa.critical_mu1(1.5, 0.3)
    assert c0 == pytest.approx(345, abs=1.0)
    assert c1 == pytest.approx(2513, rel=1e-3)
    assert c0 == pytest.approx(345.4506, abs=1e-3)  # our value, for regressions
    assert c1 == pytest.approx(MINIMAL_MU_CRI1, abs=1e-3)
    # below cri0: two real decaying rates; between: complex pair with σ_r < 0; above cri1: σ_r > 0
    s_lo = lsa.growth_rates(Params(E=1.5, mu=0.9 * c0, alpha=0.3))
    assert np.all(s_lo.imag == 0) and np.all(s_lo.real < 0)
    s_mid = lsa.leading_growth_rate(Params(E=1.5, mu=0.5 * (c0 + c1), alpha=0.3))
    assert s_mid.imag > 0 and s_mid.real < 0
    assert lsa.leading_growth_rate(Params(E=1.5, mu=1.01 * c1, alpha=0.3)).real > 0
    assert lsa.discriminant(Params(E=1.5, mu=c0, alpha=0.3)) == pytest.approx(0, abs=1e-12)


def test_no_instability_below_quincke_threshold():
    # Ē < 1: no QR instability, the stationary state stays stable (no μ̆_cri1)
    assert np.isnan(lsa.critical_mu1(0.8, 0.3))


def test_bad_search_range():
    with pytest.raises(ParameterError, match="mu_max"):
        lsa.critical_mu1(1.5, 0.3, mu_min=10.0, mu_max=5.0)
    with pytest.raises(ParameterError, match="method"):
        lsa.growth_rates(Params(E=1.5, mu=100.0, alpha=0.3), "nope")


def test_spinning_branch_and_fold():
    # Steady spinning = fixed point of the reduced system (θ₁, P_y, P_z); the branch has a fold
    # (saddle-node) at μ̆_sn = 3344.55: one stable and one saddle state above it, none below.
    fold = lsa.spinning_fold(1.5, 0.3)
    assert fold.mu == pytest.approx(3344.552, abs=0.01)
    assert abs(np.max(fold.eigenvalues.real)) < 1e-5  # zero eigenvalue at the fold
    assert lsa.spinning_states(Params(E=1.5, mu=fold.mu - 1.0, alpha=0.3)) == []
    states = lsa.spinning_states(Params(E=1.5, mu=4000.0, alpha=0.3))
    assert [s.stable for s in states] == [True, False]
    for s in states:
        p = Params(E=1.5, mu=4000.0, alpha=0.3)
        res = phys.reduced_rhs(0.0, np.array([s.theta1, s.P_y, s.P_z]), p)
        assert np.max(np.abs(res)) < 1e-10
        Om, Om1, _, _ = phys.velocities(0.0, s.theta1, s.P_y, s.P_z, p)
        assert Om == pytest.approx(s.Omega, rel=1e-10) and abs(Om1) < 1e-12


def test_spinning_dipole_steady_in_lab_frame():
    # the lab-frame dipole of a steadily spinning state solves 0 = Ω e_x × P − κ(P + κη̄Ē e_z), so the
    # electric torque is the Quincke torque κ²η̄Ē²Ω/(κ²+Ω²); the rods slow the spin below Ω_QR
    # (eq. non_omega_QR).
    p = Params(E=1.5, mu=5000.0, alpha=0.3)
    s = lsa.spinning_state(p)
    k, eta, E = p.kappa, p.eta, p.E
    assert s.P_y * E == pytest.approx(k**2 * eta * E**2 * s.Omega / (k**2 + s.Omega**2), rel=1e-12)
    assert 0 < s.Omega < p.quincke_rate
