"""Driving a sweep: a list of points (:func:`run_points`), a grid with its manifest and table
(:func:`run_sweep`, :func:`resume_sweep`)."""

from __future__ import annotations

import contextlib
import dataclasses
import datetime
import json
import logging
import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .._version import __version__
from ..params import ParameterError
from .points import (
    AXIS_NAMES,
    DEFAULT_SERIES_SAMPLES,
    INTEGRATOR_NAMES,
    MANIFEST_FORMAT,
    STREAM_MIN_STEPS,
    TABLE_INTERVAL_S,
    Point,
    _axis_values,
    _canon,
    grid,
)
from .runners import SweepRunner
from .store import Store, _atomic_write_text, _json_safe, record_point
from .table import build_table, gridded, write_table

__all__ = ["RunStats", "run_points", "SweepResult", "run_sweep", "resume_sweep", "load_manifest"]

log = logging.getLogger("elastoquincke.sweep")


def _task(
    point: Point,
    store: Store,
    *,
    keep_runs: bool,
    series_samples: int,
    recompute: bool,
    stream_min_steps: int = 0,
) -> dict:
    return {
        "stream": point.numerics.n_steps >= stream_min_steps,
        "key": point.key,
        "values": point.values(),
        "model": point.model,
        "store": str(store.root.resolve()),
        "keep_runs": bool(keep_runs),
        "series_samples": int(series_samples),
        "recompute": bool(recompute),
    }


@dataclasses.dataclass
class RunStats:
    """What :func:`run_points` did: points computed now, found finished, failed (of either)."""

    computed: int = 0
    cached: int = 0
    failed: int = 0
    wall_time_s: float = 0.0


def run_points(
    points: Sequence[Point],
    store: str | os.PathLike | Store,
    *,
    runner: SweepRunner | None = None,
    workers: int | None = None,
    scheduler: Any = None,
    keep_runs: bool = False,
    series_samples: int = DEFAULT_SERIES_SAMPLES,
    retry_failed: bool = False,
    progress: bool = False,
    desc: str = "sweep",
    on_row: Callable[[str, dict], None] | None = None,
    stats: RunStats | None = None,
    stream_min_steps: int = STREAM_MIN_STEPS,
) -> dict[str, dict[str, Any]]:
    """Make sure every point has a finished file in ``store``; return ``{key: row}``.

    Finished points are read, missing ones computed (in parallel per ``runner`` / ``workers`` /
    ``scheduler``). With ``keep_runs`` a finished point whose full run was not kept is computed again.
    ``on_row(key, row)`` is called after each point. Ctrl-C raises ``KeyboardInterrupt`` after the
    finished points are safe. Runs of at least ``stream_min_steps`` steps stream to ``partial/`` with
    checkpoints (see :data:`STREAM_MIN_STEPS`).
    """
    store = store if isinstance(store, Store) else Store(store)
    store.ensure()
    store.clean_stale()
    stats = stats if stats is not None else RunStats()
    t0 = time.perf_counter()
    rows: dict[str, dict[str, Any]] = {}
    todo: list[dict] = []
    seen: set[str] = set()
    for p in points:
        key = p.key
        if key in seen:
            continue
        seen.add(key)
        row = store.read_row(key)
        if row is not None:
            redo = (retry_failed and row["status"] == "failed") or (
                keep_runs and row["status"] == "completed" and not store.run_path(key).exists()
            )
            if not redo:
                rows[key] = row
                stats.cached += 1
                stats.failed += row["status"] == "failed"
                continue
        todo.append(
            _task(
                p,
                store,
                keep_runs=keep_runs,
                series_samples=series_samples,
                recompute=row is not None,
                stream_min_steps=stream_min_steps,
            )
        )
    if not todo:
        stats.wall_time_s += time.perf_counter() - t0
        return rows
    own = runner is None
    runner = runner or SweepRunner(workers, scheduler=scheduler)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(
            total=len(todo),
            desc=desc,
            unit="point",
            file=sys.stderr,
            dynamic_ncols=True,
            mininterval=0.5,
            smoothing=0.1,
        )
        if stats.cached:
            bar.set_postfix_str(f"{stats.cached} already done")
    n_failed_now = 0
    try:
        for task, res in runner.map(todo):
            key = task["key"]
            if isinstance(res, BaseException):
                row = record_point(
                    store,
                    task,
                    status="failed",
                    run_status="crashed",
                    message=f"{type(res).__name__}: {res}",
                    log_event="crashed",
                )
                outcome = "computed"
            elif res.get("outcome") == "interrupted":
                # the point's own message advises resume() of a single run; a sweep is continued by
                # running it again (the point continues from its checkpoint in partial/)
                log.info("point %s interrupted: %s", key, res.get("message", ""))
                raise KeyboardInterrupt(f"point {key} was interrupted")
            else:
                row, outcome = res["row"], res["outcome"]
            rows[key] = row
            if outcome == "cached":
                stats.cached += 1
            else:
                stats.computed += 1
            if row["status"] == "failed":
                stats.failed += 1
                n_failed_now += 1
                log.info("point %s failed: %s", key, row["message"])
            if bar is not None:
                bar.update(1)
                if n_failed_now:
                    bar.set_postfix_str(f"{n_failed_now} failed")
            if on_row is not None:
                on_row(key, row)
    finally:
        if bar is not None:
            bar.close()
        if own:
            runner.close()
        stats.wall_time_s += time.perf_counter() - t0
    return rows


def _manifest(
    points: Sequence[Point],
    axes: Mapping[str, Any],
    base: Mapping[str, Any],
    model: str,
    store: Store,
    out_dir: Path,
    keep_runs: bool,
    series_samples: int,
) -> dict[str, Any]:
    try:
        store_rel = os.path.relpath(store.root.resolve(), out_dir.resolve())
    except ValueError:  # pragma: no cover - another drive (Windows)
        store_rel = str(store.root.resolve())
    return {
        "format": MANIFEST_FORMAT,
        "format_version": 1,
        "elastoquincke_version": __version__,
        "model": model,
        "axes": {
            k: _axis_values(k, axes[k])
            for k in AXIS_NAMES + INTEGRATOR_NAMES
            if k in axes and axes[k] is not None
        },
        "base": {k: _canon(k, v) for k, v in base.items() if v is not None},
        "store": store_rel,
        "keep_runs": bool(keep_runs),
        "series_samples": int(series_samples),
        "n_points": len(points),
        "points": [{"key": p.key, **{k: v for k, v in p.values().items()}} for p in points],
        "updated": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }


def load_manifest(out_dir: str | os.PathLike) -> dict[str, Any]:
    """The manifest of a sweep directory (``ParameterError`` if there is none)."""
    path = Path(out_dir) / "manifest.json"
    if not path.exists():
        raise ParameterError(
            f"{out_dir} holds no sweep (no manifest.json): give the grid (--E, --mu, --alpha …)"
        )
    data = json.loads(path.read_text())
    if data.get("format") != MANIFEST_FORMAT:
        raise ParameterError(f"{path} is not an elastoquincke sweep manifest")
    return data


@contextlib.contextmanager
def _sweep_lock(out_dir: Path):
    """One driver per sweep directory at a time."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover
        yield
        return
    fh = open(out_dir / ".sweep.lock", "a+")
    try:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ParameterError(
                f"another sweep is running in {out_dir}; wait for it or use another --out"
            ) from None
        except OSError:  # pragma: no cover - no locks on this file system
            pass
        yield
    finally:
        fh.close()


@dataclasses.dataclass
class SweepResult:
    """What :func:`run_sweep` returns: the table (a DataFrame) and counts."""

    out_dir: Path
    table: Any
    points: list[Point]
    computed: int
    cached: int
    failed: int
    wall_time_s: float
    runner: str = ""

    @property
    def n_points(self) -> int:
        return len(self.points)

    @property
    def complete(self) -> bool:
        return bool((self.table["status"] != "pending").all())

    def gridded(self):
        return gridded(self.table)

    def summary_line(self) -> str:
        return (
            f"{self.n_points} point(s): {self.computed} computed, {self.cached} already done, "
            f"{self.failed} failed, in {self.wall_time_s:.1f} s on {self.runner}"
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "out": str(self.out_dir),
            "n_points": self.n_points,
            "computed": self.computed,
            "cached": self.cached,
            "failed": self.failed,
            "wall_time_s": self.wall_time_s,
            "table": str(self.out_dir / "summary.csv"),
            "runner": self.runner,
        }


def _check_points(points: Sequence[Point]) -> None:
    """ParameterError (one line, before anything runs) for a full-model point whose scheme has no
    stepper for its model, e.g. ``hydrodynamics="rpy"`` with ``scheme="bdf2-adaptive"``
    (:func:`elastoquincke.numerics.registry.check_compatible`)."""
    from ..numerics.registry import check_compatible

    seen = set()
    for p in points:
        if p.model != "full":
            if getattr(p.params, "hydrodynamics", "local") != "local":
                raise ParameterError(f"hydrodynamics={p.params.hydrodynamics!r} is an option of the full "
                                     f"model, not of model={p.model!r}")
            continue
        what = (p.params.hydrodynamics, p.params.motion, p.params.filament, p.numerics.scheme,
                p.numerics.eps_P_out, p.numerics.phi0)
        if what not in seen:
            seen.add(what)
            check_compatible(p.params, p.numerics)


def run_sweep(
    axes: Mapping[str, Any] | None,
    out: str | os.PathLike,
    *,
    base: Mapping[str, Any] | None = None,
    points: Sequence[Point] | None = None,
    model: str = "full",
    store: str | os.PathLike | None = None,
    runner: SweepRunner | None = None,
    workers: int | None = None,
    scheduler: Any = None,
    keep_runs: bool = False,
    series_samples: int = DEFAULT_SERIES_SAMPLES,
    retry_failed: bool = False,
    progress: bool = False,
    desc: str | None = None,
    stream_min_steps: int = STREAM_MIN_STEPS,
) -> SweepResult:
    """Run the grid ``axes`` × ``base`` (or an explicit list of ``points``) into directory ``out``.

    Writes ``out/manifest.json`` first, then the point files (to ``store``, default ``out``) as they
    finish, and the table ``out/summary.csv`` / ``summary.nc`` at the end (and every
    :data:`TABLE_INTERVAL_S` seconds meanwhile). Calling it again with the same grid (or
    :func:`resume_sweep`) computes only what is missing. Examples::

        run_sweep({"E": [1.2, 1.5], "mu": range(500, 3001, 25)}, "sweep-E",
                  base={"alpha": 0.3, "t_end": 2000})
        run_sweep(axes, "sweep-E", scheduler="tcp://login1:8786")      # on a Dask cluster
    """
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    base = dict(base or {})
    if points is None:
        if not axes:
            raise ParameterError("give the grid axes (e.g. {'mu': [600, 635]}) or a list of points")
        points = grid(axes, base, model=model)
    points = list(points)
    _check_points(points)
    st = Store(store if store is not None else out_dir)
    manifest = _manifest(points, axes or {}, base, model, st, out_dir, keep_runs, series_samples)
    stats = RunStats()
    rows: dict[str, dict[str, Any]] = {}
    own = runner is None
    runner = runner or SweepRunner(workers, scheduler=scheduler)
    last_write = [time.monotonic()]
    table_attrs = {"axes": manifest["axes"], "base": manifest["base"], "model": model}

    def on_row(key: str, row: dict) -> None:
        rows[key] = row
        if time.monotonic() - last_write[0] > TABLE_INTERVAL_S:
            write_table(out_dir, build_table(points, rows), attrs=table_attrs)
            last_write[0] = time.monotonic()

    try:
        with _sweep_lock(out_dir):
            _atomic_write_text(out_dir / "manifest.json", json.dumps(_json_safe(manifest), indent=1))
            try:
                rows.update(
                    run_points(
                        points,
                        st,
                        runner=runner,
                        keep_runs=keep_runs,
                        series_samples=series_samples,
                        retry_failed=retry_failed,
                        progress=progress,
                        desc=desc or f"sweep {out_dir.name}",
                        on_row=on_row,
                        stats=stats,
                        stream_min_steps=stream_min_steps,
                    )
                )
            finally:  # also when interrupted: the table shows what is done and what is pending
                table = build_table(points, rows)
                write_table(out_dir, table, attrs=table_attrs)
    finally:
        if own:
            runner.close()
    return SweepResult(
        out_dir,
        table,
        points,
        stats.computed,
        stats.cached,
        stats.failed,
        stats.wall_time_s,
        runner.describe(),
    )


def resume_sweep(out: str | os.PathLike, **kw) -> SweepResult:
    """Run the sweep recorded in ``out/manifest.json`` again (computes only the missing points)."""
    m = load_manifest(out)
    points = [
        Point.from_values({k: v for k, v in p.items() if k != "key"}, m.get("model", "full"))
        for p in m["points"]
    ]
    store = kw.pop("store", None)
    if store is None:
        store = (Path(out) / m.get("store", ".")).resolve()
    kw.setdefault("keep_runs", m.get("keep_runs", False))
    kw.setdefault("series_samples", m.get("series_samples", DEFAULT_SERIES_SAMPLES))
    return run_sweep(
        m.get("axes", {}),
        out,
        base=m.get("base", {}),
        points=points,
        model=m.get("model", "full"),
        store=store,
        **kw,
    )
