"""The dimensionless groups of the two-rod minimal model (§5): :class:`MinimalParams`.

The minimal model reads Ē, μ̆ = 8πμL³/(Kτ_s), α, ε_sl (through c = 1 + 2 ln ε_sl) and R, S (through κ);
the filament's penalty β_p and the lone-sphere switch do not enter it. :class:`MinimalParams` holds
exactly those six groups and is validated by :class:`elastoquincke.params.Params` itself (the same
ranges and :class:`~elastoquincke.params.ParameterError` messages), so the two never disagree.
The equations (:mod:`elastoquincke.physics.minimal`) and the theory
(:mod:`elastoquincke.theory.minimal_lsa`) take a ``Params``: :meth:`MinimalParams.as_params` gives it,
and :func:`~elastoquincke.minimal.simulate_minimal` accepts either.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from ..params import Params

__all__ = ["MinimalParams"]


@dataclass(frozen=True)
class MinimalParams:
    """Ē (``E``), μ̆ (``mu``), α (``alpha``), ε_sl (``eps``), R, S of the minimal model (frozen,
    validated when built; defaults as in :class:`~elastoquincke.params.Params`)."""

    E: float
    mu: float
    alpha: float
    eps: float = 0.01
    R: float = 2.3e-7
    S: float = 0.84

    def __post_init__(self) -> None:
        p = Params(E=self.E, mu=self.mu, alpha=self.alpha, eps=self.eps, R=self.R, S=self.S)
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, getattr(p, f.name))

    def as_params(self) -> Params:
        """The same groups as a :class:`~elastoquincke.params.Params` (``mu`` is μ̆)."""
        return Params(E=self.E, mu=self.mu, alpha=self.alpha, eps=self.eps, R=self.R, S=self.S)

    @property
    def kappa(self) -> float:
        """κ = (R+2)/(S+2) (eq. kappa)."""
        return self.as_params().kappa

    @property
    def c(self) -> float:
        """c = 1 + 2 log ε_sl (eq. c)."""
        return self.as_params().c

    @property
    def eta(self) -> float:
        """η̄ = α³μ̆, the sphere's rotational drag."""
        return self.as_params().eta

    def replace(self, **changes: Any) -> MinimalParams:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)
