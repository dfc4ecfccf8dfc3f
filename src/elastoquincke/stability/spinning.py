r"""Steady spinning as a relative equilibrium of the discretised full model.

In the co-rotating formulation (:class:`.dae.CorotatingDAE`: body-frame filament shape ρ(s) and base
velocity u, *lab-frame* dipole P) steady spinning is a steady state: Ω constant, θ = Ωt + θ₀, the
shape steady in the body frame, the particle centre on a circle of radius |u|/|Ω| traversed at speed
|u|, and the dipole fixed in the lab frame — tilted off the field as for a lone Quincke sphere
(0 = Ω e_x × P − κ(P + κη̄Ē e_z), eqs. non-PQ/non-P3 in the lab frame), so that its body-frame
components P_Q, P_3 turn at −Ω. The unknowns are ρ (2N), P (2), u (2), Ω and T (N): 3N+5 equations
F(q) = 0 of the DAE with q̇ = 0, solved by Newton's method with the exact sparse Jacobian.

Its stability follows from the finite eigenvalues of the same linearisation (J v = σ M v in the
co-rotating frame, no neutral modes there because θ and x_p are not unknowns), and the branch is
continued in μ̄ by pseudo-arclength (:mod:`.continuation`, parameter log μ̄) through its fold.

A first solution comes from :func:`relax`: backward-Euler time stepping of the co-rotating DAE from a
straight filament with the Quincke dipole of a trial Ω (large steps damp the filament transients but,
with Δt below 2σ_r/|σ|², keep the growth of the unstable stationary mode, so the run lands on the
attracting spinning state), then Newton.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import CubicSpline

from ..numerics.stepper import State
from ..params import Params
from .continuation import Branch, continue_branch, newton
from .dae import CorotatingDAE
from .linear import finite_spectrum

__all__ = [
    "SpinningState",
    "quincke_dipole",
    "trial_state",
    "relax",
    "solve_spinning",
    "spinning_spectrum",
    "regrid",
    "spinning_branch",
]


def quincke_dipole(params: Params, omega: float) -> tuple[float, float]:
    """Lab-frame dipole fixed while the particle spins at Ω: P = κη̄Ē(κΩ, −κ²)/(κ² + Ω²)."""
    k, eta, E = params.kappa, params.eta, params.E
    den = k * k + omega * omega
    return k * k * eta * E * omega / den, -(k**3) * eta * E / den


def trial_state(dae: CorotatingDAE, omega: float) -> np.ndarray:
    """Straight filament, Quincke dipole of spin rate Ω, u = 0, T = 0."""
    q = dae.equilibrium()
    q[dae.index["omega"]] = omega
    q[dae.index["P_y"]], q[dae.index["P_z"]] = quincke_dipole(dae.params, omega)
    return q


def relax(dae: CorotatingDAE, q0: np.ndarray, dt: float = 0.5, t_end: float = 60.0,
          tol: float = 1e-9) -> np.ndarray:
    """Backward-Euler integration of the co-rotating DAE (M(q−q_old)/Δt = F(q), Newton per step)
    until the state stops changing (‖Δq‖ ≤ tol(1+‖q‖) over a step) or t_end."""
    m = dae.mass_diagonal()
    M = sp.diags(m)
    q = np.array(q0, dtype=float, copy=True)
    t = 0.0
    while t < t_end:
        qold = q.copy()
        q, _ = newton(lambda x, qo=qold: M @ (x - qo) / dt - dae.residual(x),
                      lambda x: (M / dt - dae.jacobian(x)).tocsc(), q, tol=1e-11, maxit=25)
        t += dt
        if np.linalg.norm(q - qold) <= tol * (1.0 + np.linalg.norm(q)):
            break
    return q


@dataclass
class SpinningState:
    """A steadily spinning state (relative equilibrium) and its stability.

    ``spectrum``: finite eigenvalues of the co-rotating linearisation, decreasing real part (the
    first 12); ``stable``: all Re σ < 0.
    """

    params: Params
    n: int
    q: np.ndarray
    spectrum: np.ndarray
    wall_s: float = 0.0

    @property
    def dae(self) -> CorotatingDAE:
        return CorotatingDAE(self.params, self.n)

    def _get(self, name):
        return float(self.q[2 * self.n + CorotatingDAE.mid_names.index(name)])

    @property
    def omega(self) -> float:
        return self._get("omega")

    @property
    def u(self) -> np.ndarray:
        return np.array([self._get("u_y"), self._get("u_z")])

    @property
    def speed(self) -> float:
        return float(np.hypot(*self.u))

    @property
    def radius(self) -> float:
        """Radius of the circle traced by the particle centre, |u|/|Ω|."""
        return self.speed / abs(self.omega) if self.omega else math.inf

    @property
    def tension_base(self) -> float:
        return float(self.q[3 * self.n + 5 - self.n])

    @property
    def leading(self) -> complex:
        return complex(self.spectrum[0])

    @property
    def stable(self) -> bool:
        return bool(self.spectrum[0].real < 0)

    def lab_state(self, theta: float = 0.0, x_p=(0.0, 0.0), dt: float | None = None) -> State:
        """A :class:`~elastoquincke.numerics.stepper.State` on this orbit (to start a simulation)."""
        lab = self.dae.to_lab(self.q, theta, x_p)
        om = lab["omega"]
        th_prev = theta - (dt or 0.0) * om
        return State(t=0.0, step=0, theta=theta, theta_prev=th_prev, P_Q=float(lab["P_Q"]),
                     P_3=float(lab["P_3"]), omega=om, x_p=np.asarray(x_p, float).copy(), U=lab["U"],
                     r=lab["r"], tension=lab["tension"], theta_check=theta)

    def to_dict(self) -> dict:
        return {
            "E": self.params.E, "mu": self.params.mu, "alpha": self.params.alpha, "n": self.n,
            "omega": self.omega, "speed": self.speed, "radius": self.radius,
            "P_y": self._get("P_y"), "P_z": self._get("P_z"),
            "leading_sigma_r": self.leading.real, "leading_sigma_i": abs(self.leading.imag),
            "stable": self.stable, "wall_s": self.wall_s,
        }


def spinning_spectrum(dae: CorotatingDAE, q: np.ndarray, mu: float | None = None, k: int = 12) -> np.ndarray:
    """The ``k`` rightmost finite eigenvalues of the co-rotating linearisation at q."""
    vals = finite_spectrum(dae.jacobian(q, mu), dae.mass_diagonal(mu))
    order = np.lexsort((-vals.imag, -np.round(vals.real, 12)))
    return vals[order][:k]


def regrid(q: np.ndarray, n_from: int, n_to: int) -> np.ndarray:
    """A co-rotating state interpolated to another grid (cubic splines of ρ and T in s)."""
    s0 = np.linspace(0.0, 1.0, n_from)
    s1 = np.linspace(0.0, 1.0, n_to)
    rho = q[: 2 * n_from].reshape(n_from, 2)
    mid = q[2 * n_from : 2 * n_from + CorotatingDAE.n_mid]
    T = q[2 * n_from + CorotatingDAE.n_mid :]
    rho1 = CubicSpline(s0, rho, axis=0)(s1)
    T1 = CubicSpline(s0, T)(s1)
    return np.concatenate([rho1.ravel(), mid, T1])


def solve_spinning(params: Params, n: int = 101, guess: np.ndarray | None = None, *,
                   guess_n: int | None = None, omega_guess: float = 0.5, sign: int = +1) -> SpinningState:
    """The spinning state at ``params`` on ``n`` grid points.

    ``guess`` — a co-rotating state (on ``guess_n`` points, regridded if needed); without one,
    :func:`relax` from :func:`trial_state` (Ω = sign·omega_guess). Raises
    :class:`~.continuation.NewtonError` if Newton fails, ValueError if it lands on a non-spinning
    state (|Ω| < 1e-6).
    """
    t0 = time.perf_counter()
    dae = CorotatingDAE(params, n)
    if guess is None:
        q0 = relax(dae, trial_state(dae, sign * omega_guess))
    else:
        gn = guess_n if guess_n is not None else (guess.size - CorotatingDAE.n_mid) // 3
        q0 = regrid(guess, gn, n) if gn != n else np.asarray(guess, float)
    q, _ = newton(dae.residual, lambda x: dae.jacobian(x), q0)
    if abs(q[dae.index["omega"]]) < 1e-6:
        raise ValueError("Newton converged to a non-spinning (stationary) state")
    spec = spinning_spectrum(dae, q)
    return SpinningState(params, n, q, spec, time.perf_counter() - t0)


def spinning_branch(start: SpinningState, mu_min: float, mu_max: float, *, ds: float = 0.05,
                    ds_max: float = 0.15, max_steps: int = 120, direction: int = -1,
                    monitor_k: int = 8, stop_at_omega: float = 1e-3) -> Branch:
    """Pseudo-arclength continuation of a spinning state in p = log μ̄ (through folds).

    Each point stores ``info = {"mu", "omega", "speed", "eig"}`` (the ``monitor_k`` rightmost
    eigenvalues); folds and changes of sign of max Re σ are located (``Branch.special``). Stops when
    μ̄ leaves [mu_min, mu_max] or |Ω| falls below ``stop_at_omega`` (the branch reaching the
    stationary state).
    """
    dae = start.dae
    iom, iu = dae.index["omega"], dae.index["u_y"]

    def G(x, p):
        return dae.residual(x, math.exp(p))

    def Gx(x, p):
        return dae.jacobian(x, math.exp(p))

    def Gp(x, p):
        mu = math.exp(p)
        return mu * dae.d_dmu(x, mu)

    def monitor(x, p):
        mu = math.exp(p)
        eig = spinning_spectrum(dae, x, mu, monitor_k)
        return {"mu": mu, "omega": float(x[iom]), "speed": float(np.hypot(x[iu], x[iu + 1])), "eig": eig}

    def event(info):
        return float(info["eig"][0].real)

    def stop(pt):
        return "|omega| below threshold" if abs(pt.x[iom]) < stop_at_omega else None

    scale = np.maximum(np.abs(start.q), 1.0)
    return continue_branch(G, Gx, Gp, start.q, math.log(start.params.mu), p_min=math.log(mu_min),
                           p_max=math.log(mu_max), ds=ds, ds_max=ds_max, max_steps=max_steps,
                           direction=direction, scale=scale, monitor=monitor, event=event, stop=stop)
