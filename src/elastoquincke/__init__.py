"""elastoquincke — elasto-electro-hydrodynamics of a Quincke sphere with an elastic filament.

Implements Zhu & Stone, "Harnessing elasticity to generate self-oscillation via an
electrohydrodynamic instability" (J. Fluid Mech.): the coupled particle–filament simulator (§2,
Appendix A), the linear stability theory (§4, Appendices B–C), the two-rod minimal model (§5,
Appendix D) and tools beyond the paper.

The front door is :func:`simulate`::

    from elastoquincke import Params, Numerics, simulate
    result = simulate(Params(E=1.5, mu=635, alpha=0.3), Numerics(t_end=200))
    result.dataset          # xarray.Dataset with units and long names
"""

from ._version import __version__
from .params import Numerics, ParameterError, Params, load_toml

__all__ = ["__version__", "Params", "Numerics", "ParameterError", "load_toml", "simulate", "resume", "Result"]


def __getattr__(name):  # lazy: keep `import elastoquincke` light
    if name in ("simulate", "resume"):
        from . import simulation

        return getattr(simulation, name)
    if name == "Result":
        from .result import Result

        return Result
    raise AttributeError(name)
