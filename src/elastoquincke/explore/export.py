"""The explorer's settings as a run: a TOML file for ``elastoquincke run --config`` and a command line.

Both describe a run from t = 0 with the current parameters (not a continuation of the explorer's
state, which may have been steered through other parameters on the way). The TOML has the
``[params]`` and ``[numerics]`` tables that :func:`elastoquincke.params.load_toml` reads; values are
written with Python's shortest round-trip form, so reading them back gives the same floats. Fields are
written when they differ from their defaults, so a 3D run exports ``motion = "3d"``, its scheme and
``eps_P_out`` (``--motion 3d --scheme paper --eps-P-out …`` on the command line).
"""

from __future__ import annotations

import dataclasses
import shlex
from typing import Any

from ..params import Numerics, Params

__all__ = ["to_toml", "to_command", "export_numerics"]

#: Always written (the rest only when it differs from the default).
_ALWAYS_PARAMS = ("E", "mu", "alpha")
_ALWAYS_NUMERICS = ("n", "dt", "t_end")
#: field name → flag of ``elastoquincke run``, where it is not ``--`` + the name with ``_`` → ``-``
_FLAGS = {"E": "--E", "R": "--R", "S": "--S", "eps_P": "--eps-P"}


def export_numerics(numerics: Numerics) -> Numerics:
    """``numerics`` with ``save_every`` / ``shape_every`` put on the time grid (whole numbers of steps,
    what the run actually uses and what ``elastoquincke run`` requires)."""
    save = numerics.save_stride * numerics.dt
    shape = numerics.shape_stride * numerics.dt
    changes = {}
    if abs(save - numerics.save_every) > 1e-12 * save:
        changes["save_every"] = round(save, 12)
    if abs(shape - numerics.shape_every) > 1e-12 * shape:
        changes["shape_every"] = round(shape, 12)
    return numerics.replace(**changes) if changes else numerics


def _items(obj, always: tuple[str, ...]) -> list[tuple[str, Any]]:
    out = []
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if f.name in always or value != f.default:
            out.append((f.name, value))
    return out


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, (list, tuple)):  # Params.clamps: an array of (clamp_angle, clamp_tangent_angle)
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return '"' + str(value).replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_toml(params: Params, numerics: Numerics) -> str:
    """The TOML text of a run with these settings (``elastoquincke run --config FILE --out run.nc``)."""
    numerics = export_numerics(numerics)
    lines = ["# elastoquincke run --config this.toml --out run.nc  (exported by elastoquincke explore)",
             "[params]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in _items(params, _ALWAYS_PARAMS)]
    lines += ["", "[numerics]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in _items(numerics, _ALWAYS_NUMERICS)]
    return "\n".join(lines) + "\n"


def _flag(name: str, value: Any) -> list[str]:
    if name == "filament":
        return [] if value else ["--no-filament"]
    if name == "clamps":  # run --clamps "b1,c1;b2,c2"
        return ["--clamps", ";".join(",".join(repr(x) for x in pair) for pair in value)]
    flag = _FLAGS.get(name, "--" + name.replace("_", "-"))
    return [flag, repr(value) if isinstance(value, float) else str(value)]


def to_command(params: Params, numerics: Numerics, out: str = "explore-run.nc") -> str:
    """The ``elastoquincke run …`` command line of a run with these settings."""
    numerics = export_numerics(numerics)
    args = ["elastoquincke", "run"]
    for k, v in _items(params, _ALWAYS_PARAMS) + _items(numerics, _ALWAYS_NUMERICS):
        args += _flag(k, v)
    args += ["--out", out]
    return shlex.join(args)
