r"""The same stability and continuation tools for the two-rod minimal model (§5, Appendix D).

The minimal model's θ-free reduced system (:func:`elastoquincke.physics.minimal.reduced_rhs`,
z = (θ₁, P_y, P_z), eqs. non_model_vel and non_P_model with the lab-frame dipole) plays the role of
the co-rotating DAE of the full model: the stationary state is z = (0, 0, −κη̄Ē), steady spinning is a
fixed point with Ω ≠ 0, self-oscillation a periodic orbit. Everything here is computed *numerically*
with the generic code of this package (central-difference Jacobians, :func:`.continuation.newton`,
:func:`.continuation.continue_branch`, shooting with Newton), so comparing with the closed forms of
Appendix D (:mod:`elastoquincke.theory.minimal_lsa`) checks that code:

* :func:`stationary_eigenvalues` — eigenvalues of the 3×3 Jacobian (the neutral rotation of the 4×4
  problem is gone; −κ is the decoupled dipole mode); the other two are σ± of eq. sigma_linker;
* :func:`critical_mu1` — μ̆_cri1 by Brent's method on the leading σ_r (the numerical counterpart of
  :func:`elastoquincke.theory.minimal_lsa.critical_mu1`);
* :func:`spinning_branch` — pseudo-arclength continuation of the spinning fixed points in log μ̆,
  with the fold (saddle-node) located;
* :func:`shoot` / :func:`periodic_branch` — limit cycles (scipy ``solve_ivp``, DOP853) and their
  Floquet multipliers, continued in μ̆ (period as a function of μ̆ near the end of the branch).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..params import Params
from ..physics import minimal as phys
from .continuation import continue_branch, newton

__all__ = ["stationary_point", "jacobian", "stationary_eigenvalues", "critical_mu1", "spinning_state",
           "spinning_branch", "MinimalOrbit", "shoot", "periodic_branch"]


def _f(z, params):
    return phys.reduced_rhs(0.0, z, params)


def stationary_point(params: Params) -> np.ndarray:
    return np.array([0.0, 0.0, -params.kappa * params.eta * params.E])


def jacobian(z: np.ndarray, params: Params, rel: float = 1e-6) -> np.ndarray:
    """Fourth-order central-difference Jacobian of the reduced right-hand side."""
    z = np.asarray(z, float)
    J = np.empty((3, 3))
    for k in range(3):
        h = rel * max(1.0, abs(z[k]))
        e = np.zeros(3)
        e[k] = h
        d1 = _f(z + e, params) - _f(z - e, params)
        d2 = _f(z + 2 * e, params) - _f(z - 2 * e, params)
        J[:, k] = (8 * d1 - d2) / (12 * h)
    return J


def stationary_eigenvalues(params: Params) -> np.ndarray:
    """Eigenvalues at the stationary state, decreasing real part."""
    vals = np.linalg.eigvals(jacobian(stationary_point(params), params))
    return vals[np.lexsort((-vals.imag, -vals.real))]


def _leading_nontrivial(params: Params) -> complex:
    vals = stationary_eigenvalues(params)
    k = params.kappa
    keep = vals[np.abs(vals + k) > 1e-6 * k] if vals.size > 2 else vals
    s = keep[0]
    return complex(s.real, abs(s.imag))


def critical_mu1(E: float, alpha: float, mu_range=(10.0, 1e6), **kw) -> float:
    """μ̆_cri1: leading σ_r = 0 (scan then Brent)."""
    base = Params(E=E, mu=1.0, alpha=alpha, **kw)
    f = lambda m: _leading_nontrivial(base.replace(mu=m)).real  # noqa: E731
    grid = np.geomspace(*mu_range, 60)
    vals = [f(m) for m in grid]
    for i in range(grid.size - 1):
        if vals[i] < 0 <= vals[i + 1]:
            return float(brentq(f, grid[i], grid[i + 1], rtol=1e-12))
    return math.nan


def spinning_state(params: Params, z0: np.ndarray | None = None, t_relax: float = 400.0) -> np.ndarray:
    """A spinning fixed point: integrate from a kicked stationary state (or z0), then Newton."""
    if z0 is None:
        z0 = stationary_point(params) + np.array([0.0, 0.3 * params.kappa * params.eta * params.E, 0.0])
        sol = solve_ivp(lambda t, z: _f(z, params), (0, t_relax), z0, method="LSODA", rtol=1e-9, atol=1e-11)
        z0 = sol.y[:, -1]
    z, _ = newton(lambda z: _f(z, params), lambda z: jacobian(z, params), z0, tol=1e-13)
    return z


def spinning_branch(E: float, alpha: float, mu_start: float, mu_min: float, mu_max: float,
                    max_steps: int = 300, **kw):
    """Continuation of the spinning fixed points in p = log μ̆ (down from ``mu_start``, through the
    fold). Returns the :class:`~.continuation.Branch`; its ``special`` holds the fold."""
    base = Params(E=E, mu=mu_start, alpha=alpha, **kw)
    z0 = spinning_state(base)

    def G(z, p):
        return _f(z, base.replace(mu=math.exp(p)))

    def Gx(z, p):
        return jacobian(z, base.replace(mu=math.exp(p)))

    def Gp(z, p, h=1e-6):
        return (G(z, p + h) - G(z, p - h)) / (2 * h)

    def monitor(z, p):
        prm = base.replace(mu=math.exp(p))
        eig = np.linalg.eigvals(jacobian(z, prm))
        eig = eig[np.argsort(-eig.real)]
        Om = phys.velocities(0.0, z[0], z[1], z[2], prm)[0]
        return {"mu": prm.mu, "omega": float(Om), "eig": eig}

    return continue_branch(G, Gx, Gp, z0, math.log(mu_start), p_min=math.log(mu_min), p_max=math.log(mu_max),
                           ds=0.02, ds_max=0.05, max_steps=max_steps, direction=-1, monitor=monitor,
                           event=lambda info: float(info["eig"][0].real), newton_tol=1e-12)


class MinimalOrbit:
    """A limit cycle of the reduced minimal model: ``z`` (on the section P_y = 0, dP_y/dt > 0),
    ``period``, ``omega_amplitude``, ``multipliers`` (3, trivial ≈ 1 included)."""

    def __init__(self, params, z, period, omega_amplitude, multipliers):
        self.params, self.z, self.period = params, z, period
        self.omega_amplitude, self.multipliers = omega_amplitude, multipliers

    @property
    def stable(self) -> bool:
        m = np.abs(self.multipliers)
        i = int(np.argmin(np.abs(self.multipliers - 1)))
        return bool(np.all(np.delete(m, i) < 1.0))


def _flow(z, T, params, dense=False):
    return solve_ivp(lambda t, y: _f(y, params), (0.0, T), z, method="DOP853", rtol=1e-11, atol=1e-12,
                     dense_output=dense)


def shoot(params: Params, z0: np.ndarray, T0: float, tol: float = 1e-10, maxit: int = 20) -> MinimalOrbit:
    """Newton shooting for a periodic orbit with the phase condition P_y(0) = 0 (dense FD Jacobian)."""
    z = np.array(z0, float)
    z[1] = 0.0
    T = float(T0)
    sc = np.array([1.0, max(1.0, abs(z[2])), max(1.0, abs(z[2]))])

    def H(y):
        zz = y[:3] * sc
        end = _flow(zz, y[3], params).y[:, -1]
        return np.concatenate([(end - zz) / sc, [zz[1] / sc[1]]])

    y = np.concatenate([z / sc, [T]])
    for _ in range(maxit):
        r = H(y)
        J = np.empty((4, 4))
        for k in range(4):
            h = 1e-7 * max(1.0, abs(y[k]))
            e = np.zeros(4)
            e[k] = h
            J[:, k] = (H(y + e) - H(y - e)) / (2 * h)
        dy = np.linalg.solve(J, -r)
        y = y + dy
        if np.linalg.norm(dy) < tol * (1 + np.linalg.norm(y)):
            break
    z, T = y[:3] * sc, y[3]
    # multipliers: FD monodromy
    Mo = np.empty((3, 3))
    for k in range(3):
        h = 1e-7 * sc[k]
        e = np.zeros(3)
        e[k] = h
        Mo[:, k] = (_flow(z + e, T, params).y[:, -1] - _flow(z - e, T, params).y[:, -1]) / (2 * h)
    sol = _flow(z, T, params, dense=True)
    tt = np.linspace(0, T, 4000)
    om = np.array([phys.velocities(0.0, *sol.sol(t), params)[0] for t in tt])
    return MinimalOrbit(params, z, float(T), 0.5 * float(om.max() - om.min()), np.linalg.eigvals(Mo))


def periodic_branch(orbit: MinimalOrbit, mus) -> list[MinimalOrbit]:
    """Natural-parameter continuation over the μ̆ values ``mus`` (secant predictor in (z, T))."""
    out = [orbit]
    for mu in mus:
        prm = orbit.params.replace(mu=float(mu))
        if len(out) >= 2:
            a, b = out[-2], out[-1]
            w = (mu - b.params.mu) / (b.params.mu - a.params.mu)
            z0 = b.z + w * (b.z - a.z)
            T0 = b.period + w * (b.period - a.period)
        else:
            z0, T0 = out[-1].z, out[-1].period
        out.append(shoot(prm, z0, T0))
    return out


def shoot_fixed_period(params: Params, z0: np.ndarray, T: float, tol: float = 1e-10,
                       maxit: int = 30) -> MinimalOrbit:
    """The periodic orbit of prescribed period T, solving for μ̆ instead (``params.mu`` is the guess).

    Near a global bifurcation where T → ∞ at a finite μ̆ the period is the better parameter: μ̆(T)
    converges while dμ̆/dT → 0. Phase condition P_y(0) = 0; unknowns (θ₁, P_z, μ̆) scaled."""
    z = np.array(z0, float)
    z[1] = 0.0
    mu0 = params.mu
    sc = np.array([1.0, max(1.0, abs(z[2])), max(1.0, abs(z[2]))])

    def H(y):
        prm = params.replace(mu=mu0 * math.exp(y[3]))
        zz = y[:3] * sc
        end = _flow(zz, T, prm).y[:, -1]
        return np.concatenate([(end - zz) / sc, [zz[1] / sc[1]]])

    y = np.concatenate([z / sc, [0.0]])
    for _ in range(maxit):
        r = H(y)
        J = np.empty((4, 4))
        for k in range(4):
            h = 1e-7 * max(1.0, abs(y[k]))
            e = np.zeros(4)
            e[k] = h
            J[:, k] = (H(y + e) - H(y - e)) / (2 * h)
        dy = np.linalg.solve(J, -r)
        if np.linalg.norm(dy) > 0.2:
            dy *= 0.2 / np.linalg.norm(dy)
        y = y + dy
        if np.linalg.norm(dy) < tol * (1 + np.linalg.norm(y)):
            break
    prm = params.replace(mu=mu0 * math.exp(y[3]))
    return shoot(prm, y[:3] * sc, T, tol=tol)
