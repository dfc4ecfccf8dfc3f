"""The runs behind the paper's figures: the cache, the numerics of the full and the fast versions,
single runs and sweeps through :mod:`elastoquincke.sweep`, and the ``make`` decorator.

Every figure module ``figN.py`` has ``make(out_dir, *, fast=False, cache_dir=None, runner=None,
progress=False) -> FigureOutput``. The runs it needs are sweep points in one store under the cache
(``<cache>/store``; the cache is ``cache_dir``, else ``$ELASTOQUINCKE_CACHE``, else
``~/.cache/elastoquincke``), so a figure computes only what is missing, a killed figure continues
where it stopped, and figures that need the same run share it. Drawing is in :mod:`.style`, the
paper's captions and quoted numbers in :mod:`.captions`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..sweep import Point, Store, SweepRunner, default_cache_dir, run_points, run_sweep
from .captions import Number

__all__ = [
    "ALPHA",
    "FigureOutput",
    "Context",
    "context",
    "numerics",
    "cache_root",
    "timed",
    "write_json",
    "table_rows",
    "lsa_critical_mu",
    "mu_grid_around",
]

#: Fixed physical values of §3 (α = 0.3; ε_sl, R, S, β_p at their defaults).
ALPHA = 0.3

# Numerics of the full (paper) and the fast (seconds, for tests) versions. "single": one run shown in
# detail (Figs. 3, 4, 5, 7a, 9); "sweep": many runs reduced to a summary (Figs. 6, 7, 8); "growth":
# runs for the growth rate of the linear phase (Figs. 13, 14); "minimal": the two-rod model (Fig. 16).
# The full version reproduces the paper with the paper's own method: its scheme (Appendix A), N = 201,
# Δt = 5e-3, ε_P = 1e-3 — so the comparison includes the paper's discretisation error.
_FULL = {
    "single": dict(n=201, dt=5e-3, t_end=2000.0, save_every=0.05, shape_every=0.25, scheme="paper"),
    "sweep": dict(n=201, dt=5e-3, t_end=2000.0, save_every=0.1, shape_every=10.0, scheme="paper"),
    "sweep8": dict(n=201, dt=5e-3, t_end=3000.0, save_every=0.1, shape_every=10.0, scheme="paper"),
    # growth runs end once σ_r of the linear phase is known (stop="growth", analysis.stopping), at
    # t_end at the latest: near μ̄_cri1 a run is neither decayed nor periodic within t_end
    "growth": dict(n=201, dt=5e-3, t_end=1000.0, save_every=0.05, shape_every=10.0, scheme="paper",
                   stop="growth"),
    "minimal": dict(t_end=8000.0, save_every=0.125),
}
_FAST = {
    "single": dict(n=21, dt=5e-3, t_end=4.0, save_every=0.05, shape_every=0.25),
    # sweeps reduce each run to its regime: the runs must be long enough to be decided (t = 300 at
    # Δt = 0.01 decides stationary, undulating and spinning states at N = 21 in a second or two)
    "sweep": dict(n=21, dt=1e-2, t_end=300.0, save_every=0.05, shape_every=10.0),
    # Fig. 8 reaches Ē = 1.8: at N = 21 even the spinning runs there collapse; N = 31 resolves the
    # fields of figures/fig8.py's FAST_FIELDS (the larger Ē of each μ̄ blow up at N = 31 as well)
    "sweep8": dict(n=31, dt=1e-2, t_end=600.0, save_every=0.05, shape_every=10.0, stop="decided"),
    "growth": dict(n=21, dt=5e-3, t_end=4.0, save_every=0.05, shape_every=0.25, stop="growth"),
    "minimal": dict(t_end=80.0, save_every=0.125),
}


def numerics(kind: str, fast: bool) -> dict[str, Any]:
    """The numerics of a kind of run (``single``, ``sweep``, ``sweep8``, ``growth``, ``minimal``)."""
    return dict((_FAST if fast else _FULL)[kind])


def cache_root(cache_dir: str | Path | None = None) -> Path:
    """``cache_dir``, else ``$ELASTOQUINCKE_CACHE``, else ``~/.cache/elastoquincke``."""
    return Path(cache_dir).expanduser() if cache_dir is not None else default_cache_dir()


@dataclasses.dataclass
class FigureOutput:
    """What ``make`` returns: the PNG, the numbers compared with the paper, notes (missing pieces)."""

    figure: int | str  #: the paper's number, or "3d" (beyond the paper)
    path: Path
    numbers: list[Number] = dataclasses.field(default_factory=list)
    notes: list[str] = dataclasses.field(default_factory=list)
    elapsed_s: float = math.nan
    fast: bool = False

    def to_dict(self) -> dict[str, Any]:
        return {
            "figure": self.figure,
            "path": str(self.path),
            "numbers": [n.to_dict() for n in self.numbers],
            "notes": list(self.notes),
            "elapsed_s": self.elapsed_s,
            "fast": self.fast,
        }



_RUN_CACHE: dict[tuple[str, float], Any] = {}


def _open_run_cached(store: Store, key: str):
    """Full runs are opened once per process (figures 3, 4, 7, 9 share the μ̄ = 635 run)."""
    path = store.run_path(key)
    stamp = (str(path.resolve()), path.stat().st_mtime)
    ds = _RUN_CACHE.get(stamp)
    if ds is None:
        if len(_RUN_CACHE) >= 8:
            _RUN_CACHE.pop(next(iter(_RUN_CACHE)))
        ds = _RUN_CACHE[stamp] = store.open_run(key)
    return ds


class Context:
    """Cache, runner and mode of one figure (or of a whole ``reproduce``)."""

    def __init__(self, *, fast: bool, cache: Path, runner: SweepRunner, progress: bool):
        self.fast = fast
        self.cache = cache
        self.runner = runner
        self.progress = progress
        self.store = Store(cache / "store")
        self.mode = "fast" if fast else "full"

    def numerics(self, kind: str) -> dict[str, Any]:
        return numerics(kind, self.fast)

    def sweep(
        self,
        name: str,
        axes: Mapping[str, Any] | None = None,
        base: Mapping[str, Any] | None = None,
        *,
        points: Sequence[Point] | None = None,
        model: str = "full",
        keep_runs: bool = False,
    ):
        """Run (or read) a sweep; its manifest and table go to ``<cache>/sweeps/<mode>/<name>``."""
        res = run_sweep(
            axes,
            self.cache / "sweeps" / self.mode / name,
            base=base,
            points=points,
            model=model,
            store=self.store.root,
            runner=self.runner,
            keep_runs=keep_runs,
            progress=self.progress,
            desc=name,
        )
        return res.table

    def rows(
        self, points: Sequence[Point], *, keep_runs: bool = False, desc: str = "runs"
    ) -> dict[str, dict]:
        return run_points(
            points, self.store, runner=self.runner, keep_runs=keep_runs, progress=self.progress, desc=desc
        )

    def single(self, mu: float, E: float = 1.5, alpha: float = ALPHA, **extra):  # noqa: N803
        """The full run (dataset with shapes) of one point with the ``single`` numerics, and its row."""
        p = Point.from_values({"E": E, "mu": mu, "alpha": alpha, **self.numerics("single"), **extra})
        row = self.rows([p], keep_runs=True, desc=f"run mu={mu:g}")[p.key]
        if row["status"] != "completed" and not self.store.run_path(p.key).exists():
            return None, row
        return _open_run_cached(self.store, p.key), row

    def singles(self, mus: Sequence[float], E: float = 1.5, alpha: float = ALPHA):
        """Several single runs at once (in parallel); returns ``{mu: (dataset or None, row)}``."""
        pts = {
            m: Point.from_values({"E": E, "mu": m, "alpha": alpha, **self.numerics("single")}) for m in mus
        }
        rows = self.rows(list(pts.values()), keep_runs=True, desc="single runs")
        out = {}
        for m, p in pts.items():
            path = self.store.run_path(p.key)
            out[m] = (_open_run_cached(self.store, p.key) if path.exists() else None, rows[p.key])
        return out


@contextlib.contextmanager
def context(
    *,
    fast: bool,
    cache_dir=None,
    runner: SweepRunner | None = None,
    progress: bool = False,
    workers: int | None = None,
):
    """A :class:`Context`; a runner made here (serial in fast mode, all cores otherwise) is closed after."""
    own = runner is None
    if own:
        runner = SweepRunner(workers if workers is not None else (1 if fast else None))
    try:
        yield Context(fast=fast, cache=cache_root(cache_dir), runner=runner, progress=progress)
    finally:
        if own:
            runner.close()


def table_rows(table) -> list[dict[str, Any]]:
    return [dict(r) for r in table.to_dict("records")]


def write_json(out_dir: Path, number: int | str, output: FigureOutput) -> Path:
    path = Path(out_dir) / f"fig{number}.json"
    from ..sweep import _json_safe

    path.write_text(json.dumps(_json_safe(output.to_dict()), indent=1))
    return path


def timed(fn):
    """Decorator for ``make``: fills ``elapsed_s`` and writes ``figN.json`` next to the PNG."""
    import functools

    @functools.wraps(fn)
    def wrapper(out_dir, *, fast=False, cache_dir=None, runner=None, progress=False, workers=None):
        t0 = time.perf_counter()
        with context(
            fast=fast, cache_dir=cache_dir, runner=runner, progress=progress, workers=workers
        ) as ctx:
            out = fn(Path(out_dir), ctx)
        out.elapsed_s = time.perf_counter() - t0
        out.fast = fast
        write_json(Path(out_dir), out.figure, out)
        return out

    return wrapper


def lsa_critical_mu(E: float, alpha: float, model: str = "full") -> float:  # noqa: N803
    """μ̄_cri1 of the LSA, :func:`elastoquincke.theory.dispersion.critical_mu1` (NaN where it has no
    root)."""
    from ..theory import dispersion

    return float(dispersion.critical_mu1(E, alpha, model))


def mu_grid_around(mu_c: float, factors: Sequence[float], fallback: Sequence[float]) -> list[float]:
    """μ̄ values ``factors`` × ``mu_c`` rounded to 3 significant digits (``fallback`` if mu_c is NaN)."""
    if not (isinstance(mu_c, float) and math.isfinite(mu_c) and mu_c > 0):
        return [float(v) for v in fallback]
    out = []
    for f in factors:
        v = float(f"{f * mu_c:.3g}")
        if v not in out:
            out.append(v)
    return out
