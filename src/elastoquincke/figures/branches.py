"""Figures of the branches of the full model (beyond the paper, docs/stability.md): the bifurcation
diagram of :mod:`elastoquincke.stability.diagram`'s dataset, and how the oscillating branch ends (period
of the limit cycle against the distance to its end)."""

from __future__ import annotations

import numpy as np

from ..stability.diagram import BRANCHES

__all__ = ["plot_diagram", "period_figure"]


def plot_diagram(ds, path, title: str | None = None) -> None:
    """Bifurcation diagram: Ω amplitude (periodic), |Ω| (spinning), 0 (stationary) versus μ̄;
    solid = stable, dashed = unstable; simulation points as symbols."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    colours = {"stationary": "k", "spinning": "tab:red", "periodic": "tab:blue"}
    labels = {"stationary": "stationary", "spinning": r"spinning $|\Omega|$",
              "periodic": r"periodic $\Omega_{amp}$"}
    for name in BRANCHES:
        if f"{name}_mu" not in ds:
            continue
        mu = ds[f"{name}_mu"].values
        om = ds[f"{name}_omega"].values
        st = ds[f"{name}_stable"].values.astype(bool)
        order = np.arange(mu.size)
        if name == "stationary" or name == "periodic":
            order = np.argsort(mu)
        mu, om, st = mu[order], om[order], st[order]
        first = True
        for k in range(mu.size - 1):
            ls = "-" if (st[k] and st[k + 1]) else "--"
            ax.plot(mu[k : k + 2], om[k : k + 2], ls, color=colours[name],
                    label=labels[name] if first else None, lw=1.6)
            first = False
    if "periodic_mu" in ds and "mu_cri1" in ds.attrs:
        # supercritical Hopf: amplitude ∝ sqrt(μ − μ_cri1) between μ_cri1 and the first computed cycle
        mu_p = ds["periodic_mu"].values
        k = int(np.argmin(mu_p))
        mc, m0, a0 = ds.attrs["mu_cri1"], mu_p[k], ds["periodic_omega"].values[k]
        if m0 > mc:
            mm = np.linspace(mc, m0, 40)
            ax.plot(mm, a0 * np.sqrt((mm - mc) / (m0 - mc)), ":", color=colours["periodic"], lw=1.2,
                    label=r"$\propto(\bar\mu-\bar\mu_{cri1})^{1/2}$ to the Hopf point")
    if "simulation_mu" in ds:
        reg = ds["simulation_regime"].values
        mk = {"stationary": "s", "oscillating": "^", "spinning": "D"}
        for r in ("stationary", "oscillating", "spinning"):
            sel = reg == r
            if np.any(sel):
                ax.plot(ds["simulation_mu"].values[sel], ds["simulation_omega"].values[sel], mk[r],
                        mfc="none", color="tab:green", label=f"simulation ({r})")
    top = ax.get_ylim()[1]
    for key, lab in (("mu_cri1", r"Hopf $\bar\mu_{cri1}$"), ("mu_fold_spinning", r"fold $\bar\mu_{sn}$")):
        if key in ds.attrs:
            ax.axvline(ds.attrs[key], color="0.6", lw=0.8, ls=":")
            ax.text(ds.attrs[key], 0.12 * top, lab, rotation=90, va="center", ha="right", fontsize=8,
                    color="0.4")
    ax.set_xscale("log")
    ax.set_xlabel(r"$\bar\mu$")
    ax.set_ylabel(r"$\Omega_{amp}$ (periodic), $|\Omega|$ (spinning)")
    ax.set_title(title or rf"$\bar E$ = {ds.attrs.get('E')}, $\alpha$ = {ds.attrs.get('alpha')}, "
                          rf"N = {ds.attrs.get('n')} (solid: stable, dashed: unstable)")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def period_figure(path, full, mu_sn, A_pred=None, full201=None, mu_sn201=None, minimal=None, mu_h=None,
                  lam_u=None):
    """How the oscillating branch ends: period T of the limit cycle versus the distance to the end.

    Left: full model, log-log T against μ̄_sn − μ̄ (SNIC: T ≈ 2π/√(ab(μ̄_sn − μ̄)), slope −1/2; ``A_pred``
    = 2π/√(ab) from the normal form of the spinning fold). Right: minimal model, T against
    log(μ̆_h − μ̆) (heteroclinic cycle through the two saddle spinning states: slope −2/λ_u).
    ``full``, ``full201``, ``minimal``: pairs of arrays (μ, T)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2 if minimal is not None else 1, figsize=(10, 4), squeeze=False)
    ax = axes[0, 0]
    mu, T = map(np.asarray, full)
    ax.loglog(mu_sn - mu, T, "o", mfc="none", label=f"periodic orbits, N = 51 (μ_sn = {mu_sn:.2f})")
    if A_pred is not None:
        d = np.geomspace((mu_sn - mu).min(), (mu_sn - mu).max(), 50)
        ax.loglog(d, A_pred / np.sqrt(d), "k--", lw=1,
                  label=r"$2\pi/\sqrt{ab(\bar\mu_{sn}-\bar\mu)}$ (normal form)")
    if full201 is not None:
        m2, T2 = map(np.asarray, full201)
        ax.loglog(mu_sn201 - m2, T2, "s", ms=5, label=f"simulations, N = 201 (μ* = {mu_sn201:.2f})")
    ax.set_xlabel(r"$\bar\mu_{sn} - \bar\mu$")
    ax.set_ylabel("period T")
    ax.set_title("full model: saddle-node on the cycle (SNIC)")
    ax.legend(fontsize=7)
    if minimal is not None:
        ax = axes[0, 1]
        m3, T3 = map(np.asarray, minimal)
        x = np.log(mu_h - m3)
        ax.plot(x, T3, "o", mfc="none", label=f"minimal model (μ̆_h = {mu_h:.1f})")
        if lam_u is not None:
            b = np.mean(T3[-3:] + 2 / lam_u * x[-3:])
            xx = np.linspace(x.min(), x.max(), 20)
            ax.plot(xx, -2 / lam_u * xx + b, "k--", lw=1,
                    label=r"slope $-2/\lambda_u$ (saddle spinning state)")
        ax.set_xlabel(r"$\log(\breve\mu_h - \breve\mu)$")
        ax.set_ylabel("period T")
        ax.set_title("minimal model: heteroclinic cycle")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
