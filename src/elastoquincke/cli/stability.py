"""CLI: ``stability`` (exact linear stability of the stationary state), ``continue`` (branches) and
``stability-report`` (the tables and figures of docs/stability.md).

Physics lives in :mod:`elastoquincke.stability`, drawing in :mod:`elastoquincke.figures`; this module
parses flags, prints and plots.
"""

from __future__ import annotations

import math

import click

from ..params import ParameterError, Params
from ._app import echo_json, echo_table, main, use_file_backend
from ._options import (
    GRID_POINTS,
    IMAGE,
    NETCDF,
    NONNEGATIVE,
    NONNEGATIVE_INT,
    POSITIVE,
    POSITIVE_VALUES,
    OutDir,
    OutFile,
    hydrodynamics_option,
    physics_options,
)

#: grid points of the exact stability by default (:data:`elastoquincke.stability.linear.DEFAULT_N`)
DEFAULT_N = 201
#: ... and with interactions (:data:`elastoquincke.stability.interactions.DEFAULT_N`)
HYDRO_N = 101


def _params(E, mu, alpha, eps, R, S) -> Params:
    kw = {"E": E, "mu": mu, "alpha": alpha, "eps": eps}
    if R is not None:
        kw["R"] = R
    if S is not None:
        kw["S"] = S
    return Params(**kw)


def _extra(eps, R, S) -> dict:
    kw = {"eps": eps}
    if R is not None:
        kw["R"] = R
    if S is not None:
        kw["S"] = S
    return kw


def _mu_range(value, ctx, param) -> list[float]:
    """--mu of ``continue``: start:stop or start:stop:step with 0 < start < stop (finite)."""
    try:
        parts = [float(x) for x in str(value).split(":")]
    except ValueError:
        parts = []
    if (len(parts) not in (2, 3) or not all(math.isfinite(x) for x in parts) or parts[0] <= 0
            or parts[1] <= parts[0] or (len(parts) == 3 and parts[2] <= 0)):
        raise click.BadParameter(f"must be a range start:stop (or start:stop:step) with 0 < start < stop, "
                                 f"got {value!r}", ctx, param)
    return parts


@main.command("stability")
@click.option("--E", "E", required=True, type=NONNEGATIVE, help="field strength E/E_cri")
@click.option("--alpha", required=True, type=POSITIVE, help="size ratio A/L")
@click.option("--mu", required=True, type=POSITIVE_VALUES,
              help="EEV number mu: value, list a,b,c or range start:stop:step")
@click.option("--n", default=None, type=GRID_POINTS,
              help=f"grid points N  [default: {DEFAULT_N}; {HYDRO_N} with --hydrodynamics rpy]")
@click.option("--frame", default="lab", show_default=True, type=click.Choice(["lab", "corotating"]),
              help="formulation of the linearised DAE (same physical spectrum; local model only)")
@click.option("--spectrum", "n_spec", default=0, type=NONNEGATIVE_INT,
              help="also print this many leading physical eigenvalues (dense spectrum)")
@hydrodynamics_option
@click.option("--dt", default=5e-3, show_default=True, type=POSITIVE,
              help="--hydrodynamics rpy: time step of the step map (sigma at dt and dt/2, extrapolated)")
@physics_options
def stability_command(E, alpha, mu, n, frame, n_spec, hydrodynamics, dt, eps, R, S, as_json):
    """Exact linear stability of the stationary state of the discretised full model.

    Leading physical eigenvalue sigma = sigma_r + i sigma_i of the linearised DAE (same operators as
    the simulator; neutral rotation/translation modes removed). Grows if sigma_r > 0.

    With --hydrodynamics rpy (the RPY interaction model, planar, the paper's scheme): the eigenvalues
    lambda of the linearised step of the interacting simulator about the stationary state,
    sigma = (1 - 1/lambda)/dt at dt and dt/2 and their Richardson extrapolation (printed as sigma_r,
    sigma_i); sigma_log_r = log|lambda|/dt is what a run at dt measures. Seconds per mu at N = 41,
    about a minute at N = 101.
    """
    if hydrodynamics != "local":
        if frame != "lab":
            raise ParameterError(f"--frame {frame} is a formulation of the local model's DAE; with "
                                 f"--hydrodynamics {hydrodynamics} the step map is used (leave --frame out)")
        _stability_hydro(E, alpha, mu, HYDRO_N if n is None else n, n_spec, hydrodynamics, dt, eps, R, S,
                         as_json)
        return
    from ..stability import linear

    n = DEFAULT_N if n is None else n
    E_v, a_v, mus = E, alpha, mu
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


def _stability_hydro(E, alpha, mus, n, n_spec, hydrodynamics, dt, eps, R, S, as_json):
    """``stability --hydrodynamics rpy``: the step map of the interacting stepper
    (:mod:`elastoquincke.stability.interactions`)."""
    import time

    from ..stability import interactions

    rows = []
    for m in mus:
        p = _params(E, m, alpha, eps, R, S).replace(hydrodynamics=hydrodynamics)
        t0 = time.perf_counter()
        s1 = interactions.step_spectrum(p, n, dt)
        s2 = interactions.step_spectrum(p, n, dt / 2)
        sig = (4 * s2.sigma - s1.sigma) / 3
        row = {"E": p.E, "mu": p.mu, "alpha": p.alpha, "n": n, "hydrodynamics": hydrodynamics, "dt": dt,
               "sigma_r": sig.real, "sigma_i": abs(sig.imag),
               "period": 2 * math.pi / abs(sig.imag) if sig.imag else math.inf,
               "sigma_r_dt": s1.sigma_r, "sigma_r_dt2": s2.sigma_r,
               "sigma_log_r": float(s1.sigma_log.real), "max_abs_lambda": s1.max_abs,
               "wall_s": time.perf_counter() - t0}
        if n_spec:
            be = (1.0 - 1.0 / s1.slow) / dt
            lead = [z for z in be if z.imag >= 0][:n_spec]
            row["spectrum"] = [[float(z.real), float(z.imag)] for z in lead]
        row["growing"] = row["sigma_r"] > 0
        rows.append(row)
    if as_json:
        echo_json(rows[0] if len(rows) == 1 else {"rows": rows})
    else:
        echo_table([{k: r[k] for k in ("E", "alpha", "mu", "n", "sigma_r", "sigma_i", "period", "sigma_log_r",
                                       "wall_s")} for r in rows])


@main.command("continue")
@click.option("--E", "E", required=True, type=NONNEGATIVE, help="field strength E/E_cri")
@click.option("--alpha", required=True, type=POSITIVE, help="size ratio A/L")
@click.option("--mu", required=True, callback=lambda ctx, param, v: _mu_range(v, ctx, param),
              metavar="START:STOP[:STEP]",
              help="range of mu, start:stop (or start:stop:step for the stationary grid)")
@click.option("--branch", default="spinning", show_default=True,
              help="stationary, spinning, periodic, or a comma list, or 'all'")
@click.option("--n", default=51, show_default=True, type=GRID_POINTS, help="grid points N (continuation is "
              "expensive: 51 or 101; key numbers converge as shown in docs/stability.md)")
@click.option("--dt", default=5e-3, show_default=True, type=POSITIVE,
              help="time step of the simulator (periodic branch and simulation points)")
@click.option("--points", default=25, show_default=True, type=click.IntRange(min=2),
              help="stationary grid points")
@click.option("--mu-start", default=None, type=POSITIVE,
              help="periodic branch: mu of the starting simulation (default 1.15 mu_cri1)")
@click.option("--sim", "sim_points", default=None, type=POSITIVE_VALUES,
              help="also simulate at these mu (list) and overlay")
@click.option("--t-end", default=1500.0, show_default=True, type=POSITIVE, help="length of those simulations")
@click.option("--out", default="branches.nc", show_default=True, type=OutFile(NETCDF),
              help="netCDF file for the branches")
@click.option("--plot", "plot_file", default=None, type=OutFile(IMAGE),
              help="bifurcation diagram (png, pdf, svg, ...)")
@physics_options
def continue_command(E, alpha, mu, branch, n, dt, points, mu_start, sim_points, t_end, out, plot_file,
                     eps, R, S, as_json):
    """Branches of the full model versus mu: stationary (eigenvalues), steady spinning (relative
    equilibria, pseudo-arclength through the fold) and self-oscillation (periodic orbits of the
    simulator's step map), with stability, written to netCDF (and a bifurcation diagram)."""
    import numpy as np

    from ..stability import diagram, linear

    E_v, a_v, parts = E, alpha, mu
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
            mu_c = linear.critical_mu1(E_v, a_v, n, **kw)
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
        for m in sim_points:
            r = diagram.simulate_point(E_v, a_v, m, n, dt, t_end, **kw)
            r.pop("state")
            srows.append(r)
        results["simulation"] = {"rows": srows}
    ds = diagram.branches_dataset(E_v, a_v, results, n, dt=dt)
    ds.to_netcdf(out, engine="h5netcdf")
    if plot_file:
        use_file_backend()
        from ..figures.branches import plot_diagram

        plot_diagram(ds, plot_file)
        summary["plot"] = plot_file
    if as_json:
        echo_json(summary)
    else:
        echo_table([{k: v for k, v in summary.items() if not isinstance(v, dict)}])


# ---- stability-report: the tables and figures of docs/stability.md ----------------------------------------
def _markdown(rows: list[dict], fmt: dict | None = None) -> str:
    fmt = fmt or {}
    cols = list(rows[0])
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        cells = []
        for c in cols:
            v = r.get(c, math.nan)
            if isinstance(v, float):
                cells.append(format(v, fmt.get(c, ".6g")) if math.isfinite(v) else "—")
            else:
                cells.append(str(v))
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def critical_table(alphas=(0.2, 0.3, 0.4, 0.5), Es=(1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7), ns=(101, 201, 401),
                   echo=None) -> list[dict]:
    """μ̄_cri1(Ē, α) from the exact method at several N (wall time per point), its extrapolation in N
    (second order in h) and the paper's leading-order LSA (eq. hsig)."""
    import time

    from ..stability import linear
    from ..theory import dispersion

    rows = []
    for a in alphas:
        for E in Es:
            row = {"alpha": a, "E": E}
            for n in ns:
                t0 = time.perf_counter()
                row[f"N={n}"] = linear.critical_mu1(E, a, n)
                row[f"t{n} [s]"] = time.perf_counter() - t0
            fin = [row[f"N={n}"] for n in ns]
            if len(ns) >= 3 and all(math.isfinite(x) for x in fin):
                row["extrap."] = fin[-1] + (fin[-1] - fin[-2]) / 3.0  # second order in h
            row["LSA (eq. hsig)"] = dispersion.critical_mu1(E, a, "leading-order")
            rows.append(row)
            if echo:
                echo(_markdown([row]).splitlines()[-1])
    return rows


def convergence_table(E=1.5, alpha=0.3, mu=635.0, ns=(51, 101, 201, 401, 801)) -> list[dict]:
    """Leading σ versus N (lab frame) with the wall time of each point."""
    import time

    from ..stability import linear

    rows = []
    for n in ns:
        t0 = time.perf_counter()
        sig, _ = linear.leading_eigenvalue(Params(E=E, mu=mu, alpha=alpha), n, frame="lab")
        rows.append({"N": n, "sigma_r": sig.real, "sigma_i": abs(sig.imag),
                     "period": 2 * math.pi / abs(sig.imag), "wall [s]": time.perf_counter() - t0})
    return rows


def sigma_table(cases=None, n: int = 201, dts=(5e-3, 2.5e-3), simulate: bool = True, echo=None) -> list[dict]:
    """Exact σ against the simulator: its step map's eigenvalue (log λ/Δt, what a fit measures) at two
    Δt, their Richardson extrapolation, the backward-Euler prediction σ + σ²Δt/2, and (optionally) a
    fit of an actual run at the first Δt (:func:`elastoquincke.figures.fig13.simulated_rate`)."""
    import time

    from ..figures.fig13 import SIGMA_CASES, simulated_rate
    from ..stability import linear, stepmap

    rows = []
    for E, a, mu, simkw in (SIGMA_CASES if cases is None else cases):
        p = Params(E=E, mu=mu, alpha=a)
        t0 = time.perf_counter()
        sig, _ = linear.leading_eigenvalue(p, n)
        row = {"E": E, "mu": mu, "exact sigma_r": sig.real, "exact sigma_i": abs(sig.imag),
               "t_exact [s]": time.perf_counter() - t0}
        logs = []
        for dt in dts:
            _lam, _be, lg = stepmap.step_modes(p, n, dt).nearest(sig)
            logs.append(lg)
            row[f"step dt={dt:g}: sigma_r"] = lg.real
            row[f"step dt={dt:g}: sigma_i"] = abs(lg.imag)
        row["BE prediction sigma_r (dt0)"] = (sig + sig * sig * dts[0] / 2).real
        if len(dts) == 2:
            rich = (dts[0] * logs[1] - dts[1] * logs[0]) / (dts[0] - dts[1])
            row["Richardson sigma_r"] = rich.real
        if simulate:
            fit = simulated_rate(E, a, mu, n, dts[0], **simkw)
            row["sim fit sigma_r"] = fit["sigma_r"]
            row["sim period"] = fit["period"]
            row["BE prediction period"] = 2 * math.pi / abs((sig + sig * sig * dts[0] / 2).imag)
            row["exact period"] = 2 * math.pi / abs(sig.imag)
        rows.append(row)
        if echo:
            echo(str(row))
    return rows


def spinning_table(mu=2000.0, E=1.5, alpha=0.3, ns=(51, 101, 201, 401)) -> list[dict]:
    """The steady spinning state (relative equilibrium) versus N, each solve seeded by the previous."""
    import time

    from ..stability import spinning

    rows = []
    guess = None
    for n in ns:
        t0 = time.perf_counter()
        st = spinning.solve_spinning(Params(E=E, mu=mu, alpha=alpha), n,
                                     guess=None if guess is None else guess.q,
                                     guess_n=None if guess is None else guess.n)
        guess = st
        rows.append({"N": n, "Omega": st.omega, "speed |u|": st.speed, "radius": st.radius,
                     "leading sigma": f"{st.leading.real:.4f} ± {abs(st.leading.imag):.4f}i",
                     "wall [s]": time.perf_counter() - t0})
    return rows


_REPORTS = ("critical", "convergence", "sigma", "spinning", "fig13", "fig14")


@main.command("stability-report")
@click.argument("what", type=click.Choice(_REPORTS), metavar="WHAT")
@click.option("--out", "out_dir", default=".", show_default=True, type=OutDir(),
              help="folder for stability_fig13.png / stability_fig14.png")
@click.option("--no-sim", "no_sim", is_flag=True,
              help="sigma: skip the simulations (exact and step map only)")
def stability_report_command(what, out_dir, no_sim):
    """The tables (Markdown, with the wall time of every point) and figures of docs/stability.md.

    WHAT is one of critical, convergence, sigma, spinning (tables) or fig13, fig14 (the Fig. 13 and 14
    analogues with the exact stability, written to OUT/stability_fig13.png, stability_fig14.png).
    Each takes minutes at N = 201.
    """
    from pathlib import Path

    out = Path(out_dir)
    echo = lambda s: click.echo(s, err=True)  # noqa: E731
    if what == "critical":
        click.echo(_markdown(critical_table(echo=echo), {"E": ".2f"}))
    elif what == "convergence":
        click.echo(_markdown(convergence_table(), {"sigma_r": ".7g", "sigma_i": ".7g"}))
    elif what == "sigma":
        click.echo(_markdown(sigma_table(simulate=not no_sim, echo=echo), {}))
    elif what == "spinning":
        click.echo(_markdown(spinning_table()))
    else:
        use_file_backend()
        out.mkdir(parents=True, exist_ok=True)
        if what == "fig13":
            from ..figures.fig13 import SIGMA_CASES, simulated_rate, stability_figure

            fits = []
            for E, a, mu, kw in SIGMA_CASES:
                f = simulated_rate(E, a, mu, 201, 5e-3, **kw)
                si = f.get("sigma_i", 2 * math.pi / f["period"] if math.isfinite(f["period"]) else math.nan)
                fits.append((E, mu, f["sigma_r"], si))
            path = out / "stability_fig13.png"
            stability_figure(path, sim_fits=fits)
        else:
            from ..figures.fig14 import stability_figure

            path = out / "stability_fig14.png"
            stability_figure(path)
        click.echo(f"wrote {path}", err=True)
