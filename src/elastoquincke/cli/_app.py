"""The click application shared by every CLI module: the lazy command group, the error handling, and
small helpers for flag values and printed output.

Start-up stays light: ``elastoquincke --help`` imports no command module. :data:`COMMANDS` is the one
table of commands: name → (module of this package that defines it, one-line summary shown by
``--help``). A command's module is imported only when that command runs (or shows its own ``--help``);
on import it adds its commands to :data:`main` with ``@main.command()`` (or ``@main.group()``) as
before. A new command is a row of :data:`COMMANDS` plus its ``@main.command()``.

Matplotlib's backend is chosen here, not on import of the library: a command that writes a figure calls
:func:`use_file_backend` before it draws.
"""

from __future__ import annotations

import gc
import importlib
import json
import math
import sys
from pathlib import Path
from typing import Any

import click

from ..params import ParameterError

#: name → (module in ``elastoquincke.cli``, one-line summary for ``elastoquincke --help``)
COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("run", "Simulate the sphere-filament object into a netCDF file."),
    "analyze": ("run", "Classify a run: regime, amplitude, period, growth rate."),
    "plot": ("run", "PNG of a run: Omega(t), trajectory, filament shapes."),
    "animate": ("run", "Animated GIF of the beating filament of a run."),
    "demo": ("run", "A short self-oscillation run, its plot and summary."),
    "sweep": ("sweep", "Run a grid of simulations (values, lists or ranges)."),
    "thresholds": ("sweep", "mu_cri1 and mu_cri2 at one (E, alpha) from simulations."),
    "minimal": ("minimal", "The two-rod minimal model of section 5."),
    "lsa": ("theory", "Complex growth rate sigma of the LSA (eq. hsig)."),
    "critical": ("theory", "Critical EEV number mu_cri1(E, alpha) of the onset."),
    "rigid-rod": ("theory", "Critical field and spin rate with a rigid rod (App. C)."),
    "design": ("theory", "Lab quantities with units to the dimensionless groups."),
    "stability": ("stability", "Exact linear stability of the stationary state."),
    "continue": ("stability", "Branches versus mu: stationary, spinning, periodic."),
    "stability-report": ("stability", "Tables and figures of the stability notes."),
    "ehd-validate": ("ehd", "Prescribed base oscillation of Table 1 vs the formulas."),
    "figure": ("figures", "Regenerate one paper figure from cached runs."),
    "reproduce": ("figures", "Regenerate every figure and an HTML page of them."),
    "explore": ("explore", "Live explorer in the browser: watch and steer a run."),
}


def use_file_backend() -> None:
    """Select matplotlib's non-interactive backend (Agg) before a command draws a figure to a file.

    Called by the commands that write figures, never on import of the library: a user of the Python
    API keeps the backend of their session.
    """
    import matplotlib

    matplotlib.use("Agg")


def _usage_error(exc: ParameterError, ctx: click.Context) -> click.UsageError:
    return click.UsageError(str(exc).splitlines()[0] if str(exc) else repr(exc), ctx)


class Command(click.Command):
    """A command that turns :class:`ParameterError` into a one-line usage error (exit code 2) whose
    hint points to the command's own ``--help``."""

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except ParameterError as exc:
            raise _usage_error(exc, ctx) from None


class Group(click.Group):
    """A group of :class:`Command` (sub-groups are :class:`Group` too), with the same error handling."""

    command_class = Command

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        rows = [(name, summary(cmd)) for name in self.list_commands(ctx)
                if (cmd := self.get_command(ctx, name)) is not None and not cmd.hidden]
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except ParameterError as exc:
            raise _usage_error(exc, ctx) from None


Group.group_class = Group  # sub-groups of a Group are Groups

_ABBREVIATIONS = ("Fig.", "Figs.", "eq.", "Eq.", "eqs.", "e.g.", "i.e.", "App.", "Sec.", "cf.", "vs.")


def summary(cmd: click.Command) -> str:
    """One-line summary of a command: its ``short_help``, else the first sentence of its help (a full
    stop after an abbreviation such as "Fig." does not end it), never cut mid-phrase."""
    if cmd.short_help:
        return cmd.short_help
    text = " ".join((cmd.help or "").split("\n\n")[0].split())
    words = text.split(" ")
    for i, w in enumerate(words):
        ends = i + 1 == len(words) or words[i + 1][:1].isupper()
        if w.endswith(".") and not w.endswith(_ABBREVIATIONS) and ends:
            return " ".join(words[: i + 1])
    return text


class _App(Group):
    """The top-level group: commands are listed from :data:`COMMANDS` and imported on demand."""

    def main(self, *args: Any, **kwargs: Any) -> Any:
        """click's entry point. When it runs as the program itself (:func:`_is_the_program`), Python's
        cyclic garbage collector is tuned for a process that imports much and then ends (issue 12.1):

        * while it goes, a young generation of :data:`GC_YOUNG_THRESHOLD` objects instead of 700, so
          that the ~2·10⁵ objects that importing numba and setting up its CPU target allocate are not
          walked ~250 times (and everything twice: ≈ 0.1 s of CPU before the first step of a `run`);
        * when the command is done, what is left is frozen (``gc.freeze()``) for the interpreter's
          exit, whose last collections would otherwise walk it all once more (≈ 0.15 s) only for the
          process to end: its memory goes back to the system either way.

        Nothing is skipped that a command needs: garbage is still collected while it runs, its files are
        written and closed, ``atexit`` handlers (logging, multiprocessing) run at the exit. A ``main``
        called from Python (tests, ``CliRunner``, a notebook) leaves the collector as it is.
        """
        program = kwargs.get("standalone_mode", True) and _is_the_program(self)
        if program:
            young, *older = gc.get_threshold()
            gc.set_threshold(max(young, GC_YOUNG_THRESHOLD), *older)
        try:
            return super().main(*args, **kwargs)
        finally:
            if program:
                gc.freeze()

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(set(COMMANDS) | set(self.commands))

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in self.commands and cmd_name in COMMANDS:
            importlib.import_module(f"{__package__}.{COMMANDS[cmd_name][0]}")
        return self.commands.get(cmd_name)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """The command list from the summaries of :data:`COMMANDS` (nothing imported)."""
        rows = []
        for name in self.list_commands(ctx):
            if name in COMMANDS:
                rows.append((name, COMMANDS[name][1]))
            else:  # added at run time outside the table
                rows.append((name, self.commands[name].get_short_help_str(200)))
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)


#: Young-generation threshold of the garbage collector in the program's process (Python's default: 700).
GC_YOUNG_THRESHOLD = 10_000


def _is_the_program(app: click.Command) -> bool:
    """Whether this process is ``elastoquincke`` itself: the console script (its ``__main__`` calls
    this ``main``) or ``python -m elastoquincke`` / ``python -m elastoquincke.cli``."""
    top = sys.modules.get("__main__")
    spec = getattr(top, "__spec__", None)
    if spec is not None:
        return spec.name in ("elastoquincke.__main__", "elastoquincke.cli.__main__")
    return getattr(top, "main", None) is app and Path(sys.argv[0]).stem == "elastoquincke"


@click.group(cls=_App, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="elastoquincke")
def main() -> None:
    """elastoquincke: a Quincke sphere with an elastic filament under a DC field (Zhu & Stone, JFM).

    Every quantity is dimensionless as in the paper; names follow its symbols (E, mu, alpha, ...).
    Run 'elastoquincke COMMAND --help' for the options of a command.
    """


#: Most values one flag may give (a range start:stop:step longer than this is refused).
MAX_VALUES = 100_000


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
        else:
            values = [float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise ParameterError(
            f"--{name} must be a number, a list like 600,635,2000 or a range start:stop:step; got {text!r}"
        ) from None
    if ":" in text:
        if len(parts) != 3:
            raise ParameterError(f"--{name} range {text!r} must be start:stop:step")
        start, stop, step = parts
        if not (step > 0 and stop >= start):
            raise ParameterError(
                f"--{name} range {text!r} needs step > 0 and stop >= start (start:stop:step)"
            )
        count = (stop - start) / step
        if not math.isfinite(count) or count + 1 > MAX_VALUES:
            raise ParameterError(
                f"--{name} range {text!r} gives {count + 1:.3g} values; at most {MAX_VALUES} are allowed"
            )
        count = int(math.floor(count + 1e-9)) + 1
        # start + step * k, rounded to 12 significant digits: 1.2, not 1.2000000000000002
        values = [float(f"{start + step * k:.12g}") for k in range(count)]
    bad = [v for v in values if not math.isfinite(v)]
    if bad:
        raise ParameterError(f"--{name} must be finite, got {bad[0]}")
    return values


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
    if type(obj).__module__ == "numpy" and hasattr(obj, "item"):  # a NumPy scalar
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
