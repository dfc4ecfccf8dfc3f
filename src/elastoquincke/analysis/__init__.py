"""The one analysis layer of the package: every model's runs are measured here (paper §3, Figs. 3–9,
13, 16).

On plain NumPy arrays ``(t, x)`` (:mod:`.signals`, :mod:`.regimes`, :mod:`.swimming`, :mod:`.torques`):

* :func:`local_peaks` — local peaks of x(t) (maxima, minima or of |x|), parabola-refined (Fig. 4a,
  Ω^lpk); :func:`parabola_vertex` — the refinement itself, for any three samples (e.g. 𝒰(μ̄));
* :func:`fit_growth_rate` — σ_r (± standard error) and σ_i of the linear phase, window chosen
  automatically (Fig. 4a inset); :func:`fit_growth_rate_between` — the same log-linear peak fit over
  a window the caller gives (Figs. 13, 16b symbols); both return a :class:`GrowthFit`;
* :func:`periodic_state` — period, amplitude Ω^mag and mean of the time-periodic state (Fig. 5);
  :func:`cycle_amplitudes` — half-range per cycle;
* :func:`classify` — ``stationary`` / ``oscillating`` / ``spinning`` / ``undecided`` with a reason
  (:class:`Classification`, regimes in :data:`REGIMES`), for any model's Ω(t);
* :func:`swim_velocity`, :func:`swim_speed` — 𝒰 = 𝒟/(T₂ - T₁) (Fig. 7a);
* :func:`torque_balance` — torque decomposition and opposite-sign fraction (Fig. 9);
* :func:`interp_quadratic`, :func:`mean_between` — three-point interpolation, time average;
* :class:`StopWhenDecided` — the stopping rule of ``Numerics(stop="decided")``: :func:`classify` on
  the samples so far, evaluated at geometrically spaced times (:class:`Decision`);
  :class:`StopWhenGrowthKnown` — that of ``stop="growth"``: decided, or the growth fit known.

On a result Dataset (``docs/conventions.md``): :func:`summarize` (also from a netCDF path or a
``Result``) — the one summary of a run, dispatched on the dataset's ``model`` attribute to
:func:`summarize_planar` (``full``, ``particle``), :func:`summarize_minimal` or
:func:`summarize_prescribed` (:data:`SUMMARISERS`) — and :func:`summary_to_json`.
Definitions and thresholds: ``docs/analysis.md``.

This layer imports only NumPy (xarray when a Dataset is loaded) and nothing else of the package:
any model, the sweep, the figures and the stability tools may call it.
"""

from .regimes import REGIMES, Classification, classify
from .signals import (
    GrowthFit,
    Peaks,
    PeriodicState,
    cycle_amplitudes,
    fit_growth_rate,
    fit_growth_rate_between,
    interp_quadratic,
    local_peaks,
    mean_between,
    parabola_vertex,
    periodic_state,
)
from .stopping import Decision, StopWhenDecided, StopWhenGrowthKnown
from .summary import (
    SUMMARISERS,
    load_dataset,
    quincke_rate_from_attrs,
    summarize,
    summarize_minimal,
    summarize_planar,
    summarize_prescribed,
    summary_to_json,
)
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
    "fit_growth_rate",
    "fit_growth_rate_between",
    "interp_quadratic",
    "local_peaks",
    "mean_between",
    "parabola_vertex",
    "periodic_state",
    "SUMMARISERS",
    "load_dataset",
    "quincke_rate_from_attrs",
    "summarize",
    "summarize_minimal",
    "summarize_planar",
    "summarize_prescribed",
    "summary_to_json",
    "Decision",
    "StopWhenDecided",
    "StopWhenGrowthKnown",
    "SwimResult",
    "swim_speed",
    "swim_velocity",
    "TorqueBalance",
    "torque_balance",
]
