"""CLI: ``run``, ``analyze``, ``plot``, ``animate``, ``demo``."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import click

from .._files import atomic_path
from ..params import HYDRODYNAMICS, MOTIONS, Numerics, ParameterError, Params, load_toml, split_overrides
from ._app import echo_json, main, use_file_backend
from ._options import FINITE, GRID_POINTS, IMAGE, NONNEGATIVE, POSITIVE, OutDir, OutFile


class _ClampList(click.ParamType):
    """``--clamps``: "β1,χ1;β2,χ2;…" (radians) → ((β1, χ1), (β2, χ2), …); the ranges are checked by
    ``Params`` (:class:`~elastoquincke.params.ParameterError` naming the pair)."""

    name = "pairs"

    def convert(self, value, param, ctx):
        if not isinstance(value, str):
            return value
        pairs = []
        for k, item in enumerate(value.split(";")):
            parts = [x.strip() for x in item.split(",")]
            try:
                nums = [float(x) for x in parts]
            except ValueError:
                nums = None
            if nums is None or len(nums) != 2 or not all(math.isfinite(x) for x in nums):
                self.fail(f'filament {k + 1}: {item.strip()!r} is not a pair of finite numbers '
                          '"clamp_angle,clamp_tangent_angle" (radians); e.g. --clamps "0,0;1.5708,1.5708"',
                          param, ctx)
            pairs.append(tuple(nums))
        return tuple(pairs)


_PARAM_FLAGS = [
    click.option("--E", "E", type=FINITE, help="field strength Ē = E/E_cri  [required]"),
    click.option("--mu", type=FINITE, help="elasto-electro-viscous number μ̄  [required]"),
    click.option("--alpha", type=FINITE, help="sphere radius / filament length α  [required]"),
    click.option("--eps", type=POSITIVE, help="filament slenderness ε_sl (default 0.01)"),
    click.option("--R", "R", type=NONNEGATIVE, help="conductivity ratio (default 2.3e-7)"),
    click.option("--S", "S", type=POSITIVE, help="permittivity ratio (default 0.84)"),
    click.option("--beta-p", "beta_p", type=NONNEGATIVE, help="inextensibility penalty β_p (default 100)"),
    click.option("--no-filament", "no_filament", is_flag=True, help="a lone Quincke sphere"),
    click.option("--motion", type=click.Choice(MOTIONS), default=None,
                 help="planar (default, the paper) or 3d (unconstrained; --scheme bdf2 or paper)"),
    click.option("--hydrodynamics", type=click.Choice(HYDRODYNAMICS), default=None,
                 help="local (default, the paper's resistive-force drag) or rpy (interactions; "
                 "--scheme bdf2 or paper)"),
    click.option("--axial-drag/--no-axial-drag", "axial_drag", default=None,
                 help="3d: add the filament's rotational drag about its axis (default off: no twist)"),
    click.option("--clamp-angle", "clamp_angle", type=FINITE,
                 help="3d: polar angle (rad) of the clamp point from -e_p (default 0)"),
    click.option("--clamp-tangent-angle", "clamp_tangent_angle", type=FINITE,
                 help="3d: angle (rad) of the clamped tangent from -e_p (default 0: radial clamp)"),
    click.option("--clamps", "clamps", type=_ClampList(), default=None,
                 help='3d: several filaments, one "clamp_angle,clamp_tangent_angle" pair (rad) per '
                 'filament, separated by ";", e.g. "0,0;1.5708,1.5708" (default: the one filament of '
                 "--clamp-angle/--clamp-tangent-angle)"),
]
_NUMERIC_FLAGS = [
    click.option("--n", type=GRID_POINTS, help="grid points on the filament N (default 201)"),
    click.option("--dt", type=POSITIVE, help="time step (default: the scheme's, bdf2 0.025, paper 5e-3)"),
    click.option("--t-end", "t_end", type=POSITIVE, help="final time (default 100)"),
    click.option("--save-every", "save_every", type=POSITIVE,
                 help="time-series interval, a multiple of --dt (default 0.05)"),
    click.option("--shape-every", "shape_every", type=POSITIVE,
                 help="filament-shape interval, a multiple of --save-every (default 0.5)"),
    click.option("--eps-P", "eps_P", type=FINITE, help="initial dipole perturbation ε_P (default 1e-3)"),
    click.option("--theta0", type=FINITE, help="initial orientation angle θ₀ (default 0)"),
    click.option("--eps-P-out", "eps_P_out", type=FINITE,
                 help="3d: out-of-plane dipole perturbation, along e_x, relative to |P^∞| (default 0)"),
    click.option("--phi0", type=FINITE, help="3d: initial rotation about the field axis (rad, default 0)"),
    click.option("--scheme", type=str, help="time scheme: bdf2 (default, second order), paper "
                 "(Appendix A, first order) or bdf2-adaptive (bdf2 with step-size control, --rtol)"),
    # step-size control of --scheme bdf2-adaptive (issue 12.2)
    click.option("--rtol", type=POSITIVE, help="bdf2-adaptive: relative error per step (default 1e-6)"),
    click.option("--atol", type=POSITIVE, help="bdf2-adaptive: absolute error per step (default 1e-12)"),
    click.option("--max-inextensibility-error", "max_inextensibility_error", type=POSITIVE,
                 help="stop as blown up when max | |r_s| - 1 | exceeds this (default 0.05)"),
    click.option("--until", "stop", type=str, help="t_end (default: run to --t-end), decided (stop "
                 "as soon as the regime is classified, at --t-end at the latest) or growth (decided, or "
                 "the growth rate of the linear phase known; planar runs)"),
]

#: Largest filament grid the CLI accepts (the cost of a step grows like N, the shapes in memory too).
N_MAX = 100_001
#: Measured cost of one time step per grid point (BDF2, 2 cores): used only for the warning below.
SECONDS_PER_NODE_STEP = 5e-7
#: A run whose estimated cost exceeds this many seconds is announced with its cost before it starts.
WARN_SECONDS = 600.0


def _apply(options):
    def deco(f):
        for opt in reversed(options):
            f = opt(f)
        return f

    return deco


class _RunOut(click.ParamType):
    """A run's output file: not empty, not a directory; its folder exists and is writable, or can be
    created (the run creates it)."""

    name = "file"

    def convert(self, value, param, ctx) -> str:
        text = str(value)
        if not text.strip():
            self.fail("the path is empty", param, ctx)
        p = Path(text).expanduser()
        if p.is_dir() or text.endswith("/"):
            self.fail(f"{text!r} is a directory, not a file", param, ctx)
        OutDir().convert(str(p.parent), param, ctx)
        return str(p)


def params_from_flags(config: str | None, flags: dict) -> tuple[Params, Numerics]:
    """(Params, Numerics) from an optional TOML file and CLI flags (flags win)."""
    flags = dict(flags)
    if flags.pop("no_filament", False):
        flags["filament"] = False
    if config:
        return load_toml(config, **flags)
    missing = [k for k in ("E", "mu", "alpha") if flags.get(k) is None]
    if missing:
        raise ParameterError(
            "missing " + ", ".join("--" + m for m in missing) + " (or give them in a --config TOML file)"
        )
    return split_overrides({}, {}, flags, where="command line")


def _on_grid(value: float, step: float) -> bool:
    k = value / step
    return abs(k - round(k)) <= 1e-9 * max(1.0, abs(k))


def check_run_size(params: Params, numerics: Numerics) -> None:
    """Refuse what cannot be sampled as asked or is absurdly large; warn (stderr) when a run is long.

    ``save_every`` must be a multiple of ``dt`` and ``shape_every`` of ``save_every``: samples fall on
    time steps, and a file's attributes must state the spacing its data have.
    """
    if not _on_grid(numerics.save_every, numerics.dt):
        k = max(1, round(numerics.save_every / numerics.dt))
        raise ParameterError(
            f"--save-every {numerics.save_every:g} must be a multiple of --dt {numerics.dt:g} (samples fall "
            f"on time steps): e.g. {k * numerics.dt:g}"
        )
    if not _on_grid(numerics.shape_every, numerics.save_every):
        k = max(1, round(numerics.shape_every / numerics.save_every))
        raise ParameterError(
            f"--shape-every {numerics.shape_every:g} must be a multiple of --save-every "
            f"{numerics.save_every:g}: e.g. {k * numerics.save_every:g}"
        )
    if params.filament and numerics.n > N_MAX:
        raise ParameterError(f"--n {numerics.n} is beyond the limit of {N_MAX} grid points")
    nodes = numerics.n if params.filament else 1
    cost = numerics.n_steps * nodes * SECONDS_PER_NODE_STEP
    if cost > WARN_SECONDS:
        click.echo(
            f"note: {numerics.n_steps:.3g} time steps on {nodes} grid points: about {_duration(cost)} "
            "of computing (Ctrl-C stops cleanly; --resume continues)", err=True)


def _duration(seconds: float) -> str:
    if seconds < 3600:
        return f"{seconds / 60:.0f} min"
    if seconds < 86400 * 2:
        return f"{seconds / 3600:.1f} h"
    if seconds < 3.2e9:
        return f"{seconds / 86400:.3g} days"
    return f"{seconds / 3.15e7:.3g} years"


def _kernels_cached(scheme: str) -> bool:
    """Whether numba's on-disk cache holds the kernels of a scheme (else the first step compiles)."""
    from ..numerics import _jit

    if not getattr(_jit, "COMPILED", getattr(_jit, "HAVE_NUMBA", True)):
        return True  # numba's JIT is off: nothing is compiled
    import os

    here = Path(_jit.__file__).parent
    if not (here / f"_{scheme}_kernels.py").exists():
        return True  # a scheme without compiled kernels of its own
    pattern = f"_{scheme}_kernels.*.nbi"
    if any((here / "__pycache__").glob(pattern)):
        return True
    custom = os.environ.get("NUMBA_CACHE_DIR")
    return bool(custom) and any(Path(custom).rglob(pattern))


@main.command()
@_apply(_PARAM_FLAGS)
@_apply(_NUMERIC_FLAGS)
@click.option("--config", type=click.Path(dir_okay=False), help="TOML file with [params] and [numerics]")
@click.option("--out", type=_RunOut(), default=None,
              help="netCDF file to write  [default: run.nc]")
@click.option("--overwrite", is_flag=True, help="replace an existing run in --out (else refused)")
@click.option("--resume", "resume_file", type=click.Path(dir_okay=False),
              help="continue the run in this file, in place (to --t-end if given)")
@click.option("--progress/--no-progress", default=True, show_default=True, help="progress bar on stderr")
@click.option("--checkpoint-every", "checkpoint_every", type=POSITIVE, default=5.0, show_default=True,
              help="wall-time seconds between checkpoints (a killed run loses at most this much)")
@click.option("--json", "as_json", is_flag=True, help="print a JSON summary when done")
def run(config, out, overwrite, resume_file, progress, checkpoint_every, as_json, **flags):
    """Simulate the sphere–filament object and write a netCDF file.

    Needs --E, --mu and --alpha (or a --config file). The default time scheme is bdf2 (second order);
    --scheme paper is the paper's Appendix A scheme. An existing run in --out is never replaced without
    --overwrite; --resume continues it (a finished run: nothing to do).

    Example: elastoquincke run --E 1.5 --mu 635 --alpha 0.3 --t-end 2000 --out run.nc
    """
    from .._signals import sigterm_as_interrupt

    # the outcome, not a Result: a run imports neither xarray nor pandas unless --json asks for a summary
    from ..simulation import _resume, _simulate

    if resume_file:
        extra = {k: v for k, v in flags.items() if v not in (None, False) and k != "t_end"}
        if extra or config:
            raise ParameterError(
                "--resume continues a run with its own parameters; only --t-end may be given "
                f"(got {', '.join('--' + k for k in extra) or '--config'})"
            )
        if out is not None and Path(out).resolve() != Path(resume_file).resolve():
            raise ParameterError(
                f"--out {out} cannot be used with --resume: a run continues in its own file "
                f"({resume_file}); copy that file (and its .parts/ folder) first to continue elsewhere"
            )
        if overwrite:
            raise ParameterError("--overwrite cannot be used with --resume (a resumed run keeps its data)")
        with sigterm_as_interrupt():
            result = _resume(resume_file, t_end=flags.get("t_end"), progress=progress,
                             checkpoint_every=checkpoint_every)
    else:
        params, numerics = params_from_flags(config, flags)
        check_run_size(params, numerics)
        out = out or "run.nc"
        if params.filament and not _kernels_cached(numerics.scheme):
            click.echo("compiling kernels (first use only)…", err=True)
        with sigterm_as_interrupt():
            result = _simulate(params, numerics, out=out, progress=progress,
                               checkpoint_every=checkpoint_every, overwrite=overwrite)
    click.echo(f"{result.status}: {result.message}", err=True)
    if not result.message.startswith("nothing to do"):
        click.echo(f"wrote {result.path}", err=True)
    if as_json:
        summary = result.result().summary()
        summary["path"] = str(result.path)
        echo_json(summary)
    if result.status == "blown_up":
        sys.exit(3)
    if result.status == "interrupted":
        sys.exit(130)


def _open(path):
    """A run for the reading commands: its file, or what a killed run kept in its parts (said on stderr)."""
    from ..io import NotARunError, open_run

    p = Path(path)
    try:
        ds = open_run(p)
    except FileNotFoundError as exc:
        raise ParameterError(str(exc)) from None
    except NotARunError as exc:
        raise ParameterError(str(exc)) from None
    except (OSError, ValueError) as exc:
        raise ParameterError(f"{p} is not a readable elastoquincke result file: {exc}") from None
    if ds.attrs.get("partial"):
        click.echo(f"note: {p} is partial ({ds.attrs.get('status')}): {ds.attrs.get('message')}", err=True)
    return ds


def summarize_kept(ds) -> dict:
    """Summary of a run; an interrupted or killed run is analysed on the samples it kept.

    :func:`~elastoquincke.analysis.summarize` calls any run that did not complete ``undecided``; here
    its samples are classified and measured as those of a run that ended where it stopped, the
    ``status`` and ``message`` stay its own, and ``reason`` says up to which time it was analysed.
    """
    from ..analysis import summarize

    status = str(ds.attrs.get("status", "completed"))
    if status not in ("interrupted", "running") or ds["t"].size == 0:
        summary = summarize(ds)
    else:
        view = ds.copy(deep=False)
        view.attrs = {**ds.attrs, "status": "completed"}
        summary = summarize(view)
        summary.update(status=status, message=str(ds.attrs.get("message", "")))
        summary["reason"] = (f"{summary['reason']} (samples up to t = {float(ds['t'].values[-1]):.6g}; "
                             f"the run is {status})")
    if ds.attrs.get("partial"):
        summary["partial"] = True
        summary["t_reached"] = float(ds.attrs.get("t_reached", float("nan")))
    return summary


def format_summary(summary: dict) -> list[str]:
    """The lines of ``analyze``: names right-aligned, numbers to 6 significant digits."""
    def fmt(v) -> str:
        if isinstance(v, bool) or v is None:
            return str(v)
        if isinstance(v, float):
            return "nan" if math.isnan(v) else f"{v:.6g}"
        return str(v)

    width = max(len(k) for k in summary)
    return [f"{k:>{width}}  {fmt(v)}" for k, v in summary.items()]


@main.command()
@click.argument("path", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def analyze(path, as_json):
    """Classify a run and measure it: regime, amplitude, period, growth rate, swim speed.

    A run that was killed is read from what it kept (PATH.parts/) and analysed up to there.
    """
    ds = _open(path)
    summary = summarize_kept(ds)
    if as_json:
        echo_json(summary)
    else:
        for line in format_summary(summary):
            click.echo(line)


@main.command()
@click.argument("path", type=click.Path(dir_okay=False))
@click.option("--out", type=OutFile(IMAGE), help="image to write (default: PATH with .png)")
def plot(path, out):
    """PNG with Ω(t), the particle trajectory and filament snapshots over one period (Figs. 3–4)."""
    if out is None:
        out = OutFile(IMAGE).convert(str(Path(path).with_suffix(".png")), None, None)
    ds = _open(path)
    use_file_backend()
    from ..figures.runplots import plot_run

    with atomic_path(out, keep_suffix=True) as tmp:  # the image is whole or absent
        plot_run(ds, tmp)
    click.echo(f"wrote {out}", err=True)


@main.command()
@click.argument("path", type=click.Path(dir_okay=False))
@click.option("--out", type=OutFile((".gif",)), help="GIF to write (default: PATH with .gif)")
@click.option("--fps", type=click.IntRange(min=1, max=100), default=15, show_default=True)
@click.option("--max-frames", type=click.IntRange(min=1), default=200, show_default=True,
              help="last N saved shapes")
@click.option("--progress/--no-progress", default=True, show_default=True, help="frame count on stderr")
def animate(path, out, fps, max_frames, progress):
    """Animated GIF of the beating filament (from the saved shapes)."""
    if out is None:
        out = OutFile((".gif",)).convert(str(Path(path).with_suffix(".gif")), None, None)
    ds = _open(path)
    use_file_backend()
    from ..figures.runplots import animate_run

    def tick(i: int, n: int) -> None:
        if i + 1 == n or i % 10 == 0:
            click.echo(f"\ranimating: frame {i + 1}/{n}", err=True, nl=i + 1 == n)

    try:
        with atomic_path(out, keep_suffix=True) as tmp:
            animate_run(ds, tmp, fps=fps, max_frames=max_frames, progress=tick if progress else None)
    except ValueError as exc:
        raise ParameterError(str(exc)) from None
    click.echo(f"wrote {out}", err=True)


#: The demo: the paper's optimal swimmer (μ̄ ≈ 825 at Ē = 1.5, Fig. 7b), with a larger initial kick than
#: the paper's so that the limit cycle is reached in a short run (about 10 s on 2 cores): it ends
#: ``oscillating`` with Ω amplitude ≈ 0.32, period ≈ 29.6 and swim speed ≈ 5.6e-3 at N = 101.
DEMO = dict(E=1.5, mu=825.0, alpha=0.3, n=101, dt=5e-3, t_end=500.0, eps_P=0.05, shape_every=0.25)


@main.command()
@click.option("--out", "outdir", type=OutDir(), default="demo-output", show_default=True)
@click.option("--overwrite", is_flag=True, help="replace the demo run of an earlier call")
@click.option("--progress/--no-progress", default=True, show_default=True)
def demo(outdir, overwrite, progress):
    """A short self-oscillation run (the swimmer of Fig. 7b): writes demo-output/demo.nc, demo.png and a
    JSON summary."""
    from .._files import atomic_write_text
    from .._json import json_safe
    from .._signals import sigterm_as_interrupt
    from ..simulation import simulate

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    p = {k: DEMO[k] for k in ("E", "mu", "alpha")}
    nm = {k: v for k, v in DEMO.items() if k not in p}
    click.echo(f"demo: {p} {nm}", err=True)
    params, numerics = Params(**p), Numerics(**nm)
    if not _kernels_cached(numerics.scheme):
        click.echo("compiling kernels (first use only)…", err=True)
    with sigterm_as_interrupt():
        result = simulate(params, numerics, out=out / "demo.nc", progress=progress, overwrite=overwrite)
    use_file_backend()
    from ..figures.runplots import plot_run

    with atomic_path(out / "demo.png", keep_suffix=True) as tmp:
        plot_run(result.dataset, tmp)
    summary = result.summary()
    atomic_write_text(out / "summary.json", json.dumps(json_safe(summary), indent=2))
    click.echo(f"{result.status}: {result.message}", err=True)
    click.echo(f"wrote {out / 'demo.nc'}, {out / 'demo.png'}, {out / 'summary.json'}", err=True)
    echo_json(summary)
