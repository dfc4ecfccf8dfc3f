"""CLI: ``figure N`` (one paper figure from cached runs, computing what is missing) and ``reproduce``
(every figure and an HTML page with the paper's captions and numbers)."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from .._signals import sigterm_as_interrupt
from ..params import ParameterError
from ._app import echo_json, main, use_file_backend
from ._options import OutDir, apply, runner_options

_FIGURES = ("3", "4", "5", "6", "7", "8", "9", "13", "14", "16", "3d", "hydro")

_FIGURE_OPTIONS = [
    click.option("--fast", is_flag=True, help="coarse version in seconds (small N, short runs, few points)"),
    click.option("--cache", "cache", type=OutDir(), envvar="ELASTOQUINCKE_CACHE", default=None,
                 help="cache of runs (default $ELASTOQUINCKE_CACHE or ~/.cache/elastoquincke)"),
]


def _common(f):
    return apply(_FIGURE_OPTIONS)(runner_options(f))


def _runner(fast, workers, scheduler, scheduler_file):
    from ..sweep import SweepRunner

    if workers is None and scheduler is None and scheduler_file is None:
        workers = 1 if fast else None
    return SweepRunner(workers, scheduler=scheduler, scheduler_file=scheduler_file)


@main.command("figure")
@click.argument("number", type=click.Choice(_FIGURES), metavar="NUMBER")
@click.option(
    "--out",
    "out",
    type=OutDir(),
    default=".",
    show_default=True,
    help="directory for figN.png and figN.json (created if missing)",
)
@_common
@click.option("--hydrodynamics", type=click.Choice(["local", "rpy"]), default="local", show_default=True,
              help="figure 7 only: local (the paper) or rpy (hydrodynamic interactions, RPY blobs); rpy "
                   "runs the paper scheme at dt <= 5e-3, as the paper's figure does, and writes fig7-rpy.png "
                   "(figure hydro compares both models)")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object (path, numbers, notes, time)")
def figure(number, out, fast, cache, workers, scheduler, scheduler_file, progress, hydrodynamics, as_json):
    """Regenerate paper figure NUMBER from cached runs (computing the missing ones); NUMBER 3d is the
    figure of the three-dimensional model, hydro the paper's numbers with and without hydrodynamic
    interactions (both beyond the paper).

    Example: elastoquincke figure 6 --out figures/   (add --fast for a coarse version in seconds)
    """
    model = {}
    if hydrodynamics != "local":
        if number != "7":
            raise ParameterError(f"--hydrodynamics is an option of figure 7 only, got figure {number}")
        model["hydrodynamics"] = hydrodynamics
    use_file_backend()
    from ..figures.reproduce import figure_module

    runner = _runner(fast, workers, scheduler, scheduler_file)
    try:
        with sigterm_as_interrupt(), runner:
            res = figure_module(number).make(
                Path(out), fast=fast, cache_dir=cache, runner=runner, progress=progress, **model
            )
    except KeyboardInterrupt:
        click.echo(
            "interrupted: finished runs are kept in the cache; run the same command again to continue",
            err=True,
        )
        sys.exit(130)
    click.echo(f"wrote {res.path} in {res.elapsed_s:.1f} s", err=True)
    for n in res.notes:
        click.echo(f"note: {n}", err=True)
    if as_json:
        echo_json(res.to_dict())


@main.command()
@click.option(
    "--out",
    "out",
    type=OutDir(),
    required=True,
    help="directory for the figures and index.html (created if missing)",
)
@click.option("--only", default=None, metavar="3,6,…",
              help="only these figures (3d: the 3D model, hydro: interactions)")
@_common
@click.option("--json", "as_json", is_flag=True, help="print one JSON object when done")
def reproduce(out, only, fast, cache, workers, scheduler, scheduler_file, progress, as_json):
    """Regenerate every figure and write OUT/index.html (figures beside the paper's captions, and the
    numbers the paper quotes next to ours). Restartable: runs are cached; prints the time per figure.

    Example: elastoquincke reproduce --out site/ --fast
    """
    use_file_backend()
    from ..figures.reproduce import reproduce as run_reproduce

    figures = None
    if only:
        figures = [x.strip().lower() for x in only.split(",") if x.strip()]
        if not figures:
            raise ParameterError(f"--only takes figure numbers like 3,6,16,3d, got {only!r}")
        bad = [f for f in figures if f not in _FIGURES]
        if bad:
            raise ParameterError(f"--only: no figure {bad[0]}; choose from {', '.join(_FIGURES)}")
    try:
        with sigterm_as_interrupt():
            res = run_reproduce(
                out,
                fast=fast,
                cache_dir=cache,
                figures=figures,
                workers=workers,
                scheduler=scheduler,
                scheduler_file=scheduler_file,
                progress=progress,
                echo=lambda s: click.echo(s, err=True),
            )
    except KeyboardInterrupt:
        click.echo(
            "interrupted: finished runs are kept in the cache; run the same command again to continue",
            err=True,
        )
        sys.exit(130)
    if as_json:
        echo_json(
            {
                "index": res["index"],
                "total_s": res["total_s"],
                "failed": res["failed"],
                "figures": [
                    {"figure": r["figure"], "status": r["status"], "elapsed_s": r["elapsed_s"]}
                    for r in res["figures"]
                ],
            }
        )
    if res["failed"]:
        sys.exit(1)
