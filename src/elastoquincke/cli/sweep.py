"""CLI: ``sweep`` (a grid of runs, restart-safe, local cores or a Dask cluster) and ``thresholds``
(μ̄_cri1, μ̄_cri2 by refinement between regimes, and the (Ω^mag)² fit of Fig. 6d–f)."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from .._signals import sigterm_as_interrupt
from ..params import ParameterError, read_toml_sections
from ._app import echo_json, echo_table, main, parse_values
from ._options import NONNEGATIVE_INT, POSITIVE, POSITIVE_INT, OutDir

#: (flag, name, help) of every parameter; each takes a value, a list a,b,c or a range start:stop:step.
_AXES = [
    ("--E", "E", "field strength Ē = E/E_cri"),
    ("--mu", "mu", "elasto-electro-viscous number μ̄ (μ̆ with --model minimal)"),
    ("--alpha", "alpha", "sphere radius / filament length α"),
    ("--eps", "eps", "filament slenderness ε_sl (default 0.01)"),
    ("--R", "R", "conductivity ratio (default 2.3e-7)"),
    ("--S", "S", "permittivity ratio (default 0.84)"),
    ("--beta-p", "beta_p", "inextensibility penalty β_p (default 100)"),
    ("--n", "n", "grid points on the filament N (default 201)"),
    ("--dt", "dt", "time step (default: the scheme's, bdf2 0.025, paper 5e-3)"),
    ("--t-end", "t_end", "final time (default 100)"),
    ("--save-every", "save_every", "time-series interval (default 0.05)"),
    ("--shape-every", "shape_every", "filament-shape interval (default 0.5)"),
    ("--eps-P", "eps_P", "initial dipole perturbation ε_P (default 1e-3)"),
    ("--theta0", "theta0", "initial orientation angle θ₀ (default 0)"),
    ("--scheme", "scheme", "time scheme: bdf2 (default) or paper"),
    ("--hydrodynamics", "hydrodynamics", "hydrodynamic interactions: local (default, the paper) or rpy "
     "(RPY blobs; planar: schemes bdf2 and paper; 3d: the paper scheme, then the default scheme)"),
    ("--max-inextensibility-error", "max_inextensibility_error", "blow-up threshold (default 0.05)"),
    ("--stop", "stop", "t_end (default) or decided: end each run once its regime is decided"),
    ("--method", "method", "minimal model: solve_ivp method (default DOP853)"),
    ("--rtol", "rtol", "minimal model: relative tolerance (default 1e-10)"),
    ("--atol", "atol", "minimal model: absolute tolerance (default 1e-10)"),
]
#: Flags that only the minimal model reads (its integrator, part of its points' keys).
_MINIMAL_ONLY = ("method", "rtol", "atol")
AXIS_FLAG = {name: flag for flag, name, _ in _AXES}


def _axis_options(f):
    for flag, name, hlp in reversed(_AXES):
        f = click.option(flag, name, type=str, default=None, metavar="V|A,B|START:STOP:STEP", help=hlp)(f)
    return f


def _runner_options(f):
    opts = [
        click.option(
            "--workers",
            type=POSITIVE_INT,
            default=None,
            help="local worker processes (default: all cores; 1 = in this process)",
        ),
        click.option(
            "--scheduler",
            default=None,
            metavar="ADDRESS",
            help="run on a Dask distributed cluster, e.g. tcp://HOST:8786",
        ),
        click.option(
            "--scheduler-file",
            "scheduler_file",
            type=click.Path(exists=True, dir_okay=False),
            default=None,
            help="Dask scheduler file (dask scheduler --scheduler-file, dask-mpi)",
        ),
        click.option(
            "--progress/--no-progress",
            default=True,
            show_default=True,
            help="progress bar over points (stderr)",
        ),
    ]
    for o in reversed(opts):
        f = o(f)
    return f


def axes_from_flags(flags: dict, *, single: tuple[str, ...] = ()) -> dict:
    """Parse each parameter flag into a list of values (names as in the files: E, mu, beta_p …)."""
    axes: dict = {}
    for _flag, name, _ in _AXES:
        spec = flags.get(name)
        if spec is None:
            continue
        if name in ("scheme", "method", "stop", "hydrodynamics"):
            values = [s.strip() for s in str(spec).split(",") if s.strip()]
        else:
            values = parse_values(spec, AXIS_FLAG[name].lstrip("-"))
            if name == "n":
                bad = [v for v in values if not float(v).is_integer()]
                if bad:
                    raise ParameterError(f"--n takes whole numbers, got {bad[0]:g}")
                values = [int(v) for v in values]
        if name in single and len(values) != 1:
            raise ParameterError(f"{AXIS_FLAG[name]} takes one value here, got {len(values)}")
        axes[name] = values
    return axes


def hydrodynamics_scheme(axes: dict, base: dict, model: str = "full") -> None:
    """With ``--hydrodynamics rpy`` and no scheme given (flag or config), the scheme is the package's
    default in the plane (bdf2, :mod:`elastoquincke.numerics.hydro_bdf2`; the paper scheme has
    interactions too, :mod:`elastoquincke.numerics.hydro_stepper`) and ``paper`` when the sweep has
    ``motion="3d"`` (the 3D scheme the sweeps with interactions were first run with, kept so that their
    cached points stay valid; bdf2 has one too, :mod:`elastoquincke.numerics.hydro_bdf2_3d`, given
    ``--scheme bdf2``); a scheme without an interacting stepper or
    the minimal model is refused later by the sweep's compatibility check
    (:func:`elastoquincke.sweep.run_sweep`) or here, with one line."""
    hyd = list(axes.get("hydrodynamics", [])) + ([base["hydrodynamics"]] if "hydrodynamics" in base else [])
    if not any(h != "local" for h in hyd):
        return
    if model == "minimal":
        raise ParameterError("--hydrodynamics is an option of the full model (sphere + filament), "
                             "not of --model minimal")
    motions = list(axes.get("motion", [])) + ([base["motion"]] if "motion" in base else [])
    if "scheme" not in axes and "scheme" not in base and "3d" in motions:
        base["scheme"] = "paper"


def _config_base(config: str | None) -> dict:
    if not config:
        return {}
    params, numerics = read_toml_sections(config)
    return {**params, **numerics}


def _interrupted_message(exc: BaseException, out, what: str, command: str) -> str:
    """What a stopped sweep says: what is kept and how to continue it (never ``--resume``, which
    continues a single run)."""
    why = "terminated by signal" if "signal" in str(exc) else "Ctrl-C"
    where = f" in {out}" if out else ""
    return (
        f"interrupted ({why}): the finished {what} are kept{where} and a point in progress continues from "
        f"its last checkpoint; to continue, run the same `elastoquincke {command}` command again"
    )


def _runner(workers, scheduler, scheduler_file):
    from ..sweep import SweepRunner

    return SweepRunner(workers, scheduler=scheduler, scheduler_file=scheduler_file)


@main.command()
@_axis_options
@click.option("--no-filament", "no_filament", is_flag=True, help="a lone Quincke sphere")
@click.option(
    "--model",
    type=click.Choice(["full", "minimal"]),
    default="full",
    show_default=True,
    help="sphere + filament (full) or the two-rod minimal model of §5",
)
@click.option(
    "--config", type=click.Path(exists=True, dir_okay=False), help="TOML with [params]/[numerics] base values"
)
@click.option(
    "--out",
    "out",
    type=OutDir(),
    required=True,
    help="sweep directory (manifest, point files, summary.csv/.nc)",
)
@_runner_options
@click.option(
    "--keep-runs/--no-keep-runs",
    "keep_runs",
    default=None,
    help="keep the full run file of every point (default: no — summary + decimated Ω(t))",
)
@click.option(
    "--series-samples",
    type=POSITIVE_INT,
    default=None,
    help="samples of the decimated Ω(t) kept per point (default 4000)",
)
@click.option("--retry-failed", is_flag=True, help="compute failed points again")
@click.option(
    "--stream-min-steps",
    "stream_min_steps",
    type=NONNEGATIVE_INT,
    default=None,
    hidden=True,
    help="runs of at least this many steps are checkpointed to DIR/partial (default 20000)",
)
@click.option("--json", "as_json", is_flag=True, help="print one JSON object when done")
def sweep(
    no_filament,
    model,
    config,
    out,
    workers,
    scheduler,
    scheduler_file,
    progress,
    keep_runs,
    series_samples,
    retry_failed,
    stream_min_steps,
    as_json,
    **flags,
):
    """Run a grid of simulations; each parameter takes a value, a list or a range.

    The grid is the product of the values. Finished points are kept in OUT and never recomputed:
    run the same command again (or just `elastoquincke sweep --out OUT`) after a crash or a kill.

    Example: elastoquincke sweep --E 1.2,1.5,1.7 --mu 500:3000:25 --alpha 0.3 --t-end 2000 --out sweep-E
    """
    from ..sweep import DEFAULT_SERIES_SAMPLES, resume_sweep, run_sweep

    axes = axes_from_flags(flags)
    if model != "minimal":
        given = [AXIS_FLAG[k] for k in _MINIMAL_ONLY if k in axes]
        if given:
            raise ParameterError(
                f"{', '.join(given)} set the minimal model's integrator: use them with --model minimal"
            )
    base = _config_base(config)
    if no_filament:
        base["filament"] = False
    hydrodynamics_scheme(axes, base, model)
    kw = dict(retry_failed=retry_failed, progress=progress)
    if stream_min_steps is not None:
        kw["stream_min_steps"] = stream_min_steps
    if keep_runs is not None:
        kw["keep_runs"] = keep_runs
    if series_samples is not None:
        kw["series_samples"] = series_samples
    runner = _runner(workers, scheduler, scheduler_file)
    try:
        with sigterm_as_interrupt(), runner:
            if not axes and not base and (Path(out) / "manifest.json").exists():
                click.echo(f"continuing the sweep of {out}/manifest.json", err=True)
                res = resume_sweep(out, runner=runner, **kw)
            else:
                kw.setdefault("keep_runs", False)
                kw.setdefault("series_samples", DEFAULT_SERIES_SAMPLES)
                res = run_sweep(axes, out, base=base, model=model, runner=runner, **kw)
    except KeyboardInterrupt as exc:
        click.echo(_interrupted_message(exc, out, "points", "sweep"), err=True)
        sys.exit(130)
    click.echo(res.summary_line(), err=True)
    click.echo(f"wrote {res.out_dir / 'summary.csv'} and summary.nc", err=True)
    if as_json:
        echo_json(res.to_dict())
    elif res.n_points <= 60:
        cols = [c for c in ("E", "mu", "alpha") if c in res.table] + [
            c for c in res.table.columns if c in axes and c not in ("E", "mu", "alpha")
        ]
        cols += ["regime", "omega_amplitude", "period", "growth_rate", "swim_speed", "status"]
        echo_table(res.table[cols].to_dict("records"), file=sys.stderr)
    if res.failed:
        click.echo(f"{res.failed} point(s) failed: see the status and message columns", err=True)


@main.command()
@_axis_options
@click.option("--no-filament", "no_filament", is_flag=True, hidden=True)
@click.option(
    "--out",
    "out",
    type=OutDir(),
    default=None,
    help="directory of the runs (default: under the cache, $ELASTOQUINCKE_CACHE)",
)
@click.option(
    "--rounds",
    type=NONNEGATIVE_INT,
    default=4,
    show_default=True,
    help="refinement rounds of each bracket (0: the grid only)",
)
@click.option(
    "--per-round",
    "per_round",
    type=POSITIVE_INT,
    default=None,
    help="runs per bracket and round (default: the number of workers, at least 1)",
)
@click.option(
    "--mu-tol",
    "mu_tol",
    type=POSITIVE,
    default=1.0,
    show_default=True,
    help="stop refining a bracket narrower than this",
)
@click.option(
    "--fit-points",
    "fit_points",
    type=NONNEGATIVE_INT,
    default=4,
    show_default=True,
    help="extra runs just above mu_cri1 for the (Ω^mag)² fit (0: use what exists)",
)
@click.option(
    "--seed/--blind",
    "seed",
    default=True,
    show_default=True,
    help="bracket each threshold around its known value first (exact mu_cri1 of the discretised "
    "model, fold of the spinning branch for mu_cri2; with --hydrodynamics rpy: mu_cri1 from the "
    "interacting step map at N <= 41, mu_cri2 blind), or search blind",
)
@_runner_options
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def thresholds(
    no_filament,
    out,
    rounds,
    per_round,
    mu_tol,
    fit_points,
    seed,
    workers,
    scheduler,
    scheduler_file,
    progress,
    as_json,
    **flags,
):
    """μ̄_cri1 and μ̄_cri2 at one (Ē, α): a μ̄ sweep, then refinement between regimes.

    Neighbouring points of different regime bracket a threshold; each bracket is refined with runs
    (bisection, several points per round when workers allow). μ̄_cri1 is also extrapolated from the
    linear fit of (Ω^mag)² against μ̄ just above it (Fig. 6d–f). With --seed (default) the refinement
    first brackets each threshold around its known value (two runs at μ̄_seed·(1 ∓ 0.005)); the runs
    stop when their regime is decided unless --stop t_end is given.

    Example: elastoquincke thresholds --E 1.5 --alpha 0.3 --mu 500:3000:100 --t-end 2000 --json
    """
    from ..thresholds import locate_thresholds

    axes = axes_from_flags(flags, single=tuple(n for _f, n, _h in _AXES if n != "mu"))
    missing = [AXIS_FLAG[k] for k in ("E", "mu", "alpha") if k not in axes]
    if missing:
        raise ParameterError("missing " + ", ".join(missing))
    base = {k: v[0] for k, v in axes.items() if k != "mu"}
    if no_filament:
        base["filament"] = False
    hydrodynamics_scheme({}, base)
    runner = _runner(workers, scheduler, scheduler_file)
    try:
        with sigterm_as_interrupt(), runner:
            res = locate_thresholds(
                axes["mu"],
                base=base,
                out=out,
                runner=runner,
                rounds=rounds,
                per_round=per_round,
                mu_tol=mu_tol,
                fit_points=fit_points,
                progress=progress,
                seed=seed,
            )
    except KeyboardInterrupt as exc:
        click.echo(_interrupted_message(exc, out, "runs", "thresholds"), err=True)
        sys.exit(130)
    d = res.to_dict()
    if as_json:
        echo_json(d)
    else:
        for k in (
            "mu_cri1",
            "mu_cri1_bracket",
            "mu_cri1_note",
            "mu_cri2",
            "mu_cri2_bracket",
            "mu_cri2_note",
            "mu_cri1_seed",
            "mu_cri2_seed",
            "mu_cri1_extrapolated",
            "mu_cri1_fit_r2",
            "mu_cri1_fit_points",
            "runs",
            "out",
        ):
            click.echo(f"{k:>22}: {d.get(k)}")
