"""The two-rod minimal model of Zhu & Stone (JFM, §5): run control and analysis of its runs.

* :class:`MinimalParams` (:mod:`.params`) — its six dimensionless groups, validated by ``Params``;
* :class:`MinimalNumerics` (:mod:`.numerics`) — frozen, validated integrator settings (t_end,
  save_every, θ₀, ε_P, method, rtol, atol, max_step, stop), with the measured defaults;
  ``stop="decided"`` ends a run once the shared classifier has decided it (the full model's
  :class:`elastoquincke.analysis.StopWhenDecided`);
* :func:`simulate_minimal` (:mod:`.run`) — one run, a :class:`~elastoquincke.result.Result` with
  status ``completed`` / ``blown_up`` / ``interrupted``;
* :func:`summarize_minimal`, :func:`classify_minimal`, :func:`cycle_metrics`,
  :func:`fit_linear_mode` (:mod:`.analysis`) — through the shared :mod:`elastoquincke.analysis` layer;
* :func:`regime_at`, :func:`simulated_growth_rate`, :func:`diagram_point`, :func:`compute_diagram`,
  :func:`diagram_dataset` (:mod:`.diagram`) — studies made of several runs (Fig. 16).

The equations are :mod:`elastoquincke.physics.minimal`, the linear stability analysis
:mod:`elastoquincke.theory.minimal_lsa`, the μ̆_cri2 bisection
:func:`elastoquincke.thresholds.find_mu_cri2` and the drawing of Fig. 16
:mod:`elastoquincke.figures.fig16`.
"""

from .analysis import classify_minimal, cycle_metrics, fit_linear_mode, summarize_minimal
from .diagram import (
    compute_diagram,
    diagram_dataset,
    diagram_point,
    recommended_t_end,
    regime_at,
    simulated_growth_rate,
)
from .numerics import DEFAULT_ATOL, DEFAULT_METHOD, DEFAULT_RTOL, METHODS, MinimalNumerics
from .params import MinimalParams
from .run import simulate_minimal

__all__ = [
    "DEFAULT_METHOD",
    "DEFAULT_RTOL",
    "DEFAULT_ATOL",
    "METHODS",
    "MinimalNumerics",
    "MinimalParams",
    "simulate_minimal",
    "summarize_minimal",
    "cycle_metrics",
    "classify_minimal",
    "fit_linear_mode",
    "regime_at",
    "diagram_point",
    "recommended_t_end",
    "simulated_growth_rate",
    "compute_diagram",
    "diagram_dataset",
]
