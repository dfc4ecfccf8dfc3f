"""Fig. 16: the two-rod minimal model at (Ē, α) = (1.5, 0.3). (a) Ω̄^mag of the particle (diamonds) and
of rod #2 (circles) against μ̆ with the regimes (stationary, wiggling, spinning) and μ̆_cri1, μ̆_cri2;
(b) σ_r and σ_i against μ̆: LSA (red, :mod:`elastoquincke.theory.minimal_lsa`) and growth rates fitted to
simulations (blue), with μ̆_cri0. The runs are sweep points (model ``minimal``), cached; each stops
once its regime is decided (``stop="decided"``: panel (a) needs the regime and Ω^mag, not the series).

The drawing of each panel is a function of its own, also used by ``elastoquincke minimal lsa --plot``
and ``minimal diagram``: :func:`plot_diagram` (a), :func:`plot_dispersion` (b), :func:`plot_figure16`
(both). They draw into a given ``ax`` or save a PNG; the caller chooses matplotlib's backend."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..minimal import recommended_t_end, simulated_growth_rate
from ..params import Params
from ..sweep import Point
from ..theory import minimal_lsa
from ..thresholds import find_bracket, side_cri1, side_cri2
from .cache import FigureOutput
from .cache import timed as _timed
from .captions import Number
from .style import finish, fmt, fmt_bracket, log_x, new_figure, panel_label

__all__ = ["make", "MUS", "plot_diagram", "plot_dispersion", "plot_figure16"]

E = 1.5
ALPHA = 0.3
MUS = (
    1000.0,
    1500.0,
    2000.0,
    2300.0,
    2400.0,
    2450.0,
    2500.0,
    2550.0,
    2600.0,
    2700.0,
    3000.0,
    3500.0,
    4000.0,
    4200.0,
    4250.0,
    4300.0,
    4350.0,
    4400.0,
    4600.0,
    5000.0,
    6000.0,
)
FAST_MUS = (2000.0, 3000.0, 5000.0)
GROWTH_FACTORS = (0.8, 0.9, 0.95, 1.05, 1.1, 1.2)


def _t_end(mu: float, ctx) -> float:
    """Run length of a diagram point: ``minimal.recommended_t_end`` (fast version: at least 1500, at
    most 4000), rounded up to a whole number so that the output grid (a binary-exact ``save_every``)
    ends exactly at t_end."""
    p = Params(E=E, mu=mu, alpha=ALPHA)
    if ctx.fast:  # long enough to decide each regime (stationary, wiggling, spinning), seconds in all
        return float(math.ceil(recommended_t_end(p, base=1500.0, cap=4000.0)))
    return float(math.ceil(recommended_t_end(p)))


@_timed
def make(out_dir, ctx) -> FigureOutput:
    """Regenerate Fig. 16 into ``out_dir/fig16.png``."""
    fig, axes = new_figure(1, 2, size=(13.0, 5.0))
    numbers, notes = [], []
    ax_a, ax_b = axes[0, 0], axes[0, 1]
    panel_label(ax_a, "a")
    panel_label(ax_b, "b")
    mus = FAST_MUS if ctx.fast else MUS
    rows: list[dict] = []
    save = ctx.numerics("minimal")["save_every"]
    pts = [
        Point.from_values(
            {"E": E, "mu": m, "alpha": ALPHA, "t_end": _t_end(m, ctx), "save_every": save, "stop": "decided"},
            model="minimal",
        )
        for m in mus
    ]
    got = ctx.rows(pts, desc="fig16 minimal")
    for p in pts:
        r = dict(got[p.key])
        s = ctx.store.summary(p.key)
        r["omega_magnitude"] = s.get("omega_magnitude", math.nan)
        r["omega1_magnitude"] = s.get("omega1_magnitude", math.nan)
        rows.append(r)
    diagram = [
        {
            "mu": r["mu"],
            "regime": r["regime"] or "undecided",
            "omega_magnitude": r["omega_magnitude"],
            "omega1_magnitude": r["omega1_magnitude"],
        }
        for r in rows
    ]
    plot_diagram(E, ALPHA, diagram, None, ax=ax_a)
    c1_sim = find_bracket(rows, "mu", side_cri1) if rows else (None, None, "")
    c2_sim = find_bracket(rows, "mu", side_cri2) if rows else (None, None, "")
    b1 = (c1_sim[0]["mu"], c1_sim[1]["mu"]) if c1_sim[0] is not None else None
    b2 = (c2_sim[0]["mu"], c2_sim[1]["mu"]) if c2_sim[0] is not None else None
    for b, col in ((b1, "tab:green"), (b2, "tab:purple")):
        if b:
            ax_a.axvspan(*b, color=col, alpha=0.15, lw=0)
    ax_a.set_title(
        ax_a.get_title() + "  (shaded: simulated brackets of $\\breve\\mu_{cri1}$, $\\breve\\mu_{cri2}$)",
        fontsize=8,
    )

    # (b) dispersion: LSA lines + simulated growth rates near mu_cri1
    c0, c1 = float(minimal_lsa.critical_mu0(E, ALPHA)), float(minimal_lsa.critical_mu1(E, ALPHA))
    lo = 0.5 * c0 if math.isfinite(c0) else 100.0
    hi = 1.6 * c1 if math.isfinite(c1) else 5000.0
    fine = np.geomspace(lo, hi, 120 if ctx.fast else 400)
    plot_dispersion(E, ALPHA, fine, None, n_sim=0, ax=ax_b)
    log_x(ax_b)
    if math.isfinite(c1):
        gmus = [float(f"{f * c1:.4g}") for f in (GROWTH_FACTORS[1:5:3] if ctx.fast else GROWTH_FACTORS)]
        gpts = []
        for m in gmus:
            s = minimal_lsa.leading_growth_rate(Params(E=E, mu=m, alpha=ALPHA))
            period = 2 * math.pi / s.imag if s.imag > 0 else 50.0
            # 30/κ of dipole transient, then 25 periods of the linear mode; a whole number (see _t_end)
            t_end = (
                ctx.numerics("minimal")["t_end"] if ctx.fast else float(math.ceil(30.0 / 0.7 + 25 * period))
            )
            gpts.append(
                Point.from_values(
                    {"E": E, "mu": m, "alpha": ALPHA, "t_end": t_end, "eps_P": 1e-6, "save_every": 0.0625},
                    model="minimal",
                )
            )
        got = ctx.rows(gpts, desc="fig16 growth")
        gm = np.array([p.params.mu for p in gpts])
        gr = np.array([got[p.key]["growth_rate"] for p in gpts], dtype=float)
        gi = np.array([got[p.key]["frequency"] for p in gpts], dtype=float)
        ax_b.plot(gm, gr, "bs", mfc="none", ms=6, label=r"$\sigma_r$ (simulation)")
        ax_b.plot(gm, gi, "bo", mfc="none", ms=6, label=r"$\sigma_i$ (simulation)")
        ax_b.legend(fontsize=7)
        if not np.isfinite(gr).any():
            notes.append("(b): no growth rate could be fitted to the minimal-model runs (too short?)")
    numbers += [
        Number("16", "μ̆_cri0 (Ē=1.5, α=0.3)", "≈ 345", fmt(c0, ".4g"), "LSA (Σ = 0)"),
        Number("16", "μ̆_cri1 (Ē=1.5, α=0.3)", "≈ 2513", f"LSA {fmt(c1, '.5g')}; runs {fmt_bracket(b1)}"),
        Number(
            "16",
            "μ̆_cri2 (Ē=1.5, α=0.3)",
            "≈ 4300",
            f"runs {fmt_bracket(b2)}",
            "between neighbouring runs of the diagram",
        ),
    ]
    path = finish(fig, out_dir, 16, fast=ctx.fast, notes=notes)
    return FigureOutput(16, path, numbers, notes)


def plot_diagram(
    E: float, alpha: float, points: list[dict[str, Any]], path, *, ax=None, mu_cri2: float | None = None, **kw
):
    """Fig. 16a: Ω^mag (diamonds, particle) and Ω₁^mag (circles, rod #2) versus μ̆, coloured by regime;
    regimes shaded (wiggling blue, spinning red) with the boundaries μ̆_cri1 (LSA) and μ̆_cri2 (given,
    or half-way between the last wiggling and the first spinning point); the spinning branch of the
    theory (stable solid, saddle dashed) shows where spinning coexists with wiggling."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    own = ax is None
    if own:
        fig, ax = plt.subplots(figsize=(6.4, 4.8))
    mu = np.array([p["mu"] for p in points], dtype=float)
    order = np.argsort(mu)
    mu = mu[order]
    reg = [points[i]["regime"] for i in order]
    om = np.array([points[i]["omega_magnitude"] for i in order])
    om1 = np.array([points[i]["omega1_magnitude"] for i in order])
    lo, hi = float(mu.min()), float(mu.max())
    colors = {"stationary": "0.35", "oscillating": "tab:blue", "spinning": "tab:red", "undecided": "0.75"}
    c1 = minimal_lsa.critical_mu1(E, alpha, **kw)
    if mu_cri2 is None:
        osc = [m for m, r in zip(mu, reg) if r == "oscillating"]
        spin = [m for m, r in zip(mu, reg) if r == "spinning" and (not osc or m > max(osc))]
        mu_cri2 = 0.5 * (max(osc) + min(spin)) if osc and spin else math.nan
    left = c1 if math.isfinite(c1) else lo
    right = mu_cri2 if math.isfinite(mu_cri2) else hi
    if any(r == "oscillating" for r in reg):
        ax.axvspan(max(lo, left), min(hi, right), color="tab:blue", alpha=0.12, lw=0)
    if any(r == "spinning" for r in reg) and math.isfinite(mu_cri2):
        ax.axvspan(mu_cri2, hi, color="tab:red", alpha=0.12, lw=0)
    ax.scatter(mu, om, marker="D", s=16, c=[colors[r] for r in reg], zorder=3)
    ax.scatter(mu, om1, marker="o", s=18, facecolors="none", edgecolors=[colors[r] for r in reg], zorder=3)
    th1 = -np.linspace(1.50, 2.4, 600)
    br = minimal_lsa.spinning_branch(E, alpha, th1, **kw)
    for stable, ls in ((True, "-"), (False, "--")):
        pts = sorted((s.mu, s.Omega) for s in br if s.stable == stable and lo <= s.mu <= hi)
        if pts:
            x, y = np.array(pts).T
            ax.plot(x, y, ls, color="k", lw=0.8)
    ymax = max(float(np.nanmax(om1)), float(np.nanmax(om)), 1e-3) * 1.08
    ax.set_ylim(-0.03 * ymax, ymax)
    for c, name in ((c1, "cri1"), (mu_cri2, "cri2")):
        if math.isfinite(c) and lo <= c <= hi:
            ax.axvline(c, color="k", lw=0.6, ls=":")
            ax.text(c, ymax * 0.97, rf" $\breve\mu_{{{name}}}$={c:.0f}", fontsize=8, va="top")
    handles = [
        Line2D([], [], marker="D", ls="", color="0.3", label=r"$\bar\Omega^{mag}$ (particle)"),
        Line2D([], [], marker="o", ls="", mfc="none", color="0.3", label=r"$\bar\Omega_1^{mag}$ (rod #2)"),
        Line2D([], [], color="k", lw=0.8, label="spinning, theory (stable)"),
        Line2D([], [], color="k", lw=0.8, ls="--", label="spinning, theory (saddle)"),
        Patch(color="tab:blue", alpha=0.25, label="wiggling"),
        Patch(color="tab:red", alpha=0.25, label="steady spinning"),
    ]
    ax.legend(
        handles=handles, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, frameon=False
    )
    ax.set_xlabel(r"$\breve\mu$")
    ax.set_ylabel(r"$\bar\Omega^{mag}$, $\bar\Omega_1^{mag}$")
    ax.set_title(f"minimal model, $\\bar E$={E:g}, $\\alpha$={alpha:g}", fontsize=9)
    if own:
        fig.tight_layout()
        fig.savefig(path, dpi=150)
        plt.close(fig)
    return ax


def plot_figure16(
    E: float,
    alpha: float,
    points: list[dict[str, Any]],
    path,
    *,
    mus_lsa=None,
    n_sim: int = 9,
    mu_cri2: float | None = None,
    **kw,
) -> None:
    """Both panels of Fig. 16: (a) :func:`plot_diagram`, (b) :func:`plot_dispersion`."""
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(12.0, 4.8))
    plot_diagram(E, alpha, points, None, ax=a, mu_cri2=mu_cri2, **kw)
    mus_lsa = np.arange(100.0, 5000.0 + 1e-9, 50.0) if mus_lsa is None else mus_lsa
    plot_dispersion(E, alpha, mus_lsa, None, ax=b, n_sim=n_sim, **kw)
    a.set_title("(a) " + a.get_title(), fontsize=9)
    b.set_title("(b) " + b.get_title(), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_dispersion(E: float, alpha: float, mus, path, *, n_sim: int = 0, ax=None, **kw):
    """Fig. 16b: σ_r and σ_i of the corrected eq. sigma_linker versus μ̆ (lines) with μ̆_cri0, μ̆_cri1
    marked, and optionally ``n_sim`` values fitted from simulations near μ̆_cri1 (symbols)."""
    import matplotlib.pyplot as plt

    mus = np.asarray(sorted(mus), dtype=float)
    fine = np.linspace(mus.min(), mus.max(), max(400, mus.size))
    sig = np.array([minimal_lsa.growth_rates(Params(E=E, mu=m, alpha=alpha, **kw))[0] for m in fine])
    own = ax is None
    if own:
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(fine, sig.real, "r-", lw=1.2, label=r"$\sigma_r$ (LSA)")
    ax.plot(fine, np.abs(sig.imag), "r--", lw=1.2, label=r"$\sigma_i$ (LSA)")
    ax.axhline(0, color="k", lw=0.5)
    c0, c1 = minimal_lsa.critical_mu0(E, alpha, **kw), minimal_lsa.critical_mu1(E, alpha, **kw)
    for c, name in ((c0, "cri0"), (c1, "cri1")):
        if math.isfinite(c) and fine[0] <= c <= fine[-1]:
            ax.plot([c], [0], "kx", ms=8)
            ax.annotate(
                rf"$\breve\mu_{{{name}}}$={c:.0f}",
                (c, 0),
                textcoords="offset points",
                xytext=(3, 6),
                fontsize=8,
            )
    if n_sim > 0 and math.isfinite(c1):
        sims = [
            simulated_growth_rate(Params(E=E, mu=m, alpha=alpha, **kw))
            for m in np.linspace(0.85 * c1, 1.15 * c1, n_sim)
        ]
        ax.plot(
            [s["mu"] for s in sims],
            [s["sigma_r"] for s in sims],
            "bs",
            mfc="none",
            ms=5,
            label=r"$\sigma_r$ (simulation)",
        )
        ax.plot(
            [s["mu"] for s in sims],
            [s["sigma_i"] for s in sims],
            "bo",
            mfc="none",
            ms=5,
            label=r"$\sigma_i$ (simulation)",
        )
    ax.set_xlabel(r"$\breve\mu$")
    ax.set_ylabel(r"$\sigma_r$, $\sigma_i$")
    ax.set_title(f"minimal model, $\\bar E$={E:g}, $\\alpha$={alpha:g}", fontsize=9)
    ax.legend(fontsize=7)
    if own:
        fig.tight_layout()
        fig.savefig(path, dpi=150)
        plt.close(fig)
    return ax
