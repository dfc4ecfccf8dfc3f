"""The largest Lyapunov exponent (two nearby runs with renormalisation, analysis/lyapunov.py): validated
on known cases, then applied to a 3D run that leaves the plane (docs/three_d.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from elastoquincke.analysis.lyapunov import largest_lyapunov
from elastoquincke.params import ParameterError


def _rk4_flow(f, h: float, nsteps: int):
    """Classical RK4 with step h, ``nsteps`` per call (plain floats: fast enough for a test)."""

    def adv(v):
        x = [float(c) for c in v]
        for _ in range(nsteps):
            k1 = f(x)
            k2 = f([a + 0.5 * h * b for a, b in zip(x, k1, strict=True)])
            k3 = f([a + 0.5 * h * b for a, b in zip(x, k2, strict=True)])
            k4 = f([a + h * b for a, b in zip(x, k3, strict=True)])
            x = [a + h / 6.0 * (b + 2 * c + 2 * d + e)
                 for a, b, c, d, e in zip(x, k1, k2, k3, k4, strict=True)]
        return np.array(x)

    return adv


def _lorenz(x, s=10.0, r=28.0, b=8.0 / 3.0):
    return [s * (x[1] - x[0]), x[0] * (r - x[2]) - x[1], x[0] * x[1] - b * x[2]]


def test_lorenz_largest_exponent():
    # Source: the Lorenz system at σ = 10, ρ = 28, β = 8/3 has λ₁ = 0.9056 (Viswanath 1998, Cornell PhD
    # thesis "Lyapunov exponents from random Fibonacci sequences to the Lorenz equations"; the same
    # value in Sprott, "Chaos and Time-Series Analysis", 2003). RK4 h = 0.01 (its error is far below the
    # tolerance), τ = 0.5, T = 2000 after a transient of 20: the finite-time spread between seeds was
    # 0.003 at T = 1000, so the tolerance 0.015 (1.7 %) is ~5 standard errors.
    adv = _rk4_flow(_lorenz, 0.01, 50)
    x0 = adv(np.array([1.0, 1.0, 1.0]))
    res = largest_lyapunov(adv, x0, tau=0.5, n_intervals=4000, n_transient=40, d0=1e-8, seed=1)
    assert res.exponent == pytest.approx(0.9056, abs=0.015)
    assert res.stderr < 0.01
    assert res.running.shape == res.times.shape and math.isnan(res.running[0])


def test_stable_limit_cycle_gives_zero():
    # Van der Pol, x'' − μ(1 − x²)x' + x = 0 with μ = 1: a stable limit cycle, so λ₁ = 0 (the phase
    # direction is neutral; the other exponent is negative). The estimate tends to 0 like O(1)/T; at
    # T = 1000 the bound 5e-3 is ~5× what it gives, while an exponent of the size of the
    # cycle's contraction (≈ −1) would fail.
    adv = _rk4_flow(lambda x: [x[1], (1.0 - x[0] ** 2) * x[1] - x[0]], 0.01, 100)
    x0 = adv(adv(np.array([2.0, 0.0])))
    res = largest_lyapunov(adv, x0, tau=1.0, n_intervals=1000, n_transient=20, d0=1e-8)
    assert abs(res.exponent) < 5e-3


def test_linear_decay_gives_the_leading_eigenvalue():
    # x' = A x with A = [[−0.3, 5], [0, −1]] (non-normal: transient growth): λ₁ = −0.3 exactly, advanced
    # with the exact flow expm(Aτ); the O(1/T) bias at T = 400 is < 5e-3.
    from scipy.linalg import expm

    a = np.array([[-0.3, 5.0], [0.0, -1.0]])
    m = expm(a * 0.5)
    res = largest_lyapunov(lambda x: m @ x, [1.0, 1.0], tau=0.5, n_intervals=800, d0=1e-6,
                           direction=[0.0, 1.0])
    assert res.exponent == pytest.approx(-0.3, abs=5e-3)


@pytest.mark.parametrize("kw", [dict(tau=0.0), dict(tau=math.nan), dict(d0=-1.0), dict(n_intervals=0),
                                dict(n_transient=-1), dict(direction=[0.0, 0.0])])
def test_bad_input(kw):
    args = dict(tau=1.0, n_intervals=2)
    args.update(kw)
    with pytest.raises(ParameterError):
        largest_lyapunov(lambda x: x, [1.0, 2.0], **args)


@pytest.mark.slow
def test_3d_run_leaving_the_plane_is_not_chaotic_once_settled():
    # Ē = 1.5, μ̄ = 1000, α = 0.3, N = 31, Δt = 5e-3, paper scheme; generic start θ₀ = 0.01,
    # ε_P = ε_out = 1e-3, φ₀ = 0.3 (docs/three_d.md). Two nearby runs in the reduced coordinates of
    # stability/three_d.py (translations and the spin gauge removed), renormalised every τ = 1.
    # Measured (t ≤ 500): finite-time λ 0.097 over t ∈ (0, 50] — the rest state's leading rate
    # σ_r = 0.0997 (stationary_modes, N = 31) — then ≈ 0 (|λ| < 5e-7) on the axial spinning, whose only
    # non-decaying direction is the neutral rotation about E (its leading decaying σ is −0.104).
    from elastoquincke import Numerics, Params
    from elastoquincke.numerics.three_d_fast import make_stepper_3d
    from elastoquincke.stability.three_d import Reduced3DMap, stationary_modes

    p = Params(E=1.5, mu=1000.0, alpha=0.3, motion="3d")
    nm = Numerics(scheme="paper", n=31, dt=5e-3, t_end=1.0, theta0=0.01, eps_P=1e-3)
    st = make_stepper_3d(p, nm, eps_P_out=1e-3, phi0=0.3).initial_state()
    rm = Reduced3DMap(p, 31, 5e-3)
    res = largest_lyapunov(lambda z: rm.advance(z, 200), rm.from_state(st), tau=1.0, n_intervals=320,
                           d0=1e-7, scale=rm.scale)
    sigma = stationary_modes(p, 31, 5e-3, theta0=0.0).leading("odd").real
    assert res.finite_time(0.0, 50.0) == pytest.approx(sigma, rel=0.1)
    assert abs(res.finite_time(220.0, 320.0)) < 1e-5
    w = res.x_final[rm.sl_w]
    assert np.linalg.norm(w) == pytest.approx(0.78597, abs=1e-4)  # the axial spin rate (docs/three_d.md)
