"""CLI: ``elastoquincke minimal run | lsa | critical | diagram`` — the two-rod minimal model (§5).

Examples::

    elastoquincke minimal run --E 1.5 --alpha 0.3 --mu 3000 --t-end 4000 --json
    elastoquincke minimal lsa --E 1.5 --alpha 0.3 --mu 2000 --json
    elastoquincke minimal lsa --E 1.5 --alpha 0.3 --mu 100:5000:50 --plot fig16b.png
    elastoquincke minimal critical --E 1.5 --alpha 0.3 --secondary --json
    elastoquincke minimal diagram --E 1.5 --alpha 0.3 --out fig16a.png --fast
"""

from __future__ import annotations

import math
import sys
import time

import click

from ..params import ParameterError, Params
from ._app import echo_json, echo_table, main, parse_values

_COMMON = [
    click.option("--E", "E", type=float, required=True, help="field strength Ē = E/E_cri"),
    click.option("--alpha", type=float, required=True, help="sphere radius / filament length α"),
    click.option("--eps", type=float, default=0.01, show_default=True, help="rod slenderness ε_sl (sets c)"),
    click.option("--R", "R", type=float, default=2.3e-7, show_default=True, help="conductivity ratio"),
    click.option("--S", "S", type=float, default=0.84, show_default=True, help="permittivity ratio"),
]


def _apply(options):
    def deco(f):
        for opt in reversed(options):
            f = opt(f)
        return f

    return deco


def _extra(eps, R, S) -> dict:
    return {"eps": eps, "R": R, "S": S}


@main.group()
def minimal() -> None:
    """The two-rod minimal model of §5 (μ̆ = 8πμL³/(Kτ_s) is passed as --mu)."""


@minimal.command("run")
@_apply(_COMMON)
@click.option("--mu", type=float, required=True, help="EEV number of the minimal model μ̆")
@click.option("--t-end", "t_end", type=float, default=4000.0, show_default=True, help="final time")
@click.option("--theta0", type=float, default=0.0, show_default=True, help="initial orientation θ₀")
@click.option(
    "--eps-P",
    "eps_P",
    type=float,
    default=1e-3,
    show_default=True,
    help="initial dipole kick ε_P (eq. bp_perturb)",
)
@click.option(
    "--save-every", "save_every", type=float, default=0.05, show_default=True, help="output interval"
)
@click.option(
    "--initial",
    type=click.Choice(["paper", "spinning"]),
    default="paper",
    show_default=True,
    help="paper's initial state or the stable steadily spinning state",
)
@click.option("--method", type=str, default=None, help="solve_ivp method (default DOP853)")
@click.option("--rtol", type=float, default=None, help="relative tolerance (default 1e-10)")
@click.option("--atol", type=float, default=None, help="absolute tolerance (default 1e-10)")
@click.option("--out", type=click.Path(dir_okay=False), default=None, help="netCDF file to write")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def run_cmd(
    E, alpha, eps, R, S, mu, t_end, theta0, eps_P, save_every, initial, method, rtol, atol, out, as_json
):
    """Simulate the minimal model and summarise the final state."""
    from ..minimal import DEFAULT_ATOL, DEFAULT_METHOD, DEFAULT_RTOL, simulate_minimal, summarize_minimal

    p = Params(E=E, mu=mu, alpha=alpha, **_extra(eps, R, S))
    res = simulate_minimal(
        p,
        t_end=t_end,
        theta0=theta0,
        eps_P=eps_P,
        save_every=save_every,
        initial=initial,
        method=method or DEFAULT_METHOD,
        rtol=DEFAULT_RTOL if rtol is None else rtol,
        atol=DEFAULT_ATOL if atol is None else atol,
    )
    if out:
        res.to_netcdf(out)
    s = summarize_minimal(res.dataset)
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


@minimal.command("lsa")
@_apply(_COMMON)
@click.option(
    "--mu", "mu_spec", type=str, required=True, help="μ̆: a value, a list a,b,c or a range start:stop:step"
)
@click.option(
    "--method",
    type=click.Choice(["closed", "pencil", "jacobian"]),
    default="closed",
    show_default=True,
    help="corrected eq. sigma_linker, eq. linker_normal, or our Jacobian",
)
@click.option(
    "--plot",
    type=click.Path(dir_okay=False),
    default=None,
    help="PNG of σ_r and σ_i versus μ̆ (like Fig. 16b)",
)
@click.option(
    "--simulate",
    "n_sim",
    type=int,
    default=0,
    show_default=True,
    help="with --plot: add N growth rates fitted from simulations near μ̆_cri1",
)
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def lsa_cmd(E, alpha, eps, R, S, mu_spec, method, plot, n_sim, as_json):
    """Complex growth rate σ of the stationary state (Appendix D)."""
    from ..theory.minimal_lsa import discriminant, growth_rates

    mus = parse_values(mu_spec, "mu")
    if not mus:
        raise ParameterError("--mu needs at least one value")
    if n_sim < 0:
        raise ParameterError(f"--simulate must be >= 0, got {n_sim}")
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
        from ..minimal import plot_dispersion

        plot_dispersion(E, alpha, mus, plot, n_sim=n_sim, **_extra(eps, R, S))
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
@_apply(_COMMON)
@click.option("--secondary", is_flag=True, help="also μ̆_cri2 by bisection over simulations (slow)")
@click.option("--lo", type=float, default=None, help="lower end of the μ̆_cri2 bracket (default μ̆_cri1 + 500)")
@click.option("--hi", type=float, default=None, help="upper end of the μ̆_cri2 bracket (default 3 μ̆_cri1)")
@click.option("--tol", type=float, default=1.0, show_default=True, help="bisection tolerance in μ̆")
@click.option("--t-end", "t_end", type=float, default=6000.0, show_default=True, help="run length per point")
@click.option(
    "--initial",
    type=click.Choice(["paper", "spinning"]),
    default="paper",
    show_default=True,
    help="start of each bisection run ('spinning' finds the lower end of the hysteresis loop)",
)
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def critical_cmd(E, alpha, eps, R, S, secondary, lo, hi, tol, t_end, initial, as_json):
    """μ̆_cri0 (Σ = 0), μ̆_cri1 (σ_r = 0) and, with --secondary, μ̆_cri2 (limit cycle → spinning)."""
    from ..theory.minimal_lsa import critical_mu0, critical_mu1, spinning_fold

    kw = _extra(eps, R, S)
    Params(E=E, mu=1.0, alpha=alpha, **kw)
    obj = {
        "E": E,
        "alpha": alpha,
        "mu_cri0": critical_mu0(E, alpha, **kw),
        "mu_cri1": critical_mu1(E, alpha, **kw),
    }
    fold = spinning_fold(E, alpha, **kw)
    obj["mu_spin_fold"] = fold.mu if fold is not None else math.nan
    if secondary:
        from ..minimal import find_mu_cri2

        c1 = obj["mu_cri1"]
        if lo is None:
            lo = (c1 + 500.0) if math.isfinite(c1) else 1000.0
        if hi is None:
            hi = 3.0 * c1 if math.isfinite(c1) else 20000.0

        def progress(m, r):
            click.echo(f"  mu={m:.6g}: {r}", err=True)

        res = find_mu_cri2(
            E, alpha, lo=lo, hi=hi, tol=tol, t_end=t_end, initial=initial, progress=progress, **kw
        )
        obj.update(res.to_dict())
    if as_json:
        echo_json(obj)
    else:
        for k, v in obj.items():
            click.echo(f"{k}: {v:.6g}" if isinstance(v, float) else f"{k}: {v}")


@minimal.command("diagram")
@_apply(_COMMON)
@click.option(
    "--mu", "mu_spec", type=str, default=None, help="μ̆ values (default 1500:6000:100, --fast 1500:6000:300)"
)
@click.option(
    "--out",
    type=click.Path(dir_okay=False),
    default="minimal_diagram.png",
    show_default=True,
    help="PNG to write (Fig. 16a)",
)
@click.option("--fast", is_flag=True, help="fewer points and shorter runs")
@click.option("--workers", type=int, default=2, show_default=True, help="processes")
@click.option("--data", type=click.Path(dir_okay=False), default=None, help="also write the points (netCDF)")
@click.option(
    "--mu-cri2",
    "mu_cri2",
    type=float,
    default=None,
    help="draw the wiggling/spinning boundary here (default: half-way between the points)",
)
@click.option(
    "--with-lsa",
    "with_lsa",
    is_flag=True,
    help="whole Fig. 16: add panel (b), σ versus μ̆ with 9 simulation fits",
)
@click.option("--progress/--no-progress", default=True, show_default=True, help="progress bar on stderr")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def diagram_cmd(E, alpha, eps, R, S, mu_spec, out, fast, workers, data, mu_cri2, with_lsa, progress, as_json):
    """Fig. 16a: magnitudes of Ω and Ω₁ versus μ̆, regimes shaded (--with-lsa: both panels)."""
    from ..minimal import compute_diagram, plot_diagram, plot_figure16

    if workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {workers}")
    mus = parse_values(mu_spec or ("1500:6000:300" if fast else "1500:6000:100"), "mu")
    if not mus or min(mus) <= 0:
        raise ParameterError("--mu values must be > 0")
    kw = _extra(eps, R, S)
    Params(E=E, mu=mus[0], alpha=alpha, **kw)
    t_start = time.perf_counter()
    points, wall = compute_diagram(E, alpha, mus, fast=fast, workers=workers, progress=progress, **kw)
    if with_lsa:
        plot_figure16(E, alpha, points, out, mu_cri2=mu_cri2, n_sim=5 if fast else 9, **kw)
    else:
        plot_diagram(E, alpha, points, out, mu_cri2=mu_cri2, **kw)
    wall_total = time.perf_counter() - t_start
    if data:
        from ..minimal import diagram_dataset

        diagram_dataset(E, alpha, points, **kw).to_netcdf(data, engine="h5netcdf")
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
