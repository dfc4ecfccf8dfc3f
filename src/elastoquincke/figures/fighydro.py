r"""Beyond the paper: the paper's numbers with and without hydrodynamic interactions (issue 14;
``docs/hydrodynamics.md``).

The paper ignores the hydrodynamic interactions between the particle and the filament and along the
filament (§2). One figure, ``fighydro.png``, and the side-by-side table of the reproduce page's section
"Beyond the paper: hydrodynamic interactions" compare the paper's model (``hydrodynamics="local"``)
with the Rotne–Prager–Yamakawa interaction model (``hydrodynamics="rpy"``: the filament's own nonlocal
hydrodynamics and the two-way sphere–filament coupling) at Ē = 1.5, α = 0.3, both with the paper's
scheme (Appendix A) at Δt = 5e-3 and the same N:

(a) **Ē_cri^rod(α)**, the rigid-rod threshold of Appendix C: without interactions
    :func:`~elastoquincke.theory.rigid_rod.critical_field` (closed form), with them
    :func:`~elastoquincke.physics.hydro.rod_critical_field` (the blob model's force-free rotational
    resistance of the sphere + straight rod, 201 blobs: ``elastoquincke rigid-rod --hydrodynamics rpy``).
(b) **Ω amplitude against μ̄** (the bifurcation diagram of Fig. 6b) from runs that stop when decided
    (``stop="decided"``, t ≤ 2000), with μ̄_cri1 from the exact stability of each discretised model —
    :func:`elastoquincke.stability.linear.critical_mu1` (local) and
    :func:`elastoquincke.stability.interactions.critical_mu1` (rpy, the step map, Richardson in Δt), as
    ``elastoquincke critical --model exact [--hydrodynamics rpy] --n N`` — and μ̄_cri2 bracketed by a short
    bisection of runs (oscillating below, spinning above) seeded from the brackets of
    ``docs/hydrodynamics.md`` (:data:`CRI2_SEEDS`).
(c) **Swimming speed 𝒰(μ̄)** over the oscillating range (Fig. 7b) with (μ̄_opt, 𝒰_opt) from
    :func:`.fig7.optimum`.

Every run is a sweep point (:class:`~elastoquincke.sweep.Point`) of the figure cache, run by the
figure's :class:`~elastoquincke.sweep.SweepRunner` (in parallel with ``--workers``); a point's key hashes
every parameter, ``hydrodynamics`` included, so the two models never share a run. The stability and
rigid-rod results are cached in ``<cache>/fighydro/<mode>/stability.json``. Cost (full version, N = 101,
measured on one core): the interacting step 1.3 ms (5.1 ms at N = 201) against 0.016 ms for the local
compiled step; the rpy runs ≈ 800 s, the local runs ≈ 30 s, the two exact stabilities ≈ 40 s
(:data:`FULL_CPU_ESTIMATE_S`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from ..sweep import Point
from .cache import ALPHA, FigureOutput
from .cache import timed as _timed
from .fig3d import _JsonCache
from .fig7 import optimum
from .style import finish, fmt, new_figure, note_on, panel_label

__all__ = ["make", "HydroOutput", "FIGURE_ID", "MODELS", "FIELD", "ROD_ALPHAS", "ROD_BLOBS", "CRI2_SEEDS",
           "U_MUS", "AMPLITUDE_MUS", "SPIN_MU", "points", "numerics", "FULL_CPU_ESTIMATE_S"]

#: The name of this figure (``elastoquincke figure hydro``, ``fighydro.png``).
FIGURE_ID = "hydro"
#: The two models compared: the paper's local drag, and the RPY interactions.
MODELS = ("local", "rpy")
#: Ē of panels (b), (c) (α = 0.3, the paper's §3).
FIELD = 1.5
#: α of the Appendix C table, and the blobs of the rigid rod with interactions (the ``rigid-rod``
#: command's default; within 4e-4 of the Richardson value from 401, 801 blobs, docs/hydrodynamics.md).
ROD_ALPHAS = (0.1, 0.3, 0.5, 0.7, 0.9)
ROD_BLOBS = 201
#: μ̄_cri2 brackets the bisection starts from: the runs of docs/hydrodynamics.md at N = 101
#: (benchmarks/hydro_numbers.py ``cri2``; the same points, so the full version reproduces them).
CRI2_SEEDS = {"local": (1031.25, 1034.375), "rpy": (890.0, 905.0)}
#: At most this many bisection runs per model (the two seeds included), and the bracket width
#: (relative) at which it stops.
CRI2_MAX_RUNS = 4
CRI2_WIDTH = 0.02
#: The Ω amplitudes the paper quotes (Figs. 3, 5), and the spinning state (Fig. 3c).
AMPLITUDE_MUS = (635.0, 825.0)
SPIN_MU = 2000.0
#: μ̄ of the 𝒰 curve per model (full version), over each model's oscillating range (local N = 101:
#: μ̄_cri1 624, μ̄_cri2 ≈ 1033; rpy: 532, ≈ 897); the runs at AMPLITUDE_MUS and the lower μ̄_cri2 seed
#: add to it. The fast version has none beyond those.
U_MUS = {"local": (650.0, 700.0, 750.0, 800.0, 850.0, 900.0, 950.0, 1000.0),
         "rpy": (600.0, 665.0, 700.0, 750.0)}
#: CPU seconds of the full version estimated from the measured runs of docs/hydrodynamics.md
#: (docs/figures/hydro_fig7b.jsonl, one core): rpy 803 (600: 102, 635: 91, 665: 98, 700: 100, 750: 84,
#: 825: 95, 890: 158, 905: 61, 2000: 14), local 27, exact stabilities 37 + 0.3, rigid rods < 1, the
#: store's files ≈ 1 s per run.
FULL_CPU_ESTIMATE_S = 890.0

_FULL = dict(n=101, dt=5e-3, t_end=2000.0, save_every=0.1, shape_every=10.0, scheme="paper", stop="decided")
_FAST = dict(n=21, dt=5e-3, t_end=10.0, save_every=0.1, shape_every=10.0, scheme="paper", stop="decided")
_COLORS = {"local": "tab:blue", "rpy": "tab:red"}
_LABELS = {"local": "without interactions (paper)", "rpy": "with RPY interactions"}


@dataclasses.dataclass
class HydroOutput(FigureOutput):
    """:class:`~.cache.FigureOutput` with the side-by-side table of the reproduce page (rows of
    ``quantity``, ``local``, ``rpy``, ``note``, as text) and the numbers behind it (``values``)."""

    table: list[dict[str, str]] = dataclasses.field(default_factory=list)
    values: dict[str, Any] = dataclasses.field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        out = super().to_dict()
        out.update(table=[dict(r) for r in self.table], values=dict(self.values))
        return out


def numerics(fast: bool) -> dict[str, Any]:
    """The numerics of every run (both models): the paper's scheme at Δt = 5e-3, stop when decided."""
    return dict(_FAST if fast else _FULL)


def _point(model: str, mu: float, nm: dict) -> Point:
    return Point.from_values({"E": FIELD, "mu": mu, "alpha": ALPHA, **nm, "hydrodynamics": model})


def points(fast: bool) -> dict[tuple[str, float], Point]:
    """The runs every version makes, ``{(model, μ̄): Point}`` (the bisection may add up to
    ``CRI2_MAX_RUNS − 2`` per model)."""
    nm = numerics(fast)
    out = {}
    for model in MODELS:
        mus = set(AMPLITUDE_MUS) | {SPIN_MU} | set(CRI2_SEEDS[model]) | (set() if fast else set(U_MUS[model]))
        for mu in sorted(mus):
            out[model, mu] = _point(model, mu, nm)
    return out


def _regime(row: dict) -> str:
    if row.get("status") != "completed":
        return "failed"
    return str(row.get("regime") or "undecided")


def _cri2(ctx, model: str, rows: dict, nm: dict) -> tuple[tuple[float, float] | None, int, str]:
    """(bracket or None, runs used, how): a bisection from the seeds, oscillating below, spinning above;
    a seed on the wrong side moves the bracket by 2 × ``CRI2_WIDTH``. ``rows``: (model, μ̄) → row, the
    runs made so far (added to)."""
    lo, hi = CRI2_SEEDS[model]
    used = {lo, hi}

    def row(mu):
        if (model, mu) not in rows:
            used.add(mu)
            p = _point(model, mu, nm)
            rows[model, mu] = ctx.rows([p], desc=f"fighydro {model} mu_cri2")[p.key]
        return rows[model, mu]

    while True:
        r_lo, r_hi = _regime(row(lo)), _regime(row(hi))
        if r_lo == "oscillating" and r_hi == "spinning":
            if (hi - lo) / lo <= CRI2_WIDTH or len(used) >= CRI2_MAX_RUNS:
                return (lo, hi), len(used), f"bisection, {len(used)} runs"
            mid = float(f"{0.5 * (lo + hi):.6g}")
            if _regime(row(mid)) == "oscillating":
                lo = mid
            elif _regime(rows[model, mid]) == "spinning":
                hi = mid
            else:
                return None, len(used), f"μ̄ = {mid:g} is {_regime(rows[model, mid])}"
            continue
        if len(used) >= CRI2_MAX_RUNS:
            return None, len(used), f"not bracketed in {len(used)} runs ({lo:g}: {r_lo}, {hi:g}: {r_hi})"
        if r_lo == "spinning":
            lo, hi = float(f"{lo * (1 - 2 * CRI2_WIDTH):.6g}"), lo
        elif r_hi == "oscillating":
            lo, hi = hi, float(f"{hi * (1 + 2 * CRI2_WIDTH):.6g}")
        else:
            return None, len(used), f"{lo:g}: {r_lo}, {hi:g}: {r_hi} (runs too short to decide)"


def _critical(model: str, n: int, dt: float) -> dict:
    """μ̄_cri1 at Ē = 1.5, α = 0.3 by the exact stability of the discretised model on ``n`` points."""
    if model == "local":
        from ..stability.linear import critical_mu1

        mu = critical_mu1(FIELD, ALPHA, n)
        return {"mu_cri1": mu, "method": "exact stability of the discretised model (stability.linear)"}
    from ..stability.interactions import critical_mu1

    info: dict = {}
    mu = critical_mu1(FIELD, ALPHA, n, dt, info=info)
    return {"mu_cri1": mu, "mu_sim_dt": info.get("mu_sim_dt", math.nan), "sigma_i": info.get("sigma_i"),
            "method": "step map of the interacting stepper, Richardson in Δt (stability.interactions)"}


def _rods(alphas) -> dict:
    from ..physics.hydro import rod_critical_field
    from ..theory.rigid_rod import critical_field

    return {"local": [critical_field(a) for a in alphas],
            "rpy": [rod_critical_field(a, 0.01, ROD_BLOBS) for a in alphas]}


def _pct(new: float, old: float) -> str:
    """"; −14.8 %": the change from ``old`` to ``new`` (empty if either is missing)."""
    if not (math.isfinite(new) and math.isfinite(old) and old):
        return ""
    return f"; {100.0 * (new / old - 1.0):+.1f} %".replace("-", "−")


def _num(x: Any) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def _amp_cell(row: dict, n: int, *, spinning: bool = False) -> str:
    """A cell of the Ω rows: the amplitude (or |Ω|) of the decided state, with N and where it stopped."""
    reg = _regime(row)
    t_stop = _num(row.get("t_stopped"))
    t = fmt(t_stop if math.isfinite(t_stop) else row.get("t_reached"), ".4g")
    if reg == ("spinning" if spinning else "oscillating"):
        return f"{fmt(row.get('omega_amplitude'), '.3g')} (N = {n}, t = {t})"
    if reg == "undecided":
        g = _num(row.get("growth_rate"))
        if math.isfinite(g) and g > 0:
            return f"not saturated: still growing at t = {t} (σ_r ≈ {g:.2g}; N = {n})"
        return f"undecided at t = {t} (N = {n})"
    if reg == "failed":
        return f"run failed: {row.get('message', '')} (N = {n})"
    return f"{reg} (N = {n}, t = {t})"


@_timed
def make(out_dir, ctx) -> HydroOutput:
    """Regenerate the figure into ``out_dir/fighydro.png`` (and the page's side-by-side table)."""
    fast = ctx.fast
    nm = numerics(fast)
    n, dt = nm["n"], nm["dt"]
    jc = _JsonCache(ctx.cache / "fighydro" / ctx.mode / "stability.json")
    notes: list[str] = []

    # ---- runs: every fixed point of both models in one batch (in parallel), then the bisections ---------
    pts = points(fast)
    got = ctx.rows(list(pts.values()), desc="fighydro runs")
    rows = {k: got[p.key] for k, p in pts.items()}
    cri2 = {m: _cri2(ctx, m, rows, nm) for m in MODELS}

    # ---- stability and the rigid rod (cached) -------------------------------------------------------------
    crit = {m: jc.get(f"mu_cri1 {m} E={FIELD:g} alpha={ALPHA:g} n={n} dt={dt:g}",
                      lambda m=m: _critical(m, n, dt)) for m in MODELS}
    rods = jc.get(f"rods alphas={','.join(f'{a:g}' for a in ROD_ALPHAS)} blobs={ROD_BLOBS}",
                  lambda: _rods(ROD_ALPHAS))
    curve_a = [round(0.1 + 0.05 * k, 2) for k in range(19)]
    rod_curve = jc.get(f"rods alphas=0.1:1.0:0.05 blobs={ROD_BLOBS}", lambda: _rods(curve_a))

    def model_rows(m):
        return {mu: r for (mm, mu), r in sorted(rows.items()) if mm == m}

    osc = {m: [(mu, _num(r.get("swim_speed"))) for mu, r in model_rows(m).items()
               if _regime(r) == "oscillating" and math.isfinite(_num(r.get("swim_speed")))]
           for m in MODELS}
    opt = {m: optimum([u[0] for u in osc[m]], [u[1] for u in osc[m]]) for m in MODELS}

    fig, axes = new_figure(1, 3, size=(15.0, 4.9))
    # (a) rigid-rod threshold
    ax = axes[0, 0]
    panel_label(ax, "a")
    for m in MODELS:
        ax.plot(curve_a, rod_curve[m], "-", color=_COLORS[m], lw=1.0)
        ax.plot(ROD_ALPHAS, rods[m], "o", color=_COLORS[m], ms=5, label=_LABELS[m])
    from .reproduce import appendix_c_numbers

    paper = [float(x.paper) for x in appendix_c_numbers()]
    ax.plot(ROD_ALPHAS, paper, "x", color="k", ms=7, label="Appendix C (paper)")
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    ax.set_yscale("log")
    ax.set_yticks([1.0, 1.5, 2.0, 3.0, 4.0, 5.0])
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xlim(0.0, 1.02)
    ax.set_xlabel(r"$\alpha$")
    ax.set_ylabel(r"$\bar E_{cri}^{rod}$")
    ax.set_title(f"rigid rod: closed form (App. C) vs RPY blobs ({ROD_BLOBS})", fontsize=9)
    ax.legend(fontsize=7)
    # (b) bifurcation diagram
    ax = axes[0, 1]
    panel_label(ax, "b")
    for m in MODELS:
        c = _COLORS[m]
        for mu, r in model_rows(m).items():
            reg = _regime(r)
            amp = _num(r.get("omega_amplitude"))
            if reg == "oscillating":
                ax.plot([mu], [amp], "^", color=c, ms=6)
            elif reg == "spinning":
                ax.plot([mu], [abs(amp)], "D", color=c, ms=5)
            elif reg == "stationary":
                ax.plot([mu], [0.0], "o", color=c, mfc="none", ms=5)
            else:
                ax.plot([mu], [0.0], "x", color=c, ms=6)
        mc = float(crit[m]["mu_cri1"])
        if math.isfinite(mc):
            ax.axvline(mc, color=c, lw=1.0, ls="--")
            ax.text(mc, 0.02, rf" $\bar\mu_{{cri1}}$={mc:.4g}", transform=ax.get_xaxis_transform(), color=c,
                    fontsize=7, va="bottom", rotation=90)
        br = cri2[m][0]
        if br:
            ax.axvspan(*br, color=c, alpha=0.25, lw=0)
            ax.text(br[1], 0.98, rf"$\bar\mu_{{cri2}}$∈({br[0]:.5g}, {br[1]:.5g}) ",
                    transform=ax.get_xaxis_transform(), color=c, fontsize=7, va="top", rotation=90)
        ax.plot([], [], "-", color=c, label=_LABELS[m])
    for mk, lab in (("^", "undulating: amplitude"), ("D", "spinning: |Ω|"),
                    ("x", "undecided at t_end")):
        ax.plot([], [], mk, color="0.4", ls="none", label=lab)
    ax.set_xlabel(r"$\bar\mu$")
    ax.set_ylabel(r"$\bar\Omega^{mag}$")
    ax.set_title(rf"$\bar E$={FIELD:g}, $\alpha$={ALPHA:g}, N={n}, $\Delta t$={dt:g}", fontsize=9)
    ax.set_ylim(bottom=-0.03)
    ax.legend(fontsize=6.5, loc="center right")
    # (c) swimming speed
    ax = axes[0, 2]
    panel_label(ax, "c")
    for m in MODELS:
        if osc[m]:
            ax.plot(*zip(*osc[m], strict=True), "o-", color=_COLORS[m], ms=4, lw=0.8, label=_LABELS[m])
        if math.isfinite(opt[m][0]):
            ax.plot([opt[m][0]], [opt[m][1]], "*", color=_COLORS[m], ms=12, mec="k", mew=0.5,
                    label=rf"$\bar\mu_{{opt}}$={opt[m][0]:.4g}, $\mathcal{{U}}_{{opt}}$={opt[m][1]:.3g}")
    if not (osc["local"] or osc["rpy"]):
        note_on(ax, "no undulating run (fast version: runs too short)")
    else:
        ax.legend(fontsize=7)
    ax.set_xlabel(r"$\bar\mu$")
    ax.set_ylabel(r"$\mathcal{U}$")
    ax.set_title("swimming speed over the oscillating range (Fig. 7b)", fontsize=9)

    # ---- the side-by-side table ----------------------------------------------------------------------------
    table = []
    for a, lo_, hi_ in zip(ROD_ALPHAS, rods["local"], rods["rpy"], strict=True):
        table.append({"quantity": f"Ē_cri^rod at α = {a:g} (Appendix C)", "local": f"{lo_:.4f}",
                      "rpy": f"{hi_:.4f} ({ROD_BLOBS} blobs{_pct(hi_, lo_)})",
                      "note": f"rigid rod: closed form of Appendix C / RPY blobs' force-free rotational "
                              f"resistance of sphere + straight rod, {ROD_BLOBS} blobs (rigid-rod "
                              "--hydrodynamics rpy; within 4e-4 of the value converged in the blobs, "
                              "docs/hydrodynamics.md)"})
    c_l, c_r = float(crit["local"]["mu_cri1"]), float(crit["rpy"]["mu_cri1"])
    table.append({"quantity": "μ̄_cri1 (Hopf onset)", "local": f"{fmt(c_l, '.6g')} (N = {n})",
                  "rpy": f"{fmt(c_r, '.6g')} (N = {n}{_pct(c_r, c_l)})",
                  "note": "exact linear stability of each discretised model (critical --model exact): local "
                          "DAE spectrum / step map of the interacting stepper extrapolated to Δt → 0 "
                          f"(its onset at Δt = {dt:g}: {fmt(crit['rpy'].get('mu_sim_dt'), '.6g')})"})

    def br_cell(m):
        br, k, how = cri2[m]
        pct = _pct(mid[m], mid["local"]) if m == "rpy" else ""
        return (f"({br[0]:.7g}, {br[1]:.7g}) (N = {n}{pct})" if br else f"not bracketed (N = {n}): {how}"), k

    mid = {m: (0.5 * sum(cri2[m][0]) if cri2[m][0] else math.nan) for m in MODELS}
    (b_l, k_l), (b_r, k_r) = br_cell("local"), br_cell("rpy")
    table.append({"quantity": "μ̄_cri2 (end of the oscillating range)", "local": b_l, "rpy": b_r,
                  "note": "runs, oscillating below / spinning above: bisection seeded from "
                          f"docs/hydrodynamics.md ({k_l} local, {k_r} rpy runs; stop when decided, "
                          f"t ≤ {nm['t_end']:g})"})
    run_how = f"; paper scheme, Δt = {dt:g}, stop when decided, t ≤ {nm['t_end']:g}"
    for mu in AMPLITUDE_MUS:
        table.append({"quantity": f"Ω amplitude at μ̄ = {mu:g}",
                      "local": _amp_cell(rows["local", mu], n), "rpy": _amp_cell(rows["rpy", mu], n),
                      "note": "periodic state of a run from the paper's initial condition "
                              f"(analysis.summarize){run_how}"})
    table.append({"quantity": f"|Ω| at μ̄ = {SPIN_MU:g} (steady spinning)",
                  "local": _amp_cell(rows["local", SPIN_MU], n, spinning=True),
                  "rpy": _amp_cell(rows["rpy", SPIN_MU], n, spinning=True),
                  "note": f"converged spinning of a run (analysis.summarize){run_how}"})
    ratio = (f"; 𝒰_opt ratio {opt['rpy'][1] / opt['local'][1]:.2f}"
             if all(math.isfinite(opt[m][1]) for m in MODELS) else "")
    table.append({"quantity": "(μ̄_opt, 𝒰_opt) of Fig. 7b",
                  "local": f"({fmt(opt['local'][0], '.4g')}, {fmt(opt['local'][1], '.3g')}) (N = {n})",
                  "rpy": f"({fmt(opt['rpy'][0], '.4g')}, {fmt(opt['rpy'][1], '.3g')}) (N = {n}{ratio})",
                  "note": f"figures.fig7.optimum over the oscillating runs ({len(osc['local'])} local, "
                          f"{len(osc['rpy'])} rpy): parabola in log μ̄ through the largest 𝒰 and its "
                          "neighbours"})

    wall = {m: sum(_num(r.get("wall_time_s")) for (mm, _), r in rows.items()
                   if mm == m and math.isfinite(_num(r.get("wall_time_s"))))
            for m in MODELS}
    count = {m: sum(1 for k in rows if k[0] == m) for m in MODELS}
    notes.append(f"runs: {count['local']} local, {count['rpy']} rpy (N = {n}, Δt = {dt:g}, stop when "
                 f"decided, t ≤ {nm['t_end']:g}); their run time {wall['local']:.0f} s local, "
                 f"{wall['rpy']:.0f} s rpy (when first computed)")
    if fast:
        notes.append(f"fast version: N = {n}, runs of t = {nm['t_end']:g} — undecided, so no amplitudes, "
                     f"brackets or swimming speeds; the full version runs N = {_FULL['n']} up to "
                     f"t = {_FULL['t_end']:g}")
    values = {"n": n, "dt": dt, "rod_alphas": list(ROD_ALPHAS), "rod": rods, "mu_cri1": crit,
              "mu_cri2": {m: list(cri2[m][0]) if cri2[m][0] else None for m in MODELS},
              "optimum": {m: list(opt[m]) for m in MODELS},
              "runs": {m: {f"{mu:.10g}": {k: r.get(k) for k in ("regime", "omega_amplitude", "omega_mean",
                                                            "swim_speed", "t_stopped", "key")}
                           for mu, r in model_rows(m).items()} for m in MODELS}}
    path = finish(fig, out_dir, FIGURE_ID, fast=fast, notes=notes)
    return HydroOutput(FIGURE_ID, path, [], notes, table=table, values=values)
