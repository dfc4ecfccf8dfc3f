"""What every stepper shares: the :class:`State` of a run and the particle unknowns of the coupled solve.

This module is the bottom of :mod:`elastoquincke.numerics`: it imports only NumPy, and every scheme and
model variant imports it (never the other way round).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

__all__ = ["State", "N_PARTICLE", "base_tangent"]

#: Particle unknowns ahead of the filament in the coupled solve: U_y, U_z, Ω, P_Q, P_3.
N_PARTICLE = 5


@dataclass
class State:
    """Everything needed to continue a run exactly (also what a checkpoint stores).

    ``r`` has shape (N, 2) (y, z); ``tension`` is the tension used in the last step; ``theta_prev`` is
    θ^{k−1}, needed by the extrapolation θ̌ = 2θ^k − θ^{k−1} of eq. num_torque_free_dis.
    """

    t: float
    step: int
    theta: float
    theta_prev: float
    P_Q: float
    P_3: float
    omega: float = 0.0
    x_p: np.ndarray = field(default_factory=lambda: np.zeros(2))
    U: np.ndarray = field(default_factory=lambda: np.zeros(2))
    r: np.ndarray | None = None
    tension: np.ndarray | None = None
    #: θ̌ = 2θ^{k} − θ^{k−1} used in the torque balance of the step that produced this state
    theta_check: float = 0.0
    #: what a multistep scheme needs of step k−1 besides θ^{k−1} (``scheme="bdf2"`` with the filament:
    #: [r^{k−1} (2N, y/z interleaved), x_p^{k−1} (2), P_Q^{k−1}, P_3^{k−1}]; the lone sphere:
    #: [P_Q^{k−1}, P_3^{k−1}]); None for one-step schemes and at the start
    history: np.ndarray | None = None

    def copy(self) -> State:
        return replace(
            self,
            x_p=self.x_p.copy(),
            U=self.U.copy(),
            r=None if self.r is None else self.r.copy(),
            tension=None if self.tension is None else self.tension.copy(),
            history=None if self.history is None else self.history.copy(),
        )


def base_tangent(theta: float) -> np.ndarray:
    """r_s(0) = −e_p = (sin θ, −cos θ) (eq. nonbrs_s0)."""
    return np.array([math.sin(theta), -math.cos(theta)])
