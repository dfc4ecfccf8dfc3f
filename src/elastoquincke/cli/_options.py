"""Validated click parameter types and the option blocks that several commands share.

Every check here runs while click parses the command line, before anything is computed, and a bad value
is a one-line usage error (exit code 2) that names the option, e.g.
``Error: Invalid value for '--dt': must be > 0, got -1``. Use them in any command::

    from ._options import FINITE, POSITIVE, POSITIVE_INT, GRID_POINTS, OutFile, OutDir, VALUES

    @main.command()
    @click.option("--dt", type=POSITIVE, default=5e-3)            # finite and > 0
    @click.option("--S", "S", type=POSITIVE, default=None)        # same option, same type everywhere
    @click.option("--n", type=GRID_POINTS, default=201)           # integer >= MIN_GRID_POINTS
    @click.option("--mu", type=VALUES, required=True)             # 635 | 600,635 | 500:700:50 -> list
    @click.option("--plot", type=OutFile(IMAGE), default=None)    # writable path, matplotlib extension
    @click.option("--out", type=OutFile((".nc",)), default="r.nc")
    @click.option("--out", type=OutDir(), default=".")            # a folder (created if missing)
    @figure_options                                               # or runner_options, physics_options
    def cmd(dt, S, n, mu, plot, out): ...

Types: :class:`Float` (finite; optional bounds ``gt``/``ge``/``lt``/``le``), :class:`Values` (a value, a
list or a range ``start:stop:step``, each finite and within the same bounds), :class:`OutFile`,
:class:`OutDir`. Instances: :data:`FINITE`, :data:`POSITIVE`, :data:`NONNEGATIVE`, :data:`POSITIVE_INT`,
:data:`NONNEGATIVE_INT`, :data:`GRID_POINTS`, :data:`VALUES`, :data:`POSITIVE_VALUES`,
:data:`NONNEGATIVE_VALUES`. Physical ranges beyond these (e.g. ``eps < exp(-1/2)``) stay with
:class:`elastoquincke.params.Params`, whose :class:`~elastoquincke.params.ParameterError` the command
group turns into the same kind of error.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import click

from ..params import EPS_MAX, HYDRODYNAMICS, MIN_GRID_POINTS, ParameterError

__all__ = [
    "Float",
    "Values",
    "OutFile",
    "OutDir",
    "FINITE",
    "POSITIVE",
    "NONNEGATIVE",
    "POSITIVE_INT",
    "NONNEGATIVE_INT",
    "GRID_POINTS",
    "VALUES",
    "POSITIVE_VALUES",
    "NONNEGATIVE_VALUES",
    "IMAGE",
    "NETCDF",
    "apply",
    "physics_options",
    "runner_options",
    "hydrodynamics_option",
]

#: Extensions matplotlib's ``savefig`` writes with its standard backends (checked against matplotlib in
#: the tests; listed here so that validating a path does not import matplotlib).
IMAGE = (".png", ".pdf", ".svg", ".svgz", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff", ".webp", ".pgf",
         ".raw", ".rgba")
NETCDF = (".nc",)


def _bounds_text(gt, ge, lt, le) -> str:
    parts = []
    if gt is not None:
        parts.append(f"> {gt:g}")
    if ge is not None:
        parts.append(f">= {ge:g}")
    if lt is not None:
        parts.append(f"< {lt:g}")
    if le is not None:
        parts.append(f"<= {le:g}")
    return " and ".join(parts)


def _in_bounds(v: float, gt, ge, lt, le) -> bool:
    return not ((gt is not None and not v > gt) or (ge is not None and not v >= ge)
                or (lt is not None and not v < lt) or (le is not None and not v <= le))


class Float(click.ParamType):
    """A finite float (NaN and ±inf rejected), optionally within bounds."""

    name = "float"

    def __init__(self, *, gt: float | None = None, ge: float | None = None, lt: float | None = None,
                 le: float | None = None):
        self.bounds = (gt, ge, lt, le)

    def convert(self, value: Any, param, ctx) -> float:
        if isinstance(value, float) and math.isfinite(value) and _in_bounds(value, *self.bounds):
            return value
        try:
            v = float(value)
        except (TypeError, ValueError):
            self.fail(f"{value!r} is not a number", param, ctx)
        if not math.isfinite(v):
            self.fail(f"must be a finite number, got {value}", param, ctx)
        if not _in_bounds(v, *self.bounds):
            self.fail(f"must be {_bounds_text(*self.bounds)}, got {value}", param, ctx)
        return v


class Values(click.ParamType):
    """A number ``635``, a list ``600,635,2000`` or a range ``start:stop:step`` → list of floats, each
    finite and within the bounds (see :func:`elastoquincke.cli._app.parse_values`)."""

    name = "values"

    def __init__(self, *, gt: float | None = None, ge: float | None = None):
        self.bounds = (gt, ge, None, None)

    def convert(self, value: Any, param, ctx) -> list[float]:
        if isinstance(value, list):
            return value
        from ._app import parse_values

        try:
            values = parse_values(value, param.name if param is not None else "value")
        except ParameterError as exc:
            msg = str(exc).split(" ", 1)[1] if str(exc).startswith("--") else str(exc)
            self.fail(msg, param, ctx)
        if not values:
            self.fail("needs at least one value", param, ctx)
        bad = [v for v in values if not _in_bounds(v, *self.bounds)]
        if bad:
            self.fail(f"must be {_bounds_text(*self.bounds)}, got {bad[0]:g}", param, ctx)
        return values


def _check_writable_dir(d: Path, what: str, fail: Callable[[str], None]) -> None:
    if not d.exists():
        fail(f"{what} {str(d)!r} does not exist")
    if not d.is_dir():
        fail(f"{what} {str(d)!r} is not a directory")
    if not os.access(d, os.W_OK | os.X_OK):
        fail(f"{what} {str(d)!r} is not writable")


class OutFile(click.ParamType):
    """An output file: not empty, not a directory, its folder exists and is writable, and (when
    ``extensions`` is given) its extension is one of them (e.g. :data:`IMAGE`). Returns a string."""

    name = "file"

    def __init__(self, extensions: Sequence[str] | None = None):
        self.extensions = tuple(e.lower() for e in extensions) if extensions else None

    def convert(self, value: Any, param, ctx) -> str:
        def fail(msg: str):
            self.fail(msg, param, ctx)

        text = os.fspath(value) if isinstance(value, os.PathLike) else str(value)
        if not text.strip():
            fail("the path is empty")
        p = Path(text).expanduser()
        if p.is_dir() or text.endswith(("/", os.sep)):
            fail(f"{text!r} is a directory, not a file")
        if self.extensions is not None and p.suffix.lower() not in self.extensions:
            shown = ", ".join(e.lstrip(".") for e in self.extensions[:8])
            fail(f"{text!r}: extension {p.suffix or '(none)'!r} not supported; use one of {shown}")
        _check_writable_dir(p.parent if str(p.parent) else Path("."), "folder", fail)
        if p.exists() and not os.access(p, os.W_OK):
            fail(f"{text!r} exists and is not writable")
        return str(p)


class OutDir(click.ParamType):
    """An output folder: not empty, not a file; if it does not exist yet, its nearest existing parent
    is a writable folder (the command creates it). Returns a string."""

    name = "directory"

    def convert(self, value: Any, param, ctx) -> str:
        def fail(msg: str):
            self.fail(msg, param, ctx)

        text = os.fspath(value) if isinstance(value, os.PathLike) else str(value)
        if not text.strip():
            fail("the path is empty")
        p = Path(text).expanduser()
        if p.exists():
            if not p.is_dir():
                fail(f"{text!r} is a file, not a directory")
            _check_writable_dir(p, "folder", fail)
            return str(p)
        parent = p.parent
        while not parent.exists() and parent != parent.parent:
            parent = parent.parent
        if not parent.is_dir():
            fail(f"cannot create {text!r}: {str(parent)!r} is not a directory")
        _check_writable_dir(parent, "cannot create it: folder", fail)
        return str(p)


FINITE = Float()
POSITIVE = Float(gt=0)
NONNEGATIVE = Float(ge=0)
POSITIVE_INT = click.IntRange(min=1)
NONNEGATIVE_INT = click.IntRange(min=0)
GRID_POINTS = click.IntRange(min=MIN_GRID_POINTS)
VALUES = Values()
POSITIVE_VALUES = Values(gt=0)
NONNEGATIVE_VALUES = Values(ge=0)


def apply(options: Sequence[Callable]) -> Callable:
    """Decorate a command with a list of ``click.option(...)`` decorators, in the order listed."""

    def deco(f):
        for o in reversed(list(options)):
            f = o(f)
        return f

    return deco


#: --eps, --R, --S (the physical ratios that default in :class:`~elastoquincke.params.Params`) and --json.
PHYSICS_OPTIONS = [
    click.option("--eps", default=0.01, type=Float(gt=0, lt=EPS_MAX), show_default=True,
                 help="filament slenderness a/L (< exp(-1/2))"),
    click.option("--R", "R", default=None, type=NONNEGATIVE,
                 help="conductivity ratio sigma_p/sigma_s (default 2.3e-7)"),
    click.option("--S", "S", default=None, type=POSITIVE,
                 help="permittivity ratio eps_p/eps_s (default 0.84)"),
    click.option("--json", "as_json", is_flag=True, help="print one JSON object"),
]
physics_options = apply(PHYSICS_OPTIONS)

#: --hydrodynamics: the paper's local drag or the RPY interaction model (Params.hydrodynamics).
hydrodynamics_option = click.option(
    "--hydrodynamics", type=click.Choice(HYDRODYNAMICS), default="local", show_default=True,
    help="hydrodynamic interactions: local (the paper) or rpy (Rotne-Prager-Yamakawa blobs: the "
         "filament's nonlocal self-interaction and the sphere-filament coupling)")

#: --workers, --scheduler, --scheduler-file, --progress/--no-progress (sweeps and figures).
RUNNER_OPTIONS = [
    click.option("--workers", type=POSITIVE_INT, default=None,
                 help="local worker processes (default: all cores; 1 for a fast figure)"),
    click.option("--scheduler", default=None, metavar="ADDRESS", help="Dask scheduler, e.g. tcp://HOST:8786"),
    click.option("--scheduler-file", "scheduler_file", type=click.Path(exists=True, dir_okay=False),
                 default=None, help="Dask scheduler file"),
    click.option("--progress/--no-progress", default=True, show_default=True, help="progress bars (stderr)"),
]
runner_options = apply(RUNNER_OPTIONS)
