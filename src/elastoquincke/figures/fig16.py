"""Fig. 16: the two-rod minimal model at (Ē, α) = (1.5, 0.3). (a) Ω̄^mag of the particle (diamonds) and
of rod #2 (circles) against μ̆ with the regimes (stationary, wiggling, spinning) and μ̆_cri1, μ̆_cri2;
(b) σ_r and σ_i against μ̆: LSA (red, :mod:`elastoquincke.theory.minimal_lsa`) and growth rates fitted to
simulations (blue), with μ̆_cri0. Drawing uses :mod:`elastoquincke.minimal` (``plot_diagram``,
``plot_dispersion``) when it is installed; the runs are sweep points (model ``minimal``), cached."""

from __future__ import annotations

import math

import numpy as np

from ..params import Params
from ..sweep import Point
from ..thresholds import find_bracket, side_cri1, side_cri2
from ._common import FigureOutput, Number, finish, fmt, fmt_bracket, log_x, new_figure, note_on, panel_label
from ._common import timed as _timed

__all__ = ["make", "MUS"]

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
    """Run length of a diagram point: ``minimal.recommended_t_end`` (full version), rounded up to a
    whole number so that the output grid (a binary-exact ``save_every``) ends exactly at t_end."""
    nm = ctx.numerics("minimal")
    if ctx.fast:
        return nm["t_end"]
    try:
        from ..minimal import recommended_t_end

        return float(math.ceil(recommended_t_end(Params(E=E, mu=mu, alpha=ALPHA))))
    except Exception:
        return nm["t_end"]


def _lsa(notes):
    try:
        from ..theory import minimal_lsa
    except ImportError:
        notes.append("minimal-model LSA (elastoquincke.theory.minimal_lsa) not installed")
        return None
    return minimal_lsa


@_timed
def make(out_dir, ctx) -> FigureOutput:
    """Regenerate Fig. 16 into ``out_dir/fig16.png``."""
    fig, axes = new_figure(1, 2, size=(13.0, 5.0))
    numbers, notes = [], []
    try:
        from .. import minimal
    except ImportError:
        minimal = None
        notes.append("minimal-model simulator (elastoquincke.minimal) not installed: no simulations")
    lsa = _lsa(notes)
    ax_a, ax_b = axes[0, 0], axes[0, 1]
    panel_label(ax_a, "a")
    panel_label(ax_b, "b")
    mus = FAST_MUS if ctx.fast else MUS
    rows: list[dict] = []
    if minimal is not None:
        save = ctx.numerics("minimal")["save_every"]
        pts = [
            Point.from_values(
                {"E": E, "mu": m, "alpha": ALPHA, "t_end": _t_end(m, ctx), "save_every": save},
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
        if hasattr(minimal, "plot_diagram"):
            minimal.plot_diagram(E, ALPHA, diagram, None, ax=ax_a)
        else:
            ax_a.plot(
                [d["mu"] for d in diagram], [d["omega_magnitude"] for d in diagram], "D", label="particle"
            )
            ax_a.plot(
                [d["mu"] for d in diagram],
                [d["omega1_magnitude"] for d in diagram],
                "o",
                mfc="none",
                label="rod #2",
            )
            ax_a.legend(fontsize=7)
    else:
        note_on(ax_a, "elastoquincke.minimal is not installed")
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
    c0 = c1 = math.nan
    if lsa is not None:
        c0, c1 = float(lsa.critical_mu0(E, ALPHA)), float(lsa.critical_mu1(E, ALPHA))
        lo = 0.5 * c0 if math.isfinite(c0) else 100.0
        hi = 1.6 * c1 if math.isfinite(c1) else 5000.0
        fine = np.geomspace(lo, hi, 120 if ctx.fast else 400)
        if minimal is not None and hasattr(minimal, "plot_dispersion"):
            minimal.plot_dispersion(E, ALPHA, fine, None, n_sim=0, ax=ax_b)
        else:
            sig = np.array([lsa.leading_growth_rate(Params(E=E, mu=m, alpha=ALPHA)) for m in fine])
            ax_b.plot(fine, sig.real, "r-", label=r"$\sigma_r$ (LSA)")
            ax_b.plot(fine, np.abs(sig.imag), "r--", label=r"$\sigma_i$ (LSA)")
            ax_b.axhline(0, color="k", lw=0.5)
        log_x(ax_b)
    else:
        note_on(ax_b, "no minimal-model LSA installed")
    if minimal is not None and lsa is not None and math.isfinite(c1):
        gmus = [float(f"{f * c1:.4g}") for f in (GROWTH_FACTORS[1:5:3] if ctx.fast else GROWTH_FACTORS)]
        gpts = []
        for m in gmus:
            s = lsa.leading_growth_rate(Params(E=E, mu=m, alpha=ALPHA))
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
