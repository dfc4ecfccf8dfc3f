"""Plain JSON from what the package computes: numpy scalars and arrays, NaN and ±inf."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["json_safe"]


def json_safe(obj: Any) -> Any:
    """A copy of ``obj`` that ``json.dumps`` accepts strictly (``allow_nan=False``).

    Dicts (keys as strings), lists and tuples are walked; numpy arrays become lists and numpy scalars
    Python scalars; NaN and ±inf become ``None``; anything else that JSON has no type for becomes
    its ``str``.
    """
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    return str(obj)
