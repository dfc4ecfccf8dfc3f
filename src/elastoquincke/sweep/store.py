"""The store of a sweep: one point file per finished point, their locks and the log."""

from __future__ import annotations

import contextlib
import datetime
import json
import logging
import math
import os
import socket
import time
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .._files import atomic_path
from .._files import atomic_write_text as _atomic_write_text
from .._json import json_safe as _json_safe
from .._version import __version__
from .points import (
    _BOOL_FIELDS,
    AXIS_NAMES,
    DEFAULT_SERIES_SAMPLES,
    SERIES_VARIABLES,
    STALE_TMP_S,
    STATUS_COLUMNS,
    STORE_VERSION,
    SUMMARY_COLUMNS,
)

__all__ = [
    "Store",
    "read_point_row",
    "record_point",
    "decimate_indices",
    "_point_lock",
    "_atomic_write_text",
    "_json_safe",
]

log = logging.getLogger("elastoquincke.sweep")


class Store:
    """The directory of point files (see the module docstring for the layout)."""

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)

    @property
    def points_dir(self) -> Path:
        return self.root / "points"

    @property
    def runs_dir(self) -> Path:
        return self.root / "runs"

    @property
    def partial_dir(self) -> Path:
        return self.root / "partial"

    @property
    def log_path(self) -> Path:
        return self.root / "log.jsonl"

    def ensure(self) -> Store:
        for d in (self.points_dir, self.runs_dir, self.partial_dir):
            d.mkdir(parents=True, exist_ok=True)
        return self

    def point_path(self, key: str) -> Path:
        return self.points_dir / f"{key}.nc"

    def run_path(self, key: str) -> Path:
        return self.runs_dir / f"{key}.nc"

    def partial_path(self, key: str) -> Path:
        return self.partial_dir / f"{key}.nc"

    def lock_path(self, key: str) -> Path:
        return self.partial_dir / f"{key}.lock"

    def has(self, key: str) -> bool:
        return self.point_path(key).exists()

    def read_row(self, key: str) -> dict[str, Any] | None:
        """The table row of a finished point, or ``None`` if it is missing or unreadable."""
        path = self.point_path(key)
        if not path.exists():
            return None
        try:
            return read_point_row(path)
        except Exception as exc:  # a file that cannot be read is treated as missing (recomputed)
            log.warning("cannot read %s (%s): the point will be computed again", path, exc)
            return None

    def open_point(self, key: str):
        """The point file as an :class:`xarray.Dataset` (decimated series, summary in attrs)."""
        import xarray as xr

        path = self.point_path(key)
        if not path.exists():
            raise FileNotFoundError(f"point {key} is not in {self.points_dir}")
        ds = xr.load_dataset(path, engine="h5netcdf")
        ds.attrs["summary"] = _parse_summary(ds.attrs.get("summary", "{}"))
        return ds

    def open_run(self, key: str):
        """The full run of a point kept with ``keep_runs=True``."""
        from ..io import open_run

        path = self.run_path(key)
        if not path.exists():
            raise FileNotFoundError(f"the full run of {key} was not kept (use keep_runs=True)")
        return open_run(path)

    def summary(self, key: str) -> dict[str, Any]:
        """The whole summary dict stored with a point (NaN where undefined)."""
        import h5netcdf

        with h5netcdf.File(self.point_path(key), "r") as f:
            return _parse_summary(f.attrs.get("summary", "{}"))

    def clean_stale(self, max_age_s: float = STALE_TMP_S) -> None:
        """Remove temporary files left by writers that were killed (older than ``max_age_s``)."""
        now = time.time()
        for d in (self.points_dir, self.runs_dir):
            if not d.exists():
                continue
            for p in d.glob(".*.tmp"):
                try:
                    if now - p.stat().st_mtime > max_age_s:
                        p.unlink()
                except OSError:
                    pass


def _parse_summary(text: Any) -> dict[str, Any]:
    if isinstance(text, bytes):
        text = text.decode()
    try:
        d = json.loads(str(text))
    except ValueError:
        return {}
    return {k: (math.nan if v is None else v) for k, v in d.items()}


def _attr(v: Any) -> Any:
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.generic):
        return v.item()
    return v


def read_point_row(path: str | os.PathLike) -> dict[str, Any]:
    """The table row stored in a point file (parameters, summary columns, status, message, key)."""
    import h5netcdf

    with h5netcdf.File(path, "r") as f:
        attrs = {k: _attr(f.attrs[k]) for k in f.attrs}
    row: dict[str, Any] = {}
    for k in AXIS_NAMES:
        if k in attrs:
            v = attrs[k]
            row[k] = bool(v) if k in _BOOL_FIELDS else (int(v) if k == "n" else v)
    row["model"] = attrs.get("model", "full")
    summary = _parse_summary(attrs.get("summary", "{}"))
    for k in SUMMARY_COLUMNS:
        row[k] = summary.get(k, "" if k in ("regime", "reason") else math.nan)
    for k in STATUS_COLUMNS:
        row[k] = attrs.get(k, math.nan if k == "t_stopped" else "")
    row["run_id"] = attrs.get("run_id", "")
    row["has_run"] = bool(attrs.get("has_run", 0))
    return row


def decimate_indices(x: np.ndarray, max_samples: int) -> np.ndarray:
    """Indices that keep the look of a long series in at most ``max_samples`` samples.

    The series is cut into equal bins; in each bin the samples of its minimum and its maximum are
    kept (in time order), plus the first and the last sample. Envelopes, extremes and the
    time-periodic wave form survive, unlike plain striding which aliases an oscillation.
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    if max_samples <= 0 or n <= max_samples:
        return np.arange(n)
    nb = max(1, (max_samples - 2) // 2)
    edges = np.linspace(0, n, nb + 1).astype(int)
    keep = [0, n - 1]
    y = np.where(np.isfinite(x), x, np.nan)
    for a, b in zip(edges[:-1], edges[1:]):
        if b <= a:
            continue
        seg = y[a:b]
        if np.all(np.isnan(seg)):
            keep.append(a)
            continue
        keep.append(a + int(np.nanargmin(seg)))
        keep.append(a + int(np.nanargmax(seg)))
    return np.unique(np.array(keep, dtype=int))


def _write_point_file(path: Path, attrs: Mapping[str, Any], series: Mapping[str, np.ndarray]) -> None:
    """Write a point file atomically: a temporary file in the same directory, then ``os.replace``."""
    import h5netcdf

    from ..io import VARIABLES

    with atomic_path(path, hidden=True) as tmp, h5netcdf.File(tmp, "w") as f:
        n = len(next(iter(series.values()))) if series else 0
        f.dimensions = {"t": n}
        for name, values in series.items():
            v = f.create_variable(name, ("t",), float)
            v[:] = np.asarray(values, dtype=float)
            v.attrs["units"] = "1"
            v.attrs["long_name"] = VARIABLES.get(name, name)
        for k, v in attrs.items():
            if v is None:
                continue
            if isinstance(v, bool):
                v = int(v)
            f.attrs[k] = v


def _append_log(store: Store, record: Mapping[str, Any]) -> None:
    """One JSON line, appended with a single write (atomic for lines this short on local disks)."""
    line = (json.dumps(_json_safe(dict(record)), separators=(",", ":")) + "\n").encode()
    fd = os.open(store.log_path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line)
    finally:
        os.close(fd)


def _point_attrs(point_values: Mapping[str, Any], model: str, key: str) -> dict[str, Any]:
    attrs: dict[str, Any] = {}
    for k, v in point_values.items():
        attrs[k] = int(v) if isinstance(v, bool) else v
    attrs.update(model=model, key=key, elastoquincke_version=__version__, store_version=STORE_VERSION)
    attrs["title"] = "elastoquincke sweep point: parameters, summary and decimated series"
    return attrs


def record_point(
    store: Store,
    task: Mapping[str, Any],
    *,
    status: str,
    run_status: str,
    message: str,
    summary: Mapping[str, Any] | None = None,
    ds=None,
    run_id: str | None = None,
    wall_time: float = math.nan,
    has_run: bool = False,
    extra: Mapping[str, Any] | None = None,
    log_event: str = "computed",
) -> dict[str, Any]:
    """Write the point file of ``task`` (atomically), append the log line and return the table row."""
    key = task["key"]
    run_id = run_id or uuid.uuid4().hex
    summary = dict(summary or {})
    series: dict[str, np.ndarray] = {}
    t_reached = math.nan
    if ds is not None and "t" in ds.variables and ds["t"].size:
        t = np.asarray(ds["t"].values, dtype=float)
        t_reached = float(t[-1])
        base = np.asarray(ds["omega"].values, dtype=float) if "omega" in ds.variables else t
        idx = decimate_indices(base, int(task.get("series_samples", DEFAULT_SERIES_SAMPLES)))
        series["t"] = t[idx]
        for name in SERIES_VARIABLES:
            if name in ds.variables and ds[name].dims == ds["t"].dims:
                series[name] = np.asarray(ds[name].values, dtype=float)[idx]
    attrs = _point_attrs(task["values"], task.get("model", "full"), key)
    if ds is not None and "stopped_when_decided" in ds.attrs:  # the run stopped when decided
        attrs.update(stopped_when_decided=str(ds.attrs["stopped_when_decided"]),
                     t_stopped=float(ds.attrs.get("t_stopped", t_reached)))
    attrs.update(
        status=status,
        run_status=run_status,
        message=str(message),
        wall_time_s=float(wall_time),
        t_reached=t_reached,
        run_id=run_id,
        host=socket.gethostname(),
        pid=os.getpid(),
        finished_at=datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        has_run=int(has_run),
        summary=json.dumps(_json_safe(summary)),
        series_decimation="min/max of omega in bins, at most "
        f"{task.get('series_samples', DEFAULT_SERIES_SAMPLES)} samples",
    )
    for k, v in (extra or {}).items():
        attrs[k] = v
    store.points_dir.mkdir(parents=True, exist_ok=True)
    _write_point_file(store.point_path(key), attrs, series)
    _append_log(
        store,
        {
            "event": log_event,
            "key": key,
            "run_id": run_id,
            "status": status,
            "host": attrs["host"],
            "pid": attrs["pid"],
            "wall_time_s": wall_time,
            "finished_at": attrs["finished_at"],
        },
    )
    return read_point_row(store.point_path(key))


@contextlib.contextmanager
def _point_lock(store: Store, key: str):
    """Exclusive lock of one point; yields True if another process held it (and we waited)."""
    path = store.lock_path(key)
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no locking
        yield False
        return
    fh = open(path, "a+")
    waited = False
    try:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            waited = True
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        except OSError:  # file system without locks (some network mounts): carry on unlocked
            pass
        yield waited
    finally:
        # the (empty) lock file stays: removing it could let two processes lock different inodes
        fh.close()
