"""The click application shared by every CLI module, and small helpers for flags.

Each ``cli/<area>.py`` module adds its commands to :data:`main` with ``@main.command()`` (or a
sub-group); ``cli/__init__.py`` imports them all.
"""

from __future__ import annotations

import json
import math
import sys
from typing import Any

import click
import numpy as np

from ..params import ParameterError


class _App(click.Group):
    """A group that turns :class:`ParameterError` into a clean usage error (exit code 2)."""

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except ParameterError as exc:
            raise click.UsageError(str(exc), ctx) from None


@click.group(cls=_App, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="elastoquincke")
def main() -> None:
    """elastoquincke: a Quincke sphere with an elastic filament under a DC field (Zhu & Stone, JFM).

    Every quantity is dimensionless as in the paper; names follow its symbols (E, mu, alpha, ...).
    """


def parse_values(spec: str | float | int | None, name: str) -> list[float] | None:
    """Parse a flag value: a number ``635``, a list ``600,635,2000`` or a range ``start:stop:step``.

    A range includes ``stop`` when it falls on the grid (within 1e-9 of a step).
    """
    if spec is None:
        return None
    if isinstance(spec, (int, float)):
        return [float(spec)]
    text = str(spec).strip()
    try:
        if ":" in text:
            parts = [float(p) for p in text.split(":")]
            if len(parts) != 3:
                raise ValueError
            start, stop, step = parts
            if step <= 0 or stop < start:
                raise ParameterError(
                    f"--{name} range {text!r} needs step > 0 and stop >= start (start:stop:step)"
                )
            count = int(math.floor((stop - start) / step + 1e-9)) + 1
            return [float(v) for v in start + step * np.arange(count)]
        return [float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise ParameterError(
            f"--{name} must be a number, a list like 600,635,2000 or a range start:stop:step; got {text!r}"
        ) from None


def single_value(spec: str | None, name: str) -> float | None:
    values = parse_values(spec, name)
    if values is None:
        return None
    if len(values) != 1:
        raise ParameterError(f"--{name} takes one value here, got {len(values)}")
    return values[0]


def _clean(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def echo_json(obj: Any) -> None:
    """Print one JSON object (NaN/inf become null so that any JSON parser reads it)."""
    click.echo(json.dumps(_clean(obj), indent=None, sort_keys=False))


def echo_table(rows: list[dict[str, Any]], file=None) -> None:
    """Print rows of dicts as an aligned text table."""
    if not rows:
        return
    cols = list(rows[0])
    fmt = lambda v: f"{v:.6g}" if isinstance(v, float) else str(v)  # noqa: E731
    cells = [[fmt(r.get(c, "")) for c in cols] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(cols)]
    out = file or sys.stdout
    click.echo("  ".join(c.rjust(w) for c, w in zip(cols, widths)), file=out)
    for row in cells:
        click.echo("  ".join(v.rjust(w) for v, w in zip(row, widths)), file=out)
