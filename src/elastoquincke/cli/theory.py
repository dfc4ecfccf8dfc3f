"""Linear-stability theory commands: ``lsa``, ``critical``, ``rigid-rod``, ``design``.

Physics lives in :mod:`elastoquincke.theory`; this module only parses flags, validates through
:class:`elastoquincke.params.Params`, prints and plots.
"""

from __future__ import annotations

import math

import click

from ..params import ParameterError, Params
from ._app import echo_json, echo_table, main, use_file_backend
from ._options import (
    GRID_POINTS,
    IMAGE,
    NONNEGATIVE,
    NONNEGATIVE_VALUES,
    POSITIVE,
    POSITIVE_VALUES,
    OutFile,
    hydrodynamics_option,
    physics_options,
)

_MODEL_HELP = "torque model of the LSA: leading-order (the paper's eq. hsig) or full (eq. force-torque-full)"
_LSA_MODELS = ("leading-order", "full")


def _params(E, mu, alpha, eps, R, S) -> Params:
    kwargs = {"E": E, "mu": mu, "alpha": alpha, "eps": eps}
    if R is not None:
        kwargs["R"] = R
    if S is not None:
        kwargs["S"] = S
    return Params(**kwargs)


def _lsa_critical(model: str):
    def fn(E: float, alpha: float, *, eps: float = 0.01, R: float | None = None, S: float | None = None):
        from ..theory.dispersion import critical_mu1

        return critical_mu1(E, alpha, model, eps=eps, R=R, S=S)

    return fn


def _exact_critical(E: float, alpha: float, *, eps: float = 0.01, R: float | None = None,
                    S: float | None = None) -> float:
    from ..stability.linear import critical_mu1_exact

    return critical_mu1_exact(E, alpha, eps=eps, R=R, S=S)


def _exact_critical_at(hydrodynamics: str, n: int | None):
    """The ``exact`` model of ``critical`` on the grid ``n`` (None: the module's default), with
    interactions for ``hydrodynamics="rpy"``
    (:func:`elastoquincke.stability.interactions.critical_mu1_exact`)."""
    def fn(E: float, alpha: float, *, eps: float = 0.01, R: float | None = None, S: float | None = None):
        if hydrodynamics == "local":
            from ..stability.linear import DEFAULT_N, critical_mu1_exact
        else:
            from ..stability.interactions import DEFAULT_N, critical_mu1_exact
        return critical_mu1_exact(E, alpha, eps=eps, R=R, S=S, n=DEFAULT_N if n is None else n)

    return fn


#: The models of ``critical --model``, in one place: name → fn(E, alpha, *, eps, R, S) -> μ̄_cri1.
#: "leading-order" and "full": the LSA (:func:`elastoquincke.theory.dispersion.critical_mu1`, eq. hsig);
#: "exact": the exact stability of the discretised model
#: (:func:`elastoquincke.stability.linear.critical_mu1_exact`). Imported only when used.
CRITICAL_MODELS = {
    "leading-order": _lsa_critical("leading-order"),
    "full": _lsa_critical("full"),
    "exact": _exact_critical,
}


def _nan_to_none(x: float):
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x


# ---- lsa ------------------------------------------------------------------------------------------------
@main.command("lsa")
@click.option("--E", "E", required=True, type=NONNEGATIVE, help="field strength E/E_cri")
@click.option("--alpha", required=True, type=POSITIVE, help="size ratio A/L")
@click.option("--mu", required=True, type=POSITIVE_VALUES,
              help="EEV number: a value, a list 600,635 or a range start:stop:step")
@click.option("--model", default="leading-order", show_default=True, type=click.Choice(_LSA_MODELS),
              help=_MODEL_HELP)
@click.option("--plot", "plot_file", default=None, type=OutFile(IMAGE),
              help="save sigma_r, sigma_i versus mu (like Fig. 13) to this image (png, pdf, svg, ...)")
@physics_options
def lsa_command(E, alpha, mu, model, plot_file, eps, R, S, as_json):
    """Complex growth rate sigma = sigma_r + i sigma_i of the oscillatory mode (eq. hsig).

    Also prints W, with sigma_hat_i = mu*sigma_i = W**4 (Appendix B). sigma is null/nan where the
    model has no oscillatory root (e.g. the full model above the rigid-rod threshold).
    """
    from ..theory import dispersion

    E_v, a_v, eps_v, R_v, S_v, mus = E, alpha, eps, R, S, mu
    if plot_file and len(mus) < 2:
        raise ParameterError("--plot needs several --mu values (a list or a range)")
    rows = []
    for m in mus:
        p = _params(E_v, m, a_v, eps_v, R_v, S_v)
        r = dispersion.physical_root(p, model)
        rows.append({
            "E": p.E, "alpha": p.alpha, "mu": p.mu, "eps": p.eps, "model": model, "kappa": p.kappa,
            "sigma_r": r.sigma_r if r else math.nan, "sigma_i": r.sigma_i if r else math.nan,
            "W": r.W if r else math.nan,
        })
    if plot_file:
        mu_c = dispersion.critical_mu1(E_v, a_v, model, eps=eps_v, R=R_v, S=S_v,
                                      mu_range=(min(mus), max(mus)))
        _plot_sigma(plot_file, rows, mu_c, E_v, a_v, model)
    if as_json:
        echo_json(rows[0] if len(rows) == 1 else {"rows": rows})
    else:
        echo_table([{k: r[k] for k in ("mu", "sigma_r", "sigma_i", "W")} for r in rows])


def _plot_sigma(path, rows, mu_c, E, alpha, model):
    use_file_backend()
    import matplotlib.pyplot as plt

    mus = [r["mu"] for r in rows]
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ax.plot(mus, [r["sigma_r"] for r in rows], "r-", label=r"$\sigma_r$")
    ax.plot(mus, [r["sigma_i"] for r in rows], "r--", label=r"$\sigma_i$")
    ax.axhline(0.0, color="k", lw=0.6)
    if math.isfinite(mu_c):
        ax.plot([mu_c], [0.0], "D", color="tab:red", mfc="none", label=rf"$\bar\mu_{{cri1}}$ = {mu_c:.4g}")
    ax.set_xlabel(r"$\bar\mu$")
    ax.set_ylabel(r"$\sigma$")
    ax.set_title(rf"LSA ({model}), $\bar E$ = {E:g}, $\alpha$ = {alpha:g}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# ---- critical ---------------------------------------------------------------------------------------------
@main.command("critical")
@click.option("--E", "E", default=None, type=NONNEGATIVE_VALUES,
              help="field strength(s) E/E_cri: value, list or range  [required without --plot, "
                   "which defaults to 1.1:1.7:0.05]")
@click.option("--alpha", default=None, type=POSITIVE_VALUES,
              help="size ratio(s) A/L  [required without --plot, which defaults to 0.2,0.3,0.4,0.5]")
@click.option("--model", default="leading-order", show_default=True, type=click.Choice(list(CRITICAL_MODELS)),
              help="model for mu_cri1: the LSA (leading-order: eq. hsig; full) or the exact discretised "
                   "stability (exact)")
@click.option("--plot", "plot_file", default=None, type=OutFile(IMAGE),
              help="save mu_cri1 versus E for each alpha (like Fig. 14) to this image (png, pdf, svg, ...)")
@hydrodynamics_option
@click.option("--n", default=None, type=GRID_POINTS,
              help="--model exact: grid points N  [default: 201; 101 with --hydrodynamics rpy]")
@physics_options
def critical_command(E, alpha, model, plot_file, hydrodynamics, n, eps, R, S, as_json):
    """Critical EEV number mu_cri1(E, alpha) where sigma_r = 0 (onset of self-oscillation).

    With --model exact --hydrodynamics rpy: the zero of the leading sigma_r of the linearised step of
    the interacting simulator (planar, the paper's scheme) at dt = 5e-3 and 2.5e-3, Richardson
    extrapolated (elastoquincke.stability.interactions; minutes per point at N = 101).
    """
    if hydrodynamics != "local" and model != "exact":
        lsa = ", ".join(m for m in CRITICAL_MODELS if m != "exact")
        raise ParameterError(f"--hydrodynamics {hydrodynamics} needs --model exact (the LSA models {lsa} "
                             "are the paper's local drag)")
    if n is not None and model != "exact":
        raise ParameterError(f"--n is the grid of --model exact, got --model {model}")
    fn = CRITICAL_MODELS[model]
    if model == "exact" and (hydrodynamics != "local" or n is not None):
        fn = _exact_critical_at(hydrodynamics, n)
    if plot_file:
        E = [1.1 + 0.05 * k for k in range(13)] if E is None else E  # 1.1:1.7:0.05
        alpha = [0.2, 0.3, 0.4, 0.5] if alpha is None else alpha
    Es, alphas = E, alpha
    if not Es:
        raise ParameterError("--E is required (a value, a list or a range)")
    if not alphas:
        raise ParameterError("--alpha is required (a value, a list or a range)")
    eps_v, R_v, S_v = eps, R, S
    rows = []
    for a in alphas:
        for e in Es:
            p = _params(e, 1.0, a, eps_v, R_v, S_v)  # validates E, alpha, eps (mu is the unknown)
            mu_c = fn(p.E, p.alpha, eps=p.eps, R=R_v, S=S_v)
            rows.append({"E": p.E, "alpha": p.alpha, "eps": p.eps, "model": model,
                         "hydrodynamics": hydrodynamics, "mu_cri1": _nan_to_none(float(mu_c))})
    if plot_file:
        _plot_critical(plot_file, rows, model)
    if as_json:
        echo_json(rows[0] if len(rows) == 1 else {"rows": rows})
    else:
        echo_table([{k: (math.nan if r[k] is None else r[k]) for k in ("E", "alpha", "mu_cri1")}
                    for r in rows])


def _plot_critical(path, rows, model):
    use_file_backend()
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4))
    markers = "osD^v<>ph"
    alphas = sorted({r["alpha"] for r in rows})
    for k, a in enumerate(alphas):
        sel = [r for r in rows if r["alpha"] == a and r["mu_cri1"] is not None]
        ax.semilogy([r["E"] for r in sel], [r["mu_cri1"] for r in sel], marker=markers[k % len(markers)],
                    mfc="none", ls="-", label=rf"$\alpha$ = {a:g}")
    ax.set_xlabel(r"$\bar E$")
    ax.set_ylabel(r"$\bar\mu_{cri1}$")
    ax.set_title(f"onset of self-oscillation ({model})")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# ---- rigid-rod ------------------------------------------------------------------------------------------
@main.command("rigid-rod")
@click.option("--alpha", required=True, type=POSITIVE, help="size ratio A/L")
@click.option("--E", "E", default=None, type=NONNEGATIVE,
              help="field strength E/E_cri: also report the steady spin rate")
@hydrodynamics_option
@click.option("--blobs", default=201, show_default=True, type=click.IntRange(min=3),
              help="filament blobs of the rpy rod (--hydrodynamics rpy)")
@physics_options
def rigid_rod_command(alpha, E, hydrodynamics, blobs, eps, R, S, as_json):
    """Critical field of a sphere with a rigid rod, E_cri = sqrt(1+F) (Appendix C), and its spin rate.

    With --hydrodynamics rpy, E_cri and F come from the RPY blob model's own rotational resistance of
    the sphere + straight filament (interactions included), printed beside the Appendix C values."""
    from ..theory import rigid_rod

    a_v, eps_v, E_v = alpha, eps, E
    p = _params(0.0 if E_v is None else E_v, 1.0, a_v, eps_v, R, S)
    out = {
        "alpha": p.alpha, "eps": p.eps,
        "E_cri": rigid_rod.critical_field(p.alpha, p.eps),
        "F": rigid_rod.drag_factor(p.alpha, p.eps),
        "beta_hat": rigid_rod.beta_hat(p.alpha, p.eps),
        "b_over_L": rigid_rod.pivot_distance(p.alpha, p.eps),
    }
    one_plus_f = 1.0 + out["F"]
    if hydrodynamics != "local":
        from ..physics.hydro import rod_drag_factor

        one_plus_f = rod_drag_factor(p.alpha, p.eps, blobs)
        out = {"alpha": p.alpha, "eps": p.eps, "hydrodynamics": hydrodynamics, "blobs": blobs,
               "E_cri": math.sqrt(one_plus_f), "F": one_plus_f - 1.0,
               "E_cri_local": out["E_cri"], "F_local": out["F"]}
    if E_v is not None:
        ratio = p.E**2 / one_plus_f  # the torque balance of Appendix C with this model's 1 + F
        omega = p.kappa * math.sqrt(ratio - 1.0) if ratio > 1.0 else 0.0
        out.update({"E": p.E, "kappa": p.kappa, "omega": omega,
                    "regime": "spinning" if omega > 0 else "stationary"})
    if as_json:
        echo_json(out)
    else:
        w = max(9, *map(len, out))
        for k, v in out.items():
            click.echo(f"{k:>{w}} = {v:.6g}" if isinstance(v, float) else f"{k:>{w}} = {v}")


# ---- design ---------------------------------------------------------------------------------------------
def _check_design_input(ctx, param, value):
    """Read a design input with its units now (before anything is computed); a bad one is a usage
    error naming the option."""
    from ..theory.design import input_to_si

    try:
        input_to_si(param.name, value)
    except ParameterError as exc:
        raise click.BadParameter(str(exc), ctx, param) from None
    return value


def _design_options(f):
    from ..theory.design import INPUTS, example_inputs

    ex = example_inputs()
    for name in reversed(list(INPUTS)):
        meaning, unit, _ = INPUTS[name]
        extra = " (relative, dimensionless, or absolute in F/m)" if "permittivity" in name else f" [{unit}]"
        f = click.option(f"--{name.replace('_', '-')}", name, default=ex[name], show_default=True,
                         callback=_check_design_input, help=f"{meaning}{extra}; example default")(f)
    return f


@main.command("design")
@_design_options
@click.option("--model", default="full", show_default=True, type=click.Choice(_LSA_MODELS), help=_MODEL_HELP)
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def design_command(as_json, model, **inputs):
    """From lab quantities with units to R, S, kappa, tau_s, E_cri, E, mu, alpha, eps and the predicted
    behaviour (stationary / self-oscillating / spinning).

    Every flag takes a quantity with units, e.g. --viscosity "3 mPa*s" --field "2 MV/m"; the defaults are
    an illustrative example (hexadecane-like solvent, PMMA/PS-like particle), not data.
    """
    from ..theory.design import design

    res = design(**inputs, model=model)
    d = res.to_dict()
    if as_json:
        echo_json(d)
        return
    u = d["units"]
    for k in ("R", "S", "kappa", "tau_s", "tau_MW", "E_cri", "E", "D", "mu", "alpha", "eps", "E_cri_rod",
              "mu_cri1", "sigma_r", "sigma_i"):
        unit = f" {u[k]}" if k in u else ""
        click.echo(f"{k:>10} = {d[k]:.6g}{unit}")
    click.echo(f" behaviour = {d['behaviour']}  ({d['reason']})")
    if d["note"]:
        click.echo(f"      note: {d['note']}")
