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

:func:`critical_mu1_from_growth` finds μ̄_cri1 from the sign change of the simulated growth rate alone
(Figs. 13–14: the paper's bisection on σ_r), with linear interpolation of σ_r in the final bracket.
Every run is a sweep point, so all of this is cached and restartable like a sweep.

Seeded searches (``seed=True``, the default of both functions)
--------------------------------------------------------------
The project already knows where the thresholds of the discretised model are, so the runs need not
search blind: μ̄_cri1 is where the exact stability of the discretised stationary state changes sign
(:func:`elastoquincke.stability.linear.critical_mu1` at the runs' N), and μ̄_cri2 is the fold μ̄_sn of
the steadily spinning branch (:func:`elastoquincke.stability.diagram.spinning_rows`, pseudo-arclength
continuation at the runs' N; at Ē = 1.5, α = 0.3 the end of the oscillation is a saddle-node on the
invariant cycle, so μ̄_cri2 = μ̄_sn, docs/stability.md). :func:`seed_brackets` runs the two points
μ̄_seed·(1 ∓ δ) (δ = ``seed_delta``, default :data:`SEED_DELTA`); when they fall on one side the next
try is :data:`SEED_WIDEN` times wider on that side (at most :data:`SEED_TRIES` tries), never outside
a bracket the grid already gave; with a grid, a threshold it does not bracket is not seeded. The
bisection over simulations then continues inside that bracket as before (step 3), so the reported
value is still the simulations' own — the independent check —
and the seed is reported beside it (``<name>_seed``, ``<name>_seed_source``, ``<name>_seed_runs``).
A seed that cannot be computed (no sign change, no spinning state, a failed solve) leaves that search
blind, with a note. ``seed=False`` is the blind search of earlier versions; a mapping
``{"mu_cri1": value, "mu_cri2": value}`` gives the seeds. With interactions
(``base["hydrodynamics"] = "rpy"``) μ̄_cri1 is seeded by the interacting stepper's own onset at the
runs' Δt (:func:`elastoquincke.stability.interactions.critical_mu1` on min(N, 41) points; for bdf2
runs the continuous-time onset) and μ̄_cri2
is searched unseeded (the spinning branch is the local model's); the sources say so.

Stop when decided (``stop="decided"``, the default of both functions): every run of the search ends
as soon as the shared classifier has decided its regime (``Numerics(stop="decided")``,
:class:`elastoquincke.analysis.StopWhenDecided`), since a threshold needs only each run's regime,
Ω^mag and σ_r, not its whole time series. ``stop`` in ``base`` wins; ``stop="t_end"`` restores the
full-length runs (and their cached points: ``stop`` enters a point's key only when not the default).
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
    "critical_mu1_from_growth",
    "refine_brackets",
    "Cri2Result",
    "find_mu_cri2",
    "seed_brackets",
    "threshold_seeds",
    "SEED_DELTA",
    "SEED_WIDEN",
    "SEED_TRIES",
]

#: Relative half-width δ of the first seeded bracket: runs at μ̄_seed·(1 − δ) and μ̄_seed·(1 + δ).
#: The exact values differ from the simulations' thresholds by the time-discretisation error: at
#: N = 51, Ē = 1.5, α = 0.3 the DAE fold is 1119.91 and the simulator's own fold (paper scheme,
#: Δt = 5e-3) 1118.54, 0.12 % lower (docs/stability.md).
SEED_DELTA = 0.005
#: When both seed runs fall on one side, the next try is this many times wider on that side ...
SEED_WIDEN = 4.0
#: ... with at most this many tries in all.
SEED_TRIES = 4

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
    """Side of σ_r = 0 from the fitted growth rate of the linear phase; a run without a clear fit
    is placed by its regime when it has one (stationary: it decayed, σ_r < 0 → below; oscillating or
    spinning: it grew → above) — e.g. a run stopped when decided as soon as Ω fell below the zero
    tolerance, before a decay rate could be fitted."""
    if row.get("status") != "completed":
        return None
    side = _clear_growth(row)
    if side is None:
        reg = row.get("regime")
        side = "below" if reg == "stationary" else ("above" if reg in ("oscillating", "spinning") else None)
    return side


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
    #: The known value the search was seeded with (NaN: a blind search), where it came from, and the
    #: number of runs the seeding made.
    seed: float = math.nan
    seed_source: str = ""
    seed_runs: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {
            self.name: self.value,
            f"{self.name}_bracket": list(self.bracket) if self.bracket else None,
            f"{self.name}_regimes": [self.below, self.above] if self.bracket else None,
            f"{self.name}_note": self.note,
            f"{self.name}_rounds": self.rounds,
            f"{self.name}_seed": self.seed,
            f"{self.name}_seed_source": self.seed_source,
            f"{self.name}_seed_runs": self.seed_runs,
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


def _rebracket(job: _Job, rows: Mapping[float, Mapping[str, Any]], axis: str) -> None:
    """The tightest below → above pair of ``rows`` inside the job's bracket (all rows if it has none)."""
    if job.lo_row is not None:
        lo, hi = _ends(job, axis)
        pool = [r for v, r in rows.items() if lo <= v <= hi]
    else:
        pool = list(rows.values())
    lo_row, hi_row, note = find_bracket(pool, axis, job.side)
    if lo_row is not None:
        job.lo_row, job.hi_row = lo_row, hi_row
    elif job.lo_row is None:
        job.th.note = note


def seed_brackets(
    jobs: Sequence[_Job],
    seeds: Mapping[str, float],
    rows: dict[float, Mapping[str, Any]],
    make_point: Callable[[float], Point],
    run: Callable[[list[Point]], dict[float, Mapping[str, Any]]],
    *,
    delta: float = SEED_DELTA,
    widen: float = SEED_WIDEN,
    tries: int = SEED_TRIES,
    axis: str = "mu",
) -> int:
    """Bracket each job's threshold around its seed (module docstring, "Seeded searches").

    ``seeds`` maps a job's name (``mu_cri1``, ``mu_cri2``) to the known value. Each try runs, for
    every job not yet settled, the points seed·(1 ∓ d) that lie strictly inside its current bracket
    (all of them when it has none) and are not in ``rows`` (the points of all jobs in one call of
    ``run``, so they run in parallel), then takes the tightest bracket of the placed rows. A job is
    settled when its bracket lies within seed·[1 − d, 1 + d]; otherwise d grows ``widen``-fold.
    Jobs are changed in place, ``rows`` receives the runs; returns the number of runs made.
    """
    width = {j.th.name: float(delta) for j in jobs if math.isfinite(seeds.get(j.th.name, math.nan))}
    made = 0
    for _ in range(max(0, int(tries))):
        new: dict[float, Point] = {}
        owner: dict[float, _Job] = {}
        for j in jobs:
            if j.th.name not in width:
                continue
            v, d = float(seeds[j.th.name]), width[j.th.name]
            cands = [canonical(axis, v * (1.0 - d)), canonical(axis, v * (1.0 + d))]
            if j.lo_row is not None:
                lo, hi = _ends(j, axis)
                cands = [c for c in cands if lo < c < hi]
                if not cands and not lo <= v <= hi:
                    j.th.note = (j.th.note + "; " if j.th.note else "") + (
                        f"the seed {v:g} is outside the bracket [{lo:g}, {hi:g}] of the runs: refined blind")
            elif d > delta:  # no bracket yet after a try: widen only towards the side the runs point to
                sides = {j.side(r) for r in rows.values()} - {None}
                if sides == {"above"}:
                    cands = cands[:1]
                elif sides == {"below"}:
                    cands = cands[1:]
            if not cands:  # the bracket is within seed·[1 − d, 1 + d] already (or cannot use it)
                del width[j.th.name]
                continue
            for c in cands:
                if c not in rows and c not in new:
                    new[c], owner[c] = make_point(c), j
        if new:
            rows.update(run(list(new.values())))
            made += len(new)
            for j in owner.values():
                j.th.seed_runs += 1
        for j in jobs:
            name = j.th.name
            if name not in width:
                continue
            _rebracket(j, rows, axis)
            v, d = float(seeds[name]), width[name]
            if j.lo_row is not None:
                lo, hi = _ends(j, axis)
                if lo >= canonical(axis, v * (1.0 - d)) and hi <= canonical(axis, v * (1.0 + d)):
                    del width[name]
                    continue
            width[name] = d * float(widen)
        if not width:
            break
    for j in jobs:
        if j.th.name in width:
            j.th.note = (j.th.note + "; " if j.th.note else "") + (
                f"the seeded runs did not bracket the seed {seeds[j.th.name]:g} within "
                f"{tries} tries (delta up to {width[j.th.name] / widen:g})"
            )
    return made


def _phys_kw(base: Mapping[str, Any]) -> dict[str, Any]:
    from .sweep import PARAM_NAMES

    return {k: base[k] for k in PARAM_NAMES if k in base and k not in ("E", "mu", "alpha")}


def threshold_seeds(
    base: Mapping[str, Any],
    which: Sequence[str] = ("mu_cri1", "mu_cri2"),
    *,
    spinning_mu: float | None = None,
    below_mu: float | None = None,
) -> tuple[dict[str, float], dict[str, str]]:
    """The known values of the thresholds at ``base`` (``E``, ``alpha``, ``n`` …) and their sources.

    ``mu_cri1``: :func:`elastoquincke.stability.linear.critical_mu1` — σ_r = 0 of the exact
    discretised stationary state at the runs' N (``base["n"]``, default 201). ``mu_cri2``: the fold
    μ̄_sn of the stable spinning branch (:func:`elastoquincke.stability.diagram.spinning_rows`,
    continued down from ``spinning_mu`` — a μ̄ where the runs spin; when the spinning state cannot
    be solved there, from 1.5 and 3 times it, then 4 and 8 μ̄_cri1 — to ``below_mu``, default
    μ̄_cri1), which is μ̄_cri2 where the oscillation ends in a saddle-node on the invariant cycle
    (docs/stability.md). A value that cannot be computed is left out; its
    source says why. Returns ``(values, sources)``.
    """
    E, alpha = float(base["E"]), float(base["alpha"])
    n = int(base.get("n", 201))
    kw = _phys_kw(base)
    values: dict[str, float] = {}
    sources: dict[str, str] = {}
    if kw.get("filament") is False:
        return values, {w: "no filament: no threshold" for w in which}
    if kw.get("hydrodynamics", "local") != "local":
        return _interacting_seeds(base, which, kw)
    cri1 = math.nan
    if "mu_cri1" in which or ("mu_cri2" in which and (spinning_mu is None or below_mu is None)):
        from .stability.linear import critical_mu1

        try:
            cri1 = float(critical_mu1(E, alpha, n, **kw))
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
            sources["mu_cri1"] = f"exact stability failed: {exc}"
        else:
            if math.isfinite(cri1):
                sources["mu_cri1"] = f"exact stability of the discretised model (N = {n})"
            else:
                sources["mu_cri1"] = "exact stability: sigma_r does not change sign"
        if "mu_cri1" in which and math.isfinite(cri1):
            values["mu_cri1"] = cri1
    if "mu_cri2" in which:
        from .stability.diagram import spinning_rows

        # starts of the continuation: the runs' first spinning μ̄, then higher ones (the first solve is
        # at N ≤ 51, whose fold lies above that of a finer grid), then multiples of μ̄_cri1
        starts = [1.0, 1.5, 3.0] if spinning_mu is not None else []
        starts = [f * float(spinning_mu) for f in starts] + [4.0 * cri1, 8.0 * cri1]
        lo = float(below_mu) if below_mu is not None else cri1
        starts = [h for h in starts if math.isfinite(h) and math.isfinite(lo) and h > lo > 0]
        if not starts:
            sources["mu_cri2"] = "no range for the spinning branch (no mu_cri1)"
        for hi in starts:
            try:
                res = spinning_rows(E, alpha, lo, hi, n, **kw)
            except Exception as exc:  # a failed Newton solve or eigen-solve: try the next start
                sources["mu_cri2"] = f"spinning branch failed: {type(exc).__name__}: {exc}"
                continue
            fold = res.get("fold")
            if fold and math.isfinite(float(fold["mu"])):
                values["mu_cri2"] = float(fold["mu"])
                sources["mu_cri2"] = f"fold of the spinning branch (N = {n}, continued from {hi:.6g})"
                break
            sources["mu_cri2"] = f"no fold of the spinning branch in [{lo:g}, {hi:g}]"
    return values, sources


#: Grid of the seed of μ̄_cri1 with interactions: the interacting step map costs 8(2N + 8) steps
#: (:mod:`elastoquincke.stability.interactions`); the seed moves by 1.3 % from N = 41 to 201 at
#: Ē = 1.5, α = 0.3 (docs/hydrodynamics.md), which the widening seeded bracket absorbs
INTERACTING_SEED_N = 41


def _interacting_seeds(base: Mapping[str, Any], which: Sequence[str], kw: Mapping[str, Any]
                       ) -> tuple[dict[str, float], dict[str, str]]:
    """Seeds with interactions (``hydrodynamics != "local"``): μ̄_cri1 where the leading eigenvalue of
    the interacting stepper's linearised step has |λ| = 1 at the runs' Δt (the simulator's own onset,
    :func:`elastoquincke.stability.interactions.critical_mu1`, ``mu_sim_dt``) on min(N, 41) points
    for runs of the paper scheme, and the continuous-time onset (``mu_dt`` at Δt = 5e-3) for the
    second-order bdf2 (``numerics/hydro_bdf2.py``, the default scheme); μ̄_cri2 is searched
    unseeded (the spinning branch of :mod:`.stability.spinning` is the local model's)."""
    values: dict[str, float] = {}
    sources: dict[str, str] = {}
    if "mu_cri2" in which:
        sources["mu_cri2"] = ("no seed with interactions (the exact spinning branch is the local model's): "
                              "searched unseeded")
    if "mu_cri1" not in which:
        return values, sources
    from .stability.interactions import critical_mu1

    n = min(int(base.get("n", 201)), INTERACTING_SEED_N)
    # the paper scheme's runs: their own onset at their Δt; a second-order scheme's (bdf2, Δt ≤ 0.05):
    # the continuous-time onset, the root of Re σ_BE of the step map at Δt = 5e-3 (within 1.2e-3 of its
    # Δt → 0 limit, docs/hydrodynamics.md)
    paper = str(base.get("scheme") or "bdf2") == "paper"
    dt = float(base.get("dt") or 5e-3) if paper else 5e-3
    info: dict[str, Any] = {}
    try:
        critical_mu1(float(base["E"]), float(base["alpha"]), n, dt, extrapolate=False, simulator_onset=paper,
                     info=info, **kw)
    except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
        sources["mu_cri1"] = f"exact stability with interactions failed: {exc}"
        return values, sources
    mu = float(info.get("mu_sim_dt" if paper else "mu_dt", math.nan))
    if math.isfinite(mu):
        values["mu_cri1"] = mu
        what = "|lambda| = 1" if paper else "Re sigma_BE = 0 (the continuous-time onset)"
        sources["mu_cri1"] = (f"exact stability with interactions: {what} of the interacting step map "
                              f"(N = {n}, dt = {dt:g})")
    else:
        sources["mu_cri1"] = "exact stability with interactions: no crossing bracketed, searched unseeded"
    return values, sources


def _seeds_for(seed, base, jobs, axis: str = "mu", cache: Path | None = None
               ) -> tuple[dict[str, float], dict[str, str]]:
    """The seeds of the jobs: given (a mapping), computed (``True``) or none (``False``). Computed
    seeds are kept in ``cache/seeds/<digest>.json`` (digest of everything they depend on), so that
    a search whose runs are all cached does not solve the stability problems again."""
    names = [j.th.name for j in jobs]
    if seed is False or seed is None:
        return {}, {}
    if isinstance(seed, Mapping):
        unknown = sorted(set(seed) - set(names))
        if unknown:
            raise ParameterError(f"seed names {', '.join(unknown)}; allowed: {', '.join(names)}")
        vals = {k: _number(f"seed[{k!r}]", v, "seed value") for k, v in seed.items()}
        return vals, {k: "given" for k in vals}
    if seed is not True:
        raise ParameterError(f"seed must be True, False or a mapping of seed values, got {seed!r}")
    spin = below = None
    for j in jobs:
        if j.th.name == "mu_cri2" and j.hi_row is not None:  # the grid's first spinning run and below
            spin, below = _ends(j, axis)[1], 0.5 * _ends(j, axis)[0]
    path = None
    if cache is not None:
        what = {"names": names, "n": int(base.get("n", 201)), "E": base["E"], "alpha": base["alpha"],
                **_phys_kw(base), "spinning_mu": spin, "below_mu": below, "format": 1}
        text = json.dumps(_json_safe(what), sort_keys=True, default=str)
        path = Path(cache) / "seeds" / f"{hashlib.sha256(text.encode()).hexdigest()[:16]}.json"
        try:
            got = json.loads(path.read_text())
            return {k: float(v) for k, v in got["values"].items()}, dict(got["sources"])
        except (OSError, ValueError, KeyError, TypeError):
            pass
    values, sources = threshold_seeds(base, names, spinning_mu=spin, below_mu=below)
    if path is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            _atomic_write_text(path, json.dumps({"values": values, "sources": sources}, indent=1))
        except OSError:  # a read-only store: compute again next time
            pass
    return values, sources


def _apply_seeds(jobs, seeds, sources) -> None:
    for j in jobs:
        name = j.th.name
        if name in seeds:
            j.th.seed, j.th.seed_source = float(seeds[name]), sources.get(name, "")
        elif name in sources:
            j.th.seed_source = sources[name]
            j.th.note = (j.th.note + "; " if j.th.note else "") + f"not seeded ({sources[name]}): blind"


def _with_stop(base: Mapping[str, Any], stop: str | None) -> dict[str, Any]:
    out = dict(base)
    if stop is not None and "stop" not in out:
        from .params import STOP_RULES

        if stop not in STOP_RULES:
            raise ParameterError(
                f"stop (when each run ends) must be one of {', '.join(STOP_RULES)}, got {stop!r}")
        if stop != "t_end":
            out["stop"] = stop
    return out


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
    seed: bool | Mapping[str, float] = True,
    seed_delta: float = SEED_DELTA,
    stop: str | None = "decided",
) -> ThresholdResult:
    """μ̄_cri1 and μ̄_cri2 at the fixed values ``base`` (``E``, ``alpha``, numerics …) from a sweep
    over ``mus`` refined between regimes (module docstring). Writes ``out/thresholds.json`` and
    ``out/thresholds_points.csv``; ``out`` defaults to a directory under the cache.

    ``seed`` (default True): bracket each threshold around its known value first
    (:func:`threshold_seeds`, :func:`seed_brackets`, half-width ``seed_delta``) when ``rounds`` > 0
    and the grid brackets it (with a grid, no run is made outside its range); False: the blind
    search; a mapping: the seeds themselves. With seeds ``mus`` may be empty (no
    grid: only the runs of the search). ``stop``: ``Numerics.stop`` of every run (default
    ``"decided"``; ``base["stop"]`` wins)."""
    base = {k: v for k, v in dict(base).items() if v is not None}
    for k in ("E", "alpha"):
        if k not in base:
            raise ParameterError(f"locate_thresholds needs base[{k!r}]")
    if mu_tol <= 0:
        raise ParameterError(f"mu_tol must be > 0, got {mu_tol:g}")
    _check("seed_delta", _number("seed_delta", seed_delta, "seed bracket half-width"),
           "seed bracket half-width", gt=0, lt=1)
    base = _with_stop(base, stop)
    if not list(mus) and (seed is False or seed is None or int(rounds) <= 0):
        raise ParameterError("locate_thresholds needs mus (a grid) unless it is seeded and refines "
                             "(rounds > 0)")
    out = Path(out) if out is not None else _default_out("thresholds", base)
    own = runner is None
    runner = runner or SweepRunner(workers, scheduler=scheduler)
    try:
        st = Store(store if store is not None else out)
        if per_round is None:
            per_round = runner.workers if runner.kind == "pool" else (4 if runner.kind == "dask" else 1)
        rows: dict[float, Mapping[str, Any]] = {}
        if list(mus):
            sw = run_sweep(
                {"mu": list(mus)},
                out,
                base=base,
                store=st.root,
                runner=runner,
                progress=progress,
                desc=f"thresholds E={base['E']:g} grid",
            )
            rows = {
                canonical("mu", r["mu"]): r for r in sw.table.to_dict("records") if r["status"] != "pending"
            }
        make = lambda m: Point.from_values({**base, "mu": m})  # noqa: E731
        run = _run_fn(st, runner, progress, f"thresholds E={base['E']:g} refine")
        jobs = []
        for name, side in (("mu_cri1", side_cri1), ("mu_cri2", side_cri2)):
            lo_row, hi_row, note = find_bracket(list(rows.values()), "mu", side)
            jobs.append(_Job(Threshold(name, note=note if rows else ""), side, lo_row, hi_row))
        if int(rounds) > 0:
            # with a grid, only thresholds it brackets are seeded (no runs outside the grid's range)
            sj = [j for j in jobs if j.lo_row is not None] if rows else jobs
            seeds, sources = _seeds_for(seed, base, sj, cache=st.root) if sj else ({}, {})
            _apply_seeds(sj, seeds, sources)
            seed_brackets(sj, seeds, rows, make, run, delta=seed_delta)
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


def critical_mu1_from_growth(
    mus: Sequence[float],
    *,
    base: Mapping[str, Any],
    store: str | Path,
    runner: SweepRunner | None = None,
    rounds: int = 4,
    per_round: int = 1,
    mu_tol: float = 1.0,
    progress: bool = False,
    seed: bool | Mapping[str, float] = True,
    seed_delta: float = SEED_DELTA,
    stop: str | None = "decided",
) -> tuple[Threshold, list[dict[str, Any]]]:
    """μ̄_cri1 where the simulated growth rate σ_r changes sign (Figs. 13–14).

    Runs ``mus`` (at ``base``), brackets the first negative → positive change of σ_r, refines it
    (``rounds`` × ``per_round`` runs) and interpolates σ_r linearly in the final bracket. Returns the
    :class:`Threshold` (``name="mu_cri1"``) and every row used. ``seed``, ``seed_delta`` and
    ``stop`` as for :func:`locate_thresholds` (the seed is the exact μ̄_cri1 of the discretised model;
    ``mus`` may be empty when seeded).
    """
    base = _with_stop({k: v for k, v in dict(base).items() if v is not None}, stop)
    _check("seed_delta", _number("seed_delta", seed_delta, "seed bracket half-width"),
           "seed bracket half-width", gt=0, lt=1)
    if not list(mus) and (seed is False or seed is None or int(rounds) <= 0):
        raise ParameterError("critical_mu1_from_growth needs mus (a grid) unless it is seeded and refines "
                             "(rounds > 0)")
    own = runner is None
    runner = runner or SweepRunner(1)
    try:
        st = Store(store)
        make = lambda m: Point.from_values({**base, "mu": m})  # noqa: E731
        run = _run_fn(st, runner, progress, f"growth E={base.get('E', 0):g} alpha={base.get('alpha', 0):g}")
        rows = dict(run([make(canonical("mu", m)) for m in mus])) if list(mus) else {}
        lo_row, hi_row, note = find_bracket(list(rows.values()), "mu", side_growth)
        job = _Job(Threshold("mu_cri1", note=note if rows else ""), side_growth, lo_row, hi_row)
        if int(rounds) > 0 and (job.lo_row is not None or not rows):  # as in locate_thresholds
            seeds, sources = _seeds_for(seed, base, [job], cache=st.root)
            _apply_seeds([job], seeds, sources)
            seed_brackets([job], seeds, rows, make, run, delta=seed_delta)
        refine_brackets([job], rows, make, run, rounds=rounds, per_round=per_round, tol=mu_tol)
        return _finish(job, "mu", interpolate_growth=True), [dict(r) for r in rows.values()]
    finally:
        if own:
            runner.close()


critical_mu_growth = critical_mu1_from_growth  # former name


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
    #: The seed of a seeded search (the fold μ̆_sn for ``initial="spinning"``), NaN when blind.
    seed: float = math.nan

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
            "seed": self.seed,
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
    stop: str | None = None,
    seed: bool = True,
    seed_delta: float = SEED_DELTA,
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
    ``stop`` (``MinimalNumerics.stop``; ``sim_kwargs["stop"]`` wins; default ``"decided"`` from the
    paper's initial state, ``"t_end"`` from a spinning start): with ``"decided"`` each run ends once
    that classifier has decided it — measured at μ̆ = 4390, 4393.9, 4394.0156 (oscillating, period up
    to 444) and 4394.0234, 4398 (spinning) with t_end = 6000 the regimes are those of the full runs,
    which stop at t = 1601, 2164, 2650, 947, 735 (docs/minimal.md). Not from a spinning start: below
    the fold such a run lingers at the ghost of the spinning state with Ω nearly constant, which the
    classifier calls spinning long before the run leaves it (the decided bisection ends at 3244.6
    instead of the fold 3344.55).
    ``seed`` (default True; used with ``initial="spinning"`` only, since the paper's μ̆_cri2 is a
    heteroclinic bifurcation with no value known beforehand): the first two runs are at
    μ̆_sn·(1 ∓ ``seed_delta``) inside [lo, hi], μ̆_sn the fold of the spinning branch; when they
    straddle the threshold the bisection continues between them (the runs at ``lo`` and ``hi`` are
    then not needed), otherwise it starts from ``lo`` and ``hi`` as without a seed.
    """
    sk = dict(sim_kwargs or {})
    sk.setdefault("stop", stop if stop is not None else ("t_end" if initial == "spinning" else "decided"))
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
    good_lo = ("oscillating",)
    n = 0
    seeded = math.nan
    if seed and initial == "spinning":
        v = float(fold.mu)
        a, b = max(lo, v * (1.0 - seed_delta)), min(hi, v * (1.0 + seed_delta))
        if a < b:
            ra = run(a)
            if progress is not None:
                progress(a, ra)
            rb = run(b)
            if progress is not None:
                progress(b, rb)
            n += 2
            if ra in good_lo and rb == "spinning":
                lo, hi, r_lo, r_hi, seeded = a, b, ra, rb, v
    if not math.isfinite(seeded):
        r_lo = run(lo)
        if progress is not None:
            progress(lo, r_lo)
        r_hi = run(hi)
        if progress is not None:
            progress(hi, r_hi)
        n += 2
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
    return Cri2Result(lo, hi, below, "spinning", initial, t_end, n, seeded)
