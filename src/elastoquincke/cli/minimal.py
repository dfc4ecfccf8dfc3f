"""CLI: ``elastoquincke minimal run | lsa | critical | diagram`` — the two-rod minimal model (§5).

Examples::

    elastoquincke minimal run --E 1.5 --alpha 0.3 --mu 3000 --t-end 4000 --json
    elastoquincke minimal lsa --E 1.5 --alpha 0.3 --mu 2000 --json
    elastoquincke minimal lsa --E 1.5 --alpha 0.3 --mu 100:5000:50 --plot fig16b.png
    elastoquincke minimal critical --E 1.5 --alpha 0.3 --secondary --json
    elastoquincke minimal diagram --E 1.5 --alpha 0.3 --out fig16a.png --fast

Every value and every output path is checked before anything is computed (a bad one is a one-line
usage error, exit code 2); figures and netCDF files are written atomically (whole or absent).
"""

from __future__ import annotations

import math
import sys
import time

import click

from .._files import atomic_path
from .._signals import sigterm_as_interrupt
from ..minimal.numerics import DEFAULT_ATOL, DEFAULT_METHOD, DEFAULT_RTOL, METHODS
from ..params import EPS_MAX, ParameterError, Params
from ._app import echo_json, echo_table, main, use_file_backend
from ._options import (
    FINITE,
    IMAGE,
    NETCDF,
    NONNEGATIVE,
    NONNEGATIVE_INT,
    POSITIVE,
    POSITIVE_INT,
    POSITIVE_VALUES,
    Float,
    OutFile,
    apply,
)

_COMMON = [
    click.option("--E", "E", type=NONNEGATIVE, required=True, help="field strength Ē = E/E_cri"),
    click.option("--alpha", type=POSITIVE, required=True, help="sphere radius / filament length α"),
    click.option("--eps", type=Float(gt=0, lt=EPS_MAX), default=0.01, show_default=True,
                 help="rod slenderness ε_sl (sets c)"),
    click.option("--R", "R", type=NONNEGATIVE, default=2.3e-7, show_default=True, help="conductivity ratio"),
    click.option("--S", "S", type=POSITIVE, default=0.84, show_default=True, help="permittivity ratio"),
]


def _extra(eps, R, S) -> dict:
    return {"eps": eps, "R": R, "S": S}


def _save_figure_to(path: str, draw) -> None:
    """``draw(tmp)`` saves the figure to a temporary file beside ``path`` (same extension, so that
    matplotlib picks the format), which is then renamed onto ``path``: the figure is whole or absent."""
    use_file_backend()
    with atomic_path(path, keep_suffix=True) as tmp:
        draw(str(tmp))


@main.group()
def minimal() -> None:
    """The two-rod minimal model of §5 (μ̆ = 8πμL³/(Kτ_s) is passed as --mu)."""


@minimal.command("run")
@apply(_COMMON)
@click.option("--mu", type=POSITIVE, required=True, help="EEV number of the minimal model μ̆")
@click.option("--t-end", "t_end", type=POSITIVE, default=4000.0, show_default=True, help="final time")
@click.option("--theta0", type=FINITE, default=0.0, show_default=True, help="initial orientation θ₀")
@click.option("--eps-P", "eps_P", type=FINITE, default=1e-3, show_default=True,
              help="initial dipole kick ε_P (eq. bp_perturb)")
@click.option("--save-every", "save_every", type=POSITIVE, default=0.05, show_default=True,
              help="output interval")
@click.option("--initial", type=click.Choice(["paper", "spinning"]), default="paper", show_default=True,
              help="paper's initial state or the stable steadily spinning state")
@click.option("--method", type=click.Choice(METHODS), default=DEFAULT_METHOD, show_default=True,
              help="solve_ivp method")
@click.option("--rtol", type=Float(gt=0, lt=1), default=DEFAULT_RTOL, show_default=True,
              help="relative tolerance")
@click.option("--atol", type=POSITIVE, default=DEFAULT_ATOL, show_default=True, help="absolute tolerance")
@click.option("--until", "stop", type=click.Choice(["t_end", "decided"]), default="t_end", show_default=True,
              help="t_end: run to --t-end; decided: stop as soon as the regime is classified (at --t-end "
              "at the latest)")
@click.option("--out", type=OutFile(NETCDF), default=None, help="netCDF file to write")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def run_cmd(
    E, alpha, eps, R, S, mu, t_end, theta0, eps_P, save_every, initial, method, rtol, atol, stop, out, as_json
):
    """Simulate the minimal model and summarise the final state."""
    from ..minimal import MinimalNumerics, simulate_minimal

    p = Params(E=E, mu=mu, alpha=alpha, **_extra(eps, R, S))
    nm = MinimalNumerics(
        t_end=t_end, save_every=save_every, theta0=theta0, eps_P=eps_P, method=method, rtol=rtol, atol=atol,
        stop=stop,
    )
    with sigterm_as_interrupt():
        res = simulate_minimal(p, nm, initial=initial)
    if out:
        with atomic_path(out, hidden=True) as tmp:
            res.to_netcdf(tmp)
    s = res.summary()
    keys = [
        "regime",
        "omega_amplitude",
        "omega1_amplitude",
        "omega_mean",
        "period",
        "omega_magnitude",
        "omega1_magnitude",
        "growth_rate",
        "swim_speed",
        "reason",
    ]
    obj = {k: s.get(k) for k in keys}
    obj.update(status=res.status, message=res.message, wall_time=res.wall_time, mu=mu, E=E, alpha=alpha)
    if out:
        obj["out"] = str(out)
    if as_json:
        echo_json(obj)
    else:
        for k, v in obj.items():
            click.echo(f"{k}: {v:.6g}" if isinstance(v, float) else f"{k}: {v}")
    if res.status == "interrupted":
        click.echo(res.message, err=True)
        sys.exit(130)


@minimal.command("lsa")
@apply(_COMMON)
@click.option("--mu", "mus", type=POSITIVE_VALUES, required=True,
              help="μ̆: a value, a list a,b,c or a range start:stop:step")
@click.option("--method", type=click.Choice(["closed", "pencil", "jacobian"]), default="closed",
              show_default=True, help="corrected eq. sigma_linker, eq. linker_normal, or our Jacobian")
@click.option("--plot", type=OutFile(IMAGE), default=None,
              help="figure of σ_r and σ_i versus μ̆ (like Fig. 16b)")
@click.option("--simulate", "n_sim", type=NONNEGATIVE_INT, default=0, show_default=True,
              help="with --plot: add N growth rates fitted from simulations near μ̆_cri1")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def lsa_cmd(E, alpha, eps, R, S, mus, method, plot, n_sim, as_json):
    """Complex growth rate σ of the stationary state (Appendix D)."""
    from ..theory.minimal_lsa import discriminant, growth_rates

    rows = []
    for m in mus:
        p = Params(E=E, mu=m, alpha=alpha, **_extra(eps, R, S))
        s1, s2 = growth_rates(p, method)
        rows.append(
            {
                "mu": m,
                "sigma_r": s1.real,
                "sigma_i": abs(s1.imag),
                "sigma2_r": s2.real,
                "sigma2_i": -abs(s2.imag) if s2.imag else 0.0,
                "kind": "complex" if discriminant(p) < 0 else "real",
            }
        )
    if plot:
        from ..figures.fig16 import plot_dispersion

        _save_figure_to(plot, lambda f: plot_dispersion(E, alpha, mus, f, n_sim=n_sim, **_extra(eps, R, S)))
    if as_json:
        obj = dict(rows[0]) if len(rows) == 1 else {"rows": rows}
        obj.update(E=E, alpha=alpha, method=method)
        if plot:
            obj["plot"] = str(plot)
        echo_json(obj)
    else:
        echo_table(rows)
        if plot:
            click.echo(f"wrote {plot}", err=True)


@minimal.command("critical")
@apply(_COMMON)
@click.option("--secondary", is_flag=True, help="also μ̆_cri2 by bisection over simulations (slow)")
@click.option("--lo", type=POSITIVE, default=None,
              help="lower end of the μ̆_cri2 bracket (default μ̆_cri1 + 500)")
@click.option("--hi", type=POSITIVE, default=None, help="upper end of the μ̆_cri2 bracket (default 3 μ̆_cri1)")
@click.option("--tol", type=POSITIVE, default=1.0, show_default=True, help="bisection tolerance in μ̆")
@click.option("--t-end", "t_end", type=POSITIVE, default=6000.0, show_default=True,
              help="run length per point")
@click.option("--initial", type=click.Choice(["paper", "spinning"]), default="paper", show_default=True,
              help="start of each bisection run ('spinning' finds the lower end of the hysteresis loop)")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def critical_cmd(E, alpha, eps, R, S, secondary, lo, hi, tol, t_end, initial, as_json):
    """μ̆_cri0 (Σ = 0), μ̆_cri1 (σ_r = 0) and, with --secondary, μ̆_cri2 (limit cycle → spinning)."""
    from ..theory.minimal_lsa import critical_mu0, critical_mu1, spinning_fold

    kw = _extra(eps, R, S)
    Params(E=E, mu=1.0, alpha=alpha, **kw)
    if lo is not None and hi is not None and hi <= lo:
        raise ParameterError(f"--hi ({hi:g}) must be > --lo ({lo:g})")
    obj = {
        "E": E,
        "alpha": alpha,
        "mu_cri0": critical_mu0(E, alpha, **kw),
        "mu_cri1": critical_mu1(E, alpha, **kw),
    }
    fold = spinning_fold(E, alpha, **kw)
    obj["mu_spin_fold"] = fold.mu if fold is not None else math.nan
    if secondary:
        from ..thresholds import find_mu_cri2

        c1 = obj["mu_cri1"]
        if lo is None:
            lo = (c1 + 500.0) if math.isfinite(c1) else 1000.0
        if hi is None:
            hi = 3.0 * c1 if math.isfinite(c1) else 20000.0
        if hi <= lo:
            raise ParameterError(f"--hi ({hi:g}) must be > --lo ({lo:g})")
        runs = 2 + max(0, math.ceil(math.log2((hi - lo) / tol)))
        click.echo(
            f"mu_cri2: bisection over [{lo:.6g}, {hi:.6g}] to {tol:g}, about {runs} runs to t = {t_end:g}",
            err=True,
        )
        t0 = time.perf_counter()
        done = [0]

        def progress(m, r):
            done[0] += 1
            click.echo(
                f"  run {done[0]}/{runs}: mu={m:.6g}: {r} ({time.perf_counter() - t0:.0f} s)", err=True
            )

        with sigterm_as_interrupt():
            try:
                res = find_mu_cri2(
                    E, alpha, lo=lo, hi=hi, tol=tol, t_end=t_end, initial=initial, progress=progress, **kw
                )
            except KeyboardInterrupt as exc:
                click.echo(f"interrupted ({exc or 'Ctrl-C'}) after {done[0]} runs; nothing is kept: "
                           "run the same command again", err=True)
                sys.exit(130)
        obj.update(res.to_dict())
    if as_json:
        echo_json(obj)
    else:
        for k, v in obj.items():
            click.echo(f"{k}: {v:.6g}" if isinstance(v, float) else f"{k}: {v}")


@minimal.command("diagram")
@apply(_COMMON)
@click.option("--mu", "mus", type=POSITIVE_VALUES, default=None,
              help="μ̆ values (default 1500:6000:100, --fast 1500:6000:300)")
@click.option("--out", type=OutFile(IMAGE), default="minimal_diagram.png", show_default=True,
              help="figure to write (Fig. 16a)")
@click.option("--fast", is_flag=True, help="fewer points and shorter runs")
@click.option("--workers", type=POSITIVE_INT, default=2, show_default=True, help="processes")
@click.option("--data", type=OutFile(NETCDF), default=None, help="also write the points (netCDF)")
@click.option("--mu-cri2", "mu_cri2", type=POSITIVE, default=None,
              help="draw the wiggling/spinning boundary here (default: half-way between the points)")
@click.option("--with-lsa", "with_lsa", is_flag=True,
              help="whole Fig. 16: add panel (b), σ versus μ̆ with 9 simulation fits")
@click.option("--progress/--no-progress", default=True, show_default=True, help="progress bar on stderr")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def diagram_cmd(E, alpha, eps, R, S, mus, out, fast, workers, data, mu_cri2, with_lsa, progress, as_json):
    """Fig. 16a: magnitudes of Ω and Ω₁ versus μ̆, regimes shaded (--with-lsa: both panels)."""
    from ..cli._app import parse_values
    from ..figures.fig16 import plot_diagram, plot_figure16
    from ..minimal import compute_diagram, diagram_dataset

    if mus is None:
        mus = parse_values("1500:6000:300" if fast else "1500:6000:100", "mu")
    kw = _extra(eps, R, S)
    Params(E=E, mu=mus[0], alpha=alpha, **kw)
    t_start = time.perf_counter()
    points, wall = compute_diagram(E, alpha, mus, fast=fast, workers=workers, progress=progress, **kw)
    if with_lsa:
        _save_figure_to(
            out, lambda f: plot_figure16(E, alpha, points, f, mu_cri2=mu_cri2, n_sim=5 if fast else 9, **kw)
        )
    else:
        _save_figure_to(out, lambda f: plot_diagram(E, alpha, points, f, mu_cri2=mu_cri2, **kw))
    wall_total = time.perf_counter() - t_start
    if data:
        with atomic_path(data, hidden=True) as tmp:
            diagram_dataset(E, alpha, points, **kw).to_netcdf(tmp, engine="h5netcdf")
    if as_json:
        echo_json(
            {
                "E": E,
                "alpha": alpha,
                "out": str(out),
                "wall_time": wall_total,
                "wall_time_simulations": wall,
                "points": points,
            }
        )
    else:
        echo_table(
            [
                {k: p[k] for k in ("mu", "regime", "omega_magnitude", "omega1_magnitude", "t_end")}
                for p in points
            ]
        )
        click.echo(f"wrote {out} ({wall_total:.1f} s)", err=True)
    sys.stdout.flush()
