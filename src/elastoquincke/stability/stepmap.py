r"""Linearisation of the simulator's own time step (the Appendix A scheme of :class:`PaperStepper`).

One step maps z^k = (r^k (2N), x_p^k, θ^k, θ^{k−1}, P_Q^k, P_3^k, U^k) to z^{k+1} — everything
:meth:`PaperStepper.step` reads (the tension is recomputed from r^k, U^k enters the lagged tension
flux, θ^{k−1} the extrapolation θ̌ of eq. num_torque_free_dis). :func:`step_jacobian` differentiates
that map by central differences about a state (by default the stationary state), and
:func:`step_modes` turns its eigenvalues λ into continuous-time rates.

Relation to the DAE eigenvalue σ (:mod:`.linear`): for a pure backward-Euler discretisation of
M q̇ = Jq a mode e^{σt} has λ = 1/(1 − σΔt) exactly. The scheme lags the tension, the tangent of the
projection term, the base velocity of the tension flux and θ̌ = 2θ^k − θ^{k−1}; each lagged term
X^k = X^{k+1} − ΔtẊ + … perturbs the step by O(Δt) relative to the implicit one, i.e. λ = 1/(1 − σΔt)
+ O(Δt²). Hence

    σ_BE(Δt) = (1 − 1/λ)/Δt = σ + O(Δt),     σ_log(Δt) = log(λ)/Δt = σ + O(Δt),

(they differ by σ²Δt/2 + O(Δt²)); a simulation's fitted growth rate and angular frequency are
Re σ_log and Im σ_log. Richardson extrapolation 2σ(Δt/2) − σ(Δt) removes the first-order term.
"""

from __future__ import annotations

import math

import numpy as np

from ..numerics.registry import make_stepper
from ..numerics.state import State
from ..params import Numerics, Params

__all__ = ["state_to_vector", "vector_to_state", "stationary_state", "step_jacobian", "step_modes",
           "StepModes"]


def state_to_vector(st: State) -> np.ndarray:
    """z = (r, x_p, θ, θ_prev, P_Q, P_3, U) of a stepper state."""
    return np.concatenate([st.r.ravel(), st.x_p, [st.theta, st.theta_prev, st.P_Q, st.P_3], st.U])


def vector_to_state(z: np.ndarray, n: int, t: float = 0.0, step: int = 0) -> State:
    r = z[: 2 * n].reshape(n, 2).copy()
    x = z[2 * n :]
    return State(t=t, step=step, theta=float(x[2]), theta_prev=float(x[3]), P_Q=float(x[4]),
                 P_3=float(x[5]), x_p=x[0:2].copy(), U=x[6:8].copy(), r=r, tension=np.zeros(n),
                 theta_check=float(x[2]))


def stationary_state(params: Params, n: int, theta: float = 0.0) -> State:
    """The straight, aligned equilibrium as a stepper state (a fixed point of the step)."""
    a = -params.kappa * params.eta * params.E
    tan = np.array([math.sin(theta), -math.cos(theta)])
    r = (params.alpha + np.linspace(0.0, 1.0, n))[:, None] * tan[None, :]
    return State(t=0.0, step=0, theta=theta, theta_prev=theta, P_Q=a * math.sin(theta),
                 P_3=a * math.cos(theta), r=r, tension=np.zeros(n), theta_check=theta)


def _scales(params: Params, n: int) -> np.ndarray:
    p = max(1.0, params.kappa * params.eta * params.E)
    return np.concatenate([np.ones(2 * n + 4), [p, p], np.full(2, 1e-2)])


def step_jacobian(params: Params, n: int, dt: float, state: State | None = None,
                  rel_step: float | None = None, stepper=None) -> np.ndarray:
    """Jacobian ∂z^{k+1}/∂z^k of one :class:`PaperStepper` step (dense, 2N+8 square).

    ``stepper``: a planar paper-scheme stepper on this grid and Δt to differentiate instead of the
    one :func:`make_stepper` builds (e.g. a :class:`~elastoquincke.numerics.hydro_stepper.HydroPaperStepper`
    with some interaction terms off, :mod:`.interactions`); it must have the state layout above.

    Fourth-order central differences (f(±h), f(±2h)): the step is strongly nonlinear on small scales
    (the penalty term μ̄β_p(1 − |r_s|²)/c of eq. fila_T reacts quadratically to a perturbation), and the
    second-order quotient's O(h²) error, divided by Δt in σ = (1 − 1/λ)/Δt, would be visible. The
    nonlinearity sharpens as the grid is refined (a node displacement δ changes r_s by δ/h), so the
    default relative step is min(1e-6, 4e-4/N²) (1e-8 at N = 201; checked against 10× smaller).
    """
    if rel_step is None:
        rel_step = min(1e-6, 4e-4 / n**2)
    if stepper is None:
        stepper = make_stepper(params, Numerics(n=n, dt=dt, t_end=max(dt, 1.0), scheme="paper"),
                               backend="numpy")
    st0 = state if state is not None else stationary_state(params, n)
    z0 = state_to_vector(st0)
    sc = _scales(params, n)
    J = np.empty((z0.size, z0.size))

    def f(z):
        return state_to_vector(stepper.step(vector_to_state(z, n)))

    for k in range(z0.size):
        h = rel_step * sc[k]
        e = np.zeros(z0.size)
        e[k] = h
        J[:, k] = (8.0 * (f(z0 + e) - f(z0 - e)) - (f(z0 + 2 * e) - f(z0 - 2 * e))) / (12.0 * h)
    return J


class StepModes:
    """Eigenvalues λ of the linearised step and the rates they imply.

    ``lam`` — all eigenvalues; ``sigma_be`` = (1 − 1/λ)/Δt; ``sigma_log`` = log λ / Δt (principal
    branch); ``nearest(σ)`` — the mode whose σ_BE is closest to a continuous-time σ.
    """

    def __init__(self, lam: np.ndarray, dt: float):
        self.lam = np.asarray(lam, dtype=complex)
        self.dt = dt
        with np.errstate(divide="ignore", invalid="ignore"):
            self.sigma_be = (1.0 - 1.0 / self.lam) / dt
            self.sigma_log = np.log(self.lam) / dt

    def nearest(self, sigma: complex) -> tuple[complex, complex, complex]:
        """(λ, σ_BE, σ_log) of the mode nearest to σ (σ_i ≥ 0 chosen within a pair)."""
        target = 1.0 / (1.0 - sigma * self.dt)
        i = int(np.argmin(np.abs(self.lam - target)))
        lam = self.lam[i]
        if lam.imag < 0:
            lam = lam.conjugate()
        return complex(lam), complex((1 - 1 / lam) / self.dt), complex(np.log(lam) / self.dt)


def step_modes(params: Params, n: int, dt: float, state: State | None = None) -> StepModes:
    """Eigenvalues of :func:`step_jacobian` as :class:`StepModes`."""
    return StepModes(np.linalg.eigvals(step_jacobian(params, n, dt, state)), dt)
