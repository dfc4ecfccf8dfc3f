"""Fig. 13: σ_r and σ_i against μ̄ at Ē = 1.15 (a) and 1.5 (b), α = 0.3 — the LSA (red curves, eq. hsig,
:mod:`elastoquincke.theory.dispersion`) against the growth rates fitted to simulations (blue symbols);
μ̄_cri1 where σ_r = 0 (LSA: diamond, simulation: pentagram). Beyond the paper, when present: the LSA with
the finite-filament force/torque model and the exact linear stability of the discretised model
(:mod:`elastoquincke.stability`)."""

from __future__ import annotations

import math

import numpy as np

from ..sweep import Point
from .cache import ALPHA, FigureOutput, lsa_critical_mu, mu_grid_around
from .cache import timed as _timed
from .captions import Number
from .style import finish, fmt, new_figure, panel_label

__all__ = ["make", "theory_curves", "zero_crossing", "FIELDS", "simulated_rate", "SIGMA_CASES",
           "stability_figure"]

FIELDS = (1.15, 1.5)
FULL_FACTORS = (0.6, 0.7, 0.8, 0.9, 0.95, 1.0, 1.05, 1.1, 1.25, 1.5)
FAST_MUS = {1.15: (10000.0, 13600.0, 17000.0), 1.5: (500.0, 635.0, 1000.0)}


def theory_curves(E: float, alpha: float, mus, *, exact_n: int | None, notes: list[str]) -> dict:  # noqa: N803
    """{label: complex σ array}: the LSA (leading order and finite filament) and, with ``exact_n``, the
    exact stability of the discretised model (a failed eigen-solve leaves a gap and a note)."""
    from ..stability import linear
    from ..theory import dispersion

    out: dict[str, np.ndarray] = {}
    out["LSA (eq. hsig, leading order)"] = dispersion.lsa_sigma_curve(E, alpha, mus, "leading-order")
    out["LSA, finite-filament model"] = dispersion.lsa_sigma_curve(E, alpha, mus, "full")
    if exact_n:
        vals = []
        for m in mus:
            try:
                vals.append(complex(linear.exact_sigma(E, alpha, float(m), n=exact_n)))
            except np.linalg.LinAlgError as exc:  # a failed eigen-solve: leave a gap
                notes.append(f"exact stability at mu={float(m):g}: {exc}")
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
        # ctx.numerics("growth") stops each run once its σ_r is known (stop="growth", analysis.stopping)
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


# ---- the stability notes' analogue of Fig. 13 (docs/stability.md) ----------------------------------------
def simulated_rate(E, alpha, mu, n=201, dt=5e-3, t_end=400.0, t_fit=(18.0, None), eps_P=1e-3,  # noqa: N803
                   method: str = "peaks", guess=None) -> dict:
    """Growth rate and period of a simulation (paper scheme, every step saved) from eq. bp_perturb.

    ``method="peaks"``: slope of log Ω_lpk (local maxima of Ω, as in Fig. 5a) over ``t_fit``, period
    from the spacing of those maxima (:func:`elastoquincke.analysis.signals.fit_growth_rate_between`);
    ``"modal"``: nonlinear least squares of Ω = Re(C e^{σt}) over ``t_fit`` (for slow, nearly real
    modes, where a period has no peaks to fit).
    """
    import time

    from ..analysis.signals import fit_growth_rate_between
    from ..params import Numerics, Params
    from ..simulation import simulate

    t0 = time.perf_counter()
    res = simulate(Params(E=E, mu=mu, alpha=alpha),
                   Numerics(n=n, dt=dt, t_end=t_end, save_every=dt, shape_every=t_end, eps_P=eps_P,
                            scheme="paper"))
    t = np.asarray(res.dataset["t"].values, dtype=float)
    om = np.asarray(res.dataset["omega"].values, dtype=float)
    lo, hi = t_fit[0], t_fit[1] or t_end
    if method == "modal":  # least squares of Ω = Re(C e^{σt}) (slow, nearly real modes)
        from scipy.optimize import least_squares

        sel = (t >= lo) & (t <= hi)
        tt, yy = t[sel], om[sel]
        tt0 = tt[0]

        def resid(x):
            e = np.exp(x[0] * (tt - tt0))
            B = np.stack([e * np.cos(x[1] * (tt - tt0)), e * np.sin(x[1] * (tt - tt0))], axis=1)  # noqa: N806
            c, *_ = np.linalg.lstsq(B, yy, rcond=None)
            return (B @ c - yy) / np.max(np.abs(yy))

        sol = least_squares(resid, x0=guess or [0.1, 0.05], x_scale=[0.1, 0.05])
        return {"sigma_r": float(sol.x[0]), "sigma_i": float(abs(sol.x[1])),
                "period": 2 * math.pi / abs(sol.x[1]), "wall_s": time.perf_counter() - t0}
    fit = fit_growth_rate_between(t, om, lo, hi, kind="max")
    period = 2 * math.pi / fit.frequency if fit.n_points > 2 else math.nan
    return {"sigma_r": float(fit.rate), "period": period, "wall_s": time.perf_counter() - t0}


#: (E, alpha, mu, options of :func:`simulated_rate`) of the simulations compared with the exact σ.
SIGMA_CASES = (
    (1.5, 0.3, 600.0, {"t_end": 400.0, "t_fit": (18.0, 393.0)}),
    (1.5, 0.3, 635.0, {"t_end": 400.0, "t_fit": (18.0, 393.0)}),
    (1.5, 0.3, 2000.0, {"t_end": 80.0, "t_fit": (15.0, 75.0), "eps_P": 1e-10, "method": "modal",
                        "guess": [0.19, 0.03]}),
    (1.15, 0.3, 8000.0, {"t_end": 400.0, "t_fit": (30.0, 393.0)}),
    (1.15, 0.3, 20000.0, {"t_end": 600.0, "t_fit": (30.0, 590.0), "eps_P": 1e-6}),
)


def stability_figure(path, E_values=(1.15, 1.5), alpha=0.3, n=201, sim_points: dict | None = None,  # noqa: N803
                     sim_fits: list | None = None) -> None:
    """σ_r and σ_i versus μ̄ (the Fig. 13 analogue of docs/stability.md): leading-order LSA (eq. hsig),
    exact discretised model, simulator points (step-map eigenvalue at Δt = 5e-3, i.e. what a fitted
    run gives) and, given ``sim_fits`` [(E, μ̄, σ_r, σ_i)], fits of actual runs."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    from ..params import Params
    from ..stability import linear, stepmap
    from ..theory import dispersion

    fig, axes = plt.subplots(2, len(E_values), figsize=(5 * len(E_values), 6.5), sharex="col")
    ranges = {1.15: (1500.0, 30000.0), 1.5: (450.0, 2500.0)}
    for j, E in enumerate(E_values):  # noqa: N806
        lo, hi = ranges.get(E, (300.0, 5000.0))
        mus = np.geomspace(lo, hi, 28)
        ex = np.array([linear.leading_eigenvalue(Params(E=E, mu=m, alpha=alpha), n)[0] for m in mus])
        ls = dispersion.lsa_sigma_curve(E, alpha, mus, "leading-order")
        pts = (sim_points or {}).get(E)
        if pts is None:
            pts = []
            for m in np.geomspace(lo, hi, 7):
                p = Params(E=E, mu=m, alpha=alpha)
                sig, _ = linear.leading_eigenvalue(p, 101)
                pts.append((m, stepmap.step_modes(p, 101, 5e-3).nearest(sig)[2]))
        for i, part in enumerate(("real", "imag")):
            ax = axes[i, j]
            f = (lambda z: z.real) if part == "real" else (lambda z: np.abs(z.imag))
            ax.plot(mus, f(ls), "r-", label="leading-order LSA (eq. hsig)")
            ax.plot(mus, f(ex), "k-", label=f"exact discretised, N={n}")
            ax.plot([q[0] for q in pts], [f(np.array(q[1])) for q in pts], "bo", mfc="none",
                    label="simulator, dt=5e-3 (step-map eigenvalue)")
            fits = [r for r in (sim_fits or []) if r[0] == E]
            if fits:
                ax.plot([r[1] for r in fits], [r[2] if part == "real" else r[3] for r in fits], "b+", ms=10,
                        label="simulation fit, N=201, dt=5e-3")
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(NullFormatter())
            if part == "real":
                ax.axhline(0, color="0.5", lw=0.7)
            ax.set_ylabel(r"$\sigma_r$" if part == "real" else r"$\sigma_i$")
            ax.set_title(rf"$\bar E$ = {E}, $\alpha$ = {alpha}")
        axes[1, j].set_xlabel(r"$\bar\mu$")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
