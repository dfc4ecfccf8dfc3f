"""Fig. 3: Ω̄(t̄) for μ̄ = 600, 635 and 2000 at Ē = 1.5, α = 0.3 (stationary, undulating, spinning)."""

from __future__ import annotations

from .cache import ALPHA, FigureOutput, timed
from .captions import Number
from .style import finish, fmt, new_figure, note_on, panel_label

__all__ = ["make", "MUS"]

MUS = (600.0, 635.0, 2000.0)
E = 1.5
PAPER_REGIMES = {600.0: "stationary", 635.0: "oscillating", 2000.0: "spinning"}


@timed
def make(out_dir, ctx) -> FigureOutput:
    """Regenerate Fig. 3 into ``out_dir/fig3.png`` (see :mod:`elastoquincke.figures.cache`)."""
    runs = ctx.singles(MUS, E=E, alpha=ALPHA)
    fig, axes = new_figure(3, 1, size=(9.0, 7.5))
    notes: list[str] = []
    for ax, letter, mu in zip(axes[:, 0], "abc", MUS):
        ds, row = runs[mu]
        panel_label(ax, letter)
        if ds is None:
            note_on(ax, f"mu={mu:g}: run failed: {row['message']}")
            continue
        ax.plot(ds["t"].values, ds["omega"].values, lw=0.7, color="C0")
        ax.set_ylabel(r"$\bar\Omega$")
        ax.set_title(
            rf"$\bar\mu$ = {mu:g}: {row['regime']}"
            + (f" ({row['reason'][:60]})" if row["regime"] == "undecided" else ""),
            fontsize=9,
        )
    axes[-1, 0].set_xlabel(r"$\bar t$")
    r635, r2000 = runs[635.0][1], runs[2000.0][1]
    numbers = [
        Number(
            "3",
            "Ω̄ amplitude of the periodic state, μ̄=635, Ē=1.5",
            "≈ 0.1",
            fmt(r635["omega_amplitude"]),
            f"regime: {r635['regime']}",
        ),
        Number(
            "3",
            "steady Ω̄ of the spinning state, μ̄=2000, Ē=1.5",
            "≈ −0.6",
            fmt(r2000["omega_mean"]),
            f"regime: {r2000['regime']}",
        ),
        Number(
            "3",
            "regimes at μ̄ = 600, 635, 2000",
            "stationary, undulating, spinning",
            ", ".join(runs[m][1]["regime"] for m in MUS),
        ),
    ]
    for m in MUS:
        if runs[m][1]["regime"] != PAPER_REGIMES[m]:
            notes.append(f"mu={m:g}: regime {runs[m][1]['regime']} (paper: {PAPER_REGIMES[m]})")
    path = finish(fig, out_dir, 3, fast=ctx.fast, notes=notes)
    return FigureOutput(3, path, numbers, notes)
