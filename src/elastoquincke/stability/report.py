"""Reproduce the tables and figures of docs/stability.md: ``python -m elastoquincke.stability.report
<what> [--out DIR]`` with <what> one of ``critical``, ``convergence``, ``sigma``, ``spinning``,
``fig13``, ``fig14``.

Each prints a Markdown table (and writes a PNG for ``fig13``) with the wall time of every point.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from ..params import Numerics, Params
from . import linear, spinning, stepmap

__all__ = ["critical_table", "convergence_table", "sigma_table", "spinning_table", "fig13", "fig14",
           "period_figure", "simulated_rate"]


def _md(rows: list[dict], fmt: dict | None = None) -> str:
    fmt = fmt or {}
    cols = list(rows[0])
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        cells = []
        for c in cols:
            v = r.get(c, math.nan)
            if isinstance(v, float):
                cells.append(format(v, fmt.get(c, ".6g")) if math.isfinite(v) else "—")
            else:
                cells.append(str(v))
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def critical_table(alphas=(0.2, 0.3, 0.4, 0.5), Es=(1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7), ns=(101, 201, 401),
                   lsa: bool = True) -> list[dict]:
    """μ̄_cri1(Ē, α) from the exact method at several N (with wall time per point), and the paper's
    leading-order LSA (theory.dispersion) when available."""
    rows = []
    for a in alphas:
        for E in Es:
            row = {"alpha": a, "E": E}
            for n in ns:
                info = {}
                t0 = time.perf_counter()
                row[f"N={n}"] = linear.critical_mu(E, a, n, info=info)
                row[f"t{n} [s]"] = time.perf_counter() - t0
            fin = [row[f"N={n}"] for n in ns]
            if len(ns) >= 3 and all(math.isfinite(x) for x in fin):
                row["extrap."] = fin[-1] + (fin[-1] - fin[-2]) / 3.0  # second order in h
            if lsa:
                try:
                    from ..theory import dispersion

                    row["LSA (eq. hsig)"] = dispersion.critical_mu(E, a, "leading-order")
                except ImportError:
                    pass
            rows.append(row)
            print(_md([row]).splitlines()[-1], flush=True)
    return rows


def convergence_table(E=1.5, alpha=0.3, mu=635.0, ns=(51, 101, 201, 401, 801)) -> list[dict]:
    """Leading σ versus N (lab frame) with the wall time of each point."""
    rows = []
    for n in ns:
        t0 = time.perf_counter()
        sig, _ = linear.leading_eigenvalue(Params(E=E, mu=mu, alpha=alpha), n, frame="lab")
        rows.append({"N": n, "sigma_r": sig.real, "sigma_i": abs(sig.imag),
                     "period": 2 * math.pi / abs(sig.imag),
                     "wall [s]": time.perf_counter() - t0})
    return rows


def simulated_rate(E, alpha, mu, n=201, dt=5e-3, t_end=400.0, t_fit=(18.0, None), eps_P=1e-3,
                   method: str = "peaks", guess=None) -> dict:
    """Growth rate and period of a simulation from eq. bp_perturb (compiled stepper when available).

    ``method="peaks"``: slope of log Ω_lpk (local maxima of Ω, as in Fig. 5a) over ``t_fit``, period
    from the spacing of those maxima; ``"modal"``: nonlinear least squares of Ω = Re(C e^{σt}) over
    ``t_fit`` (for slow, nearly real modes, where a period has no peaks to fit).
    """
    from scipy.signal import find_peaks

    from ..numerics.stepper import PaperStepper
    from .periodic import make_fast_stepper

    p = Params(E=E, mu=mu, alpha=alpha)
    stp = make_fast_stepper(p, n, dt)
    st = PaperStepper(p, Numerics(n=n, dt=dt, eps_P=eps_P)).initial_state()
    K = int(round(t_end / dt))
    om = np.empty(K)
    t0 = time.perf_counter()
    for k in range(K):
        st = stp.step(st)
        om[k] = st.omega
    t = dt * np.arange(1, K + 1)
    lo, hi = t_fit[0], t_fit[1] or t_end
    sel = (t >= lo) & (t <= hi)
    if method == "modal":  # least squares of Ω = Re(C e^{σt}) (slow, nearly real modes)
        from scipy.optimize import least_squares

        tt, yy = t[sel], om[sel]
        tt0 = tt[0]

        def res(x):
            e = np.exp(x[0] * (tt - tt0))
            B = np.stack([e * np.cos(x[1] * (tt - tt0)), e * np.sin(x[1] * (tt - tt0))], axis=1)
            c, *_ = np.linalg.lstsq(B, yy, rcond=None)
            return (B @ c - yy) / np.max(np.abs(yy))

        sol = least_squares(res, x0=guess or [0.1, 0.05], x_scale=[0.1, 0.05])
        return {"sigma_r": float(sol.x[0]), "sigma_i": float(abs(sol.x[1])),
                "period": 2 * math.pi / abs(sol.x[1]), "wall_s": time.perf_counter() - t0}
    pk, _ = find_peaks(om[sel])
    tp, ap = t[sel][pk], om[sel][pk]
    # parabolic refinement of each maximum
    i = np.flatnonzero(sel)[pk]
    y0, y1, y2 = om[i - 1], om[i], om[i + 1]
    den = y0 - 2 * y1 + y2
    off = 0.5 * (y0 - y2) / den
    tp = t[i] + off * dt
    ap = y1 - 0.25 * (y0 - y2) * off
    slope = np.polyfit(tp, np.log(ap), 1)[0]
    period = float(np.mean(np.diff(tp))) if tp.size > 2 else math.nan
    return {"sigma_r": float(slope), "period": period, "wall_s": time.perf_counter() - t0}


SIGMA_CASES = (
    # (E, alpha, mu, fit options of the simulation)
    (1.5, 0.3, 600.0, {"t_end": 400.0, "t_fit": (18.0, 393.0)}),
    (1.5, 0.3, 635.0, {"t_end": 400.0, "t_fit": (18.0, 393.0)}),
    (1.5, 0.3, 2000.0, {"t_end": 80.0, "t_fit": (15.0, 75.0), "eps_P": 1e-10, "method": "modal",
                        "guess": [0.19, 0.03]}),
    (1.15, 0.3, 8000.0, {"t_end": 400.0, "t_fit": (30.0, 393.0)}),
    (1.15, 0.3, 20000.0, {"t_end": 600.0, "t_fit": (30.0, 590.0), "eps_P": 1e-6}),
)


def sigma_table(cases=SIGMA_CASES, n: int = 201, dts=(5e-3, 2.5e-3), simulate: bool = True) -> list[dict]:
    """Exact σ against the simulator: its step map's eigenvalue (log λ/Δt, what a fit measures) at two
    Δt, their Richardson extrapolation, the backward-Euler prediction σ + σ²Δt/2, and (optionally) a
    fit of an actual run at the first Δt."""
    rows = []
    for E, a, mu, simkw in cases:
        p = Params(E=E, mu=mu, alpha=a)
        t0 = time.perf_counter()
        sig, _ = linear.leading_eigenvalue(p, n)
        row = {"E": E, "mu": mu, "exact sigma_r": sig.real, "exact sigma_i": abs(sig.imag),
               "t_exact [s]": time.perf_counter() - t0}
        logs = []
        for dt in dts:
            lam, be, lg = stepmap.step_modes(p, n, dt).nearest(sig)
            logs.append(lg)
            row[f"step dt={dt:g}: sigma_r"] = lg.real
            row[f"step dt={dt:g}: sigma_i"] = abs(lg.imag)
        row["BE prediction sigma_r (dt0)"] = (sig + sig * sig * dts[0] / 2).real
        if len(dts) == 2:
            rich = (dts[0] * logs[1] - dts[1] * logs[0]) / (dts[0] - dts[1])
            row["Richardson sigma_r"] = rich.real
        if simulate:
            fit = simulated_rate(E, a, mu, n, dts[0], **simkw)
            row["sim fit sigma_r"] = fit["sigma_r"]
            row["sim period"] = fit["period"]
            row["BE prediction period"] = 2 * math.pi / abs((sig + sig * sig * dts[0] / 2).imag)
            row["exact period"] = 2 * math.pi / abs(sig.imag)
        rows.append(row)
        print(row, flush=True)
    return rows


def spinning_table(mu=2000.0, E=1.5, alpha=0.3, ns=(51, 101, 201, 401)) -> list[dict]:
    rows = []
    guess = None
    for n in ns:
        t0 = time.perf_counter()
        st = spinning.solve_spinning(Params(E=E, mu=mu, alpha=alpha), n,
                                     guess=None if guess is None else guess.q,
                                     guess_n=None if guess is None else guess.n)
        guess = st
        rows.append({"N": n, "Omega": st.omega, "speed |u|": st.speed, "radius": st.radius,
                     "leading sigma": f"{st.leading.real:.4f} ± {abs(st.leading.imag):.4f}i",
                     "wall [s]": time.perf_counter() - t0})
    return rows


def fig13(path, E_values=(1.15, 1.5), alpha=0.3, n=201, sim_points: dict | None = None,
          sim_fits: list | None = None):
    """σ_r and σ_i versus μ̄ (like Fig. 13): leading-order LSA (theory), exact discretised model,
    simulator points (step-map eigenvalue at Δt = 5e-3, i.e. what a fitted run gives)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker  # noqa: F401

    fig, axes = plt.subplots(2, len(E_values), figsize=(5 * len(E_values), 6.5), sharex="col")
    ranges = {1.15: (1500.0, 30000.0), 1.5: (450.0, 2500.0)}
    for j, E in enumerate(E_values):
        lo, hi = ranges.get(E, (300.0, 5000.0))
        mus = np.geomspace(lo, hi, 28)
        ex = np.array([linear.leading_eigenvalue(Params(E=E, mu=m, alpha=alpha), n)[0] for m in mus])
        try:
            from ..theory import dispersion

            ls = dispersion.growth_rate_curve(E, alpha, mus, "leading-order")
        except ImportError:
            ls = None
        pts = (sim_points or {}).get(E)
        if pts is None:
            pm = np.geomspace(lo, hi, 7)
            pts = []
            for m in pm:
                p = Params(E=E, mu=m, alpha=alpha)
                sig, _ = linear.leading_eigenvalue(p, 101)
                pts.append((m, stepmap.step_modes(p, 101, 5e-3).nearest(sig)[2]))
        for i, part in enumerate(("real", "imag")):
            ax = axes[i, j]
            f = (lambda z: z.real) if part == "real" else (lambda z: np.abs(z.imag))
            if ls is not None:
                ax.plot(mus, f(ls), "r-", label="leading-order LSA (eq. hsig)")
            ax.plot(mus, f(ex), "k-", label=f"exact discretised, N={n}")
            ax.plot([q[0] for q in pts], [f(np.array(q[1])) for q in pts], "bo", mfc="none",
                    label="simulator, dt=5e-3 (step-map eigenvalue)")
            fits = [r for r in (sim_fits or []) if r[0] == E]
            if fits:
                ax.plot([r[1] for r in fits], [r[2] if part == "real" else r[3] for r in fits], "b+", ms=10,
                        label="simulation fit, N=201, dt=5e-3")
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
            if part == "real":
                ax.axhline(0, color="0.5", lw=0.7)
            ax.set_ylabel(r"$\sigma_r$" if part == "real" else r"$\sigma_i$")
            ax.set_title(rf"$\bar E$ = {E}, $\alpha$ = {alpha}")
        axes[1, j].set_xlabel(r"$\bar\mu$")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def fig14(path, alphas=(0.2, 0.3, 0.4, 0.5), Es=None, n: int = 201):
    """μ̄_cri1 versus Ē for each α (like Fig. 14): exact (filled) and leading-order LSA (hollow)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    Es = np.arange(1.1, 1.7001, 0.05) if Es is None else np.asarray(Es)
    try:
        from ..theory import dispersion
    except ImportError:
        dispersion = None
    fig, ax = plt.subplots(figsize=(6, 4.5))
    marks = dict(zip(alphas, "osD^v<>"))
    for a in alphas:
        ex = [linear.critical_mu(float(E), a, n) for E in Es]
        line, = ax.plot(Es, ex, "-" + marks[a], label=rf"exact, $\alpha$={a}")
        if dispersion is not None:
            ls = [dispersion.critical_mu(float(E), a, "leading-order") for E in Es]
            ax.plot(Es, ls, ":" + marks[a], mfc="none", color=line.get_color(),
                    label=rf"LSA eq. hsig, $\alpha$={a}")
    ax.set_yscale("log")
    ax.set_xlabel(r"$\bar E$")
    ax.set_ylabel(r"$\bar\mu_{cri1}$")
    ax.set_title(f"onset of self-oscillation (exact: N = {n})")
    ax.legend(fontsize=7, ncol=2)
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
    import matplotlib

    matplotlib.use("Agg")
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("what", choices=["critical", "convergence", "sigma", "spinning", "fig13", "fig14"])
    ap.add_argument("--out", default=".")
    ap.add_argument("--no-sim", action="store_true")
    args = ap.parse_args(argv)
    out = Path(args.out)
    if args.what == "critical":
        print(_md(critical_table(), {"E": ".2f"}))
    elif args.what == "convergence":
        print(_md(convergence_table(), {"sigma_r": ".7g", "sigma_i": ".7g"}))
    elif args.what == "sigma":
        print(_md(sigma_table(simulate=not args.no_sim), {}))
    elif args.what == "spinning":
        print(_md(spinning_table()))
    elif args.what == "fig13":
        fits = []
        for E, a, mu, kw in SIGMA_CASES:
            f = simulated_rate(E, a, mu, 201, 5e-3, **kw)
            si = f.get("sigma_i", 2 * math.pi / f["period"] if math.isfinite(f["period"]) else math.nan)
            fits.append((E, mu, f["sigma_r"], si))
        fig13(out / "stability_fig13.png", sim_fits=fits)
    elif args.what == "fig14":
        fig14(out / "stability_fig14.png")


if __name__ == "__main__":
    main()
