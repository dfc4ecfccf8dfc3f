"""The lone Quincke sphere (``Params(filament=False)``): eqs. non-theta and num_PQ3, no filament.

Unknowns of a step: Ω^{k+1}, P_Q^{k+1}, P_3^{k+1} (one 3×3 linear solve), then θ^{k+1}; U = 0 and
x_p stays where it is. The time scheme follows ``numerics.scheme``:

* ``"paper"`` — the Appendix A discretisation: backward Euler for the dipole eqs. num_PQ3 with
  sin θ^{k+1}, cos θ^{k+1} linearised about θ^k (eq. theta_small), the torque balance eq. non-theta
  with θ̌ = 2θ^k − θ^{k−1}, and θ^{k+1} = θ^k + ΔtΩ^{k+1}. First order in Δt.
* ``"bdf2"`` — as the filament's BDF2 scheme (:mod:`.bdf2`): (3X^{k+1} − 4X^k + X^{k−1})/(2Δt) for
  θ, P_Q, P_3, with sin θ^{k+1}, cos θ^{k+1} linearised about θ* = 2θ^k − θ^{k−1} (θ^{k+1} − θ* is
  O(Δt²), so the neglected term is O(Δt⁴)), and the torque balance at θ̌ = θ*. The first step (no
  history) is the paper's step. Second order in Δt; the state keeps [P_Q^{k−1}, P_3^{k−1}] in
  :attr:`State.history`, so checkpoint and resume are exact.
"""

from __future__ import annotations

import math

import numpy as np

from ..params import Numerics, Params
from ..physics import quincke
from .state import State

__all__ = ["ParticleStepper", "build"]


class ParticleStepper:
    """A lone Quincke sphere (no filament), with the time scheme ``numerics.scheme`` (module docstring)."""

    model = "particle"

    def __init__(self, params: Params, numerics: Numerics):
        self.params = params
        self.numerics = numerics
        self.dt = numerics.dt
        self.scheme = numerics.scheme

    def initial_state(self) -> State:
        th = self.numerics.theta0
        pq, p3 = quincke.initial_dipole(self.params, th, self.numerics.eps_P)
        om = quincke.electric_torque(self.params, th, pq, p3) / self.params.eta  # eq. non-theta at t = 0
        return State(t=0.0, step=0, theta=th, theta_prev=th, P_Q=pq, P_3=p3, omega=om, theta_check=th)

    def step(self, st: State) -> State:
        """Advance one time step: the paper's step, or BDF2 once a history exists (``scheme="bdf2"``)."""
        if self.scheme == "bdf2":
            new = self._step_paper(st) if st.history is None else self._step_bdf2(st)
            new.history = np.array([st.P_Q, st.P_3])
            return new
        return self._step_paper(st)

    def _step_paper(self, st: State) -> State:
        p, dt = self.params, self.dt
        k, eta, E = p.kappa, p.eta, p.E
        th, thc = st.theta, 2.0 * st.theta - st.theta_prev
        g = k * k * eta * E
        A = np.array(
            [
                [g * dt * dt * math.cos(th), 1.0 + k * dt, 0.0],
                [-g * dt * dt * math.sin(th), 0.0, 1.0 + k * dt],
                [eta, -E * math.cos(thc), E * math.sin(thc)],
            ]
        )
        b = np.array([st.P_Q - g * dt * math.sin(th), st.P_3 - g * dt * math.cos(th), 0.0])
        om, pq, p3 = np.linalg.solve(A, b)
        return State(
            t=(st.step + 1) * dt,
            step=st.step + 1,
            theta=th + dt * om,
            theta_prev=th,
            P_Q=pq,
            P_3=p3,
            omega=om,
            x_p=st.x_p.copy(),
            U=np.zeros(2),
            theta_check=thc,
        )

    def _step_bdf2(self, st: State) -> State:
        p, dt = self.params, self.dt
        k, eta, E = p.kappa, p.eta, p.E
        g = k * k * eta * E
        pq_prev, p3_prev = float(st.history[0]), float(st.history[1])
        th_star = 2.0 * st.theta - st.theta_prev
        # θ^{k+1} = th0 + (2Δt/3) Ω^{k+1}; sin/cos θ^{k+1} linearised about θ*
        th0 = (4.0 * st.theta - st.theta_prev) / 3.0
        d0 = th0 - th_star
        c, s = math.cos(th_star), math.sin(th_star)
        a0 = 1.5 + k * dt
        w = g * dt * dt * (2.0 / 3.0)
        A = np.array(
            [
                [w * c, a0, 0.0],
                [-w * s, 0.0, a0],
                [eta, -E * c, E * s],
            ]
        )
        b = np.array(
            [
                2.0 * st.P_Q - 0.5 * pq_prev - g * dt * (s + c * d0),
                2.0 * st.P_3 - 0.5 * p3_prev - g * dt * (c - s * d0),
                0.0,
            ]
        )
        om, pq, p3 = np.linalg.solve(A, b)
        return State(
            t=(st.step + 1) * dt,
            step=st.step + 1,
            theta=th0 + (2.0 / 3.0) * dt * om,
            theta_prev=st.theta,
            P_Q=pq,
            P_3=p3,
            omega=om,
            x_p=st.x_p.copy(),
            U=np.zeros(2),
            theta_check=th_star,
        )

    def diagnostics(self, st: State) -> dict[str, float]:
        p = self.params
        el = quincke.electric_torque(p, st.theta_check, st.P_Q, st.P_3)
        return {
            "torque_elastic": 0.0,
            "torque_electric": el,
            "torque_hydro": -p.eta * st.omega,
        }


def build(params: Params, numerics: Numerics, backend: str | None = None) -> ParticleStepper:
    """The registry's builder for ``model="particle"`` (every scheme; NumPy only, ``backend`` unused)."""
    return ParticleStepper(params, numerics)
