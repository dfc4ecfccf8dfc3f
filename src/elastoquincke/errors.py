"""The package's error type, in a module of its own so that every layer can raise it.

It imports nothing: parameter validation (:mod:`elastoquincke.params`), the scheme table
(:mod:`elastoquincke.numerics.registry`) and the analysis layer all raise the same
:class:`ParameterError`, and :mod:`elastoquincke.params` re-exports it under its familiar name.
"""

from __future__ import annotations

__all__ = ["ParameterError"]


class ParameterError(ValueError):
    """A parameter is missing, of the wrong type, or outside its allowed range."""
