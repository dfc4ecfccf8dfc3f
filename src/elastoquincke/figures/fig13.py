"""Fig. 13: σ_r and σ_i against μ̄ at Ē = 1.15 (a) and 1.5 (b), α = 0.3 — the LSA (red curves, eq. hsig,
:mod:`elastoquincke.theory.dispersion`) against the growth rates fitted to simulations (blue symbols);
μ̄_cri1 where σ_r = 0 (LSA: diamond, simulation: pentagram). Beyond the paper, when present: the LSA with
the finite-filament force/torque model and the exact linear stability of the discretised model
(:mod:`elastoquincke.stability`)."""

from __future__ import annotations

import math

import numpy as np

from ..sweep import Point
from ._common import (
    ALPHA,
    FigureOutput,
    Number,
    finish,
    fmt,
    lsa_critical_mu,
    mu_grid_around,
    new_figure,
    panel_label,
)
from ._common import timed as _timed

__all__ = ["make", "theory_curves", "zero_crossing", "FIELDS"]

FIELDS = (1.15, 1.5)
FULL_FACTORS = (0.6, 0.7, 0.8, 0.9, 0.95, 1.0, 1.05, 1.1, 1.25, 1.5)
FAST_MUS = {1.15: (10000.0, 13600.0, 17000.0), 1.5: (500.0, 635.0, 1000.0)}


def theory_curves(E: float, alpha: float, mus, *, exact_n: int | None, notes: list[str]) -> dict:  # noqa: N803
    """{label: complex σ array} for the theories that are installed (missing ones noted)."""
    out: dict[str, np.ndarray] = {}
    try:
        from ..theory import dispersion
    except ImportError:
        notes.append("LSA curves missing: elastoquincke.theory.dispersion is not installed")
        dispersion = None
    if dispersion is not None:
        out["LSA (eq. hsig, leading order)"] = dispersion.growth_rate_curve(E, alpha, mus, "leading-order")
        out["LSA, finite-filament model"] = dispersion.growth_rate_curve(E, alpha, mus, "full")
    if exact_n:
        try:
            from ..stability import linear
        except ImportError:
            notes.append("exact stability missing: elastoquincke.stability is not installed")
            linear = None
        if linear is not None:
            vals = []
            for m in mus:
                try:
                    vals.append(complex(linear.growth_rate(E, alpha, float(m), n=exact_n)))
                except Exception:  # a failed eigen-solve: leave a gap
                    vals.append(complex(math.nan, math.nan))
            out[f"exact discretised stability (N={exact_n})"] = np.array(vals)
    return out


STYLES = {
    "LSA (eq. hsig, leading order)": dict(color="tab:red", lw=1.6, ls="-"),
    "LSA, finite-filament model": dict(color="tab:orange", lw=1.0, ls="--"),
}


def zero_crossing(mu, sr) -> float:
    """μ̄ of the first negative → positive change of σ_r, by linear interpolation (NaN if none)."""
    mu = np.asarray(mu, dtype=float)
    sr = np.asarray(sr, dtype=float)
    ok = np.isfinite(mu) & np.isfinite(sr)
    mu, sr = mu[ok], sr[ok]
    o = np.argsort(mu)
    mu, sr = mu[o], sr[o]
    for i in range(mu.size - 1):
        if sr[i] < 0 <= sr[i + 1]:
            return float(mu[i] + (mu[i + 1] - mu[i]) * (-sr[i]) / (sr[i + 1] - sr[i]))
    return math.nan


@_timed
def make(out_dir, ctx) -> FigureOutput:
    """Regenerate Fig. 13 into ``out_dir/fig13.png``."""
    fig, axes = new_figure(2, 2, size=(11.0, 7.5))
    numbers, notes = [], []
    for k, E in enumerate(FIELDS):
        if ctx.fast:
            mus = FAST_MUS[E]
        else:
            mus = mu_grid_around(
                lsa_critical_mu(E, ALPHA),
                FULL_FACTORS,
                (450, 500, 550, 600, 650, 700, 800, 1000)
                if E == 1.5
                else (8000, 10000, 12000, 14000, 16000, 20000),
            )
        pts = [Point.from_values({"E": E, "mu": m, "alpha": ALPHA, **ctx.numerics("growth")}) for m in mus]
        got = ctx.rows(pts, desc=f"fig13 E={E:g}")
        rows = [got[p.key] for p in pts]
        mu = np.array([r["mu"] for r in rows], dtype=float)
        sr = np.array([r["growth_rate"] for r in rows], dtype=float)
        si = np.array([r["frequency"] for r in rows], dtype=float)
        fine = np.geomspace(mu.min() * 0.9, mu.max() * 1.1, 16 if ctx.fast else 60)
        local_notes: list[str] = []
        curves = theory_curves(E, ALPHA, fine, exact_n=None if ctx.fast else 101, notes=local_notes)
        for note in local_notes:
            if note not in notes:
                notes.append(note)
        ax_r, ax_i = axes[0, k], axes[1, k]
        panel_label(ax_r, "ab"[k])
        for label, sig in curves.items():
            st = STYLES.get(label, dict(color="k", lw=0.9, ls=":"))
            ax_r.plot(fine, sig.real, label=label, **st)
            ax_i.plot(fine, np.abs(sig.imag), label=label, **st)
        ax_r.plot(mu, sr, "o", color="tab:blue", ms=6, label="simulation")
        ax_i.plot(mu, si, "o", color="tab:blue", ms=6, label="simulation")
        ax_r.axhline(0, color="0.5", lw=0.6)
        mc_lsa = lsa_critical_mu(E, ALPHA, "leading-order")
        mc_sim = zero_crossing(mu, sr)
        if math.isfinite(mc_lsa):
            ax_r.plot(
                [mc_lsa],
                [0],
                "D",
                mfc="none",
                mec="tab:red",
                ms=9,
                mew=1.5,
                label=rf"LSA $\bar\mu_{{cri1}}$={mc_lsa:.4g}",
            )
        if math.isfinite(mc_sim):
            ax_r.plot(
                [mc_sim],
                [0],
                "*",
                color="tab:blue",
                ms=14,
                mec="k",
                mew=0.5,
                label=rf"simulation $\bar\mu_{{cri1}}$={mc_sim:.4g}",
            )
        if not np.isfinite(sr).any():
            notes.append(f"E={E:g}: no growth rate could be fitted to the runs (too short?)")
        ax_r.set_ylabel(r"$\sigma_r$")
        ax_i.set_ylabel(r"$\sigma_i$")
        ax_i.set_xlabel(r"$\bar\mu$")
        ax_r.set_title(rf"$\bar E$ = {E:g}, $\alpha$ = {ALPHA:g}", fontsize=9)
        ax_r.legend(fontsize=6.5, loc="best")
        numbers.append(
            Number(
                "13",
                f"μ̄_cri1 at Ē={E:g}: LSA vs simulation",
                "agree quantitatively" if E == 1.15 else "agree qualitatively",
                f"{fmt(mc_lsa)} vs {fmt(mc_sim)}",
                "simulation: σ_r = 0 between runs",
            )
        )
    path = finish(fig, out_dir, 13, fast=ctx.fast, notes=notes)
    return FigureOutput(13, path, numbers, notes)
