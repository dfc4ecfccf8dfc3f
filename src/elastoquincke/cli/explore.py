"""CLI: ``elastoquincke explore`` — the live explorer in the browser (:mod:`elastoquincke.explore`)."""

from __future__ import annotations

import errno

import click

from ..params import ParameterError
from ._app import main
from ._options import FINITE, GRID_POINTS, POSITIVE


@main.command()
@click.option("--host", default="127.0.0.1", show_default=True,
              help="address to listen on (the page has no authentication: keep it local)")
@click.option("--port", type=click.IntRange(0, 65535), default=8765, show_default=True,
              help="port (0: any free port)")
@click.option("--open", "open_browser", is_flag=True, help="open the page in a web browser")
@click.option("--E", "E", type=FINITE, default=1.5, show_default=True, help="field strength Ē")
@click.option("--mu", type=FINITE, default=825.0, show_default=True, help="elasto-electro-viscous number μ̄")
@click.option("--alpha", type=FINITE, default=0.3, show_default=True,
              help="sphere radius / filament length α")
@click.option("--n", type=GRID_POINTS, default=51, show_default=True, help="grid points on the filament N")
@click.option("--dt", type=POSITIVE, default=1e-2, show_default=True, help="time step")
@click.option("--eps-P", "eps_P", type=FINITE, default=0.05, show_default=True,
              help="initial dipole perturbation ε_P (eq. bp_perturb)")
@click.option("--speed", type=POSITIVE, default=10.0, show_default=True,
              help="simulated time (units of τ_s) per second of wall time; large = as fast as possible")
@click.option("--fps", type=click.IntRange(1, 120), default=30, show_default=True, help="frames per second")
def explore(host, port, open_browser, E, mu, alpha, n, dt, eps_P, speed, fps):  # noqa: N803
    """Watch the sphere and its filament live in a web browser, and steer Ē, μ̄, α while it runs.

    Starts a local web server (prints its address; Ctrl-C stops it) with the simulation running on it
    (the compiled stepper, N = 51 by default). The page draws the filament and Ω(t), shows the regime,
    Ω amplitude, period and swimming speed of the recent history, and exports the parameters as a TOML
    file and an 'elastoquincke run' command. See docs/explore.md.
    """
    from ..explore import Explorer, make_server
    from ..params import Numerics, Params

    params = Params(E=E, mu=mu, alpha=alpha)
    numerics = Numerics(n=n, dt=dt, t_end=1000.0, eps_P=eps_P)
    explorer = Explorer(params, numerics, speed=speed, fps=fps)
    try:
        server = make_server(explorer, host=host, port=port)
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            raise ParameterError(f"--port {port} is in use on {host}: choose another (or --port 0)") from None
        raise ParameterError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
    click.echo(f"elastoquincke explore: serving on {server.url}  (Ctrl-C to stop)", err=False)
    if open_browser:
        import webbrowser

        webbrowser.open(server.url)
    try:
        server.serve_forever(poll_interval=0.2)
    except KeyboardInterrupt:
        click.echo("elastoquincke explore: stopped", err=True)
    finally:
        server.closing.set()
        explorer.stop()
        server.server_close()
