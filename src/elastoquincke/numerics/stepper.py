"""Compatibility names of the former ``numerics.stepper`` module (no code lives here).

``State``, ``N_PARTICLE`` → :mod:`.state`; ``PaperStepper`` → :mod:`.paper_numpy`; ``ParticleStepper``
→ :mod:`.particle`; ``make_stepper``, ``BACKENDS`` → :mod:`.registry`. New code imports from those.
"""

from __future__ import annotations

from .paper_numpy import PaperStepper
from .particle import ParticleStepper
from .registry import BACKENDS, make_stepper
from .state import N_PARTICLE, State

__all__ = ["State", "PaperStepper", "ParticleStepper", "make_stepper", "N_PARTICLE", "BACKENDS"]
