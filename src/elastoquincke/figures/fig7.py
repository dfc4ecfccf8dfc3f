"""Fig. 7: swimming. (a) Trajectory of the particle centre for μ̄ = 635, Ē = 1.5 with the displacement
𝒟 over whole periods that defines 𝒰 = 𝒟/(T̄₂ − T̄₁) (dashed arrow); (b) 𝒰 against μ̄ in
(μ̄_cri1, μ̄_cri2) at Ē = 1.5 with the optimum (μ̄_opt, 𝒰_opt); (c) μ̄_opt and 𝒰_opt against Ē."""

from __future__ import annotations

import math

import numpy as np

from ..analysis import periodic_state
from ..sweep import Point
from .cache import ALPHA, FigureOutput, lsa_critical_mu, mu_grid_around
from .cache import timed as _timed
from .captions import Number
from .fig6 import thresholds_for
from .style import finish, fmt, new_figure, note_on, panel_label

__all__ = ["make", "optimum", "FIELDS"]

#: Ē of panel (c) in the full version (the fast version uses the three fields of Fig. 6).
FIELDS = (1.2, 1.3, 1.4, 1.5, 1.55, 1.6, 1.65, 1.7)
#: Extra μ̄ of panel (b) (full version), to resolve the optimum near 825.
FINE_MUS = tuple(float(v) for v in np.arange(650.0, 1601.0, 25.0))
#: μ̄ grid of panel (c) per field, in units of the LSA μ̄_cri1.
C_FACTORS = tuple(np.round(np.linspace(1.05, 3.0, 14), 3))


def optimum(mu, U) -> tuple[float, float]:
    """(μ̄_opt, 𝒰_opt): the largest 𝒰, refined by the parabola through it and its neighbours (in
    log μ̄) when it is an interior point."""
    mu = np.asarray(mu, dtype=float)
    U = np.asarray(U, dtype=float)
    ok = np.isfinite(mu) & np.isfinite(U)
    mu, U = mu[ok], U[ok]
    if mu.size == 0:
        return math.nan, math.nan
    o = np.argsort(mu)
    mu, U = mu[o], U[o]
    i = int(np.argmax(U))
    if 0 < i < mu.size - 1:
        x = np.log(mu[i - 1 : i + 2])
        y = U[i - 1 : i + 2]
        a, b, c = np.polyfit(x, y, 2)
        if a < 0:
            xv = -b / (2 * a)
            if x[0] <= xv <= x[2]:
                return float(math.exp(xv)), float(c - b * b / (4 * a))
    return float(mu[i]), float(U[i])


def _oscillating(rows):
    return [
        r
        for r in rows
        if r.get("regime") == "oscillating" and math.isfinite(float(r.get("swim_speed", math.nan)))
    ]


def _rows_for_field(ctx, E: float, extra_mus=()):  # noqa: N803
    res = thresholds_for(ctx, E) if E in (1.2, 1.5, 1.7) else None
    rows = list(res.rows) if res is not None else []
    mus = list(extra_mus)
    if not ctx.fast and res is None:
        mus += mu_grid_around(lsa_critical_mu(E, ALPHA), C_FACTORS, np.arange(300.0, 3001.0, 150.0))
    if mus:
        # 𝒰 over the last 5 periods of a converged cycle: each run ends once its regime is decided
        num = {**ctx.numerics("sweep"), "stop": "decided"}
        pts = [Point.from_values({"E": E, "mu": m, "alpha": ALPHA, **num}) for m in mus]
        got = ctx.rows(pts, desc=f"fig7 E={E:g}")
        rows += [got[p.key] for p in pts]
    uniq = {r["mu"]: r for r in rows}
    return [uniq[m] for m in sorted(uniq)], res


#: Values of ``make(..., hydrodynamics=...)`` (``figure 7 --hydrodynamics``)
HYDRODYNAMICS = ("local", "rpy")
#: With interactions every run uses the interacting stepper, which exists for the paper's scheme only
#: (:mod:`elastoquincke.numerics.hydro_stepper`); its Δt is then at most the paper's 5e-3
#: (β_p·Δt ≤ 0.5, the scheme's stability limit)
INTERACTING_MAX_DT = 5e-3


class _Interacting:
    """A figure context whose runs carry ``hydrodynamics`` (the paper scheme, Δt ≤ 5e-3) and whose
    sweep folders are separate (``<mode>-<hydrodynamics>``); points are keyed by every parameter,
    so no run is ever shared with the local model's."""

    def __init__(self, ctx, hydrodynamics: str):
        self._ctx = ctx
        self.hydrodynamics = hydrodynamics
        self.mode = f"{ctx.mode}-{hydrodynamics}"

    def __getattr__(self, name):
        return getattr(self._ctx, name)

    def numerics(self, kind: str) -> dict:
        d = dict(self._ctx.numerics(kind))
        d.update(hydrodynamics=self.hydrodynamics, scheme="paper",
                 dt=min(float(d.get("dt") or INTERACTING_MAX_DT), INTERACTING_MAX_DT))
        return d

    def single(self, mu: float, E: float = 1.5, alpha: float = ALPHA, **extra):  # noqa: N803
        num = self.numerics("single")
        model = {k: num[k] for k in ("hydrodynamics", "scheme", "dt")}
        return self._ctx.single(mu, E=E, alpha=alpha, **model, **extra)


def make(out_dir, *, hydrodynamics: str = "local", **kw) -> FigureOutput:
    """Regenerate Fig. 7 into ``out_dir/fig7.png``; with ``hydrodynamics="rpy"`` every run has the
    hydrodynamic interactions (paper scheme, Δt ≤ 5e-3, :class:`_Interacting`) and the figure is
    ``out_dir/fig7-rpy.png``. ``kw``: those of :func:`.cache.timed` (fast, cache_dir, runner, …)."""
    if hydrodynamics not in HYDRODYNAMICS:
        from ..errors import ParameterError

        raise ParameterError(f"hydrodynamics (Fig. 7) must be one of {', '.join(HYDRODYNAMICS)}, "
                             f"got {hydrodynamics!r}")
    if hydrodynamics == "local":
        return _make_local(out_dir, **kw)
    return _timed(lambda out, ctx: _draw(out, _Interacting(ctx, hydrodynamics)))(out_dir, **kw)


@_timed
def _make_local(out_dir, ctx) -> FigureOutput:
    return _draw(out_dir, ctx)


def _draw(out_dir, ctx) -> FigureOutput:
    fig, axes = new_figure(1, 3, size=(14.0, 4.6))
    numbers, notes = [], []
    hydro = getattr(ctx, "hydrodynamics", "local")
    label = 7 if hydro == "local" else f"7-{hydro}"
    if hydro != "local":
        notes.append(f"with hydrodynamic interactions (hydrodynamics={hydro!r}): the paper scheme, "
                     f"dt <= {INTERACTING_MAX_DT:g}")
    # (a) trajectory and the displacement over whole periods
    ax = axes[0, 0]
    panel_label(ax, "a")
    ds, row = ctx.single(635.0, E=1.5, alpha=ALPHA)
    if ds is None:
        note_on(ax, f"run failed: {row['message']}")
    else:
        t, y, z = ds["t"].values, ds["y_p"].values, ds["z_p"].values
        ax.plot(y, z, color="k", lw=0.5)
        ps = periodic_state(t, ds["omega"].values)
        if ps.converged and ps.phase_times.size >= 2:
            T1, T2 = float(ps.phase_times[0]), float(ps.phase_times[-1])
            p1 = (np.interp(T1, t, y), np.interp(T1, t, z))
            p2 = (np.interp(T2, t, y), np.interp(T2, t, z))
            ax.annotate(
                "", xy=p2, xytext=p1, arrowprops=dict(arrowstyle="->", ls="--", color="tab:red", lw=1.2)
            )
            D = math.hypot(p2[0] - p1[0], p2[1] - p1[1])
            ax.set_title(
                rf"$\bar\mu$=635: $\mathcal{{U}} = \bar{{\mathcal{{D}}}}/(\bar T_2-\bar T_1)$ = "
                rf"{D / (T2 - T1):.3g}",
                fontsize=9,
            )
        else:
            ax.set_title(r"$\bar\mu$=635 (no periodic state: no $\mathcal{U}$)", fontsize=9)
            notes.append("(a): no converged periodic state in the mu=635 run")
        ax.set_xlabel(r"$\bar y_p$")
        ax.set_ylabel(r"$\bar z_p$")
        ax.set_aspect("equal", adjustable="datalim")
    # (b) U versus mu at E = 1.5
    ax = axes[0, 1]
    panel_label(ax, "b")
    rows15, res15 = _rows_for_field(ctx, 1.5, () if ctx.fast else FINE_MUS)
    osc = _oscillating(rows15)
    mu_opt, U_opt = optimum([r["mu"] for r in osc], [r["swim_speed"] for r in osc])
    if osc:
        ax.plot([r["mu"] for r in osc], [r["swim_speed"] for r in osc], "o-", color="tab:blue", ms=4, lw=0.8)
        if math.isfinite(mu_opt):
            ax.plot(
                [mu_opt],
                [U_opt],
                "*",
                color="tab:red",
                ms=12,
                label=rf"$\bar\mu_{{opt}}$={mu_opt:.4g}, "
                rf"$\mathcal{{U}}_{{opt}}$={U_opt:.3g}",
            )
            ax.legend(fontsize=7)
    else:
        note_on(ax, "no undulating run at E=1.5 (fast version: runs too short)")
    for th, color in ((res15.cri1, "tab:green"), (res15.cri2, "tab:purple")):
        if th.bracket:
            ax.axvline(th.value, color=color, lw=0.8, ls=":")
    ax.set_xlabel(r"$\bar\mu$")
    ax.set_ylabel(r"$\mathcal{U}$")
    ax.set_title(r"$\bar E$ = 1.5", fontsize=9)
    numbers.append(
        Number("7b", "𝒰_opt at Ē=1.5", "≈ 6×10⁻³", fmt(U_opt, ".3g"), f"{len(osc)} undulating runs")
    )
    numbers.append(Number("7b", "μ̄_opt at Ē=1.5", "≈ 825", fmt(mu_opt, ".4g")))
    # (c) mu_opt and U_opt versus E
    ax = axes[0, 2]
    panel_label(ax, "c")
    fields = (1.2, 1.5, 1.7) if ctx.fast else FIELDS
    Es, mus_opt, Us_opt = [], [], []
    for E in fields:
        rows, _ = _rows_for_field(ctx, E)
        o = _oscillating(rows)
        m, u = optimum([r["mu"] for r in o], [r["swim_speed"] for r in o])
        Es.append(E)
        mus_opt.append(m)
        Us_opt.append(u)
    Es, mus_opt, Us_opt = map(np.array, (Es, mus_opt, Us_opt))
    ok = np.isfinite(mus_opt)
    if ok.any():
        ax.plot(Es[ok], mus_opt[ok], "s-", color="tab:blue", ms=5, label=r"$\bar\mu_{opt}$")
        ax2 = ax.twinx()
        ax2.plot(Es[ok], Us_opt[ok], "o--", color="tab:red", ms=5, label=r"$\mathcal{U}_{opt}$")
        ax2.set_ylabel(r"$\mathcal{U}_{opt}$", color="tab:red")
        ax.legend(fontsize=7, loc="upper left")
        ax2.legend(fontsize=7, loc="upper right")
        E_best = float(Es[ok][int(np.nanargmax(Us_opt[ok]))])
    else:
        note_on(ax, "no undulating runs: no optimum")
        E_best = math.nan
    ax.set_xlabel(r"$\bar E$")
    ax.set_ylabel(r"$\bar\mu_{opt}$", color="tab:blue")
    numbers.append(
        Number(
            "7c",
            "Ē of the largest 𝒰_opt",
            "≈ 1.55–1.6",
            fmt(E_best, ".3g"),
            "fields: " + ", ".join(f"{e:g}" for e in fields),
        )
    )
    path = finish(fig, out_dir, label, fast=ctx.fast, notes=notes)
    return FigureOutput(label, path, numbers, notes)
