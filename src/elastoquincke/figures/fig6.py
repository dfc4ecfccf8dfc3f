"""Fig. 6: Ω̄^mag against μ̄ for Ē = 1.2, 1.5, 1.7 (α = 0.3) with the regimes and the thresholds
μ̄_cri1, μ̄_cri2 (a–c), and (Ω̄^mag)² against μ̄ near μ̄_cri1 with its linear fit (d–f).

The thresholds come from :func:`elastoquincke.thresholds.locate_thresholds`: a μ̄ grid (centred on the
LSA estimate of μ̄_cri1 when :mod:`elastoquincke.theory.dispersion` is there), brackets between
neighbouring points of different regime refined with runs, and the (Ω̄^mag)² fit.
"""

from __future__ import annotations

import math

import numpy as np

from ..thresholds import locate_thresholds
from .cache import ALPHA, FigureOutput, lsa_critical_mu, mu_grid_around
from .cache import timed as _timed
from .captions import Number
from .style import finish, fmt, fmt_bracket, log_x, new_figure, note_on, panel_label, plot_regimes

__all__ = ["make", "FIELDS", "thresholds_for"]

FIELDS = (1.2, 1.5, 1.7)
#: μ̄ grid of the full version, in units of the LSA μ̄_cri1 (finite-filament model) of each Ē.
FULL_FACTORS = tuple(np.round(np.geomspace(0.6, 8.0, 32), 4))
#: μ̄ of the fast version: decided at N = 21 within its t = 300 (stationary, undulating, spinning at
#: Ē = 1.7); at N = 21 a spinning filament at μ̄ ≳ 2500 is not resolved (the run blows up).
FAST_MUS = (400.0, 1000.0, 1600.0)


def thresholds_for(ctx, E: float):  # noqa: N803
    """The :class:`~elastoquincke.thresholds.ThresholdResult` of one field (cached runs)."""
    base = {"E": E, "alpha": ALPHA, **ctx.numerics("sweep")}
    if ctx.fast:
        mus, rounds, fit_points = FAST_MUS, 0, 0
    else:
        mus = mu_grid_around(lsa_critical_mu(E, ALPHA), FULL_FACTORS, np.arange(200.0, 8001.0, 200.0))
        rounds, fit_points = 4, 5
    per_round = ctx.runner.workers if ctx.runner.kind == "pool" else 1
    return locate_thresholds(
        mus,
        base=base,
        out=ctx.cache / "sweeps" / ctx.mode / f"fig6-E{E:g}",
        store=ctx.store.root,
        runner=ctx.runner,
        rounds=rounds,
        per_round=per_round,
        fit_points=fit_points,
        progress=ctx.progress,
        stop="decided",  # regimes, Ω^mag and σ_r only: each run ends once its regime is decided
    )


@_timed
def make(out_dir, ctx) -> FigureOutput:
    """Regenerate Fig. 6 into ``out_dir/fig6.png``."""
    fig, axes = new_figure(2, 3, size=(13.0, 7.5))
    numbers, notes = [], []
    for k, E in enumerate(FIELDS):
        res = thresholds_for(ctx, E)
        rows = sorted(res.rows, key=lambda r: r["mu"])
        mu = np.array([r["mu"] for r in rows], dtype=float)
        amp = np.array([r["omega_amplitude"] for r in rows], dtype=float)
        reg = [r["regime"] for r in rows]
        ax = axes[0, k]
        panel_label(ax, "abc"[k])
        plot_regimes(ax, mu, amp, reg)
        for th, color in ((res.cri1, "tab:green"), (res.cri2, "tab:purple")):
            if th.bracket:
                ax.axvspan(*th.bracket, color=color, alpha=0.2, lw=0)
                ax.axvline(th.value, color=color, lw=0.8, ls=":")
                lab = r"$\bar\mu_{cri1}$" if th.name == "mu_cri1" else r"$\bar\mu_{cri2}$"
                ax.text(
                    th.value,
                    0.97,
                    f" {lab}={th.value:.4g}",
                    transform=ax.get_xaxis_transform(),
                    color=color,
                    fontsize=7,
                    va="top",
                    rotation=90,
                )
            elif th.note:
                notes.append(f"E={E:g} {th.name}: {th.note}")
        log_x(ax)
        ax.set_xlabel(r"$\bar\mu$")
        ax.set_ylabel(r"$\bar\Omega^{mag}$")
        ax.set_title(rf"$\bar E$ = {E:g}, $\alpha$ = {ALPHA:g}", fontsize=9)
        if k == 0:
            ax.legend(fontsize=7, loc="upper left")
        # (d-f): (Ω^mag)^2 near mu_cri1 with the linear fit
        axf = axes[1, k]
        panel_label(axf, "def"[k])
        fit = res.fit
        if fit is not None:
            x = np.array(fit.mu)
            axf.plot(x, np.array(fit.amplitude) ** 2, "^", color="tab:blue", ms=6, label="undulating")
            xx = np.linspace(min(fit.mu_c if math.isfinite(fit.mu_c) else x.min(), x.min()), x.max(), 50)
            axf.plot(
                xx,
                fit.slope * xx + fit.intercept,
                "k-",
                lw=0.8,
                label=rf"fit: $\bar\mu_{{cri1}}$ = {fit.mu_c:.4g} $\pm$ {fit.mu_c_stderr:.2g}, "
                rf"$R^2$ = {fit.r2:.4f}",
            )
            axf.axhline(0, color="0.5", lw=0.5)
            axf.legend(fontsize=7, loc="upper left")
        else:
            note_on(axf, "fewer than two undulating points just above mu_cri1:\nno (Omega^mag)^2 fit")
        axf.set_xlabel(r"$\bar\mu$")
        axf.set_ylabel(r"$(\bar\Omega^{mag})^2$")
        d = res.to_dict()
        if E == 1.5:
            numbers.append(
                Number(
                    "6b",
                    "μ̄_cri1 at Ē=1.5",
                    "∈ (600, 635)",
                    f"∈ {fmt_bracket(res.cri1.bracket)}",
                    f"midpoint {fmt(res.cri1.value)}",
                )
            )
            numbers.append(
                Number(
                    "6e",
                    "μ̄_cri1 at Ē=1.5 from the (Ω̄^mag)² fit",
                    "(Fig. 6e, not quoted)",
                    fmt(d.get("mu_cri1_extrapolated")),
                    f"R² = {fmt(d.get('mu_cri1_fit_r2'))}, {d.get('mu_cri1_fit_points', 0)} points",
                )
            )
        numbers.append(
            Number(
                "6",
                f"μ̄_cri1, μ̄_cri2 at Ē={E:g}",
                "(not quoted)",
                f"{fmt_bracket(res.cri1.bracket)}, {fmt_bracket(res.cri2.bracket)}",
                f"{len(rows)} runs",
            )
        )
    path = finish(fig, out_dir, 6, fast=ctx.fast, notes=notes)
    return FigureOutput(6, path, numbers, notes)
