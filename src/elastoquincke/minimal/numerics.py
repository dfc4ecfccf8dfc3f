"""How a run of the two-rod minimal model is integrated: :class:`MinimalNumerics` (frozen, validated).

The minimal model (paper §5) is a system of six ODEs, integrated with SciPy's ``solve_ivp`` methods.
The default is **DOP853 with rtol = atol = 1e-10**, chosen by measurement (table in docs/minimal.md,
"Integrator"): on the limit cycle at (Ē, α, μ̆) = (1.5, 0.3, 3000), t ∈ [0, 4000], against a DOP853
reference at rtol = 1e-13, DOP853 at 1e-10 needs 61k right-hand-side evaluations for a phase error of
9e-9 and period/amplitude errors ≤ 2e-10; LSODA at 1e-10 needs 40k but its phase error is 60× larger
(5e-7); RK45 needs 116k for 6e-8; BDF (the family of the paper's MATLAB ode15s) 86k for 1e-6; Radau
409k for 1.4e-8. The problem is not stiff for μ̆ ≳ 50 (rates between |σ_r| ≪ 1 and κ ≈ 0.70), so the
implicit methods pay for Jacobians and LU solves without a step-size gain. Two exceptions, both
measured: for small μ̆ the spring makes it stiff (σ ≈ −40 at μ̆ = 10: LSODA 30× cheaper) and once a
run has settled on a fixed point of the reduced system (stationary or steadily spinning) LSODA, which
switches to BDF, is 4–5× cheaper at the same tolerance — the diagram of Fig. 16a uses LSODA there;
pass ``method="LSODA"`` for μ̆ ≲ 50.

Validation reuses the helpers of :mod:`elastoquincke.params`, so a bad value raises the same
:class:`~elastoquincke.params.ParameterError` naming the field, its value and the allowed range.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from ..params import STOP_RULES, ParameterError, _check, _number

__all__ = ["MinimalNumerics", "DEFAULT_METHOD", "DEFAULT_RTOL", "DEFAULT_ATOL", "METHODS", "MAX_SAMPLES"]

DEFAULT_METHOD = "DOP853"
DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-10
#: ``solve_ivp`` methods accepted (the implicit ones get the analytic Jacobian).
METHODS = ("DOP853", "RK45", "RK23", "LSODA", "Radau", "BDF")
#: Largest number of saved samples of one run (t_end / save_every + 1).
MAX_SAMPLES = 20_000_000


@dataclass(frozen=True)
class MinimalNumerics:
    """Integrator settings of a minimal-model run (frozen; validated when built).

    Parameters
    ----------
    t_end
        Final time (> 0).
    save_every
        Spacing of the uniform output grid (0 < save_every ≤ t_end).
    theta0
        Initial orientation angle θ₀ of the particle (radians, from e_z).
    eps_P
        Relative dipole kick ε_P of the paper's initial state (§5.1; default 1e-3 as in the full model).
    method, rtol, atol
        ``solve_ivp`` method (one of :data:`METHODS`) and its tolerances (0 < rtol < 1, atol > 0).
    max_step
        Largest step of the integrator (``None``: unbounded).
    stop
        When the run ends, as ``Numerics.stop`` of the full model (one of
        :data:`elastoquincke.params.STOP_RULES`): ``"t_end"`` (default) at ``t_end``; ``"decided"`` as
        soon as :class:`elastoquincke.analysis.StopWhenDecided` — the classifier
        :func:`elastoquincke.analysis.classify` that :func:`~elastoquincke.minimal.summarize_minimal`
        uses, with the same Ω_QR and κ — classifies the samples of Ω so far (checked after each
        integrator step), and at ``t_end`` at the latest.
    """

    t_end: float = 4000.0
    save_every: float = 0.05
    theta0: float = 0.0
    eps_P: float = 1e-3
    method: str = DEFAULT_METHOD
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    max_step: float | None = None
    stop: str = "t_end"

    def __post_init__(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("t_end", _number("t_end", self.t_end, "final time"))
        _check("t_end", self.t_end, "final time", gt=0)
        set_("save_every", _number("save_every", self.save_every, "output interval"))
        _check("save_every", self.save_every, "output interval", gt=0)
        if self.save_every > self.t_end:
            raise ParameterError(
                f"save_every (output interval) must be <= t_end ({self.t_end:g}), got {self.save_every:g}"
            )
        set_("theta0", _number("theta0", self.theta0, "initial orientation angle"))
        set_("eps_P", _number("eps_P", self.eps_P, "initial dipole perturbation"))
        if self.method not in METHODS:
            raise ParameterError(f"method must be one of {', '.join(METHODS)}, got {self.method!r}")
        set_("rtol", _number("rtol", self.rtol, "relative tolerance"))
        _check("rtol", self.rtol, "relative tolerance", gt=0, lt=1)
        set_("atol", _number("atol", self.atol, "absolute tolerance"))
        _check("atol", self.atol, "absolute tolerance", gt=0)
        if self.max_step is not None:
            set_("max_step", _number("max_step", self.max_step, "largest time step"))
            _check("max_step", self.max_step, "largest time step", gt=0)
        rules = tuple(r for r in STOP_RULES if r != "growth")  # "growth": the full planar model only
        if self.stop not in rules:
            raise ParameterError(f"stop (when the run ends) must be one of {', '.join(rules)}, "
                                 f"got {self.stop!r}")
        if self.n_samples > MAX_SAMPLES:
            raise ParameterError(
                f"t_end={self.t_end:g} with save_every={self.save_every:g} gives {self.n_samples} samples "
                f"(at most {MAX_SAMPLES}); use a shorter t_end or a larger save_every"
            )

    @property
    def n_samples(self) -> int:
        """Samples of the output grid, t = 0, save_every, … ≤ t_end."""
        return int(math.floor(self.t_end / self.save_every + 1e-9)) + 1

    def replace(self, **changes: Any) -> MinimalNumerics:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)
