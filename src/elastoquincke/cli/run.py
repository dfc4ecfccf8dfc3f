"""CLI: ``run``, ``analyze``, ``plot``, ``animate``, ``demo``."""

from __future__ import annotations

import signal
import sys
from pathlib import Path

import click

from ..params import Numerics, ParameterError, Params, load_toml, split_overrides
from ._app import echo_json, main

_PARAM_FLAGS = [
    click.option("--E", "E", type=float, help="field strength Ē = E/E_cri"),
    click.option("--mu", type=float, help="elasto-electro-viscous number μ̄"),
    click.option("--alpha", type=float, help="sphere radius / filament length α"),
    click.option("--eps", type=float, help="filament slenderness ε_sl (default 0.01)"),
    click.option("--R", "R", type=float, help="conductivity ratio (default 2.3e-7)"),
    click.option("--S", "S", type=float, help="permittivity ratio (default 0.84)"),
    click.option("--beta-p", "beta_p", type=float, help="inextensibility penalty β_p (default 100)"),
    click.option("--no-filament", "no_filament", is_flag=True, help="a lone Quincke sphere"),
]
_NUMERIC_FLAGS = [
    click.option("--n", type=int, help="grid points on the filament N (default 201)"),
    click.option("--dt", type=float, help="time step (default 5e-3)"),
    click.option("--t-end", "t_end", type=float, help="final time (default 100)"),
    click.option("--save-every", "save_every", type=float, help="time-series interval (default 0.05)"),
    click.option("--shape-every", "shape_every", type=float, help="filament-shape interval (default 0.5)"),
    click.option("--eps-P", "eps_P", type=float, help="initial dipole perturbation ε_P (default 1e-3)"),
    click.option("--theta0", type=float, help="initial orientation angle θ₀ (default 0)"),
    click.option("--scheme", type=str, help="time scheme: bdf2 (default) or paper"),
]


def _apply(options):
    def deco(f):
        for opt in reversed(options):
            f = opt(f)
        return f

    return deco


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


def _sigterm_as_interrupt() -> None:
    def handler(signum, frame):
        raise KeyboardInterrupt("terminated by signal")

    try:
        signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not in the main thread (e.g. under a test runner thread)
        pass


@main.command()
@_apply(_PARAM_FLAGS)
@_apply(_NUMERIC_FLAGS)
@click.option("--config", type=click.Path(dir_okay=False), help="TOML file with [params] and [numerics]")
@click.option("--out", type=click.Path(dir_okay=False), default="run.nc", show_default=True,
              help="netCDF file to write")
@click.option("--resume", "resume_file", type=click.Path(dir_okay=False),
              help="continue the run in this file (to --t-end if given)")
@click.option("--progress/--no-progress", default=True, show_default=True, help="progress bar on stderr")
@click.option("--checkpoint-every", "checkpoint_every", type=float, default=5.0, show_default=True,
              help="wall-time seconds between checkpoints (a killed run loses at most this much)")
@click.option("--json", "as_json", is_flag=True, help="print a JSON summary when done")
def run(config, out, resume_file, progress, checkpoint_every, as_json, **flags):
    """Simulate the sphere–filament object (Appendix A scheme) and write a netCDF file.

    Example: elastoquincke run --E 1.5 --mu 635 --alpha 0.3 --t-end 2000 --out run.nc
    """
    from ..simulation import resume, simulate

    _sigterm_as_interrupt()
    if resume_file:
        extra = {k: v for k, v in flags.items() if v not in (None, False) and k != "t_end"}
        if extra or config:
            raise ParameterError(
                "--resume continues a run with its own parameters; only --t-end may be given "
                f"(got {', '.join('--' + k for k in extra) or '--config'})"
            )
        result = resume(resume_file, t_end=flags.get("t_end"), progress=progress,
                        checkpoint_every=checkpoint_every)
    else:
        params, numerics = params_from_flags(config, flags)
        result = simulate(params, numerics, out=out, progress=progress, checkpoint_every=checkpoint_every)
    click.echo(f"{result.status}: {result.message}", err=True)
    click.echo(f"wrote {result.path}", err=True)
    if as_json:
        summary = result.summary()
        summary["path"] = str(result.path)
        echo_json(summary)
    if result.status == "blown_up":
        sys.exit(3)
    if result.status == "interrupted":
        sys.exit(130)


def _open(path):
    from ..io import open_run

    p = Path(path)
    if not p.exists():
        raise ParameterError(f"file {p} does not exist")
    try:
        return open_run(p)
    except (OSError, ValueError) as exc:
        raise ParameterError(f"{p} is not a readable elastoquincke result file: {exc}") from None


@main.command()
@click.argument("path", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def analyze(path, as_json):
    """Classify a run and measure it: regime, amplitude, period, growth rate, swim speed."""
    from ..analysis import summarize

    ds = _open(path)
    summary = summarize(ds)
    if as_json:
        echo_json(summary)
    else:
        for k, v in summary.items():
            click.echo(f"{k:>26}: {v}")


@main.command()
@click.argument("path", type=click.Path(dir_okay=False))
@click.option("--out", type=click.Path(dir_okay=False), help="PNG to write (default: PATH with .png)")
def plot(path, out):
    """PNG with Ω(t), the particle trajectory and filament snapshots over one period (Figs. 3–4)."""
    from ..figures.runplots import plot_run

    ds = _open(path)
    out = out or str(Path(path).with_suffix(".png"))
    plot_run(ds, out)
    click.echo(f"wrote {out}", err=True)


@main.command()
@click.argument("path", type=click.Path(dir_okay=False))
@click.option("--out", type=click.Path(dir_okay=False), help="GIF to write (default: PATH with .gif)")
@click.option("--fps", type=int, default=15, show_default=True)
@click.option("--max-frames", type=int, default=200, show_default=True, help="last N saved shapes")
def animate(path, out, fps, max_frames):
    """Animated GIF of the beating filament (from the saved shapes)."""
    from ..figures.runplots import animate_run

    ds = _open(path)
    out = out or str(Path(path).with_suffix(".gif"))
    try:
        animate_run(ds, out, fps=fps, max_frames=max_frames)
    except ValueError as exc:
        raise ParameterError(str(exc)) from None
    click.echo(f"wrote {out}", err=True)


#: The demo: the paper's optimal swimmer (μ̄ ≈ 825 at Ē = 1.5, Fig. 7b), with a larger initial kick than
#: the paper's so that the limit cycle is reached in a short run (about 10 s on 2 cores): it ends
#: ``oscillating`` with Ω amplitude ≈ 0.32, period ≈ 29.6 and swim speed ≈ 5.6e-3 at N = 101.
DEMO = dict(E=1.5, mu=825.0, alpha=0.3, n=101, dt=5e-3, t_end=500.0, eps_P=0.05, shape_every=0.25)


@main.command()
@click.option("--out", "outdir", type=click.Path(file_okay=False), default="demo-output", show_default=True)
@click.option("--progress/--no-progress", default=True, show_default=True)
def demo(outdir, progress):
    """A short self-oscillation run (the swimmer of Fig. 7b): writes demo-output/demo.nc, demo.png and a
    JSON summary."""
    import json

    from ..figures.runplots import plot_run
    from ..simulation import simulate

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    p = {k: DEMO[k] for k in ("E", "mu", "alpha")}
    nm = {k: v for k, v in DEMO.items() if k not in p}
    click.echo(f"demo: {p} {nm}", err=True)
    result = simulate(Params(**p), Numerics(**nm), out=out / "demo.nc", progress=progress)
    plot_run(result.dataset, out / "demo.png")
    summary = result.summary()
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=str))
    click.echo(f"{result.status}: {result.message}", err=True)
    click.echo(f"wrote {out / 'demo.nc'}, {out / 'demo.png'}, {out / 'summary.json'}", err=True)
    echo_json(summary)
