"""Analysis shared by the full and the minimal model (paper §3, Figs. 3–9).

On plain NumPy arrays:

* :func:`local_peaks` — local peaks of Ω(t), parabola-refined (Fig. 4a, Ω^lpk);
* :func:`growth_rate` — σ_r (± standard error) and σ_i of the linear phase (Fig. 4a inset);
* :func:`periodic_state` — period, amplitude Ω^mag and mean of the time-periodic state (Fig. 5);
* :func:`classify` — ``stationary`` / ``oscillating`` / ``spinning`` / ``undecided`` with a reason;
* :func:`swim_velocity`, :func:`swim_speed` — 𝒰 = 𝒟/(T₂ - T₁) (Fig. 7a);
* :func:`torque_balance` — torque decomposition and opposite-sign fraction (Fig. 9).

On a result Dataset (``docs/conventions.md``): :func:`summarize` (also from a netCDF path) and
:func:`summary_to_json`. Definitions and thresholds: ``docs/analysis.md``.
"""

from .regimes import REGIMES, Classification, classify
from .signals import (
    GrowthFit,
    Peaks,
    PeriodicState,
    cycle_amplitudes,
    growth_rate,
    interp_quadratic,
    local_peaks,
    mean_between,
    periodic_state,
)
from .summary import load_dataset, quincke_rate_from_attrs, summarize, summary_to_json
from .swimming import SwimResult, swim_speed, swim_velocity
from .torques import TorqueBalance, torque_balance

__all__ = [
    "REGIMES",
    "Classification",
    "classify",
    "GrowthFit",
    "Peaks",
    "PeriodicState",
    "cycle_amplitudes",
    "growth_rate",
    "interp_quadratic",
    "local_peaks",
    "mean_between",
    "periodic_state",
    "load_dataset",
    "quincke_rate_from_attrs",
    "summarize",
    "summary_to_json",
    "SwimResult",
    "swim_speed",
    "swim_velocity",
    "TorqueBalance",
    "torque_balance",
]
