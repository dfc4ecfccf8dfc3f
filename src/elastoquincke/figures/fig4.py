"""Fig. 4: the μ̄ = 635, Ē = 1.5 run in detail — (a) the growing phase with its local peaks Ω̄^lpk and
log Ω̄^lpk against t̄ (inset), (b) the time-periodic phase with six instants t̄_i of one period, (c) the
particle–filament configurations at t̄_i, (d) the trajectory of the particle centre."""

from __future__ import annotations

import math

import numpy as np

from ..analysis import fit_growth_rate, local_peaks, periodic_state
from .cache import ALPHA, FigureOutput, timed
from .captions import Number
from .style import finish, fmt, note_on, panel_label

__all__ = ["make", "MU", "E"]

MU = 635.0
E = 1.5


def _growth_window(t, om, fit, kappa: float) -> tuple[float, float]:
    """The growing phase: from 0 until |Ω| first reaches 90 % of its final peak level (after the
    dipole transient t < 10/κ), at least to the end of the growth fit."""
    t_skip = t[0] + 10.0 / max(kappa, 1e-12)
    a = np.abs(om)
    tail = a[int(0.8 * a.size) :]
    level = 0.9 * (tail.max() if tail.size else a.max())
    above = np.flatnonzero((a >= level) & (t > t_skip))
    t1 = float(t[above[0]]) if above.size else float(t[-1])
    if math.isfinite(fit.t_end):
        t1 = max(t1, float(fit.t_end))
    if t1 <= t[0]:
        t1 = float(t[-1])
    return float(t[0]), min(float(t[-1]), 1.05 * t1)


def _instants(t, om) -> tuple[np.ndarray, float, float, str]:
    """Six instants within one period of the periodic state (or of the last 10 % of the run)."""
    ps = periodic_state(t, om)
    if ps.converged and ps.phase_times.size >= 2:
        t0, t1 = float(ps.phase_times[-2]), float(ps.phase_times[-1])
        how = f"one period T = {ps.period:.4g} of the periodic state"
    else:
        mx = local_peaks(t, om, "max")
        if len(mx) >= 2:
            t0, t1 = float(mx.t[-2]), float(mx.t[-1])
            how = "no converged periodic state: the last cycle between two maxima"
        else:
            t0, t1 = float(t[-1] - 0.1 * (t[-1] - t[0])), float(t[-1])
            how = "no converged periodic state: six instants of the last 10 % of the run"
    return t0 + (t1 - t0) * np.arange(6) / 6.0, t0, t1, how


@timed
def make(out_dir, ctx) -> FigureOutput:
    """Regenerate Fig. 4 into ``out_dir/fig4.png``."""
    ds, row = ctx.single(MU, E=E, alpha=ALPHA)
    notes: list[str] = []
    numbers: list[Number] = []
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(11.0, 9.0), layout="constrained")
    gs = fig.add_gridspec(3, 6, height_ratios=[1.1, 0.9, 1.0])
    ax_a = fig.add_subplot(gs[0, :3])
    ax_b = fig.add_subplot(gs[0, 3:])
    ax_c = [fig.add_subplot(gs[1, k]) for k in range(6)]
    ax_d = fig.add_subplot(gs[2, :])
    for ax, letter in ((ax_a, "a"), (ax_b, "b"), (ax_c[0], "c"), (ax_d, "d")):
        panel_label(ax, letter)
    if ds is None:
        for ax in (ax_a, ax_b, ax_d):
            note_on(ax, f"run failed: {row['message']}")
        path = finish(fig, out_dir, 4, fast=ctx.fast, notes=[row["message"]])
        return FigureOutput(4, path, numbers, [row["message"]])
    t = ds["t"].values
    om = ds["omega"].values
    kappa = float(ds.attrs.get("kappa", 1.0))
    fit = fit_growth_rate(t, om, kappa=kappa)

    # (a) growing phase with the local peaks
    ta, tb = _growth_window(t, om, fit, kappa)
    sel = (t >= ta) & (t <= tb)
    ax_a.plot(t[sel], om[sel], lw=0.6, color="C0", label=r"$\bar\Omega$")
    pk = local_peaks(t[sel], om[sel], "max")
    pk_pos = pk.select(pk.value > 0)
    if len(pk_pos):
        ax_a.plot(pk_pos.t, pk_pos.value, "-", color="tab:red", lw=1.2, label=r"$\bar\Omega^{lpk}$")
    ax_a.set_xlabel(r"$\bar t$")
    ax_a.set_ylabel(r"$\bar\Omega$")
    ax_a.set_title(r"growing phase, $\bar\mu$=635, $\bar E$=1.5", fontsize=9)
    ax_a.legend(fontsize=7, loc="lower left")
    ins = ax_a.inset_axes([0.6, 0.62, 0.37, 0.33])
    if len(pk_pos) >= 2:
        ins.plot(pk_pos.t, np.log(pk_pos.value), ".", color="tab:red", ms=3)
        if math.isfinite(fit.rate):
            tt = np.array([fit.t_start, fit.t_end])
            ins.plot(tt, fit.intercept + fit.rate * tt, "k-", lw=0.8)
            ins.text(0.03, 0.92, rf"$\sigma_r$={fit.rate:.4g}", transform=ins.transAxes, fontsize=7, va="top")
    ins.set_xlabel(r"$\bar t$", fontsize=7)
    ins.set_ylabel(r"$\log\bar\Omega^{lpk}$", fontsize=7)
    ins.tick_params(labelsize=6)

    # (b) periodic phase with six instants
    ti, t0, t1, how = _instants(t, om)
    span = t1 - t0
    selb = (t >= t0 - 0.25 * span) & (t <= t1 + 0.25 * span)
    ax_b.plot(t[selb], om[selb], color="C0", lw=1.0)
    oi = np.interp(ti, t, om)
    cols = plt.get_cmap("viridis")(np.linspace(0, 0.9, 6))
    for k in range(6):
        ax_b.plot(ti[k], oi[k], "o", color=cols[k], ms=6)
        ax_b.annotate(
            rf"$\bar t_{k + 1}$", (ti[k], oi[k]), textcoords="offset points", xytext=(3, 5), fontsize=7
        )
    ax_b.set_xlabel(r"$\bar t$")
    ax_b.set_ylabel(r"$\bar\Omega$")
    ax_b.set_title("time-periodic phase: " + how, fontsize=8)
    if "no converged" in how:
        notes.append(how)

    # (c) configurations at the six instants
    alpha = float(ds.attrs.get("alpha", ALPHA))
    if "r" in ds:
        ts = ds["t_shape"].values
        r_all = ds["r"].values
        th = np.linspace(0, 2 * np.pi, 60)
        for k, ax in enumerate(ax_c):
            j = int(np.argmin(np.abs(ts - ti[k])))
            i = int(np.argmin(np.abs(t - ts[j])))
            yc, zc = ds["y_p"].values[i], ds["z_p"].values[i]
            r = r_all[j]
            ax.plot(r[:, 0] - yc, r[:, 1] - zc, color=cols[k], lw=1.6)
            ax.plot(alpha * np.cos(th), alpha * np.sin(th), color="k", lw=1.0)
            ax.set_aspect("equal")
            ax.set_xlim(-0.9, 0.9)
            ax.set_ylim(-1.45, 0.45)
            ax.set_title(rf"$\bar t_{k + 1}$={ts[j]:.4g}", fontsize=7)
            ax.tick_params(labelsize=6)
            if k:
                ax.set_yticklabels([])
        ax_c[0].set_ylabel(r"$\bar z-\bar z_p$", fontsize=8)
    else:
        note_on(ax_c[0], "no filament shapes")

    # (d) trajectory
    ax_d.plot(ds["y_p"].values, ds["z_p"].values, color="k", lw=0.5)
    ax_d.set_xlabel(r"$\bar y_p$")
    ax_d.set_ylabel(r"$\bar z_p$")
    ax_d.set_title(rf"trajectory of the particle centre, $\bar t\in$[{t[0]:g}, {t[-1]:g}]", fontsize=9)
    numbers.append(
        Number(
            "4a",
            "growth rate σ_r of the local peaks, μ̄=635",
            "(slope of the inset)",
            fmt(fit.rate),
            f"fit over t̄ ∈ [{fmt(fit.t_start)}, {fmt(fit.t_end)}], {fit.n_points} peaks",
        )
    )
    if not math.isfinite(fit.rate):
        notes.append(f"no linear phase found: {fit.reason}")
    path = finish(fig, out_dir, 4, fast=ctx.fast, notes=notes)
    return FigureOutput(4, path, numbers, notes)
