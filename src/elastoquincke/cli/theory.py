"""Linear-stability theory commands: ``lsa``, ``critical``, ``rigid-rod``, ``design``.

Physics lives in :mod:`elastoquincke.theory`; this module only parses flags, validates through
:class:`elastoquincke.params.Params`, prints and plots.
"""

from __future__ import annotations

import math

import click

from ..params import ParameterError, Params
from ._app import echo_json, echo_table, main, parse_values, single_value

_MODEL_HELP = "torque model of the LSA: leading-order (the paper's eq. hsig) or full (eq. force-torque-full)"
_LSA_MODELS = ("leading-order", "full")


def _lsa_model(model: str) -> str:
    if model not in _LSA_MODELS:
        raise ParameterError(f"--model must be one of {', '.join(_LSA_MODELS)}, got {model!r}")
    return model


def _params(E, mu, alpha, eps, R, S) -> Params:
    kwargs = {"E": E, "mu": mu, "alpha": alpha, "eps": eps}
    if R is not None:
        kwargs["R"] = R
    if S is not None:
        kwargs["S"] = S
    return Params(**kwargs)


def _required(value, name: str) -> float:
    v = single_value(value, name)
    if v is None:
        raise ParameterError(f"--{name} is required")
    return v


def _nan_to_none(x: float):
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x


def _common(f):
    f = click.option("--eps", default="0.01", show_default=True, help="filament slenderness a/L")(f)
    f = click.option("--R", "R", default=None, help="conductivity ratio sigma_p/sigma_s (default 2.3e-7)")(f)
    f = click.option("--S", "S", default=None, help="permittivity ratio eps_p/eps_s (default 0.84)")(f)
    f = click.option("--json", "as_json", is_flag=True, help="print one JSON object")(f)
    return f


def _ratio(value, name):
    return single_value(value, name)


# ---- lsa ------------------------------------------------------------------------------------------------
@main.command("lsa")
@click.option("--E", "E", required=True, help="field strength E/E_cri")
@click.option("--alpha", required=True, help="size ratio A/L")
@click.option("--mu", required=True, help="EEV number: a value, a list 600,635 or a range start:stop:step")
@click.option("--model", default="leading-order", show_default=True, help=_MODEL_HELP)
@click.option("--plot", "plot_file", default=None, type=click.Path(dir_okay=False),
              help="save sigma_r, sigma_i versus mu (like Fig. 13) to this PNG")
@_common
def lsa_command(E, alpha, mu, model, plot_file, eps, R, S, as_json):
    """Complex growth rate sigma = sigma_r + i sigma_i of the oscillatory mode (eq. hsig).

    Also prints W, with sigma_hat_i = mu*sigma_i = W**4 (Appendix B). sigma is null/nan where the
    model has no oscillatory root (e.g. the full model above the rigid-rod threshold).
    """
    from ..theory import dispersion

    model = _lsa_model(model)
    E_v, a_v, eps_v = _required(E, "E"), _required(alpha, "alpha"), _required(eps, "eps")
    R_v, S_v = _ratio(R, "R"), _ratio(S, "S")
    mus = parse_values(mu, "mu")
    if not mus:
        raise ParameterError("--mu needs at least one value")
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
        if len(rows) < 2:
            raise ParameterError("--plot needs several --mu values (a list or a range)")
        mu_c = dispersion.critical_mu(E_v, a_v, model, eps=eps_v, R=R_v, S=S_v,
                                      mu_range=(min(mus), max(mus)))
        _plot_sigma(plot_file, rows, mu_c, E_v, a_v, model)
    if as_json:
        echo_json(rows[0] if len(rows) == 1 else {"rows": rows})
    else:
        echo_table([{k: r[k] for k in ("mu", "sigma_r", "sigma_i", "W")} for r in rows])


def _plot_sigma(path, rows, mu_c, E, alpha, model):
    import matplotlib

    matplotlib.use("Agg")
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
@click.option("--E", "E", default=None,
              help="field strength(s) E/E_cri: value, list or range (with --plot default 1.1:1.7:0.05)")
@click.option("--alpha", default=None, help="size ratio(s) A/L (with --plot default 0.2,0.3,0.4,0.5)")
@click.option("--model", default="leading-order", show_default=True,
              help="model for mu_cri1: any registered in theory.dispersion.CRITICAL_MODELS "
                   "(leading-order, full, ...)")
@click.option("--plot", "plot_file", default=None, type=click.Path(dir_okay=False),
              help="save mu_cri1 versus E for each alpha (like Fig. 14) to this PNG")
@_common
def critical_command(E, alpha, model, plot_file, eps, R, S, as_json):
    """Critical EEV number mu_cri1(E, alpha) where sigma_r = 0 (onset of self-oscillation)."""
    from ..theory import dispersion

    fn = dispersion.critical_model(model)  # ParameterError listing the registered names
    if plot_file:
        E = "1.1:1.7:0.05" if E is None else E
        alpha = "0.2,0.3,0.4,0.5" if alpha is None else alpha
    Es, alphas = parse_values(E, "E"), parse_values(alpha, "alpha")
    if not Es:
        raise ParameterError("--E is required")
    if not alphas:
        raise ParameterError("--alpha is required")
    eps_v, R_v, S_v = _required(eps, "eps"), _ratio(R, "R"), _ratio(S, "S")
    rows = []
    for a in alphas:
        for e in Es:
            p = _params(e, 1.0, a, eps_v, R_v, S_v)  # validates E, alpha, eps (mu is the unknown)
            mu_c = fn(p.E, p.alpha, eps=p.eps, R=R_v, S=S_v)
            rows.append({"E": p.E, "alpha": p.alpha, "eps": p.eps, "model": model,
                         "mu_cri1": _nan_to_none(float(mu_c))})
    if plot_file:
        _plot_critical(plot_file, rows, model)
    if as_json:
        echo_json(rows[0] if len(rows) == 1 else {"rows": rows})
    else:
        echo_table([{k: (math.nan if r[k] is None else r[k]) for k in ("E", "alpha", "mu_cri1")}
                    for r in rows])


def _plot_critical(path, rows, model):
    import matplotlib

    matplotlib.use("Agg")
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
@click.option("--alpha", required=True, help="size ratio A/L")
@click.option("--E", "E", default=None, help="field strength E/E_cri: also report the steady spin rate")
@_common
def rigid_rod_command(alpha, E, eps, R, S, as_json):
    """Critical field of a sphere with a rigid rod, E_cri = sqrt(1+F) (Appendix C), and its spin rate."""
    from ..theory import rigid_rod

    a_v, eps_v = _required(alpha, "alpha"), _required(eps, "eps")
    E_v = single_value(E, "E")
    p = _params(0.0 if E_v is None else E_v, 1.0, a_v, eps_v, _ratio(R, "R"), _ratio(S, "S"))
    out = {
        "alpha": p.alpha, "eps": p.eps,
        "E_cri": rigid_rod.critical_field(p.alpha, p.eps),
        "F": rigid_rod.drag_factor(p.alpha, p.eps),
        "beta_hat": rigid_rod.beta_hat(p.alpha, p.eps),
        "b_over_L": rigid_rod.pivot_distance(p.alpha, p.eps),
    }
    if E_v is not None:
        omega = rigid_rod.spin_rate(p.E, p.alpha, p.kappa, p.eps)
        out.update({"E": p.E, "kappa": p.kappa, "omega": omega,
                    "regime": "spinning" if omega > 0 else "stationary"})
    if as_json:
        echo_json(out)
    else:
        for k, v in out.items():
            click.echo(f"{k:>9} = {v:.6g}" if isinstance(v, float) else f"{k:>9} = {v}")


# ---- design ---------------------------------------------------------------------------------------------
def _design_options(f):
    from ..theory.design import INPUTS, example_inputs

    ex = example_inputs()
    for name in reversed(list(INPUTS)):
        meaning, unit, _ = INPUTS[name]
        extra = " (relative, dimensionless, or absolute in F/m)" if "permittivity" in name else f" [{unit}]"
        f = click.option(f"--{name.replace('_', '-')}", name, default=ex[name], show_default=True,
                         help=f"{meaning}{extra}; example default")(f)
    return f


@main.command("design")
@_design_options
@click.option("--model", default="full", show_default=True, help=_MODEL_HELP)
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def design_command(as_json, model, **inputs):
    """From lab quantities with units to R, S, kappa, tau_s, E_cri, E, mu, alpha, eps and the predicted
    behaviour (stationary / self-oscillating / spinning).

    Every flag takes a quantity with units, e.g. --viscosity "3 mPa*s" --field "2 MV/m"; the defaults are
    an illustrative example (hexadecane-like solvent, PMMA/PS-like particle), not data.
    """
    from ..theory.design import design

    res = design(**inputs, model=_lsa_model(model))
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
