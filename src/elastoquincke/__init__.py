"""elastoquincke — elasto-electro-hydrodynamics of a Quincke sphere with an elastic filament.

Implements Zhu & Stone, "Harnessing elasticity to generate self-oscillation via an
electrohydrodynamic instability" (J. Fluid Mech.): the coupled particle–filament simulator (§2,
Appendix A), the linear stability theory (§4, Appendices B–C), the two-rod minimal model (§5,
Appendix D) and tools beyond the paper.

The front door is :func:`simulate`::

    from elastoquincke import Params, Numerics, simulate
    result = simulate(Params(E=1.5, mu=635, alpha=0.3), Numerics(t_end=200))
    result.status, result.message   # "completed" / "blown_up" / "interrupted", and why
    result.dataset                  # xarray.Dataset with units and long names
    result.summary()                # regime, amplitude, period, growth rate, swim speed …

Names exported here: :class:`Params`, :class:`Numerics`, :func:`load_toml`, :class:`ParameterError`
(parameters, :mod:`elastoquincke.params`); :func:`simulate`, :func:`resume` (run control);
:func:`simulate_minimal` (the two-rod minimal model); :class:`Result` (what every front door
returns); :func:`open_run` (a run file as a Dataset); ``__version__``. ``import elastoquincke`` loads
only the parameter module: the others, with NumPy, xarray, SciPy and the compiled kernels, are
imported when a name is first used.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ._version import __version__
from .params import Numerics, ParameterError, Params, load_toml

if TYPE_CHECKING:  # what static tools see; at run time these are loaded by __getattr__
    from .io import open_run
    from .minimal import simulate_minimal
    from .result import Result
    from .simulation import resume, simulate

__all__ = [
    "__version__",
    "Params",
    "Numerics",
    "ParameterError",
    "load_toml",
    "simulate",
    "resume",
    "simulate_minimal",
    "Result",
    "open_run",
]

#: name → module (relative to this package) that defines it, imported on first use.
_LAZY = {
    "simulate": ".simulation",
    "resume": ".simulation",
    "simulate_minimal": ".minimal",
    "Result": ".result",
    "open_run": ".io",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__() -> list[str]:
    return sorted(set(__all__) | {n for n in globals() if n.startswith("__")})
