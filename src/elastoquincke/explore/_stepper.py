"""The one place where the explorer gets the simulator's compiled stepper.

The explorer uses a stepper through four members only: ``initial_state()``, ``step(state)`` (returns
the next :class:`~elastoquincke.numerics.state.State`), ``diagnostics(state)`` (a dict with
``inextensibility_error``) and ``grid.s``. If the stepper factory moves, only the import below changes.
"""

from __future__ import annotations

from ..numerics.registry import make_stepper as _make_stepper
from ..numerics.state import base_tangent  # r_s(0) = (sin θ, −cos θ), eq. nonbrs_s0
from ..params import Numerics, Params

__all__ = ["build_stepper", "base_tangent"]


def build_stepper(params: Params, numerics: Numerics):
    """The stepper of the simulator for ``params`` and ``numerics`` (default backend: compiled)."""
    return _make_stepper(params, numerics)
