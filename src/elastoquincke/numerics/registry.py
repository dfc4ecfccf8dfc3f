"""The time schemes of the simulator and :func:`make_stepper`, which builds the stepper of a run.

One table, :data:`SCHEME_TABLE`, lists every scheme: its name, order in Δt, a one-line description,
a stability hint for blow-up messages, its default Δt, and, per model variant, where its stepper is built (a
``"module:function"`` path, imported only when a stepper is made). This module imports nothing but the
standard library, so :mod:`elastoquincke.params` takes the allowed scheme names from it, and listing
the schemes (``--help``, validation) never loads compiled kernels.

Model variants: ``"full"`` — the sphere with its planar filament (``Params(filament=True)``);
``"particle"`` — the lone sphere (``Params(filament=False)``); ``"full3d"`` and ``"particle3d"`` — the
same in three dimensions (``Params(motion="3d")``, :mod:`.three_d`); ``"full-rpy"`` — the planar
sphere and filament with hydrodynamic interactions (``Params(hydrodynamics="rpy")``, :mod:`.hydro_bdf2`,
:mod:`.hydro_stepper`), ``"full3d-rpy"`` the same in 3D (:mod:`.hydro_bdf2_3d`, :mod:`.hydro_stepper_3d`);
``"multi3d"`` — several filaments on the sphere in 3D (``Params(motion="3d", clamps=...)``,
:mod:`.three_d_multi`); see :func:`model_of`.

A new scheme is one module with a ``build(params, numerics, backend)`` function that returns a stepper
(the interface is described in ``docs/architecture.md``), one :class:`SchemeInfo` entry below, and a
test. Builders raise ``ValueError`` for a ``backend`` they do not provide.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ..errors import ParameterError

if TYPE_CHECKING:  # annotations only: params imports this module
    from ..params import Numerics, Params

__all__ = ["SchemeInfo", "SCHEME_TABLE", "BACKENDS", "scheme_names", "scheme_info", "model_of",
           "make_stepper", "check_compatible"]

#: Implementations a caller may ask for: ``"numba"`` — compiled kernels (the default; the paper
#: scheme falls back to NumPy with a one-time warning when they cannot be compiled); ``"numpy"`` — the
#: straightforward NumPy/SciPy :class:`~.paper_numpy.PaperStepper` (``scheme="paper"`` only).
BACKENDS = ("numba", "numpy")


def _no_hint(params: Params, dt: float) -> str | None:
    return None


@dataclass(frozen=True)
class SchemeInfo:
    """What the simulator needs to know of a time scheme without building it.

    ``builders`` maps a model variant (:func:`model_of`) to ``"module:function"``, the function being
    called as ``function(params, numerics, backend)``. ``stability_hint(params, dt)`` returns a sentence
    for the blow-up message when Δt is known to be beyond the scheme's stability limit, else None.
    """

    name: str
    order: int
    description: str
    builders: Mapping[str, str]
    stability_hint: Callable[[Any, float], str | None] = field(default=_no_hint)
    #: True: the step size is chosen by error control (``Numerics.rtol``, ``atol``); ``Numerics.dt`` is
    #: the first step, and one ``step`` of the stepper goes from one saved sample to the next
    adaptive: bool = False
    #: The time step of ``Numerics(dt=None)`` (the default): the largest Δt at which the scheme meets
    #: the accuracy targets of issue 12 (σ_r at Ē = 1.5, μ̄ = 635 within 0.5 %, the μ̄ = 825 limit
    #: cycle's amplitude and period within 0.2 %, N = 201; benchmarks/work_precision.py), or its
    #: stability limit; for an adaptive scheme the first step and the unit of its sample grid.
    #: :class:`~elastoquincke.params.Numerics` lowers it to a divisor of ``save_every``.
    default_dt: float = 5e-3

    def builder(self, model: str) -> Callable:
        """The stepper builder of this scheme for ``model`` (imports its module)."""
        try:
            target = self.builders[model]
        except KeyError:
            have = [s.name for s in SCHEME_TABLE if model in s.builders]
            raise ValueError(
                f"scheme {self.name!r} has no stepper for the model {model!r} "
                f"(it has: {', '.join(self.builders)}); schemes with one: {', '.join(have) or 'none'}"
            ) from None
        module, _, attr = target.partition(":")
        return getattr(importlib.import_module(module), attr)


def _paper_hint(params: Params, dt: float) -> str | None:
    """Appendix A lags the penalty term of eq. fila_T: stable only for β_p·Δt ≲ 0.5 with the filament."""
    bdt = params.beta_p * dt
    if params.filament and bdt > 0.5:
        return (
            f"The paper's lagged-tension scheme is stable only for beta_p*dt <~ 0.5 (here "
            f"beta_p*dt = {bdt:.3g}): reduce dt to <= {0.5 / params.beta_p:.3g}."
        )
    return None


def _adaptive_hint(params: Params, dt: float) -> str:
    """A blow-up under step-size control: the controller found no step that keeps the solution finite."""
    return ("The step-size control of scheme 'bdf2-adaptive' could not keep the solution finite (or its "
            "steps fell below 1e-6*dt): lower rtol (Numerics.rtol) or increase n.")


_PKG = "elastoquincke.numerics"

#: Every time scheme, in the order they are listed to users (the first is not implied to be the default;
#: that is :attr:`elastoquincke.params.Numerics.scheme`).
SCHEME_TABLE: tuple[SchemeInfo, ...] = (
    SchemeInfo(
        name="bdf2",
        order=2,
        description="second-order BDF with the tension solved together with the shape",
        builders={"full": f"{_PKG}.bdf2:build", "particle": f"{_PKG}.particle:build",
                  "full3d": f"{_PKG}.three_d_bdf2:build", "particle3d": f"{_PKG}.three_d_bdf2:build",
                  "full-rpy": f"{_PKG}.hydro_bdf2:build", "full3d-rpy": f"{_PKG}.hydro_bdf2_3d:build"},
        # 0.025: σ_r 0.34 %, amplitude 0.045 %, period 0.051 % (0.03 meets them too, σ_r 0.498 %,
        # but does not divide the default save_every = 0.05; 0.04 misses σ_r, 0.91 %)
        default_dt=0.025,
    ),
    SchemeInfo(
        name="paper",
        order=1,
        description="the paper's Appendix A scheme: backward Euler with the tension lagged",
        builders={"full": f"{_PKG}.fast:build", "particle": f"{_PKG}.particle:build",
                  "full3d": f"{_PKG}.three_d_fast:build", "particle3d": f"{_PKG}.three_d_fast:build",
                  "full-rpy": f"{_PKG}.hydro_stepper:build", "multi3d": f"{_PKG}.three_d_multi:build",
                  "full3d-rpy": f"{_PKG}.hydro_stepper_3d:build"},
        stability_hint=_paper_hint,
        default_dt=5e-3,  # the paper's Δt, and β_p·Δt = 0.5 at β_p = 100 (its stability limit)
    ),
    SchemeInfo(
        name="bdf2-adaptive",
        order=2,
        description="bdf2 with error estimate and step-size control (Numerics.rtol, atol)",
        builders={"full": f"{_PKG}.bdf2_adaptive:build"},
        stability_hint=_adaptive_hint,
        adaptive=True,
        default_dt=5e-3,  # the first step with which its default rtol was measured
    ),
)

_BY_NAME = {s.name: s for s in SCHEME_TABLE}


def scheme_names() -> tuple[str, ...]:
    """Names of the registered schemes (what ``Numerics(scheme=...)`` accepts)."""
    return tuple(_BY_NAME)


def scheme_info(name: str) -> SchemeInfo:
    """The :class:`SchemeInfo` of a scheme; ``ValueError`` naming the known ones if there is none."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ValueError(f"unknown scheme {name!r}; known: {', '.join(_BY_NAME)}") from None


def model_of(params: Params) -> str:
    """The model variant a parameter set describes: ``"full"`` or ``"particle"``, with the suffix
    ``"3d"`` when ``params.motion == "3d"`` (``"full3d"``, ``"particle3d"``), and ``"-rpy"`` when
    ``params.hydrodynamics == "rpy"`` (``"full-rpy"``, :mod:`.hydro_stepper`); ``"multi3d"`` for
    several filaments in 3D (``Params.clamps`` with more than one pair, :mod:`.three_d_multi`)."""
    base = "full" if params.filament else "particle"
    base = base + "3d" if getattr(params, "motion", "planar") == "3d" else base
    if base == "full3d" and getattr(params, "n_filaments", 1) > 1:  # Params.clamps: several filaments
        return "multi3d"
    hydro = getattr(params, "hydrodynamics", "local")
    return base if hydro == "local" else f"{base}-{hydro}"


def make_stepper(params: Params, numerics: Numerics, backend: str | None = None):
    """The stepper for a parameter set: the scheme ``numerics.scheme`` for the model of ``params``.

    ``backend``: None or ``"numba"`` — the compiled implementation (``scheme="paper"``:
    :class:`~.fast.FastPaperStepper`, or the NumPy reference with a one-time warning on the
    ``elastoquincke.numerics`` logger if the kernels cannot be compiled); ``"numpy"`` — the reference
    :class:`~.paper_numpy.PaperStepper` (``scheme="paper"`` only). Both give the same trajectory to
    round-off. The lone sphere has one NumPy implementation for every backend.
    """
    if backend is not None and backend not in BACKENDS:
        raise ValueError(f"backend must be one of {', '.join(BACKENDS)} or None, got {backend!r}")
    info = scheme_info(numerics.scheme)
    if model_of(params) not in info.builders:
        check_compatible(params, numerics)  # ParameterError naming what is implemented
    return info.builder(model_of(params))(params, numerics, backend)


def check_compatible(params: Params, numerics: Numerics) -> None:
    """ParameterError unless ``params`` and ``numerics`` make a run together: the scheme
    ``numerics.scheme`` has a stepper for the model of ``params``
    (:func:`~elastoquincke.numerics.registry.model_of`; ``motion="3d"`` has ``scheme="bdf2"`` and
    ``"paper"``), and
    the 3D-only initial conditions ``eps_P_out`` and ``phi0`` are left at 0 for a planar run (never
    silently ignored)."""
    if params.motion != "3d":
        for name in ("eps_P_out", "phi0"):
            if getattr(numerics, name) != 0.0:
                raise ParameterError(f"{name} (3D initial condition) must be 0 with motion='planar', got "
                                     f"{getattr(numerics, name):g}; pass motion='3d' (--motion 3d)")
    if params.motion == "3d" and numerics.stop == "growth":
        raise ParameterError("stop='growth' (fit of the planar linear phase) is for motion='planar', got "
                             "motion='3d'; pass stop='decided' (--until decided)")
    info = scheme_info(numerics.scheme)
    model = model_of(params)
    if model in info.builders:
        return
    have = [name for name in scheme_names() if model in scheme_info(name).builders]
    if params.hydrodynamics != "local":
        raise ParameterError(
            f"hydrodynamics={params.hydrodynamics!r} is not implemented for scheme={numerics.scheme!r} "
            f"with the model {model!r} (implemented: "
            f"{', '.join(f'scheme={n!r}' for n in have) or 'none for this model'}; "
            "hydrodynamics='rpy' needs filament=True)")
    if model == "multi3d" and have:
        raise ParameterError(f"several filaments (clamps with {params.n_filaments} pairs) are implemented "
                             f"for scheme={' or '.join(map(repr, have))} only; pass scheme={have[0]!r} "
                             f"(got scheme={numerics.scheme!r})")
    if params.motion == "3d" and have:
        raise ParameterError(f"motion='3d' is implemented for scheme={' or '.join(map(repr, have))} only; "
                             f"pass scheme={have[0]!r} (got scheme={numerics.scheme!r})")
    raise ParameterError(f"scheme={numerics.scheme!r} has no stepper for the model {model!r} (schemes "
                         f"with one: {', '.join(have) or 'none'})")
