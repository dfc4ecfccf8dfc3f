"""Fig. 14: μ̄_cri1 against Ē for α = 0.2 (circles), 0.3 (squares), 0.4 (diamonds), 0.5 (triangles):
LSA (hollow, eq. hsig) and simulations (filled: bisection on the sign of the fitted growth rate,
:func:`elastoquincke.thresholds.critical_mu1_from_growth`). Beyond the paper, when
:mod:`elastoquincke.stability` is installed: the exact μ̄_cri1 of the discretised model (crosses)."""

from __future__ import annotations

import math

import numpy as np

from ..thresholds import critical_mu1_from_growth
from .cache import FigureOutput, lsa_critical_mu, mu_grid_around
from .cache import timed as _timed
from .captions import Number
from .style import finish, fmt, new_figure

__all__ = ["make", "ALPHAS", "fields_for", "stability_figure"]

ALPHAS = (0.2, 0.3, 0.4, 0.5)
MARKERS = {0.2: "o", 0.3: "s", 0.4: "D", 0.5: "^"}
COLORS = {0.2: "tab:blue", 0.3: "tab:red", 0.4: "tab:green", 0.5: "tab:purple"}
SIM_FACTORS = (0.7, 0.85, 1.0, 1.2, 1.45)


def _rod_threshold(alpha: float) -> float:
    from ..theory.rigid_rod import critical_field

    return float(critical_field(alpha))


def fields_for(alpha: float, n: int = 5) -> list[float]:
    """Ē from 1.15 to just below the rigid-rod threshold Ē_cri^rod(α) (Appendix C), at most 1.75."""
    hi = min(1.75, 1.0 + 0.93 * (_rod_threshold(alpha) - 1.0))
    return [float(v) for v in np.round(np.linspace(1.15, hi, n), 3)]


@_timed
def make(out_dir, ctx) -> FigureOutput:
    """Regenerate Fig. 14 into ``out_dir/fig14.png``."""
    fig, axes = new_figure(1, 1, size=(7.5, 5.5))
    ax = axes[0, 0]
    numbers, notes = [], []
    sim_alphas = (0.3, 0.5) if ctx.fast else ALPHAS
    from ..stability import linear as exact

    if ctx.fast:
        notes.append("fast version: exact stability not drawn")
    unresolved: list[str] = []
    for alpha in ALPHAS:
        Es = fields_for(alpha, 3 if ctx.fast else 5)
        lsa = np.array([lsa_critical_mu(E, alpha, "leading-order") for E in Es])
        if np.isfinite(lsa).any():
            ax.plot(
                Es,
                lsa,
                MARKERS[alpha],
                mfc="none",
                mec=COLORS[alpha],
                ms=8,
                mew=1.3,
                ls="-",
                color=COLORS[alpha],
                lw=0.5,
                label=rf"LSA, $\alpha$={alpha:g}",
            )
        else:
            notes.append(f"alpha={alpha:g}: the LSA has no root at these fields")
        if not ctx.fast:
            ex = []
            for E in Es:
                try:
                    ex.append(float(exact.critical_mu1(E, alpha, n=101)))
                except (RuntimeError, np.linalg.LinAlgError) as exc:  # no bracket / failed eigen-solve
                    notes.append(f"exact mu_cri1 at (alpha={alpha:g}, E={E:g}): {exc}")
                    ex.append(math.nan)
            ax.plot(Es, ex, "+", color=COLORS[alpha], ms=9, label=rf"exact (N=101), $\alpha$={alpha:g}")
        if alpha not in sim_alphas:
            continue
        sim_E = Es[1:2] if ctx.fast else Es
        sims = []
        for E in sim_E:
            guess = lsa_critical_mu(E, alpha, "full")
            mus = mu_grid_around(guess, SIM_FACTORS, (300, 600, 1200, 2400, 4800))
            if ctx.fast:
                mus = mus[1:4]
            base = {"E": E, "alpha": alpha, **ctx.numerics("growth")}
            per_round = ctx.runner.workers if ctx.runner.kind == "pool" else 1
            th, _rows = critical_mu1_from_growth(
                mus,
                base=base,
                store=ctx.store.root,
                runner=ctx.runner,
                rounds=0 if ctx.fast else 3,
                per_round=per_round,
                mu_tol=0.002 * (guess if math.isfinite(guess) else 1000.0),
                progress=ctx.progress,
                stop="growth",  # σ_r of the linear phase only: each run ends once σ_r is known
            )
            sims.append(th.value)
            if not th.bracket:
                unresolved.append(f"(α={alpha:g}, Ē={E:g})")
        sims = np.array(sims)
        if np.isfinite(sims).any():
            ax.plot(
                sim_E,
                sims,
                MARKERS[alpha],
                color=COLORS[alpha],
                ms=7,
                ls="none",
                label=rf"simulation, $\alpha$={alpha:g}",
            )
        if alpha == 0.3:
            numbers.append(
                Number(
                    "14",
                    "μ̄_cri1 at α=0.3: LSA / simulation, per Ē",
                    "(plotted, not quoted)",
                    "; ".join(f"Ē={E:g}: {fmt(lsa[Es.index(E)])} / {fmt(s)}" for E, s in zip(sim_E, sims)),
                )
            )
    if unresolved:
        notes.append(
            f"no simulated mu_cri1 at {len(unresolved)} of the (alpha, E): the growth rate of the runs "
            "did not change sign or could not be fitted (run longer or widen the grid): "
            + ", ".join(unresolved)
        )
    ax.set_yscale("log")
    ax.set_xlabel(r"$\bar E$")
    ax.set_ylabel(r"$\bar\mu_{cri1}$")
    ax.legend(fontsize=6.5, ncol=2, loc="upper right")
    ax.set_title("hollow: LSA; filled: simulations", fontsize=9)
    path = finish(fig, out_dir, 14, fast=ctx.fast, notes=notes)
    return FigureOutput(14, path, numbers, notes)


def stability_figure(path, alphas=ALPHAS, Es=None, n: int = 201) -> None:  # noqa: N803
    """μ̄_cri1 versus Ē for each α (the Fig. 14 analogue of docs/stability.md): exact discretised model
    (filled, :func:`elastoquincke.stability.linear.critical_mu1`) and leading-order LSA (hollow,
    eq. hsig)."""
    import matplotlib.pyplot as plt

    from ..stability import linear
    from ..theory import dispersion

    Es = np.arange(1.1, 1.7001, 0.05) if Es is None else np.asarray(Es)  # noqa: N806
    fig, ax = plt.subplots(figsize=(6, 4.5))
    marks = dict(zip(alphas, "osD^v<>"))
    for a in alphas:
        ex = [linear.critical_mu1(float(E), a, n) for E in Es]
        line, = ax.plot(Es, ex, "-" + marks[a], label=rf"exact, $\alpha$={a}")
        ls = [dispersion.critical_mu1(float(E), a, "leading-order") for E in Es]
        ax.plot(Es, ls, ":" + marks[a], mfc="none", color=line.get_color(),
                label=rf"LSA eq. hsig, $\alpha$={a}")
    ax.set_yscale("log")
    ax.set_xlabel(r"$\bar E$")
    ax.set_ylabel(r"$\bar\mu_{cri1}$")
    ax.set_title(f"onset of self-oscillation (exact: N = {n})")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
