"""Computing one point: the unit of work a runner sends to a process, a pool worker or a Dask worker."""

from __future__ import annotations

import logging
import os
import signal
import sys
import time
import traceback
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .._files import atomic_path
from .points import Point
from .store import Store, _point_lock, record_point

__all__ = ["compute_point"]

log = logging.getLogger("elastoquincke.sweep")


_IN_SIMULATION = False
_STOP_REQUESTED = False


def _on_sigterm(signum, frame):  # pragma: no cover - exercised through the kill/restart test
    """SIGTERM in a pool worker (sent by the kernel when the driver dies, or by a batch system):
    stop the simulation at its next sample (it checkpoints), then exit."""
    global _STOP_REQUESTED
    _STOP_REQUESTED = True
    if _IN_SIMULATION:
        raise KeyboardInterrupt("terminated by signal")


def _worker_init() -> None:
    """Initializer of local pool workers: die with the driver, stop cleanly on SIGTERM."""
    parent = os.getppid()
    if sys.platform.startswith("linux"):
        try:  # prctl(PR_SET_PDEATHSIG, SIGTERM): the kernel signals us when the driver dies
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)
        except Exception:  # pragma: no cover - not fatal: orphans finish their point and stop
            pass
        if os.getppid() != parent:  # pragma: no cover - the driver died before prctl
            os._exit(1)
    signal.signal(signal.SIGTERM, _on_sigterm)
    # the driver reports failed points; keep the workers' own warnings off the progress bar
    logging.getLogger("elastoquincke").addHandler(logging.NullHandler())
    logging.getLogger("elastoquincke").propagate = False
    # a Ctrl-C goes to the whole process group: let the simulator turn it into a clean interruption
    signal.signal(signal.SIGINT, signal.default_int_handler)


def _run_full(point: Point, partial: Path, stream: bool = True):
    """Simulate (or continue from the checkpoint of ``partial``) and return the Result.

    With ``stream`` the run goes to ``partial`` with checkpoints (a kill loses at most a few seconds);
    without it (short runs) it stays in memory, which is much cheaper than writing part files."""
    global _IN_SIMULATION
    from ..simulation import resume, simulate

    if _partial_exists(partial):
        try:
            from ..io import load_state, read_run_attrs

            _, attrs = load_state(partial)
            p, n, _model = read_run_attrs(attrs)
            if p != point.params or n.replace(t_end=point.numerics.t_end) != point.numerics:
                raise ValueError("its parameters differ from this point's")
            log.info("continuing %s from its checkpoint", partial)
            _IN_SIMULATION = True
            try:
                return resume(partial, t_end=point.numerics.t_end)
            finally:
                _IN_SIMULATION = False
        except KeyboardInterrupt:
            raise
        except Exception as exc:
            log.warning("cannot continue %s (%s): starting the point again", partial, exc)
            _remove_partial(partial)
    _IN_SIMULATION = True
    try:
        return simulate(point.params, point.numerics, out=partial if stream else None)
    finally:
        _IN_SIMULATION = False


def _parts(partial: Path) -> Path:
    from ..io import parts_dir

    return parts_dir(partial)


def _partial_exists(partial: Path) -> bool:
    """A run in progress: its file, or the part files the simulator streams before merging them."""
    from ..io import has_run_data

    return has_run_data(partial)


def _remove_partial(partial: Path, *, keep_file: bool = False) -> None:
    import shutil

    if not keep_file:
        partial.unlink(missing_ok=True)
    shutil.rmtree(_parts(partial), ignore_errors=True)
    partial.with_name(partial.name + ".tmp").unlink(missing_ok=True)


def _run_minimal(point: Point):
    global _IN_SIMULATION
    from ..minimal import simulate_minimal

    _IN_SIMULATION = True
    try:
        return simulate_minimal(point.params, point.integrator)
    finally:
        _IN_SIMULATION = False


def compute_point(task: Mapping[str, Any]) -> dict[str, Any]:
    """Compute one point and write its file; the unit of work sent to workers.

    ``task`` is a plain dict (picklable, also for Dask): ``key``, ``values`` (flat parameter dict),
    ``model``, ``store`` (directory), ``keep_runs``, ``series_samples``, ``recompute``. Returns
    ``{"outcome": "computed" | "cached" | "interrupted", "row": {...}}``. Failures of the run are
    recorded in the point file (``status="failed"``), never raised.
    """
    store = Store(task["store"]).ensure()
    key = task["key"]
    recompute = bool(task.get("recompute", False))
    final = store.point_path(key)
    if final.exists() and not recompute:
        row = store.read_row(key)
        if row is not None:
            return {"outcome": "cached", "row": row}
    with _point_lock(store, key) as waited:
        if final.exists() and (waited or not recompute):
            row = store.read_row(key)
            if row is not None:
                return {"outcome": "cached", "row": row}
        return _compute_locked(task, store)


def _compute_locked(task: Mapping[str, Any], store: Store) -> dict[str, Any]:
    key = task["key"]
    model = task.get("model", "full")
    keep_runs = bool(task.get("keep_runs", False))
    partial = store.partial_path(key)
    run_id = uuid.uuid4().hex
    t0 = time.perf_counter()
    ds = None
    summary: dict[str, Any] = {}
    extra: dict[str, Any] = {}
    try:
        point = Point.from_values(task["values"], model)
        if model == "minimal":
            result = _run_minimal(point)
        else:
            result = _run_full(point, partial, bool(task.get("stream", True)))
        if result.status == "interrupted":
            if _STOP_REQUESTED:  # pragma: no cover - the driver is gone: leave the checkpoint, quit
                os._exit(143)
            return {"outcome": "interrupted", "key": key, "message": result.message}
        ds = result.dataset
        run_status, message = result.status, result.message
        status = "completed" if result.status == "completed" else "failed"
        try:
            summary = dict(result.summary())  # the same summary as Result.summary() of that run
        except Exception as exc:
            status = "failed"
            message = f"{message}; analysis failed: {type(exc).__name__}: {exc}"
            extra["traceback"] = traceback.format_exc(limit=8)
    except KeyboardInterrupt:
        if _STOP_REQUESTED:  # pragma: no cover
            os._exit(143)
        return {"outcome": "interrupted", "key": key, "message": "interrupted"}
    except Exception as exc:
        status, run_status = "failed", "error"
        message = f"{type(exc).__name__}: {exc}"
        extra["traceback"] = traceback.format_exc(limit=8)
    wall = time.perf_counter() - t0
    has_run = False
    run_path = store.run_path(key)
    # the run file first: a point file never names a missing run
    if keep_runs and model == "full" and partial.exists():
        os.replace(partial, run_path)
        has_run = True
    elif keep_runs and ds is not None:  # a run kept in memory (minimal model, short runs)
        with atomic_path(run_path, hidden=True) as tmp:
            ds.to_netcdf(tmp, engine="h5netcdf")
        has_run = True
    if model == "full":
        _remove_partial(partial)
    row = record_point(
        store,
        task,
        status=status,
        run_status=run_status,
        message=message,
        summary=summary,
        ds=ds,
        run_id=run_id,
        wall_time=wall,
        has_run=has_run,
        extra=extra,
    )
    if _STOP_REQUESTED:  # pragma: no cover - finished the point, then honour the SIGTERM
        os._exit(143)
    return {"outcome": "computed", "row": row}
