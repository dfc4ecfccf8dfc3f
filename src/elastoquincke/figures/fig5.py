"""Fig. 5: Ω̄(t̄) for μ̄ = 825 and 1000 at Ē = 1.5 (fewer periods to saturate, fore-aft asymmetry)."""

from __future__ import annotations

from .cache import ALPHA, FigureOutput, timed
from .captions import Number
from .style import finish, fmt, new_figure, note_on, panel_label

__all__ = ["make", "MUS"]

MUS = (825.0, 1000.0)
E = 1.5


@timed
def make(out_dir, ctx) -> FigureOutput:
    """Regenerate Fig. 5 into ``out_dir/fig5.png``."""
    runs = ctx.singles(MUS, E=E, alpha=ALPHA)
    fig, axes = new_figure(2, 1, size=(9.0, 5.5))
    numbers, notes = [], []
    for ax, letter, mu in zip(axes[:, 0], "ab", MUS):
        ds, row = runs[mu]
        panel_label(ax, letter)
        if ds is None:
            note_on(ax, f"mu={mu:g}: run failed: {row['message']}")
            continue
        ax.plot(ds["t"].values, ds["omega"].values, lw=0.7, color="C0")
        ax.set_ylabel(r"$\bar\Omega$")
        ax.set_title(
            rf"$\bar\mu$ = {mu:g}, $\bar E$ = 1.5: {row['regime']}, period {fmt(row['period'])}, "
            rf"$\bar\Omega^{{mag}}$ = {fmt(row['omega_amplitude'])}",
            fontsize=9,
        )
        numbers.append(
            Number(
                "5",
                f"Ω̄^mag and period at μ̄={mu:g}",
                "(not quoted)",
                f"{fmt(row['omega_amplitude'])}, {fmt(row['period'])}",
                f"regime: {row['regime']}",
            )
        )
        if row["regime"] != "oscillating":
            notes.append(f"mu={mu:g}: regime {row['regime']} (paper: undulating) {row['reason'][:80]}")
    axes[-1, 0].set_xlabel(r"$\bar t$")
    path = finish(fig, out_dir, 5, fast=ctx.fast, notes=notes)
    return FigureOutput(5, path, numbers, notes)
