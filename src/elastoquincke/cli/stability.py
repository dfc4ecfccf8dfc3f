"""CLI: ``stability`` (exact linear stability of the stationary state) and ``continue`` (branches).

Physics lives in :mod:`elastoquincke.stability`; importing it registers the ``"exact"`` model of the
``critical`` command (``elastoquincke critical --model exact``).
"""

from __future__ import annotations

import math

import click

from ..params import ParameterError, Params
from ..stability import linear  # noqa: F401  (registers "exact" in theory.dispersion.CRITICAL_MODELS)
from ._app import echo_json, echo_table, main, parse_values, single_value


def _params(E, mu, alpha, eps, R, S) -> Params:
    kw = {"E": E, "mu": mu, "alpha": alpha, "eps": eps}
    if R is not None:
        kw["R"] = R
    if S is not None:
        kw["S"] = S
    return Params(**kw)


def _req(value, name):
    v = single_value(value, name)
    if v is None:
        raise ParameterError(f"--{name} is required")
    return v


def _extra(eps, R, S) -> dict:
    kw = {"eps": eps}
    if R is not None:
        kw["R"] = R
    if S is not None:
        kw["S"] = S
    return kw


def _phys(f):
    f = click.option("--eps", default=0.01, type=float, show_default=True, help="filament slenderness a/L")(f)
    f = click.option("--R", "R", default=None, type=float, help="conductivity ratio (default 2.3e-7)")(f)
    f = click.option("--S", "S", default=None, type=float, help="permittivity ratio (default 0.84)")(f)
    f = click.option("--json", "as_json", is_flag=True, help="print one JSON object")(f)
    return f


@main.command("stability")
@click.option("--E", "E", required=True, help="field strength E/E_cri")
@click.option("--alpha", required=True, help="size ratio A/L")
@click.option("--mu", required=True, help="EEV number mu: value, list a,b,c or range start:stop:step")
@click.option("--n", default=linear.DEFAULT_N, show_default=True, type=int, help="grid points N")
@click.option("--frame", default="lab", show_default=True, type=click.Choice(["lab", "corotating"]),
              help="formulation of the linearised DAE (same physical spectrum)")
@click.option("--spectrum", "n_spec", default=0, type=int,
              help="also print this many leading physical eigenvalues (dense spectrum)")
@_phys
def stability_command(E, alpha, mu, n, frame, n_spec, eps, R, S, as_json):
    """Exact linear stability of the stationary state of the discretised full model.

    Leading physical eigenvalue sigma = sigma_r + i sigma_i of the linearised DAE (same operators as
    the simulator; neutral rotation/translation modes removed). Grows if sigma_r > 0.
    """
    E_v, a_v = _req(E, "E"), _req(alpha, "alpha")
    mus = parse_values(mu, "mu")
    rows = []
    for m in mus:
        p = _params(E_v, m, a_v, eps, R, S)
        if n_spec or frame != "lab":
            spec = linear.stationary_spectrum(p, n, frame=frame)
            row = spec.to_dict()
            if n_spec:
                lead = [spec.sigma, *spec._others(n_spec - 1)]
                row["spectrum"] = [[float(z.real), float(z.imag)] for z in lead]
        else:
            import time

            t0 = time.perf_counter()
            sig, _ = linear.leading_eigenvalue(p, n)
            row = {"E": p.E, "mu": p.mu, "alpha": p.alpha, "n": n, "frame": frame, "sigma_r": sig.real,
                   "sigma_i": abs(sig.imag),
                   "period": 2 * math.pi / abs(sig.imag) if sig.imag else math.inf,
                   "wall_s": time.perf_counter() - t0}
        row["growing"] = row["sigma_r"] > 0
        rows.append(row)
    if as_json:
        echo_json(rows[0] if len(rows) == 1 else {"rows": rows})
    else:
        echo_table([{k: r[k] for k in ("E", "alpha", "mu", "n", "sigma_r", "sigma_i", "period", "wall_s")}
                    for r in rows])


@main.command("continue")
@click.option("--E", "E", required=True, help="field strength E/E_cri")
@click.option("--alpha", required=True, help="size ratio A/L")
@click.option("--mu", required=True, help="range of mu, start:stop (or start:stop:step for the "
              "stationary grid)")
@click.option("--branch", default="spinning", show_default=True,
              help="stationary, spinning, periodic, or a comma list, or 'all'")
@click.option("--n", default=51, show_default=True, type=int, help="grid points N (continuation is "
              "expensive: 51 or 101; key numbers converge as shown in docs/stability.md)")
@click.option("--dt", default=5e-3, show_default=True, type=float,
              help="time step of the simulator (periodic branch and simulation points)")
@click.option("--points", default=25, show_default=True, type=int, help="stationary grid points")
@click.option("--mu-start", default=None, type=float,
              help="periodic branch: mu of the starting simulation (default 1.15 mu_cri1)")
@click.option("--sim", "sim_points", default=None, help="also simulate at these mu (list) and overlay")
@click.option("--t-end", default=1500.0, show_default=True, type=float, help="length of those simulations")
@click.option("--out", default="branches.nc", show_default=True, type=click.Path(dir_okay=False),
              help="netCDF file for the branches")
@click.option("--plot", "plot_file", default=None, type=click.Path(dir_okay=False),
              help="bifurcation diagram (PNG)")
@_phys
def continue_command(E, alpha, mu, branch, n, dt, points, mu_start, sim_points, t_end, out, plot_file,
                     eps, R, S, as_json):
    """Branches of the full model versus mu: stationary (eigenvalues), steady spinning (relative
    equilibria, pseudo-arclength through the fold) and self-oscillation (periodic orbits of the
    simulator's step map), with stability, written to netCDF (and a bifurcation diagram)."""
    import numpy as np

    from ..stability import diagram

    E_v, a_v = _req(E, "E"), _req(alpha, "alpha")
    parts = [float(x) for x in str(mu).split(":")]
    if len(parts) not in (2, 3) or parts[0] <= 0 or parts[1] <= parts[0]:
        raise ParameterError(f"--mu must be a range start:stop with 0 < start < stop, got {mu!r}")
    mu_lo, mu_hi = parts[0], parts[1]
    names = list(diagram.BRANCHES) if branch == "all" else [b.strip() for b in branch.split(",")]
    bad = [b for b in names if b not in diagram.BRANCHES]
    if bad:
        raise ParameterError(f"--branch must be among {', '.join(diagram.BRANCHES)} (or all), got {branch!r}")
    kw = _extra(eps, R, S)
    _params(E_v, mu_lo, a_v, eps, R, S)  # validate
    results, summary = {}, {"E": E_v, "alpha": a_v, "n": n, "out": out}
    mu_c = None
    if "stationary" in names:
        mus = (np.arange(mu_lo, mu_hi + 1e-9 * mu_hi, parts[2]) if len(parts) == 3
               else np.geomspace(mu_lo, mu_hi, points))
        res = diagram.stationary_branch(E_v, a_v, mus, n, **kw)
        results["stationary"] = res
        mu_c = res["mu_cri1"]
        summary["mu_cri1"] = mu_c
    if "spinning" in names:
        res = diagram.spinning_rows(E_v, a_v, mu_lo, mu_hi, n, **kw)
        results["spinning"] = res
        summary["spinning_fold_mu"] = res["fold"]["mu"] if res["fold"] else None
        summary["spinning_fold_omega"] = res["fold"]["omega"] if res["fold"] else None
        summary["spinning_points"] = len(res["rows"])
    if "periodic" in names:
        if mu_c is None:
            mu_c = linear.critical_mu(E_v, a_v, n, **kw)
            summary["mu_cri1"] = mu_c
        if not math.isfinite(mu_c):
            raise ParameterError("no Hopf point (mu_cri1) for these E, alpha: no periodic branch")
        m0 = mu_start if mu_start is not None else 1.15 * mu_c
        res = diagram.periodic_rows(E_v, a_v, m0, mu_hi, n, dt, mu_low=max(mu_lo, mu_c), **kw)
        results["periodic"] = res
        rows = res["rows"]
        summary["periodic_points"] = len(rows)
        if rows:
            summary["periodic_last"] = {k: rows[-1][k] for k in ("mu", "period", "omega")}
    if sim_points:
        srows = []
        for m in parse_values(sim_points, "sim"):
            r = diagram.simulate_point(E_v, a_v, m, n, dt, t_end, **kw)
            r.pop("state")
            srows.append(r)
        results["simulation"] = {"rows": srows}
    ds = diagram.branches_dataset(E_v, a_v, results, n, dt=dt)
    ds.to_netcdf(out, engine="h5netcdf")
    if plot_file:
        diagram.plot_diagram(ds, plot_file)
        summary["plot"] = plot_file
    if as_json:
        echo_json(summary)
    else:
        echo_table([{k: v for k, v in summary.items() if not isinstance(v, dict)}])
