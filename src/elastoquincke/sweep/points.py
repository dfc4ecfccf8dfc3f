"""Points of a sweep and their keys: the axes, canonical values, :class:`Point`, :func:`point_key`,
:func:`grid`.

A point's key is a readable prefix (``E1.5_mu635_alpha0.3``) and a SHA-256 digest of the canonical JSON
of every field that changes its run, so the same point always has the same file whatever grid it
belongs to. Full-model points hash every field of ``Params`` and ``Numerics``; minimal-model points hash
``Params``, the fields of ``Numerics`` the two-rod model uses (``t_end``, ``save_every``, ``theta0``,
``eps_P``, and ``stop`` when not the default) and the integrator settings of
:class:`~elastoquincke.minimal.MinimalNumerics` (``method``, ``rtol``, ``atol``, ``max_step``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..params import Numerics, ParameterError, Params

#: Names of the physical and numerical parameters, as the CLI and the files spell them.
#: (``clamps``, the clamp list of several filaments, is not a sweep axis: the table keeps its columns)
PARAM_NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Params) if f.name != "clamps")
NUMERIC_NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Numerics))
AXIS_NAMES: tuple[str, ...] = PARAM_NAMES + NUMERIC_NAMES
#: Fields of ``Numerics`` that a run of the minimal model reads (the others do not enter its key).
MINIMAL_NUMERIC_NAMES: tuple[str, ...] = ("t_end", "save_every", "eps_P", "theta0")
#: Integrator settings of a minimal-model point (:class:`~elastoquincke.minimal.MinimalNumerics`),
#: accepted as values or axes of minimal sweeps and part of their keys.
INTEGRATOR_NAMES: tuple[str, ...] = ("method", "rtol", "atol", "max_step")

#: Integrator settings that are not also fields of ``Numerics`` (the columns a minimal sweep adds).
INTEGRATOR_ONLY_NAMES: tuple[str, ...] = tuple(k for k in INTEGRATOR_NAMES if k not in NUMERIC_NAMES)


def allowed_names(model: str = "full") -> tuple[str, ...]:
    """The parameter names a point of ``model`` accepts, each once: :data:`AXIS_NAMES`, and for the
    minimal model also its integrator settings (``rtol``/``atol`` of a minimal point are those of
    :class:`~elastoquincke.minimal.MinimalNumerics`, not the full model's step-size control)."""
    return AXIS_NAMES + (INTEGRATOR_ONLY_NAMES if model == "minimal" else ())


#: ``full``: :func:`elastoquincke.simulate` (sphere + filament, or a lone sphere with
#: ``filament=False``); ``minimal``: the two-rod model of §5 (:func:`elastoquincke.minimal.simulate_minimal`).
MODELS = ("full", "minimal")

#: Summary quantities copied from :func:`elastoquincke.analysis.summarize` into the table.
SUMMARY_COLUMNS: tuple[str, ...] = (
    "regime",
    "omega_amplitude",
    "omega_mean",
    "period",
    "growth_rate",
    "growth_rate_stderr",
    "frequency",
    "swim_speed",
    "omega1_amplitude",
    "reason",
)
#: Bookkeeping columns: ``status`` is ``completed``, ``failed`` or (not yet run) ``pending``;
#: ``run_status`` the simulator's own status (``completed``, ``blown_up``, ``error``, ``crashed``);
#: ``t_stopped`` and ``stopped_when_decided`` the run's attributes of the same names when it stopped
#: when decided (``stop="decided"``: the time and ``"<regime>: <reason>"``), else NaN and empty.
STATUS_COLUMNS: tuple[str, ...] = (
    "status", "run_status", "message", "wall_time_s", "t_reached", "t_stopped", "stopped_when_decided", "key"
)
TABLE_COLUMNS: tuple[str, ...] = AXIS_NAMES + ("model",) + SUMMARY_COLUMNS + STATUS_COLUMNS

#: Decimated Ω(t) kept in a point file: at most this many samples (min/max per bin, see
#: :func:`decimate_indices`), enough to draw Ω(t) of a long run faithfully.
DEFAULT_SERIES_SAMPLES = 4000
#: Variables kept (decimated) in a point file when the run has them.
SERIES_VARIABLES = ("omega", "y_p", "z_p", "omega1", "theta1")
#: Runs of at least this many time steps stream to ``partial/`` with checkpoints (a killed point
#: continues from there); shorter ones run in memory, which saves the cost of the part files (about a
#: second per run) and loses at most a short run when killed.
STREAM_MIN_STEPS = 20_000
#: Most points of one grid (a sweep of more is refused before anything is computed).
MAX_POINTS = 100_000
#: Bump to invalidate every stored point (part of each key).
STORE_VERSION = 1
MANIFEST_FORMAT = "elastoquincke-sweep"
#: While a sweep runs its table is rewritten at most this often (seconds).
TABLE_INTERVAL_S = 30.0
#: Temporary files older than this are left-overs of killed writers and are removed.
STALE_TMP_S = 3600.0



#: Parameters whose values are words (``scheme``, ``stop``, the minimal model's ``method`` …).
_TEXT_FIELDS: frozenset[str] = frozenset(
    [f.name for cls in (Params, Numerics) for f in dataclasses.fields(cls) if isinstance(f.default, str)]
    + ["method"]
)


#: Parameters whose values are true/false (``filament``, and any flag added later).
_BOOL_FIELDS: frozenset[str] = frozenset(
    f.name for cls in (Params, Numerics) for f in dataclasses.fields(cls) if isinstance(f.default, bool)
) | {"filament"}


def _canon(name: str, value: Any) -> Any:
    """A canonical value of parameter ``name``: int ``n``, bool ``filament`` (and every other
    true/false field), str ``scheme`` (and every
    other word-valued field), and
    floats rounded to 12 significant digits (so that a range 0.1:0.5:0.1 gives 0.3, not
    0.30000000000000004, and the same point always has the same key)."""
    if name == "n":
        v = float(value)
        if not v.is_integer():
            raise ParameterError(f"n (grid points on the filament) must be an integer, got {value!r}")
        return int(v)
    if name in _BOOL_FIELDS:
        if isinstance(value, str):
            low = value.strip().lower()
            if low in ("1", "true", "yes"):
                return True
            if low in ("0", "false", "no"):
                return False
            raise ParameterError(f"{name} must be true or false, got {value!r}")
        return bool(value)
    if name in _TEXT_FIELDS:
        return str(value)
    if isinstance(value, (bool, np.bool_)):
        raise ParameterError(f"{name} must be a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    return float(f"{v:.12g}")


def canonical(name: str, value: Any) -> Any:
    """The canonical value of a parameter as it appears in keys, files and tables."""
    return _canon(name, value)


def default_cache_dir() -> Path:
    """``$ELASTOQUINCKE_CACHE`` if set, else ``~/.cache/elastoquincke``."""
    env = os.environ.get("ELASTOQUINCKE_CACHE")
    if env:
        return Path(env).expanduser()
    return Path.home() / ".cache" / "elastoquincke"


def _fmt(v: float) -> str:
    return f"{v:.10g}"


#: The fields of ``Params`` and ``Numerics`` when the store format was fixed (store version 1). A field
#: added later enters a key only when it differs from its default, so that adding an option to
#: ``Params`` or ``Numerics`` keeps every existing key (and cache) valid.
KEY_FIELDS_V1: frozenset[str] = frozenset(
    ("E", "mu", "alpha", "eps", "R", "S", "beta_p", "filament")
    + ("n", "dt", "t_end", "save_every", "shape_every", "eps_P", "theta0", "scheme")
    + ("max_inextensibility_error",)
)


_NUMERIC_DEFAULTS: dict[str, Any] = {f.name: f.default for f in dataclasses.fields(Numerics)}


def _keyed(obj: Any) -> dict[str, Any]:
    """The fields of a ``Params`` or ``Numerics`` that enter a key (see :data:`KEY_FIELDS_V1`)."""
    out = {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if f.name in KEY_FIELDS_V1 or v != f.default:
            out[f.name] = v
    return out


def point_key(params: Params, numerics: Numerics, model: str = "full", integrator: Any = None) -> str:
    """Stable file name of a point: readable prefix + SHA-256 of every field that changes its run.

    ``model="full"``: every field of ``params`` and ``numerics`` (fields added after the first store
    version only when they differ from their default, so existing keys stay valid).
    ``model="minimal"``: ``params``, the fields of ``numerics`` the two-rod model reads
    (:data:`MINIMAL_NUMERIC_NAMES`, and ``stop`` when it is not the default ``"t_end"``) and the
    integrator settings ``method``, ``rtol``, ``atol``, ``max_step`` of ``integrator`` (a
    :class:`~elastoquincke.minimal.MinimalNumerics`; default: the model's defaults), so that a change
    of integrator never reuses a stale point and a run stopped when decided is never taken for a
    full-length one (nor the other way round).
    """
    if model == "minimal":
        if integrator is None:
            from ..minimal.numerics import MinimalNumerics

            integrator = MinimalNumerics()
        nm = numerics.to_dict()
        values = {
            **_keyed(params),  # fields added to Params later enter only when not the default
            **{k: nm[k] for k in MINIMAL_NUMERIC_NAMES},
            **{k: getattr(integrator, k) for k in INTEGRATOR_NAMES},
            "model": model,
            "store_version": STORE_VERSION,
        }
        if numerics.stop != _NUMERIC_DEFAULTS["stop"]:  # added later: only when not the default
            values["stop"] = numerics.stop
    else:
        values = {**_keyed(params), **_keyed(numerics), "model": model, "store_version": STORE_VERSION}
    text = json.dumps(values, sort_keys=True, separators=(",", ":"))
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    prefix = "" if model == "full" else f"{model}_"
    if not params.filament:
        prefix += "sphere_"
    return f"{prefix}E{_fmt(params.E)}_mu{_fmt(params.mu)}_alpha{_fmt(params.alpha)}_{digest}"


@dataclasses.dataclass(frozen=True)
class Point:
    """One run of a sweep: the physical groups, the numerics, the model and (minimal model) the
    integrator settings.

    ``integrator`` is a :class:`~elastoquincke.minimal.MinimalNumerics` for ``model="minimal"``
    (default: the model's defaults, with ``t_end``, ``save_every``, ``theta0``, ``eps_P`` taken from
    ``numerics``); it must be ``None`` for the full model.
    """

    params: Params
    numerics: Numerics
    model: str = "full"
    integrator: Any = None

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ParameterError(f"model must be one of {', '.join(MODELS)}, got {self.model!r}")
        if self.model == "minimal":
            from ..minimal.numerics import MinimalNumerics

            integ = self.integrator if self.integrator is not None else MinimalNumerics()
            if not isinstance(integ, MinimalNumerics):
                raise ParameterError(
                    f"integrator must be an elastoquincke.minimal.MinimalNumerics, got {type(integ).__name__}"
                )
            nm = self.numerics
            integ = integ.replace(t_end=nm.t_end, save_every=nm.save_every, theta0=nm.theta0, eps_P=nm.eps_P,
                                  stop=nm.stop)
            object.__setattr__(self, "integrator", integ)
        elif self.integrator is not None:
            raise ParameterError("integrator settings (method, rtol, atol, max_step) are for model='minimal'")

    @classmethod
    def from_values(cls, values: Mapping[str, Any], model: str = "full") -> Point:
        """Build from a flat mapping of parameter names (``E``, ``mu``, ``dt``, …) to values; with
        ``model="minimal"`` also ``method``, ``rtol``, ``atol``, ``max_step``."""
        allowed = allowed_names(model)
        unknown = sorted(set(values) - set(allowed))
        if unknown:
            raise ParameterError(
                f"unknown parameter(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}"
            )
        missing = [k for k in ("E", "mu", "alpha") if values.get(k) is None]
        if missing:
            raise ParameterError("missing " + ", ".join(missing) + " (give a value, a list or a range)")
        p = {k: _canon(k, v) for k, v in values.items() if k in PARAM_NAMES and v is not None}
        own = INTEGRATOR_NAMES if model == "minimal" else ()  # the integrator's, not the full model's
        n = {k: _canon(k, v) for k, v in values.items()
             if k in NUMERIC_NAMES and k not in own and v is not None}
        integ = None
        if model == "minimal":
            from ..minimal.numerics import MinimalNumerics

            i = {k: _canon(k, v) for k, v in values.items() if k in INTEGRATOR_NAMES and v is not None}
            integ = MinimalNumerics(**i)
        return cls(Params(**p), Numerics(**n), model, integ)

    def values(self) -> dict[str, Any]:
        """Every parameter as a flat dict (the table's leading columns; minimal points add the
        integrator settings)."""
        out = {**self.params.to_dict(), **self.numerics.to_dict()}
        if self.integrator is not None:
            out.update({k: getattr(self.integrator, k) for k in INTEGRATOR_NAMES})
            if out["max_step"] is None:
                del out["max_step"]
        return out

    @property
    def key(self) -> str:
        return point_key(self.params, self.numerics, self.model, self.integrator)

    def label(self) -> str:
        return f"E={_fmt(self.params.E)} mu={_fmt(self.params.mu)} alpha={_fmt(self.params.alpha)}"


def _axis_values(name: str, values: Any) -> list[Any]:
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        values = [values]
    out: list[Any] = []
    for v in values:
        c = _canon(name, v)
        if c not in out:
            out.append(c)
    if not out:
        raise ParameterError(f"axis {name} has no values")
    return out


def grid(
    axes: Mapping[str, Any], base: Mapping[str, Any] | None = None, *, model: str = "full"
) -> list[Point]:
    """The product of ``axes`` (name → value or list of values) over ``base`` (fixed values).

    Axes are taken in the canonical order of :data:`AXIS_NAMES` (``E``, ``mu``, ``alpha``, … ``n``,
    ``dt``, ``t_end`` …), the last varying fastest; duplicate points are dropped. Every point is
    validated (``ParameterError`` names the parameter).
    """
    allowed = allowed_names(model)
    unknown = sorted((set(axes) | set(base or {})) - set(allowed))
    if unknown:
        raise ParameterError(f"unknown parameter(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}")
    names = [n for n in allowed if n in axes and axes[n] is not None]
    lists = [_axis_values(n, axes[n]) for n in names]
    size = math.prod(len(v) for v in lists)
    if size > MAX_POINTS:
        shape = " x ".join(f"{len(v)} {n}" for n, v in zip(names, lists))
        raise ParameterError(f"the grid has {size} points ({shape}); at most {MAX_POINTS} are allowed")
    points: list[Point] = []
    seen: set[str] = set()
    for combo in itertools.product(*lists):
        values = {k: v for k, v in (base or {}).items() if v is not None}
        values.update(zip(names, combo))
        p = Point.from_values(values, model)
        if p.key not in seen:
            seen.add(p.key)
            points.append(p)
    return points
