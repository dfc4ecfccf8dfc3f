"""Elastohydrodynamic-model validation command: ``ehd-validate`` (paper §4.2, Table 1, Figs. 11–12).

Physics lives in :mod:`elastoquincke.theory.validation` and
:mod:`elastoquincke.numerics.prescribed`; this module parses flags, prints and plots.
"""

from __future__ import annotations

import click

from ..params import ParameterError
from ._app import echo_json, echo_table, main, use_file_backend
from ._options import GRID_POINTS, POSITIVE, POSITIVE_INT, OutDir


def _cases(spec: str) -> list[int]:
    text = str(spec).strip().lower()
    if text == "all":
        return [1, 2, 3, 4, 5, 6]
    out = []
    for part in text.split(","):
        part = part.strip()
        if part not in {"1", "2", "3", "4", "5", "6"}:
            raise ParameterError(f"--case must be 1..6, a list like 1,5 or 'all'; got {spec!r}")
        out.append(int(part))
    return out


@main.command("ehd-validate")
@click.option("--case", "case_spec", default="all", show_default=True,
              help="Table 1 case 1..6, a list like 1,5, or all")
@click.option("--n", default=201, show_default=True, type=GRID_POINTS, help="grid points on the filament")
@click.option("--dt", default=5e-3, show_default=True, type=POSITIVE,
              help="time step (the lagged-tension scheme needs beta_p*dt <~ 0.5-1)")
@click.option("--fit-periods", default=2, show_default=True, type=POSITIVE_INT,
              help="whole forcing periods of the least-squares fit (after the settling time)")
@click.option("--plot", "plot_dir", default=None, type=OutDir(),
              help="write fig11_force.png and fig12_torque.png (like Figs. 11-12) to this folder")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def ehd_validate_command(case_spec, n, dt, fit_periods, plot_dir, as_json):
    """Simulate the prescribed base oscillation of Table 1 and compare with the formulas.

    The base rocks on an arc of radius delta about a pivot, theta' = Theta*sin(sigma_i*t); the fitted
    amplitude and phase of the simulated base force F_z and pivot torque Gamma_x|_V are compared with
    eq. force-torque-full ("full") and eq. force-torque-simple ("leading-order"). Errors are
    theory/numerics - 1 (amplitude, %) and theory - numerics (phase, degrees). All six cases at the
    default n=201, dt=5e-3 take a few minutes.
    """
    from ..theory.validation import plot_validation, validate_case

    cases = _cases(case_spec)
    if plot_dir:
        use_file_backend()
    results = []
    for i, k in enumerate(cases, 1):
        # progress on stderr also with --json: stdout then holds only the JSON object
        click.echo(f"case {k} ({i}/{len(cases)}): simulating at n={n}, dt={dt:g} ...", err=True)
        res = validate_case(k, n=n, dt=dt, fit_periods=fit_periods, keep_dataset=plot_dir is not None)
        click.echo(f"case {k}: done in {res.wall_time_s:.1f} s", err=True)
        results.append(res)
    plots = [str(p) for p in plot_validation(results, plot_dir)] if plot_dir else []
    if as_json:
        echo_json({"cases": [r.to_dict() for r in results], "plots": plots,
                   "error_definitions": {"amplitude_error": "A_theory/A_numerical - 1",
                                         "phase_error_deg": "phi_theory - phi_numerical, "
                                                            "signal = A sin(sigma_i t + phi)"}})
        return
    rows = [row for r in results for row in r.rows()]
    echo_table(rows)
    for p in plots:
        click.echo(f"wrote {p}")
