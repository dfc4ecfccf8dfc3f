"""Thresholds from sweeps: μ̄_cri1 (Hopf onset) and μ̄_cri2 (oscillation → steady spinning), Fig. 6;
and μ̆_cri2 of the two-rod minimal model (§5.3) by bisection (:func:`find_mu_cri2`).

Method
------
1. A sweep over μ̄ at fixed (Ē, α) (:func:`elastoquincke.sweep.run_sweep`) classifies every point
   (``stationary``, ``oscillating``, ``spinning`` or ``undecided``; :func:`elastoquincke.analysis.summarize`).
2. Each point is put on one side of each threshold:

   * μ̄_cri1 — *below*: stationary; *above*: oscillating or spinning. An ``undecided`` run (near the
     onset the linear growth or decay is slow, so a finite run often ends undecided) is placed by the
     sign of its fitted growth rate σ_r when that is clear (|σ_r| > 2 standard errors);
   * μ̄_cri2 — *below*: stationary or oscillating; *above*: spinning; undecided runs are not placed.

   Failed runs are never placed. The first pair of neighbouring placed points with *below* then
   *above* (in increasing μ̄) is the bracket.
3. Each bracket is refined with runs: ``per_round`` equally spaced interior points per round (1:
   bisection; with k workers the bracket shrinks k+1-fold per round), for ``rounds`` rounds or until
   it is narrower than ``mu_tol``. Refinement stops early, with a note, when none of the new points
   can be placed (e.g. they are all undecided: run longer). The value reported is the midpoint of the
   final bracket, and the bracket itself.
4. The supercritical Hopf bifurcation makes (Ω^mag)² grow linearly in μ̄ − μ̄_cri1 just above it
   (Fig. 6d–f): :func:`amplitude_fit` fits (Ω^mag)² = a (μ̄ − μ̄_c) by least squares to the
   oscillating points in (μ̄_cri1, (1 + fit_span) μ̄_cri1] (``fit_points`` extra runs are made there
   when too few exist), giving an extrapolated μ̄_cri1 with its standard error and the fit's R².

:func:`critical_mu_growth` finds μ̄_cri1 from the sign change of the simulated growth rate alone
(Figs. 13–14: the paper's bisection on σ_r), with linear interpolation of σ_r in the final bracket.
Every run is a sweep point, so all of this is cached and restartable like a sweep.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._files import atomic_write_text as _atomic_write_text
from ._json import json_safe as _json_safe
from .minimal import regime_at
from .params import ParameterError, Params, _check, _number
from .sweep import (
    Point,
    Store,
    SweepRunner,
    canonical,
    default_cache_dir,
    run_points,
    run_sweep,
)
from .theory.minimal_lsa import spinning_fold, spinning_state

__all__ = [
    "Threshold",
    "AmplitudeFit",
    "ThresholdResult",
    "side_cri1",
    "side_cri2",
    "side_growth",
    "find_bracket",
    "amplitude_fit",
    "locate_thresholds",
    "critical_mu_growth",
    "refine_brackets",
    "Cri2Result",
    "find_mu_cri2",
]

Side = Callable[[Mapping[str, Any]], "str | None"]


def _f(row: Mapping[str, Any], key: str) -> float:
    try:
        v = float(row.get(key, math.nan))
    except (TypeError, ValueError):
        return math.nan
    return v


def _clear_growth(row: Mapping[str, Any]) -> str | None:
    gr, se = _f(row, "growth_rate"), _f(row, "growth_rate_stderr")
    if not math.isfinite(gr) or gr == 0.0:
        return None
    if math.isfinite(se) and abs(gr) <= 2.0 * se:
        return None
    return "below" if gr < 0 else "above"


def side_cri1(row: Mapping[str, Any]) -> str | None:
    """Side of μ̄_cri1: stationary → below; oscillating, spinning → above; undecided → sign of σ_r."""
    if row.get("status") != "completed":
        return None
    reg = row.get("regime")
    if reg == "stationary":
        return "below"
    if reg in ("oscillating", "spinning"):
        return "above"
    return _clear_growth(row)


def side_cri2(row: Mapping[str, Any]) -> str | None:
    """Side of μ̄_cri2: stationary, oscillating → below; spinning → above; undecided → unknown."""
    if row.get("status") != "completed":
        return None
    reg = row.get("regime")
    if reg in ("stationary", "oscillating"):
        return "below"
    if reg == "spinning":
        return "above"
    return None


def side_growth(row: Mapping[str, Any]) -> str | None:
    """Side of σ_r = 0 from the fitted growth rate of the linear phase alone."""
    if row.get("status") != "completed":
        return None
    return _clear_growth(row)


def find_bracket(rows: Sequence[Mapping[str, Any]], axis: str, side: Side):
    """The first neighbouring pair (in increasing ``axis``) of placed rows going below → above.

    Returns ``(lo_row, hi_row, note)``; ``lo_row``/``hi_row`` are ``None`` when there is no such pair
    (``note`` says whether every placed point is below, above, or none could be placed).
    """
    placed = sorted(((_f(r, axis), r, side(r)) for r in rows), key=lambda x: x[0])
    placed = [(x, r, s) for x, r, s in placed if s is not None and math.isfinite(x)]
    if not placed:
        return None, None, "no point could be placed (all undecided or failed: run longer)"
    for (_x0, r0, s0), (_x1, r1, s1) in zip(placed[:-1], placed[1:]):
        if s0 == "below" and s1 == "above":
            return r0, r1, ""
    sides = {s for _x, _r, s in placed}
    if sides == {"above"}:
        return None, None, f"every placed point is above: the threshold is below {axis}={placed[0][0]:g}"
    if sides == {"below"}:
        return None, None, f"every placed point is below: the threshold is above {axis}={placed[-1][0]:g}"
    return None, None, "no below-to-above pair (the placed points are out of order)"


@dataclasses.dataclass
class Threshold:
    """A threshold located between runs: ``value`` (midpoint or interpolation), ``bracket``
    ``(lo, hi)``, the regimes at its ends and notes."""

    name: str
    value: float = math.nan
    bracket: tuple[float, float] | None = None
    below: str = ""
    above: str = ""
    note: str = ""
    rounds: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {
            self.name: self.value,
            f"{self.name}_bracket": list(self.bracket) if self.bracket else None,
            f"{self.name}_regimes": [self.below, self.above] if self.bracket else None,
            f"{self.name}_note": self.note,
            f"{self.name}_rounds": self.rounds,
        }


@dataclasses.dataclass
class AmplitudeFit:
    """(Ω^mag)² = slope·μ̄ + intercept near μ̄_cri1; ``mu_c`` = −intercept/slope ± ``mu_c_stderr``."""

    slope: float
    intercept: float
    r2: float
    mu_c: float
    mu_c_stderr: float
    mu: list[float]
    amplitude: list[float]

    @property
    def n_points(self) -> int:
        return len(self.mu)

    def to_dict(self, prefix: str = "mu_cri1") -> dict[str, Any]:
        return {
            f"{prefix}_extrapolated": self.mu_c,
            f"{prefix}_extrapolated_stderr": self.mu_c_stderr,
            f"{prefix}_fit_slope": self.slope,
            f"{prefix}_fit_intercept": self.intercept,
            f"{prefix}_fit_r2": self.r2,
            f"{prefix}_fit_points": self.n_points,
            f"{prefix}_fit_mu": self.mu,
            f"{prefix}_fit_omega_amplitude": self.amplitude,
        }


def amplitude_fit(
    rows: Sequence[Mapping[str, Any]],
    lo: float,
    hi: float = math.inf,
    *,
    max_points: int | None = None,
    axis: str = "mu",
) -> AmplitudeFit | None:
    """Least-squares line through (μ̄, (Ω^mag)²) of the oscillating rows with lo < μ̄ <= hi.

    Uses the ``max_points`` closest to ``lo`` when given. ``None`` with fewer than two points. The
    standard error of μ̄_c = −b/a follows from the covariance of (a, b) (delta method).
    """
    pts = sorted(
        (_f(r, axis), _f(r, "omega_amplitude"))
        for r in rows
        if r.get("regime") == "oscillating" and r.get("status") == "completed"
    )
    pts = [(x, a) for x, a in pts if math.isfinite(x) and math.isfinite(a) and lo < x <= hi]
    if max_points:
        pts = pts[:max_points]
    if len(pts) < 2:
        return None
    x = np.array([p[0] for p in pts])
    y = np.array([p[1] for p in pts]) ** 2
    A = np.vstack([x, np.ones_like(x)]).T
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    a, b = float(coef[0]), float(coef[1])
    res = y - A @ coef
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(res**2)) / ss_tot if ss_tot > 0 else math.nan
    mu_c = -b / a if a != 0 else math.nan
    se = math.nan
    if x.size > 2 and a != 0:
        s2 = float(np.sum(res**2)) / (x.size - 2)
        cov = s2 * np.linalg.inv(A.T @ A)
        g = np.array([b / a**2, -1.0 / a])  # gradient of -b/a with respect to (a, b)
        se = float(math.sqrt(max(0.0, g @ cov @ g)))
    return AmplitudeFit(a, b, r2, float(mu_c), se, [float(v) for v in x], [float(p[1]) for p in pts])


@dataclasses.dataclass
class _Job:
    th: Threshold
    side: Side
    lo_row: Mapping[str, Any] | None
    hi_row: Mapping[str, Any] | None
    done: bool = False


def _ends(job: _Job, axis: str) -> tuple[float, float]:
    return _f(job.lo_row, axis), _f(job.hi_row, axis)


def refine_brackets(
    jobs: Sequence[_Job],
    rows: dict[float, Mapping[str, Any]],
    make_point: Callable[[float], Point],
    run: Callable[[list[Point]], dict[float, Mapping[str, Any]]],
    *,
    rounds: int,
    per_round: int,
    tol: float,
    axis: str = "mu",
) -> None:
    """Shrink every job's bracket in place (see the module docstring); ``rows`` maps the axis value
    to its row and receives the new runs."""
    per_round = max(1, int(per_round))
    for _ in range(max(0, int(rounds))):
        active = [
            j
            for j in jobs
            if not j.done and j.lo_row is not None and _ends(j, axis)[1] - _ends(j, axis)[0] > tol
        ]
        if not active:
            return
        new: dict[float, Point] = {}
        for j in active:
            lo, hi = _ends(j, axis)
            for v in np.linspace(lo, hi, per_round + 2)[1:-1]:
                v = canonical(axis, v)
                if v not in rows and v not in new:
                    new[v] = make_point(v)
        if new:
            rows.update(run(list(new.values())))
        for j in active:
            lo, hi = _ends(j, axis)
            inside = [r for v, r in rows.items() if lo <= v <= hi]
            lo_row, hi_row, _note = find_bracket(inside, axis, j.side)
            if lo_row is None or (_f(lo_row, axis), _f(hi_row, axis)) == (lo, hi):
                j.done = True
                j.th.note = (
                    "refinement stopped: the runs inside the bracket could not be placed "
                    "(undecided or failed: run longer)"
                )
                continue
            j.lo_row, j.hi_row = lo_row, hi_row
            j.th.rounds += 1


def _finish(job: _Job, axis: str, interpolate_growth: bool = False) -> Threshold:
    th = job.th
    if job.lo_row is None:
        return th
    lo, hi = _ends(job, axis)
    th.bracket = (lo, hi)
    th.below = str(job.lo_row.get("regime", ""))
    th.above = str(job.hi_row.get("regime", ""))
    th.value = 0.5 * (lo + hi)
    if interpolate_growth:
        g0, g1 = _f(job.lo_row, "growth_rate"), _f(job.hi_row, "growth_rate")
        if math.isfinite(g0) and math.isfinite(g1) and g1 != g0:
            th.value = float(lo + (hi - lo) * (-g0) / (g1 - g0))
    return th


@dataclasses.dataclass
class ThresholdResult:
    """μ̄_cri1, μ̄_cri2 and the amplitude fit at one (Ē, α), with every row used."""

    base: dict[str, Any]
    cri1: Threshold
    cri2: Threshold
    fit: AmplitudeFit | None
    rows: list[dict[str, Any]]
    out: Path | None = None

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"E": self.base.get("E"), "alpha": self.base.get("alpha")}
        d.update(self.cri1.to_dict())
        d.update(self.cri2.to_dict())
        if self.fit is not None:
            d.update(self.fit.to_dict("mu_cri1"))
        else:
            d.update({"mu_cri1_extrapolated": math.nan, "mu_cri1_fit_r2": math.nan, "mu_cri1_fit_points": 0})
        d["runs"] = len(self.rows)
        d["out"] = str(self.out) if self.out else None
        return d

    def table(self):
        import pandas as pd

        return pd.DataFrame(sorted(self.rows, key=lambda r: _f(r, "mu")))


def _run_fn(store: Store, runner: SweepRunner, progress: bool, desc: str):
    def run(points: list[Point]) -> dict[float, Mapping[str, Any]]:
        got = run_points(points, store, runner=runner, progress=progress, desc=desc)
        return {canonical("mu", p.params.mu): got[p.key] for p in points}

    return run


def _default_out(kind: str, base: Mapping[str, Any]) -> Path:
    text = json.dumps({k: base[k] for k in sorted(base)}, sort_keys=True, default=str)
    h = hashlib.sha256(text.encode()).hexdigest()[:8]
    return default_cache_dir() / kind / f"E{base.get('E'):g}_alpha{base.get('alpha'):g}_{h}"


def locate_thresholds(
    mus: Sequence[float],
    *,
    base: Mapping[str, Any],
    out: str | Path | None = None,
    store: str | Path | None = None,
    runner: SweepRunner | None = None,
    workers: int | None = None,
    scheduler: Any = None,
    rounds: int = 4,
    per_round: int | None = None,
    mu_tol: float = 1.0,
    fit_points: int = 4,
    fit_span: float = 0.2,
    progress: bool = False,
) -> ThresholdResult:
    """μ̄_cri1 and μ̄_cri2 at the fixed values ``base`` (``E``, ``alpha``, numerics …) from a sweep
    over ``mus`` refined between regimes (module docstring). Writes ``out/thresholds.json`` and
    ``out/thresholds_points.csv``; ``out`` defaults to a directory under the cache."""
    base = {k: v for k, v in dict(base).items() if v is not None}
    for k in ("E", "alpha"):
        if k not in base:
            raise ParameterError(f"locate_thresholds needs base[{k!r}]")
    if mu_tol <= 0:
        raise ParameterError(f"mu_tol must be > 0, got {mu_tol:g}")
    out = Path(out) if out is not None else _default_out("thresholds", base)
    own = runner is None
    runner = runner or SweepRunner(workers, scheduler=scheduler)
    try:
        st = Store(store if store is not None else out)
        if per_round is None:
            per_round = runner.workers if runner.kind == "pool" else (4 if runner.kind == "dask" else 1)
        sw = run_sweep(
            {"mu": list(mus)},
            out,
            base=base,
            store=st.root,
            runner=runner,
            progress=progress,
            desc=f"thresholds E={base['E']:g} grid",
        )
        rows: dict[float, Mapping[str, Any]] = {
            canonical("mu", r["mu"]): r for r in sw.table.to_dict("records") if r["status"] != "pending"
        }
        make = lambda m: Point.from_values({**base, "mu": m})  # noqa: E731
        run = _run_fn(st, runner, progress, f"thresholds E={base['E']:g} refine")
        jobs = []
        for name, side in (("mu_cri1", side_cri1), ("mu_cri2", side_cri2)):
            lo_row, hi_row, note = find_bracket(list(rows.values()), "mu", side)
            jobs.append(_Job(Threshold(name, note=note), side, lo_row, hi_row))
        refine_brackets(jobs, rows, make, run, rounds=rounds, per_round=per_round, tol=mu_tol)
        cri1, cri2 = (_finish(j, "mu") for j in jobs)
        fit = None
        if cri1.bracket is not None:
            lo = cri1.bracket[1] - 1e-9
            hi = (1.0 + fit_span) * cri1.bracket[1]
            if cri2.bracket is not None:
                hi = min(hi, cri2.bracket[0])
            have = [v for v, r in rows.items() if lo < v <= hi and r.get("regime") == "oscillating"]
            if fit_points > 0 and len(have) < fit_points and hi > lo:
                extra = [canonical("mu", v) for v in np.linspace(cri1.bracket[1], hi, fit_points + 1)[1:]]
                extra = [v for v in extra if v not in rows]
                if extra:
                    rows.update(run([make(v) for v in extra]))
            fit = amplitude_fit(list(rows.values()), lo, hi)
        res = ThresholdResult(base, cri1, cri2, fit, [dict(r) for r in rows.values()], out)
        out.mkdir(parents=True, exist_ok=True)
        _atomic_write_text(out / "thresholds.json", json.dumps(_json_safe(res.to_dict()), indent=1))
        res.table().to_csv(out / "thresholds_points.csv", index=False, float_format="%.10g")
        return res
    finally:
        if own:
            runner.close()


def critical_mu_growth(
    mus: Sequence[float],
    *,
    base: Mapping[str, Any],
    store: str | Path,
    runner: SweepRunner | None = None,
    rounds: int = 4,
    per_round: int = 1,
    mu_tol: float = 1.0,
    progress: bool = False,
) -> tuple[Threshold, list[dict[str, Any]]]:
    """μ̄_cri1 where the simulated growth rate σ_r changes sign (Figs. 13–14).

    Runs ``mus`` (at ``base``), brackets the first negative → positive change of σ_r, refines it
    (``rounds`` × ``per_round`` runs) and interpolates σ_r linearly in the final bracket. Returns the
    :class:`Threshold` (``name="mu_cri1"``) and every row used.
    """
    own = runner is None
    runner = runner or SweepRunner(1)
    try:
        st = Store(store)
        make = lambda m: Point.from_values({**base, "mu": m})  # noqa: E731
        run = _run_fn(st, runner, progress, f"growth E={base.get('E', 0):g} alpha={base.get('alpha', 0):g}")
        rows = dict(run([make(canonical("mu", m)) for m in mus]))
        lo_row, hi_row, note = find_bracket(list(rows.values()), "mu", side_growth)
        job = _Job(Threshold("mu_cri1", note=note), side_growth, lo_row, hi_row)
        refine_brackets([job], rows, make, run, rounds=rounds, per_round=per_round, tol=mu_tol)
        return _finish(job, "mu", interpolate_growth=True), [dict(r) for r in rows.values()]
    finally:
        if own:
            runner.close()


# --------------------------------------------------------------------------------------------------
# the minimal model (§5.3): μ̆_cri2 by bisection over simulations
# --------------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Cri2Result:
    """μ̆_cri2 bracket ``(lo, hi)``: ``lo`` ends in ``below`` and ``hi`` in ``above``."""

    lo: float
    hi: float
    below: str
    above: str
    initial: str
    t_end: float
    evaluations: int

    @property
    def mu_cri2(self) -> float:
        return 0.5 * (self.lo + self.hi)

    def to_dict(self) -> dict[str, Any]:
        return {
            "mu_cri2": self.mu_cri2,
            "mu_cri2_bracket": [self.lo, self.hi],
            "below": self.below,
            "above": self.above,
            "initial": self.initial,
            "t_end": self.t_end,
            "evaluations": self.evaluations,
        }


def find_mu_cri2(
    E: float,
    alpha: float,
    *,
    lo: float = 3500.0,
    hi: float = 5000.0,
    tol: float = 1.0,
    t_end: float = 6000.0,
    initial: str = "paper",
    progress=None,
    sim_kwargs: Mapping[str, Any] | None = None,
    **kw,
) -> Cri2Result:
    """Bisection for μ̆_cri2, where the wiggling limit cycle gives way to steady spinning.

    ``lo`` must end oscillating and ``hi`` spinning (checked). With ``initial="paper"`` this is the
    paper's μ̆_cri2 (≈ 4300; we find 4394.02); with ``initial="spinning"`` each run starts on the
    stable spinning state of its μ̆ (below the fold, where there is none, on the fold's state with the
    dipole rescaled by η̄) and the bisection instead finds where steady spinning stops persisting —
    the lower end of the hysteresis loop, by simulation, to compare with the fold μ̆_sn of
    :func:`elastoquincke.theory.minimal_lsa.spinning_fold` (docs/minimal.md).
    ``sim_kwargs`` go to :func:`~elastoquincke.minimal.simulate_minimal` (e.g. ``eps_P``, ``rtol``);
    ``**kw`` to Params. Each run is classified by :func:`elastoquincke.minimal.classify_minimal` (the
    shared classifier of :mod:`elastoquincke.analysis`); ``progress(mu, regime)`` is called after each.
    """
    sk = dict(sim_kwargs or {})
    for name, v in (("lo", lo), ("hi", hi), ("tol", tol), ("t_end", t_end)):
        _check(name, _number(name, v, "bisection setting"), "bisection setting", gt=0)
    if hi <= lo:
        raise ParameterError(f"hi ({hi:g}) must be > lo ({lo:g})")
    mk = lambda m: Params(E=E, mu=m, alpha=alpha, **kw)  # noqa: E731
    if initial == "spinning":

        fold = spinning_fold(E, alpha, **kw)
        if fold is None:
            raise ParameterError("no spinning state exists for these parameters")
        fold_eta = Params(E=E, mu=fold.mu, alpha=alpha, **kw).eta

        def run(m):
            p = mk(m)
            st = spinning_state(p)
            if st is not None:
                init: Any = "spinning"
            else:  # below the fold: start from the fold's spinning state, dipole rescaled by η̄
                b = fold.body_state(0.0)
                sc = p.eta / fold_eta
                init = {"theta": 0.0, "theta1": b["theta1"], "P_Q": sc * b["P_Q"], "P_3": sc * b["P_3"]}
            return regime_at(p, t_end=t_end, initial=init, **sk)
    else:
        run = lambda m: regime_at(mk(m), t_end=t_end, initial=initial, **sk)  # noqa: E731
    r_lo = run(lo)
    if progress is not None:
        progress(lo, r_lo)
    r_hi = run(hi)
    if progress is not None:
        progress(hi, r_hi)
    n = 2
    good_lo = ("oscillating",)
    if r_lo not in good_lo or r_hi != "spinning":
        raise ParameterError(
            f"bracket [{lo:g}, {hi:g}] does not straddle mu_cri2: got {r_lo!r} at lo and {r_hi!r} at hi"
        )
    below = r_lo
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        r = run(mid)
        n += 1
        if progress is not None:
            progress(mid, r)
        if r == "spinning":
            hi = mid
        elif r in good_lo:
            lo, below = mid, r
        else:
            raise ParameterError(f"at mu={mid:g} the run ended {r!r}; increase t_end (now {t_end:g})")
    return Cri2Result(lo, hi, below, "spinning", initial, t_end, n)
