"""Fig. 9: torques on the particle for μ̄ = 635, Ē = 1.5 — elastic Γ̄ˣ^{f→p} (solid), electric Γ̄ˣ^{elec}
(dashed), hydrodynamic Γ̄ˣ^{hydro} (dot-dashed) and their total (straight solid) over the run (a) and over
the time-periodic state (b), shaded where the elastic and the hydrodynamic torques have opposite signs."""

from __future__ import annotations

from ..analysis import periodic_state, torque_balance
from .cache import ALPHA, FigureOutput
from .cache import timed as _timed
from .captions import Number
from .style import finish, fmt, new_figure, note_on, panel_label

__all__ = ["make"]


def _draw(ax, t, el, ec, hy, sel):
    tot = el + ec + hy
    ax.plot(t[sel], el[sel], "-", color="C0", lw=1.0, label=r"$\bar\Gamma_x^{f\rightarrow p}$ (elastic)")
    ax.plot(t[sel], ec[sel], "--", color="C1", lw=1.0, label=r"$\bar\Gamma_x^{elec}$ (electric)")
    ax.plot(t[sel], hy[sel], "-.", color="C2", lw=1.0, label=r"$\bar\Gamma_x^{hydro}$ (hydrodynamic)")
    ax.plot(t[sel], tot[sel], "-", color="k", lw=0.6, label=r"$\bar\Gamma_x^{total}$")
    ax.set_xlabel(r"$\bar t$")
    ax.set_ylabel("torque")


@_timed
def make(out_dir, ctx) -> FigureOutput:
    """Regenerate Fig. 9 into ``out_dir/fig9.png``."""
    ds, row = ctx.single(635.0, E=1.5, alpha=ALPHA)
    fig, axes = new_figure(2, 1, size=(9.5, 7.0))
    numbers, notes = [], []
    if ds is None or "torque_elastic" not in ds:
        for ax in axes[:, 0]:
            note_on(ax, f"no torques: {row['message']}")
        path = finish(fig, out_dir, 9, fast=ctx.fast, notes=[row["message"]])
        return FigureOutput(9, path, numbers, [row["message"]])
    t = ds["t"].values
    el, ec, hy = (ds[k].values for k in ("torque_elastic", "torque_electric", "torque_hydro"))
    ax = axes[0, 0]
    panel_label(ax, "a")
    _draw(ax, t, el, ec, hy, slice(None))
    ax.legend(fontsize=7, ncol=4, loc="upper left")
    ax = axes[1, 0]
    panel_label(ax, "b")
    ps = periodic_state(t, ds["omega"].values)
    if ps.converged and ps.phase_times.size >= 3:
        t0, t1 = float(ps.phase_times[-3]), float(ps.phase_times[-1])
        how = "two periods of the time-periodic state"
    else:
        t0, t1 = float(t[-1] - 0.1 * (t[-1] - t[0])), float(t[-1])
        how = "last 10 % of the run (no converged periodic state)"
        notes.append("(b): " + how)
    sel = (t >= t0) & (t <= t1)
    _draw(ax, t, el, ec, hy, sel)
    opp = (el * hy < 0) & sel
    ax.fill_between(
        t,
        0,
        1,
        where=opp,
        transform=ax.get_xaxis_transform(),
        color="0.85",
        lw=0,
        label="elastic and hydrodynamic of opposite sign",
    )
    ax.set_title("close-up: " + how, fontsize=9)
    tb = torque_balance(t, el, ec, hy, t_start=t0, t_end=t1)
    tb_all = torque_balance(t, el, ec, hy)
    numbers.append(
        Number(
            "9",
            "total torque Γ̄ˣ^total (torque balance)",
            "= 0 (satisfied numerically)",
            f"max |total| = {fmt(tb_all.max_abs_residual, '.2e')}",
            f"relative {fmt(tb_all.max_relative_residual, '.2e')}",
        )
    )
    numbers.append(
        Number(
            "9b",
            "fraction of the shown time with elastic, hydrodynamic torques of opposite sign",
            "(shaded; not quoted)",
            fmt(tb.opposite_sign_fraction, ".3g"),
        )
    )
    path = finish(fig, out_dir, 9, fast=ctx.fast, notes=notes)
    return FigureOutput(9, path, numbers, notes)
