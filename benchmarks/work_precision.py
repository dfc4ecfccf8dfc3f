"""Work–precision of the time schemes: error of the linear growth rate and period against CPU time.

Problem: Ē = 1.5, α = 0.3, μ̄ = 635 (just above μ̄_cri1: the stationary state is unstable and Ω grows
in an oscillatory way, paper §3 and Fig. 4a), N = 201, ε_P = 1e-3, run to t = 420.

Measurement (the paper's Fig. 4a inset): Ω sampled every 0.04 (every step for larger Δt); local
peaks of |Ω| (parabola-refined,
:func:`elastoquincke.analysis.signals.local_peaks`) with 50 <= t <= 400; σ_r = slope of the
least-squares line log|Ω^lpk| = a + σ_r t; the period = twice the slope of the least-squares line of
the peak times against their index (successive |Ω| peaks alternate in sign, half a period apart).
The window is fixed, so every run is measured the same way.

Reference (converged in Δt at N = 201, same measurement), recorded below in ``REFERENCE``: Richardson
extrapolation of BDF2 at Δt = 0.01 and 5e-3, (4 X(Δt/2) − X(Δt)) / 3, which agrees with the
first-order Richardson extrapolation of the paper's scheme at Δt = 1.25e-3 and 6.25e-4,
2 X(Δt/2) − X(Δt), to the digits given in ``REFERENCE_CHECK`` (``--reference`` recomputes both).

Schemes: ``paper`` (Appendix A: backward Euler, lagged tension; stable only for β_p·Δt ≲ 0.5, i.e.
Δt ≲ 5e-3), ``paper+R`` (two paper runs at Δt and Δt/2 combined by Richardson extrapolation, cost of
both), ``bdf2`` (second order, tension and penalty implicit), ``bdf2-adaptive`` (the same with error
estimate and step-size control; its rows are labelled by rtol, first step 5e-3, samples every
SAMPLE, which is also its largest step).

``--limit-cycle``: the μ̄ = 825 limit cycle instead (t_end = 500, default ``save_every``): Ω's
amplitude and period from :func:`elastoquincke.analysis.summarize`, against the Richardson extrapolation
(second order) of bdf2 at Δt = 0.01 and 5e-3 computed in the same invocation (also printed).
After each table: per error target, the cheapest run of each scheme that meets it and which scheme
is cheapest there.

Run: ``python benchmarks/work_precision.py`` (5–10 minutes on one core; ``--quick`` about 1 minute)
— prints the table, writes ``work_precision.png`` (``--png PATH``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from pathlib import Path

import numpy as np

from elastoquincke import Numerics, Params
from elastoquincke.numerics.registry import make_stepper

PARAMS = Params(E=1.5, mu=635.0, alpha=0.3)
N = 201
EPS_P = 1e-3
T_END = 420.0
WINDOW = (50.0, 400.0)
#: Ω is sampled every SAMPLE (or every step when Δt is larger): near a peak successive samples then
#: differ by ~ω²|Ω|SAMPLE²/2 ≈ 3e-8, far above the ~1e-9 round-off noise of Ω at N = 201, which with
#: samples at every step of Δt = 5e-3 makes spurious double peaks
SAMPLE = 0.04

#: converged values (Δt → 0 at N = 201) — see the module docstring; produced by ``--reference``:
#: BDF2 at Δt = 0.01 / 5e-3: σ_r 0.00469319 / 0.00469506, period 18.719893 / 18.719022, Richardson
#: (second order) 0.00469568 and 18.718732 (rounded below)
REFERENCE = {"growth_rate": 0.00469568, "period": 18.71873}
#: the paper scheme's own Richardson limit (first order; Δt = 1.25e-3 / 6.25e-4: σ_r 0.00462521 /
#: 0.00466044, period 18.718668 / 18.718710), as a check of REFERENCE: agreement to 2e-6 relative
REFERENCE_CHECK = {"growth_rate": 0.00469567, "period": 18.71875}

PAPER_DTS = (5e-3, 2.5e-3, 1.25e-3, 6.25e-4)
BDF2_DTS = (0.16, 0.08, 0.04, 0.03, 0.025, 0.02, 0.01)
ADAPTIVE_RTOLS = (3e-6, 1e-6, 5e-7, 2e-7)
QUICK = {"paper": (5e-3, 2.5e-3), "bdf2": (0.08, 0.04, 0.02), "bdf2-adaptive": (3e-6, 1e-6)}
TARGET = 0.01
#: error targets of the "where is each scheme cheapest" table (relative)
TARGETS = (0.01, 0.005, 0.002, 0.001)
#: the μ̄ = 825 limit cycle (``--limit-cycle``)
LC_PARAMS = Params(E=1.5, mu=825.0, alpha=0.3)
LC_T_END = 500.0
LC_BDF2_DTS = (0.04, 0.025, 0.02, 0.01, 0.005)


def _peaks(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    try:
        from elastoquincke.analysis.signals import local_peaks

        pk = local_peaks(t, x, kind="abs")
        return pk.t, pk.value
    except ImportError:  # analysis layer absent: the same parabola refinement, written out
        a = np.abs(x)
        i = np.nonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:]))[0] + 1
        y0, y1, y2 = x[i - 1], x[i], x[i + 1]
        d = y0 - 2 * y1 + y2
        u = np.where(d != 0, 0.5 * (y0 - y2) / d, 0.0)
        h = t[1] - t[0]
        return t[i] + u * h, y1 - 0.25 * (y0 - y2) * u


def measure(t: np.ndarray, omega: np.ndarray) -> dict[str, float]:
    """σ_r and the period from the local peaks of |Ω| in WINDOW (module docstring)."""
    tp, vp = _peaks(t, omega)
    sel = (tp >= WINDOW[0]) & (tp <= WINDOW[1])
    tp, vp = tp[sel], vp[sel]
    if tp.size < 4:
        return {"growth_rate": math.nan, "period": math.nan, "n_peaks": int(tp.size)}
    rate = np.polyfit(tp, np.log(np.abs(vp)), 1)[0]
    half = np.polyfit(np.arange(tp.size), tp, 1)[0]
    return {"growth_rate": float(rate), "period": float(2.0 * half), "n_peaks": int(tp.size)}


def run_adaptive(rtol: float, dt: float = 5e-3) -> dict:
    """``bdf2-adaptive`` at ``rtol``: one stepper call per sample (every SAMPLE)."""
    nm = Numerics(n=N, dt=dt, t_end=T_END, eps_P=EPS_P, scheme="bdf2-adaptive", rtol=rtol,
                  save_every=SAMPLE)
    s = make_stepper(PARAMS, nm)
    st = s.initial_state()
    m = nm.n_steps // nm.save_stride
    om = np.empty(m + 1)
    om[0] = st.omega
    c0, w0 = time.process_time(), time.perf_counter()
    for i in range(1, m + 1):
        st = s.step(st)
        om[i] = st.omega
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    acc, rej = s.step_counts(st)
    res = {"scheme": "bdf2-adaptive", "dt": rtol, "steps": acc + rej, "rejected": rej, "cpu_s": cpu,
           "wall_s": wall, "finite": bool(np.all(np.isfinite(om)))}
    res.update(measure(np.arange(om.size) * (nm.save_stride * dt), om))
    return res


def run(scheme: str, dt: float) -> dict:
    if scheme == "bdf2-adaptive":
        return run_adaptive(dt)
    nm = Numerics(n=N, dt=dt, t_end=T_END, eps_P=EPS_P, scheme=scheme)
    s = make_stepper(PARAMS, nm)
    st = s.initial_state()
    s.step(s.step(st))  # compile (or load from numba's cache) outside the timing
    m = nm.n_steps
    stride = max(1, int(round(SAMPLE / dt)))
    om = np.empty(m // stride + 1)
    om[0] = st.omega
    c0, w0 = time.process_time(), time.perf_counter()
    for i in range(1, m + 1):
        st = s.step(st)
        if i % stride == 0:
            om[i // stride] = st.omega
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    res = {"scheme": scheme, "dt": dt, "steps": m, "cpu_s": cpu, "wall_s": wall,
           "finite": bool(np.all(np.isfinite(om)))}
    res.update(measure(np.arange(om.size) * (stride * dt), om))
    return res


def richardson(a: dict, b: dict, order: int) -> dict:
    """Combine runs at Δt (a) and Δt/2 (b): X = (2^p X(Δt/2) − X(Δt)) / (2^p − 1), cost of both."""
    f = 2.0**order
    out = {"scheme": f"{a['scheme']}+R", "dt": a["dt"], "steps": a["steps"] + b["steps"],
           "cpu_s": a["cpu_s"] + b["cpu_s"], "wall_s": a["wall_s"] + b["wall_s"], "finite": True}
    for k in ("growth_rate", "period"):
        out[k] = (f * b[k] - a[k]) / (f - 1.0)
    out["n_peaks"] = b["n_peaks"]
    return out


def errors(r: dict, ref: dict) -> dict:
    return {k: abs(r[k] / ref[k] - 1.0) for k in ("growth_rate", "period")}


def reference() -> None:
    b1, b2 = run("bdf2", 0.01), run("bdf2", 0.005)
    p1, p2 = run("paper", 1.25e-3), run("paper", 6.25e-4)
    rb, rp = richardson(b1, b2, 2), richardson(p1, p2, 1)
    for label, r in (("bdf2 dt=0.01", b1), ("bdf2 dt=0.005", b2), ("paper dt=1.25e-3", p1),
                     ("paper dt=6.25e-4", p2), ("bdf2 Richardson", rb), ("paper Richardson", rp)):
        print(f"{label:20s} growth_rate {r['growth_rate']:.8f} period {r['period']:.6f}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer runs (about a minute)")
    ap.add_argument("--reference", action="store_true", help="recompute the reference values and exit")
    ap.add_argument("--png", default="work_precision.png", help="figure file (default: %(default)s)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--limit-cycle", action="store_true",
                    help="the μ̄ = 825 limit cycle (amplitude, period) instead of the μ̄ = 635 growth")
    args = ap.parse_args(argv)
    if args.reference:
        reference()
        return
    if args.limit_cycle:
        limit_cycle(args.quick, args.json)
        return
    dts = QUICK if args.quick else {"paper": PAPER_DTS, "bdf2": BDF2_DTS, "bdf2-adaptive": ADAPTIVE_RTOLS}
    la0 = os.getloadavg()
    runs = {sch: [run(sch, dt) for dt in dts[sch]] for sch in ("paper", "bdf2", "bdf2-adaptive")}
    pr = runs["paper"]
    runs["paper+R"] = [richardson(pr[i], pr[i + 1], 1) for i in range(len(pr) - 1)]
    la1 = os.getloadavg()
    rows = []
    for sch in ("paper", "paper+R", "bdf2", "bdf2-adaptive"):
        for r in runs[sch]:
            r.update({f"err_{k}": v for k, v in errors(r, REFERENCE).items()})
            rows.append(r)
    if args.json:
        print(json.dumps(rows))
    print(f"# work-precision, Ē=1.5 μ̄=635 α=0.3 N={N} ε_P={EPS_P:g}, fit window {WINDOW}")
    print(f"# reference σ_r = {REFERENCE['growth_rate']:.8f}, period = {REFERENCE['period']:.5f} "
          "(Richardson in Δt; module docstring)")
    print(f"# load average {la0[0]:.2f} before, {la1[0]:.2f} after, on {os.cpu_count()} cores; "
          "times are CPU time of this process (wall in parentheses)")
    print("| scheme | Δt (adaptive: rtol) | steps | CPU s (wall) | σ_r | σ_r error | period | period error |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['scheme']} | {r['dt']:g} | {r['steps']} | {r['cpu_s']:.1f} ({r['wall_s']:.1f}) | "
              f"{r['growth_rate']:.6f} | {100 * r['err_growth_rate']:.3f} % | {r['period']:.4f} | "
              f"{100 * r['err_period']:.4f} % |")
    # cost of 1 % on σ_r: bdf2 — cheapest run that meets it; paper — first-order extrapolation in Δt
    # from its finest run (error ∝ Δt, cost ∝ 1/Δt)
    ok = [r for r in runs["bdf2"] if r["err_growth_rate"] <= TARGET]
    fine = min(runs["paper"], key=lambda r: r["dt"])
    paper_cost = fine["cpu_s"] * fine["err_growth_rate"] / TARGET
    paper_dt = fine["dt"] * TARGET / fine["err_growth_rate"]
    if ok:
        best = min(ok, key=lambda r: r["cpu_s"])
        print(f"# 1 % on σ_r: bdf2 at Δt = {best['dt']:g} ({best['cpu_s']:.1f} s CPU); paper needs "
              f"Δt ≈ {paper_dt:.2g} (≈ {paper_cost:.0f} s CPU, extrapolated): "
              f"{paper_cost / best['cpu_s']:.0f}× more CPU time")
    cheapest_table(runs, ("growth_rate", "period"))
    _plot(runs, Path(args.png))
    print(f"# figure: {args.png}")


def cheapest_table(runs: dict, keys: tuple[str, ...]) -> None:
    """Per error target on each quantity: the cheapest run of each scheme that meets it (all the
    keys at once), and the cheapest scheme."""
    print(f"# cheapest run meeting the target on {' and '.join(keys)} (CPU s; Δt or rtol):")
    print("| target | " + " | ".join(runs) + " | cheapest |")
    print("|---" * (len(runs) + 2) + "|")
    for tgt in TARGETS:
        cells, best = [], None
        for sch, rs in runs.items():
            ok = [r for r in rs if all(r.get("err_" + k, math.inf) <= tgt for k in keys)]
            if not ok:
                cells.append("—")
                continue
            r = min(ok, key=lambda r: r["cpu_s"])
            cells.append(f"{r['cpu_s']:.2f} ({r['dt']:g})")
            if best is None or r["cpu_s"] < best[1]:
                best = (sch, r["cpu_s"])
        print(f"| {100 * tgt:g} % | " + " | ".join(cells) + f" | {best[0] if best else '—'} |")


def run_limit_cycle(scheme: str, x: float) -> dict:
    """The μ̄ = 825 run (in memory, default sampling) and its amplitude and period."""
    from elastoquincke import simulate
    from elastoquincke.analysis import summarize

    if scheme == "bdf2-adaptive":
        nm = Numerics(n=N, t_end=LC_T_END, scheme=scheme, rtol=x)
    else:
        nm = Numerics(n=N, dt=x, t_end=LC_T_END, scheme=scheme)
    make_stepper(LC_PARAMS, nm.replace(t_end=1.0))  # compile (or load the cache) outside the timing
    c0, w0 = time.process_time(), time.perf_counter()
    res = simulate(LC_PARAMS, nm)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    sm = summarize(res.dataset)
    out = {"scheme": scheme, "dt": x, "cpu_s": cpu, "wall_s": wall, "regime": sm["regime"],
           "amplitude": float(sm["omega_amplitude"]), "period": float(sm["period"])}
    if scheme == "bdf2-adaptive":
        n = nm.n
        out["steps"] = int(res.state.history[4 * n + 13] + res.state.history[4 * n + 14])
    else:
        out["steps"] = nm.n_steps
    return out


def limit_cycle(quick: bool, as_json: bool) -> None:
    la0 = os.getloadavg()
    ref_runs = [run_limit_cycle("bdf2", dt) for dt in (0.01, 0.005)]
    ref = {k: (4.0 * ref_runs[1][k] - ref_runs[0][k]) / 3.0 for k in ("amplitude", "period")}
    runs = {"bdf2": [r for r in ref_runs]}
    runs["bdf2"] += [run_limit_cycle("bdf2", dt) for dt in LC_BDF2_DTS if dt not in (0.01, 0.005)
                     and not (quick and dt < 0.02)]
    runs["bdf2-adaptive"] = [run_limit_cycle("bdf2-adaptive", rt)
                             for rt in (QUICK["bdf2-adaptive"] if quick else ADAPTIVE_RTOLS)]
    la1 = os.getloadavg()
    print(f"# limit cycle, Ē=1.5 μ̄=825 α=0.3 N={N}, t_end={LC_T_END:g}; reference (bdf2 Richardson "
          f"0.01/0.005): amplitude {ref['amplitude']:.7f}, period {ref['period']:.5f}")
    print(f"# load average {la0[0]:.2f} before, {la1[0]:.2f} after; CPU time of this process")
    print("| scheme | Δt (adaptive: rtol) | steps | CPU s (wall) | regime | amplitude | error | period "
          "| error |")
    print("|---|---|---|---|---|---|---|---|---|")
    for sch, rs in runs.items():
        for r in rs:
            for k in ("amplitude", "period"):
                r["err_" + k] = abs(r[k] / ref[k] - 1.0)
            print(f"| {sch} | {r['dt']:g} | {r['steps']} | {r['cpu_s']:.1f} ({r['wall_s']:.1f}) | "
                  f"{r['regime']} | {r['amplitude']:.6f} | {100 * r['err_amplitude']:.3f} % | "
                  f"{r['period']:.4f} | {100 * r['err_period']:.3f} % |")
    if as_json:
        print(json.dumps(runs))
    cheapest_table(runs, ("amplitude", "period"))


def _plot(runs: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    style = {"paper": ("o-", "C0"), "paper+R": ("s--", "C2"), "bdf2": ("^-", "C3"),
             "bdf2-adaptive": ("D-", "C1")}
    for ax, key, label in ((axes[0], "growth_rate", "growth rate σ_r"), (axes[1], "period", "period")):
        for sch, rs in runs.items():
            x = [r["cpu_s"] for r in rs]
            y = [max(r["err_" + key], 1e-9) for r in rs]
            ax.loglog(x, y, style[sch][0], color=style[sch][1], label=sch)
            for r, xi, yi in zip(rs, x, y):
                ax.annotate(f"{r['dt']:g}", (xi, yi), fontsize=7, xytext=(3, 3), textcoords="offset points")
        if key == "growth_rate":
            ax.axhline(TARGET, color="grey", lw=0.8, ls=":")
        ax.set_xlabel("CPU time of the run (s)")
        ax.set_ylabel(f"relative error of the {label}")
        ax.set_title(f"{label}: Ē=1.5, μ̄=635, α=0.3, N={N}")
        ax.legend()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
