r"""Beyond the paper: the three-dimensional model (issue 13; ``docs/three_d.md``).

One figure, ``fig3d.png``, that answers the question the paper leaves open (§6) — which state the
object settles into when its motion is not constrained to a plane — by the two methods of issue 13:

(a) **Regime diagram over μ̄** at Ē = 1.2, 1.5, 1.7 (α = 0.3). Method (a): the end state (``analyze``'s
    regime of :func:`~elastoquincke.analysis.three_d.summarize_3d`) of 3D simulations from a generic
    perturbation of the stationary state (tilt θ₀ = 0.01, ε_P = ε_out = 10⁻³, φ₀ = 0.3; paper scheme),
    filled symbols; the planar run of the same numerics below it, open symbols. Method (b), drawn on
    it: the double Hopf point μ̄_cri1 of the 3D step map (where the stationary state's leading σ
    crosses 0, :func:`~elastoquincke.stability.three_d.stationary_modes`), the μ̄ where the axial
    spinning is a stable fixed point (:func:`~elastoquincke.stability.three_d.axial_spinning`), and the
    μ̄ range where the whirling (rotating wave) exists, unstable (:data:`WHIRL_RANGE`).
(b) **Rates of method (b)** against μ̄: the stationary state's leading σ_r (in-plane = out-of-plane,
    the double pair), the axial spinning's leading σ_r (< 0: stable), and the out-of-plane Floquet
    exponent log|m|/T of the planar beating and the planar steady spinning (> 0: unstable;
    :data:`BEATING_FLOQUET`).
(c) **Swimming speed** 𝒰 of the selected 3D state against μ̄, beside the planar speed of the same
    numerics (the Fig. 7b curve): the axial spinning does not swim.
(d), (e) **One transient run** (Ē = 1.5, μ̄ = 1000): filament shapes and particle trajectory in 3D, and
    |Ω|, its in-plane and out-of-plane parts and the tilt of e_p from E against t — the planar
    beating grows, leaves the plane and ends in the axial spin. The largest Lyapunov exponent of that
    run (two nearby runs, :func:`~elastoquincke.analysis.lyapunov.largest_lyapunov`) is quoted: ≈ 0
    once settled (the neutral rotation about E), not chaotic.

Runs go through the figure cache (:mod:`.cache`), so a second call only redraws; the stability
computations are cached in ``<cache>/fig3d/<mode>/stability.json``. The Floquet multipliers and the
whirling range are the results of ``stability/three_d.py`` at N = 31, Δt = 5e-3 quoted in
``docs/three_d.md`` (their computation takes minutes: periodic-orbit shooting, continuation).
"""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path

import numpy as np

from ..sweep import Point
from .cache import ALPHA, FigureOutput, lsa_critical_mu
from .cache import timed as _timed
from .captions import Number
from .style import finish, fmt, log_x, new_figure, note_on, panel_label

__all__ = ["make", "FIELDS", "START", "BEATING_FLOQUET", "SPINNING_FLOQUET", "WHIRL_RANGE",
           "REGIME3D_STYLE", "FIGURE_ID"]

#: The name of this figure (``elastoquincke figure 3d``, ``fig3d.png``).
FIGURE_ID = "3d"
#: Ē of the regime diagram (α = 0.3).
FIELDS = (1.2, 1.5, 1.7)
#: μ̄ of the runs per Ē, in units of the LSA μ̄_cri1 (full and fast versions).
FULL_FACTORS = (0.8, 1.05, 1.3, 1.6, 2.0, 2.5)  # 3.0-4.0 blow up at N = 31 (Ē = 1.7)
FAST_FACTORS = (0.8, 2.0)
#: The generic 3D perturbation of the stationary state (docs/three_d.md, "First results").
START = dict(theta0=0.01, eps_P=1e-3, eps_P_out=1e-3, phi0=0.3)
#: The transient run of panels (d), (e).
TRANSIENT = dict(E=1.5, mu=1000.0)

#: Out-of-plane Floquet multipliers of the planar beating, stability/three_d.py ``planar_floquet_3d``
#: at N = 31, Δt = 5e-3, θ_m = 0 (docs/three_d.md, "The branches"): (Ē, μ̄, period T, |m|, log|m|/T);
#: |m| > 1e6 over 16 pieces of the period (``segments=16``).
BEATING_FLOQUET = (
    (1.2, 5000.0, 37.93, 3.59, 0.034),
    (1.5, 650.0, 19.33, 1.65, 0.026),
    (1.5, 700.0, 20.98, 9.38, 0.107),
    (1.5, 800.0, 24.18, 1.03e3, 0.287),
    (1.5, 1000.0, 31.33, 5.46e6, 0.495),
    (1.7, 450.0, 40.57, 4.36e15, 0.888),
)
#: The same for the planar steady spinning over one turn (N = 31).
SPINNING_FLOQUET = ((1.5, 2000.0, 12.90, 128.9, 0.313),)
#: μ̄ range of the whirling branch born at the Hopf point (subcritical, unstable all along; N = 31;
#: at Ē = 1.2 the continuation was stopped at μ̄ = 1674, still unstable): Ē → (μ̄_low, μ̄_Hopf).
WHIRL_RANGE = {1.2: (1674.0, 4100.0), 1.5: (551.95, 628.7), 1.7: (365.0, 375.8)}

#: Symbols of the 3D regimes (``analyze`` names).
REGIME3D_STYLE = {
    "stationary": dict(marker="o", color="0.45", label="stationary"),
    "axial-spinning": dict(marker="*", color="tab:green", label="axial spinning"),
    "spinning": dict(marker="D", color="tab:red", label="spinning (fixed axis)"),
    "oscillating": dict(marker="^", color="tab:blue", label="oscillating (planar beating)"),
    "oscillating-3d": dict(marker="v", color="tab:cyan", label="oscillating, 3D"),
    "whirling": dict(marker="P", color="tab:purple", label="whirling"),
    "quasi-periodic": dict(marker="s", color="tab:orange", label="quasi-periodic"),
    "irregular": dict(marker="X", color="k", label="irregular"),
    "undecided": dict(marker="x", color="0.6", label="undecided (run longer)"),
    "failed": dict(marker="x", color="tab:red", label="run failed"),
}
_COLORS = {1.2: "tab:orange", 1.5: "tab:blue", 1.7: "tab:red"}
_ROW = {E: i for i, E in enumerate(FIELDS)}  # rows of panel (a)


def _numerics(fast: bool, kind: str) -> dict:
    """Numerics of the runs. The sweep's runs stop when decided (``stop="decided"``: panels (a) and (c)
    need the end state's regime and swimming speed, not the series; the 3D rule waits until the
    out-of-plane motion is settled, :func:`~elastoquincke.analysis.three_d.classify_3d`); the
    transient run of panels (d), (e) runs to its ``t_end``."""
    if kind == "sweep":
        return (dict(n=21, dt=5e-3, t_end=40.0, save_every=0.1, shape_every=10.0, scheme="paper",
                     stop="decided") if fast
                else dict(n=31, dt=5e-3, t_end=2000.0, save_every=0.1, shape_every=10.0, scheme="paper",
                          stop="decided"))
    return (dict(n=21, dt=5e-3, t_end=30.0, save_every=0.05, shape_every=1.0, scheme="paper") if fast
            else dict(n=31, dt=5e-3, t_end=400.0, save_every=0.05, shape_every=1.0, scheme="paper"))


@functools.cache
def _mu_c(E: float) -> float:  # noqa: N803
    """The planar LSA μ̄_cri1 at α = 0.3 (0.6 s each: computed once per process)."""
    return lsa_critical_mu(E, ALPHA)


def _mus(E: float, fast: bool) -> list[float]:  # noqa: N803
    mu_c = _mu_c(E)
    return [float(f"{f * mu_c:.3g}") for f in (FAST_FACTORS if fast else FULL_FACTORS)]


def _point(E: float, mu: float, nm: dict, three_d: bool) -> Point:  # noqa: N803
    v = {"E": E, "mu": mu, "alpha": ALPHA, **nm, "theta0": START["theta0"], "eps_P": START["eps_P"]}
    if three_d:
        v.update(motion="3d", eps_P_out=START["eps_P_out"], phi0=START["phi0"])
    return Point.from_values(v)


class _JsonCache:
    """Results of the stability tools, kept in ``<cache>/fig3d/<mode>/stability.json``."""

    def __init__(self, path: Path):
        self.path = path
        try:
            self.data = json.loads(path.read_text())
        except (OSError, ValueError):
            self.data = {}

    def get(self, key: str, compute):
        if key not in self.data:
            self.data[key] = compute()
            self.path.parent.mkdir(parents=True, exist_ok=True)
            tmp = self.path.with_suffix(".tmp")
            tmp.write_text(json.dumps(self.data, indent=1))
            tmp.replace(self.path)
        return self.data[key]


def _stationary_sigma(E: float, mu: float, n: int, dt: float) -> dict:  # noqa: N803
    from ..params import Params
    from ..stability.three_d import stationary_modes

    m = stationary_modes(Params(E=E, mu=mu, alpha=ALPHA), n, dt, theta0=0.0)
    odd, even = m.leading("odd"), m.leading("even")
    return {"odd": [odd.real, odd.imag], "even": [even.real, even.imag]}


def _axial(E: float, mu: float, n: int, dt: float) -> dict:  # noqa: N803
    from ..params import Params
    from ..physics import quincke3d as q3
    from ..stability.three_d import axial_spinning

    p = Params(E=E, mu=mu, alpha=ALPHA)
    a = axial_spinning(p, n, dt)
    s = a.sigma_leading
    return {"omega": a.omega, "sigma": [s.real, s.imag], "residual": a.residual,
            "lone_sphere": q3.lone_sphere_rate(p)}


def _hopf(E, n, dt, cache, fast):  # noqa: N803
    """μ̄_cri1 of the 3D step map: the zero of the stationary state's leading σ_r (out-of-plane block)."""
    from scipy.optimize import brentq

    mu_c = _mu_c(E)

    def f(mu):
        return cache.get(f"stat E={E:g} mu={mu:.10g} n={n} dt={dt:g}",
                         lambda: _stationary_sigma(E, mu, n, dt))["odd"][0]

    lo, hi = 0.9 * mu_c, 1.1 * mu_c
    if not (f(lo) < 0 < f(hi)):
        return math.nan
    return cache.get(f"hopf E={E:g} n={n} dt={dt:g}",
                     lambda: float(brentq(f, lo, hi, xtol=1e-3 * mu_c if fast else 1e-5 * mu_c)))


def _lyapunov(nm: dict, n_intervals: int) -> dict:
    from ..analysis.lyapunov import largest_lyapunov
    from ..numerics.three_d_fast import make_stepper_3d
    from ..params import Numerics, Params
    from ..stability.three_d import Reduced3DMap

    p = Params(E=TRANSIENT["E"], mu=TRANSIENT["mu"], alpha=ALPHA, motion="3d")
    numerics = Numerics(scheme="paper", n=nm["n"], dt=nm["dt"], t_end=1.0, theta0=START["theta0"],
                        eps_P=START["eps_P"])
    st = make_stepper_3d(p, numerics, eps_P_out=START["eps_P_out"], phi0=START["phi0"]).initial_state()
    rm = Reduced3DMap(p, nm["n"], nm["dt"])
    k = int(round(1.0 / nm["dt"]))
    res = largest_lyapunov(lambda z: rm.advance(z, k), rm.from_state(st), tau=k * nm["dt"],
                           n_intervals=n_intervals, d0=1e-7, scale=rm.scale)
    t_end = float(res.times[-1])
    return {"t": res.times.tolist(), "log_growth": res.log_growth.tolist(), "tau": res.tau,
            "early": res.finite_time(0.0, min(50.0, t_end)),
            "settled": res.finite_time(0.6 * t_end, t_end), "t_end": t_end}


def _style(regime: str) -> dict:
    return REGIME3D_STYLE.get(regime, REGIME3D_STYLE["undecided"])


def _regime(row: dict) -> str:
    if row.get("status") != "completed":
        return "failed"
    return str(row.get("regime") or "undecided")


@_timed
def make(out_dir, ctx) -> FigureOutput:
    """Regenerate the 3D figure into ``out_dir/fig3d.png``."""
    import matplotlib.pyplot as plt

    fast = ctx.fast
    nm = _numerics(fast, "sweep")
    n, dt = nm["n"], nm["dt"]
    jc = _JsonCache(ctx.cache / "fig3d" / ctx.mode / "stability.json")
    numbers, notes = [], []

    # ---- method (a): the runs (3D and planar, the same numerics) -----------------------------------------
    pts3, pts2 = {}, {}
    for E in FIELDS:
        for mu in _mus(E, fast):
            pts3[E, mu] = _point(E, mu, nm, True)
            pts2[E, mu] = _point(E, mu, nm, False)
    rows = ctx.rows(list(pts3.values()) + list(pts2.values()), desc="fig3d runs")
    out3 = {k: rows[p.key] for k, p in pts3.items()}
    out2 = {k: rows[p.key] for k, p in pts2.items()}

    # ---- method (b): stability ----------------------------------------------------------------------------
    hopf = {E: _hopf(E, n, dt, jc, fast) for E in FIELDS}
    sig_grid = {}
    for E in FIELDS:
        mu_c = _mu_c(E)
        grid = mu_c * np.geomspace(0.5, 5.0, 5 if fast else 12)
        sig_grid[E] = [(float(m), jc.get(f"stat E={E:g} mu={m:.10g} n={n} dt={dt:g}",
                                          lambda E=E, m=m: _stationary_sigma(E, float(m), n, dt)))
                       for m in grid]
    axial = {}
    for E in FIELDS:
        mus = _mus(E, fast)
        for mu in (mus[-1:] if fast else mus):
            try:
                axial[E, mu] = jc.get(f"axial E={E:g} mu={mu:.10g} n={n} dt={dt:g}",
                                      lambda E=E, mu=mu: _axial(E, mu, n, dt))
            except Exception as exc:  # a Newton that does not converge is a note, not a failed figure
                notes.append(f"axial spinning at E={E:g}, mu={mu:g}: {type(exc).__name__}: {exc}")

    fig, axes = new_figure(2, 3, size=(15.5, 9.0))
    gs = axes[0, 0].get_gridspec()
    for a in (axes[0, 0], axes[0, 1], axes[1, 1]):
        a.remove()
    ax_a = fig.add_subplot(gs[0, 0:2])
    ax_b, ax_c, ax_e = axes[0, 2], axes[1, 0], axes[1, 2]
    ax_d = fig.add_subplot(gs[1, 1], projection="3d")

    # (a) regime diagram
    ax = ax_a
    panel_label(ax, "a")
    seen = set()
    for (E, mu), row in out3.items():
        reg = _regime(row)
        st = _style(reg)
        ax.plot([mu], [_ROW[E] + 0.1], ls="none", marker=st["marker"], color=st["color"], ms=11 if reg ==
                "axial-spinning" else 8, label=None if reg in seen else "3D: " + st["label"])
        seen.add(reg)
        reg2 = _regime(out2[E, mu])
        st2 = _style(reg2)
        ax.plot([mu], [_ROW[E] - 0.12], ls="none", marker=st2["marker"], color=st2["color"], mfc="none", ms=7,
                label=None if ("p", reg2) in seen else "planar: " + st2["label"])
        seen.add(("p", reg2))
    for E in FIELDS:
        lo, hi = WHIRL_RANGE[E]
        ax.fill_between([lo, hi], _ROW[E] + 0.22, _ROW[E] + 0.3, color="tab:purple", alpha=0.35, lw=0,
                        label="whirling exists, unstable (b)" if E == FIELDS[0] else None)
        if math.isfinite(hopf[E]):
            ax.plot([hopf[E]] * 2, [_ROW[E] - 0.25, _ROW[E] + 0.25], color="tab:green", lw=1.6, ls="--",
                    label=r"double Hopf $\bar\mu_{cri1}$, 3D step map (b)" if E == FIELDS[0] else None)
        stab = sorted(mu for (e, mu), a in axial.items() if e == E and a["sigma"][0] < 0)
        if stab:
            ax.plot([min(stab), max(stab)] if len(stab) > 1 else stab * 2, [_ROW[E] + 0.38] * 2,
                    color="tab:green", lw=4, alpha=0.6, solid_capstyle="round",
                    label="axial spinning stable, σ<0 (b)" if E == FIELDS[0] else None)
    log_x(ax)
    ax.set_ylim(-0.45, len(FIELDS) + 0.25)
    ax.set_yticks(range(len(FIELDS)), [f"{E:g}" for E in FIELDS])
    ax.set_ylabel(r"$\bar E$")
    ax.set_xlabel(r"$\bar\mu$")
    ax.set_title(r"end state of 3D runs from a generic perturbation (filled) and of the planar runs "
                 r"(open), $\alpha$ = 0.3", fontsize=9)
    ax.legend(fontsize=6.5, ncol=3, loc="upper left", bbox_to_anchor=(0.0, 1.0), framealpha=0.85)

    # (b) rates of method (b)
    ax = ax_b
    panel_label(ax, "b")
    for E in FIELDS:
        c = _COLORS[E]
        g = sig_grid[E]
        ax.plot([m for m, _ in g], [s["odd"][0] for _, s in g], "-", color=c, lw=1.2,
                label=rf"stationary, $\bar E$={E:g}")
        ax.plot([m for m, _ in g], [s["even"][0] for _, s in g], ":", color="k", lw=0.6)
        ax_pts = [(mu, a["sigma"][0]) for (e, mu), a in axial.items() if e == E]
        if ax_pts:
            ax.plot(*zip(*ax_pts, strict=True), "*", color=c, ms=9, ls="none",
                    label="axial spinning" if E == FIELDS[0] else None)
        fl = [(mu, rate) for e, mu, _T, _m, rate in BEATING_FLOQUET if e == E]
        if fl:
            ax.plot(*zip(*fl, strict=True), "^", color=c, mfc="none", ms=7, ls="none",
                    label="beating, out of plane" if E == FIELDS[1] else None)
    for e, mu, _T, _m, rate in SPINNING_FLOQUET:
        ax.plot([mu], [rate], "D", color=_COLORS[e], mfc="none", ms=7, label="planar spinning, out of plane")
    ax.axhline(0.0, color="k", lw=0.6)
    log_x(ax)
    ax.set_xlabel(r"$\bar\mu$")
    ax.set_ylabel(r"leading $\sigma_r$ / Floquet exponent $\log|m|/T$")
    ax.set_title(f"3D stability (step map, N={n}; dotted: in-plane block)", fontsize=9)
    ax.legend(fontsize=6.5, loc="best")

    # (c) swimming speed of the selected state
    ax = ax_c
    panel_label(ax, "c")
    for E in FIELDS:
        c = _COLORS[E]
        mus = _mus(E, fast)
        u2 = [float(out2[E, m].get("swim_speed", math.nan)) for m in mus]
        ax.plot(mus, u2, "--o", color=c, mfc="none", ms=5, lw=0.9, label=rf"planar (Fig. 7b), $\bar E$={E:g}")
        for m in mus:
            row = out3[E, m]
            st = _style(_regime(row))
            u = float(row.get("swim_speed", math.nan))
            ax.plot([m], [u if math.isfinite(u) else 0.0], ls="none", marker=st["marker"], color=c,
                    ms=9 if st is REGIME3D_STYLE["axial-spinning"] else 6)
    ax.plot([], [], "*", color="0.3", ls="none", label="3D, selected state (symbol: regime)")
    log_x(ax)
    ax.set_xlabel(r"$\bar\mu$")
    ax.set_ylabel(r"swimming speed $\mathcal{U}$")
    u_ax = [float(r.get("swim_speed", math.nan)) for r in out3.values() if _regime(r) == "axial-spinning"]
    u_ax = [u for u in u_ax if math.isfinite(u)]
    bound = f"≤ {max(u_ax):.1g} " if u_ax else ""
    ax.set_title(r"axial spinning does not swim ($\mathcal{U}$ → 0; " + bound
                 + "at the decision, the decaying approach)", fontsize=9)
    ax.legend(fontsize=6.5, loc="best")
    u15 = [float(out3[1.5, m].get("swim_speed", math.nan)) for m in _mus(1.5, fast)
           if _regime(out3[1.5, m]) == "axial-spinning"]

    # (d), (e) one transient run
    ts_nm = _numerics(fast, "single")
    tp = Point.from_values({"E": TRANSIENT["E"], "mu": TRANSIENT["mu"], "alpha": ALPHA, **ts_nm,
                            "theta0": START["theta0"], "eps_P": START["eps_P"], "motion": "3d",
                            "eps_P_out": START["eps_P_out"], "phi0": START["phi0"]})
    trow = ctx.rows([tp], keep_runs=True, desc="fig3d transient")[tp.key]
    ds = ctx.store.open_run(tp.key) if ctx.store.run_path(tp.key).exists() else None
    if ds is None:
        note_on(ax_e, f"run failed: {trow.get('message')}")
        ax_d.set_axis_off()
    else:
        from .run3d import _equal_3d, _vec

        t = np.asarray(ds["t"].values, float)
        om = _vec(ds, ("omega", "omega_y", "omega_z"))
        xp = _vec(ds, ("x_p", "y_p", "z_p"))
        ep = _vec(ds, ("e_p_x", "e_p_y", "e_p_z"))
        tshape = np.asarray(ds["t_shape"].values, float)
        idx = np.unique(np.linspace(0, tshape.size - 1, 9).round().astype(int))
        shapes = np.asarray(ds["r"].values[idx], float)
        cmap = plt.get_cmap("viridis")
        for k, i in enumerate(idx):
            col = cmap(k / max(1, idx.size - 1))
            r = shapes[k]
            ax_d.plot(r[:, 0], r[:, 1], r[:, 2], color=col, lw=1.6, label=f"t={tshape[i]:.4g}")
            j = int(np.argmin(np.abs(t - tshape[i])))
            ax_d.scatter(*xp[j], color=col, s=14)
        ax_d.plot(xp[:, 0], xp[:, 1], xp[:, 2], color="k", lw=0.5)
        _equal_3d(ax_d, shapes.reshape(-1, 3), pad=ALPHA)
        ax_d.quiver(0, 0, 0, 0, 0, 0.8, color="tab:red", lw=1.0, arrow_length_ratio=0.15)
        ax_d.set_xlabel("x")
        ax_d.set_ylabel("y")
        ax_d.set_zlabel("z")
        ax_d.legend(fontsize=5.5, loc="upper left")
        ax_d.set_title(rf"(d) filament and $x_p$ in 3D, $\bar E$={TRANSIENT['E']:g}, "
                       rf"$\bar\mu$={TRANSIENT['mu']:g} (red: E)", fontsize=9)
        ax = ax_e
        panel_label(ax, "e")
        # in-plane part: Ω along n, the principal axis of Ω(t) while the tilt of e_p is below 10° (the
        # growing planar beating rotates about the normal n of its plane: a standing wave)
        tilt = np.degrees(np.arccos(np.clip(ep[:, 2], -1.0, 1.0)))
        early = tilt < 10.0
        early = early if early.sum() >= 10 else np.ones_like(early)
        nrm = np.linalg.eigh(om[early].T @ om[early])[1][:, -1]
        om_in = np.abs(om @ nrm)
        om_out = np.linalg.norm(om - np.outer(om @ nrm, nrm), axis=1)
        ax.plot(t, np.linalg.norm(om, axis=1), color="k", lw=0.9, label=r"$|\Omega|$")
        ax.plot(t, om_in, color="tab:blue", lw=0.6, label=r"$|\Omega\cdot n|$ (n: beating plane normal)")
        ax.plot(t, om_out, color="tab:red", lw=0.6, label=r"$|\Omega - (\Omega\cdot n)n|$ (out of plane)")
        ax.set_yscale("log")
        ax.set_ylim(1e-6, 2.0)
        ax.set_xlabel(r"$\bar t$")
        ax.set_ylabel(r"$\bar\Omega$")
        ax2 = ax.twinx()
        ax2.plot(t, tilt, color="tab:green", lw=1.0)
        ax2.set_ylabel("tilt of $e_p$ from E (deg)", color="tab:green")
        ax2.set_ylim(0, 100)
        ax.legend(fontsize=6.5, loc="lower right")
        regime_t = trow.get("regime")
        lya = jc.get(f"lyapunov n={n} dt={dt:g} intervals={20 if fast else 400}",
                     lambda: _lyapunov(nm, 20 if fast else 400))
        ax.set_title(f"transient: ends {regime_t}; λ₁ (two nearby runs) {lya['early']:.3g} over t ≤ 50, "
                     f"{lya['settled']:.2g} over t > {0.6 * lya['t_end']:.0f}", fontsize=8)
        numbers.append(Number("3D", "largest Lyapunov exponent of the transient run, settled",
                              "— (§6: 'even chaos' expected)", fmt(lya["settled"], ".2g"),
                              f"Ē=1.5, μ̄=1000, N={n}; finite-time λ over t ≤ 50: {lya['early']:.3g} "
                              "(the rest state's σ_r)"))

    # ---- numbers -------------------------------------------------------------------------------------------
    past = {E: sorted({_regime(out3[E, m]) for m in _mus(E, fast) if m > _mu_c(E)})
            for E in FIELDS}
    numbers.append(Number("3D", "end state of 3D runs past the planar onset (Ē = 1.2, 1.5, 1.7)",
                          "— (open question, §6)", "; ".join(f"{E:g}: {', '.join(past[E])}" for E in FIELDS),
                          f"N={n}, t ≤ {nm['t_end']:g} (stop when decided), generic start (method a)"))
    for E in FIELDS:
        numbers.append(Number("3D", f"μ̄_cri1 at Ē={E:g}, 3D step map (double Hopf)", "—",
                              fmt(hopf[E], ".5g"), f"planar LSA {_mu_c(E):.5g}; N={n}"))
    a15 = [a for (e, _m), a in axial.items() if e == 1.5]
    if a15:
        numbers.append(Number("3D", "axial spin rate Ω·e_p at Ē=1.5 (fixed point)", "—",
                              fmt(a15[-1]["omega"], ".6g"),
                              f"κ√(Ē²−1) = {a15[-1]['lone_sphere']:.6g}; σ_r = {a15[-1]['sigma'][0]:.3g}"))
    if u15:
        numbers.append(Number("3D", "swimming speed of the selected state (Ē=1.5)", "planar 𝒰_opt ≈ 6×10⁻³",
                              fmt(max(u15), ".2g"), "axial spinning: no swimming (what is left is the "
                              "decaying approach when the run stops when decided)"))
    stops = [float(r.get("t_stopped", math.nan)) for r in out3.values()]
    stops = [x for x in stops if math.isfinite(x)]
    notes.append(f"runs stop when decided (stop='decided', t_end = {nm['t_end']:g}): {len(stops)} of "
                 f"{len(out3)} 3D runs stopped"
                 + (f", at t = {min(stops):.4g} … {max(stops):.4g}" if stops else ""))
    if fast:
        notes.append("fast version: most runs of t = 40 at N = 21 end before they are decided; the full "
                     "version runs up to t = 2000 at N = 31")
    notes.append("Floquet exponents and whirling range: stability/three_d.py at N = 31 "
                 "(docs/three_d.md, 'Stability in 3D'); the other stability results are computed here")
    path = finish(fig, out_dir, FIGURE_ID, fast=fast, notes=notes)
    return FigureOutput(FIGURE_ID, path, numbers, notes)
