"""Fig. 8: Ω̄^mag against Ē for μ̄ = 500, 2000 and 8000 (α = 0.3), with Ē_cri1 (Hopf, green star) and
Ē_cri2 (secondary bifurcation, magenta star) between neighbouring runs, the lone-sphere Quincke rate
Ω̄_QR = κ√(Ē²−1) (solid curve) and its pitchfork at Ē = 1 (hollow square)."""

from __future__ import annotations

import math

import numpy as np

from ..params import Params
from ..thresholds import find_bracket, side_cri1, side_cri2
from .cache import ALPHA, FigureOutput, table_rows
from .cache import timed as _timed
from .captions import Number
from .style import finish, fmt, new_figure, plot_regimes

__all__ = ["make", "MUS"]

MUS = (500.0, 2000.0, 8000.0)
FULL_FIELDS = tuple(float(v) for v in np.round(np.arange(0.9, 2.001, 0.05), 3))
#: Ē of the fast version per μ̄ (N = 31): each μ̄ up to the largest Ē whose run that grid resolves
#: (beyond it the coarse filament collapses: inextensibility error > 5 %), so that the panel still
#: shows the shape — Ω̄^mag = 0, the oscillating branch, the jump to the spinning branch.
#: Few points (the oscillating runs need t̄ ≈ 400–500 to be decided): each Ē_cri lies in one bracket.
FAST_FIELDS = {
    500.0: (0.9, 1.4, 1.7, 1.8),
    2000.0: (0.9, 1.2, 1.4, 1.5),
    8000.0: (0.9, 1.1, 1.15, 1.2),
}


@_timed
def make(out_dir, ctx) -> FigureOutput:
    """Regenerate Fig. 8 into ``out_dir/fig8.png``."""
    fields_of = FAST_FIELDS if ctx.fast else dict.fromkeys(MUS, FULL_FIELDS)
    fields = sorted({E for f in fields_of.values() for E in f})
    fig, axes = new_figure(1, 1, size=(7.5, 5.5))
    ax = axes[0, 0]
    kappa = Params(E=1.5, mu=1.0, alpha=ALPHA).kappa
    EE = np.linspace(1.0, max(fields), 200)
    ax.plot(
        EE, kappa * np.sqrt(EE**2 - 1.0), "k-", lw=1.2, label=r"$\bar\Omega_{QR}=\kappa\sqrt{\bar E^2-1}$"
    )
    ax.plot([1.0], [0.0], "s", mfc="none", mec="k", ms=9, label=r"$\bar E=1$ (pitchfork)")
    numbers, notes = [], []
    colors = ("tab:blue", "tab:orange", "tab:green")
    for mu, col in zip(MUS, colors):
        # regimes and Ω̄^mag only: each run ends once its regime is decided
        tab = ctx.sweep(
            f"fig8-mu{mu:g}", {"E": list(fields_of[mu])},
            {"mu": mu, "alpha": ALPHA, **ctx.numerics("sweep8"), "stop": "decided"},
        )
        rows = table_rows(tab)
        E = np.array([r["E"] for r in rows])
        amp = np.array([r["omega_amplitude"] for r in rows], dtype=float)
        reg = [r["regime"] for r in rows]
        ok = np.isfinite(amp)
        ax.plot(E[ok], amp[ok], "-", color=col, lw=0.7, alpha=0.7)
        plot_regimes(ax, E, amp, reg, ms=4)
        ax.plot([], [], "-", color=col, label=rf"$\bar\mu$ = {mu:g}")
        ecs = []
        for side, mark, mcol, name in (
            (side_cri1, "*", "limegreen", "E_cri1"),
            (side_cri2, "*", "magenta", "E_cri2"),
        ):
            lo, hi, note = find_bracket(rows, "E", side)
            if lo is None:
                ecs.append("—")
                continue
            Ec = 0.5 * (lo["E"] + hi["E"])
            # Ē_cri1 on the axis (the cycle is born with zero amplitude); Ē_cri2 at the amplitude of the
            # last oscillating run below it, where the branch jumps
            y_lo = float(lo.get("omega_amplitude", np.nan))
            ax.plot(
                [Ec],
                [0.0 if name == "E_cri1" or not np.isfinite(y_lo) else y_lo],
                mark,
                color=mcol,
                ms=13,
                mec="k",
                mew=0.5,
            )
            ecs.append(f"{fmt(Ec, '.3g')} ∈ ({lo['E']:g}, {hi['E']:g})")
        numbers.append(
            Number(
                "8",
                f"Ē_cri1, Ē_cri2 at μ̄={mu:g}",
                "(stars; not quoted)",
                "; ".join(ecs),
                "midpoints of the grid brackets",
            )
        )
    # one legend entry per regime only
    handles, labels = ax.get_legend_handles_labels()
    seen = {}
    for h, lab in zip(handles, labels):
        seen.setdefault(lab, h)
    ax.legend(seen.values(), seen.keys(), fontsize=7, loc="upper left")
    ax.set_xlabel(r"$\bar E$")
    ax.set_ylabel(r"$\bar\Omega^{mag}$")
    ax.set_title(
        rf"$\alpha$ = {ALPHA:g}; stars: $\bar E_{{cri1}}$ (green), $\bar E_{{cri2}}$ (magenta)", fontsize=9
    )
    if ctx.fast:
        notes.append(
            "fast version (N = 31): Ē only up to "
            + ", ".join(f"{max(fields_of[mu]):g} at μ̄ = {mu:g}" for mu in MUS)
            + " — beyond, the coarse filament collapses"
        )
    if not math.isfinite(kappa):
        notes.append("kappa undefined")
    path = finish(fig, out_dir, 8, fast=ctx.fast, notes=notes)
    return FigureOutput(8, path, numbers, notes)
