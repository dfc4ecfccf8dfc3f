"""Parameter sweeps: a grid of runs on the local cores or on a Dask cluster, safe to kill and restart.

A sweep is a list of :class:`Point` s — one (``Params``, ``Numerics``) pair each, usually the product
of a few axes (:func:`grid`) — and a *store* directory holding one small file per finished point::

    DIR/manifest.json        the grid (axes, fixed values, the key of every point, in order)
    DIR/points/<key>.nc      one finished point: parameters, summary, status, decimated Ω(t)
    DIR/runs/<key>.nc        the full run of a point (only with ``keep_runs=True``)
    DIR/partial/<key>.nc     a run in progress, checkpointed; resumed if the sweep is restarted
    DIR/log.jsonl            one line per point computed (run id, host, pid, wall time)
    DIR/summary.csv, .nc     the table: one row per point of the grid

Restart safety
--------------
* A point is *finished* when ``points/<key>.nc`` exists. That file is written to a temporary name in
  the same directory and renamed (``os.replace``, atomic on POSIX), so it is either complete or
  absent; a sweep killed at any moment and started again skips every finished point and computes
  each missing one once.
* ``<key>`` is a stable function of the parameters: a readable prefix (``E1.5_mu635_alpha0.3``) and
  a SHA-256 digest of the canonical JSON of every field of ``Params`` and ``Numerics`` (and the
  model), so the same point always has the same file, whatever grid it belongs to: grids that
  overlap share their points.
* While a point runs, its run streams to ``partial/<key>.nc`` with the simulator's checkpoints; a
  point interrupted by a kill (worker processes get SIGTERM when the driver dies, on Linux) continues
  from its last checkpoint on restart instead of from t = 0 (:func:`elastoquincke.simulation.resume`,
  bit for bit).
* Each point holds an exclusive lock (``flock``) while it is computed, so two sweeps sharing a store
  never compute the same point at the same time: the second waits and then reads the result.
* A point that fails — a numerical blow-up, an exception, a worker process that dies — is recorded
  as ``status="failed"`` with its message and is not recomputed on restart unless
  ``retry_failed=True`` (``--retry-failed``); the sweep goes on.

Where points run (:class:`SweepRunner`): in this process (``workers=1``), a local
:class:`~concurrent.futures.ProcessPoolExecutor` (default: all cores) or a Dask distributed cluster
(``scheduler="tcp://host:8786"``, a scheduler file, a ``Client`` or a cluster object). Workers write
the point files themselves, so a cluster needs a file system shared with the machine that starts the
sweep (as is usual on HPC systems); see ``docs/sweeps.md`` for dask-jobqueue on SLURM/PBS.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime
import hashlib
import itertools
import json
import logging
import math
import os
import signal
import socket
import sys
import time
import traceback
import uuid
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._version import __version__
from .params import Numerics, ParameterError, Params

__all__ = [
    "PARAM_NAMES",
    "NUMERIC_NAMES",
    "AXIS_NAMES",
    "TABLE_COLUMNS",
    "SUMMARY_COLUMNS",
    "MODELS",
    "Point",
    "point_key",
    "grid",
    "Store",
    "SweepRunner",
    "SweepResult",
    "compute_point",
    "run_points",
    "run_sweep",
    "resume_sweep",
    "load_manifest",
    "load_table",
    "build_table",
    "gridded",
    "decimate_indices",
    "DEFAULT_SERIES_SAMPLES",
    "default_cache_dir",
    "canonical",
]

log = logging.getLogger(__name__)

#: Names of the physical and numerical parameters, as the CLI and the files spell them.
PARAM_NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Params))
NUMERIC_NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Numerics))
AXIS_NAMES: tuple[str, ...] = PARAM_NAMES + NUMERIC_NAMES

#: ``full``: :func:`elastoquincke.simulate` (sphere + filament, or a lone sphere with
#: ``filament=False``); ``minimal``: the two-rod model of §5 (:func:`elastoquincke.minimal.simulate_minimal`).
MODELS = ("full", "minimal")

#: Summary quantities copied from :func:`elastoquincke.analysis.summarize` into the table.
SUMMARY_COLUMNS: tuple[str, ...] = (
    "regime",
    "omega_amplitude",
    "omega_mean",
    "period",
    "growth_rate",
    "growth_rate_stderr",
    "frequency",
    "swim_speed",
    "omega1_amplitude",
    "reason",
)
#: Bookkeeping columns: ``status`` is ``completed``, ``failed`` or (not yet run) ``pending``;
#: ``run_status`` the simulator's own status (``completed``, ``blown_up``, ``error``, ``crashed``).
STATUS_COLUMNS: tuple[str, ...] = ("status", "run_status", "message", "wall_time_s", "t_reached", "key")
TABLE_COLUMNS: tuple[str, ...] = AXIS_NAMES + ("model",) + SUMMARY_COLUMNS + STATUS_COLUMNS

#: Decimated Ω(t) kept in a point file: at most this many samples (min/max per bin, see
#: :func:`decimate_indices`), enough to draw Ω(t) of a long run faithfully.
DEFAULT_SERIES_SAMPLES = 4000
#: Variables kept (decimated) in a point file when the run has them.
SERIES_VARIABLES = ("omega", "y_p", "z_p", "omega1", "theta1")
#: Runs of at least this many time steps stream to ``partial/`` with checkpoints (a killed point
#: continues from there); shorter ones run in memory, which saves the cost of the part files (about a
#: second per run) and loses at most a short run when killed.
STREAM_MIN_STEPS = 20_000
#: Bump to invalidate every stored point (part of each key).
STORE_VERSION = 1
MANIFEST_FORMAT = "elastoquincke-sweep"
#: While a sweep runs its table is rewritten at most this often (seconds).
TABLE_INTERVAL_S = 30.0
#: Temporary files older than this are left-overs of killed writers and are removed.
STALE_TMP_S = 3600.0

_THREAD_ENV = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMBA_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
)


# --------------------------------------------------------------------------------------------------
# points and grids
# --------------------------------------------------------------------------------------------------
def _canon(name: str, value: Any) -> Any:
    """A canonical value of parameter ``name``: int ``n``, bool ``filament``, str ``scheme``, and
    floats rounded to 12 significant digits (so that a range 0.1:0.5:0.1 gives 0.3, not
    0.30000000000000004, and the same point always has the same key)."""
    if name == "n":
        v = float(value)
        if not v.is_integer():
            raise ParameterError(f"n (grid points on the filament) must be an integer, got {value!r}")
        return int(v)
    if name == "filament":
        if isinstance(value, str):
            low = value.strip().lower()
            if low in ("1", "true", "yes"):
                return True
            if low in ("0", "false", "no"):
                return False
            raise ParameterError(f"filament must be true or false, got {value!r}")
        return bool(value)
    if name == "scheme":
        return str(value)
    if isinstance(value, (bool, np.bool_)):
        raise ParameterError(f"{name} must be a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    return float(f"{v:.12g}")


def canonical(name: str, value: Any) -> Any:
    """The canonical value of a parameter as it appears in keys, files and tables."""
    return _canon(name, value)


def default_cache_dir() -> Path:
    """``$ELASTOQUINCKE_CACHE`` if set, else ``~/.cache/elastoquincke``."""
    env = os.environ.get("ELASTOQUINCKE_CACHE")
    if env:
        return Path(env).expanduser()
    return Path.home() / ".cache" / "elastoquincke"


def _fmt(v: float) -> str:
    return f"{v:.10g}"


def point_key(params: Params, numerics: Numerics, model: str = "full") -> str:
    """Stable file name of a point: readable prefix + SHA-256 of every parameter (see module doc)."""
    values = {**params.to_dict(), **numerics.to_dict(), "model": model, "store_version": STORE_VERSION}
    text = json.dumps(values, sort_keys=True, separators=(",", ":"))
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    prefix = "" if model == "full" else f"{model}_"
    if not params.filament:
        prefix += "sphere_"
    return f"{prefix}E{_fmt(params.E)}_mu{_fmt(params.mu)}_alpha{_fmt(params.alpha)}_{digest}"


@dataclasses.dataclass(frozen=True)
class Point:
    """One run of a sweep: the physical groups, the numerics and the model."""

    params: Params
    numerics: Numerics
    model: str = "full"

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ParameterError(f"model must be one of {', '.join(MODELS)}, got {self.model!r}")

    @classmethod
    def from_values(cls, values: Mapping[str, Any], model: str = "full") -> Point:
        """Build from a flat mapping of parameter names (``E``, ``mu``, ``dt``, …) to values."""
        unknown = sorted(set(values) - set(AXIS_NAMES))
        if unknown:
            raise ParameterError(
                f"unknown parameter(s) {', '.join(unknown)}; allowed: {', '.join(AXIS_NAMES)}"
            )
        missing = [k for k in ("E", "mu", "alpha") if values.get(k) is None]
        if missing:
            raise ParameterError("missing " + ", ".join(missing) + " (give a value, a list or a range)")
        p = {k: _canon(k, v) for k, v in values.items() if k in PARAM_NAMES and v is not None}
        n = {k: _canon(k, v) for k, v in values.items() if k in NUMERIC_NAMES and v is not None}
        return cls(Params(**p), Numerics(**n), model)

    def values(self) -> dict[str, Any]:
        """Every parameter as a flat dict (the table's leading columns)."""
        return {**self.params.to_dict(), **self.numerics.to_dict()}

    @property
    def key(self) -> str:
        return point_key(self.params, self.numerics, self.model)

    def label(self) -> str:
        return f"E={_fmt(self.params.E)} mu={_fmt(self.params.mu)} alpha={_fmt(self.params.alpha)}"


def _axis_values(name: str, values: Any) -> list[Any]:
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        values = [values]
    out: list[Any] = []
    for v in values:
        c = _canon(name, v)
        if c not in out:
            out.append(c)
    if not out:
        raise ParameterError(f"axis {name} has no values")
    return out


def grid(
    axes: Mapping[str, Any], base: Mapping[str, Any] | None = None, *, model: str = "full"
) -> list[Point]:
    """The product of ``axes`` (name → value or list of values) over ``base`` (fixed values).

    Axes are taken in the canonical order of :data:`AXIS_NAMES` (``E``, ``mu``, ``alpha``, … ``n``,
    ``dt``, ``t_end`` …), the last varying fastest; duplicate points are dropped. Every point is
    validated (``ParameterError`` names the parameter).
    """
    unknown = sorted((set(axes) | set(base or {})) - set(AXIS_NAMES))
    if unknown:
        raise ParameterError(f"unknown parameter(s) {', '.join(unknown)}; allowed: {', '.join(AXIS_NAMES)}")
    names = [n for n in AXIS_NAMES if n in axes and axes[n] is not None]
    lists = [_axis_values(n, axes[n]) for n in names]
    points: list[Point] = []
    seen: set[str] = set()
    for combo in itertools.product(*lists):
        values = {k: v for k, v in (base or {}).items() if v is not None}
        values.update(zip(names, combo))
        p = Point.from_values(values, model)
        if p.key not in seen:
            seen.add(p.key)
            points.append(p)
    return points


# --------------------------------------------------------------------------------------------------
# the store
# --------------------------------------------------------------------------------------------------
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
        from .io import open_run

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
            row[k] = bool(v) if k == "filament" else (int(v) if k == "n" else v)
    row["model"] = attrs.get("model", "full")
    summary = _parse_summary(attrs.get("summary", "{}"))
    for k in SUMMARY_COLUMNS:
        row[k] = summary.get(k, "" if k in ("regime", "reason") else math.nan)
    for k in STATUS_COLUMNS:
        row[k] = attrs.get(k, "")
    row["run_id"] = attrs.get("run_id", "")
    row["has_run"] = bool(attrs.get("has_run", 0))
    return row


# --------------------------------------------------------------------------------------------------
# computing one point (runs in a worker)
# --------------------------------------------------------------------------------------------------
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


def _summarize(ds, model: str) -> dict[str, Any]:
    if model == "minimal":
        from .minimal import summarize_minimal

        return dict(summarize_minimal(ds))
    try:
        from .analysis import summarize
    except ImportError:  # pragma: no cover - older layout
        from .analysis.summary import summarize
    return dict(summarize(ds))


def _run_full(point: Point, partial: Path, stream: bool = True):
    """Simulate (or continue from the checkpoint of ``partial``) and return the Result.

    With ``stream`` the run goes to ``partial`` with checkpoints (a kill loses at most a few seconds);
    without it (short runs) it stays in memory, which is much cheaper than writing part files."""
    global _IN_SIMULATION
    from .simulation import resume, simulate

    if _partial_exists(partial):
        try:
            from .io import load_state, read_run_attrs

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
    from .io import parts_dir

    return parts_dir(partial)


def _partial_exists(partial: Path) -> bool:
    """A run in progress: its file, or the part files the simulator streams before merging them."""
    from .io import has_run_data

    return has_run_data(partial)


def _remove_partial(partial: Path, *, keep_file: bool = False) -> None:
    import shutil

    if not keep_file:
        partial.unlink(missing_ok=True)
    shutil.rmtree(_parts(partial), ignore_errors=True)
    partial.with_name(partial.name + ".tmp").unlink(missing_ok=True)


def _run_minimal(point: Point):
    global _IN_SIMULATION
    from .minimal import simulate_minimal

    nm = point.numerics
    _IN_SIMULATION = True
    try:
        return simulate_minimal(
            point.params, t_end=nm.t_end, theta0=nm.theta0, eps_P=nm.eps_P, save_every=nm.save_every
        )
    finally:
        _IN_SIMULATION = False


def _json_safe(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _json_safe(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    return str(obj)


def _write_point_file(path: Path, attrs: Mapping[str, Any], series: Mapping[str, np.ndarray]) -> None:
    """Write a point file atomically: a temporary file in the same directory, then ``os.replace``."""
    import h5netcdf

    from .io import VARIABLES

    tmp = path.parent / f".{path.name}.{uuid.uuid4().hex[:8]}.tmp"
    try:
        with h5netcdf.File(tmp, "w") as f:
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
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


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
            summary = _summarize(ds, model)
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
        tmp = run_path.parent / f".{run_path.name}.{uuid.uuid4().hex[:8]}.tmp"
        try:
            ds.to_netcdf(tmp, engine="h5netcdf")
            os.replace(tmp, run_path)
            has_run = True
        finally:
            tmp.unlink(missing_ok=True)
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


# --------------------------------------------------------------------------------------------------
# where points run
# --------------------------------------------------------------------------------------------------
class WorkerCrash(RuntimeError):
    """A worker process died while computing a point."""


def _local_cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class SweepRunner:
    """Runs :func:`compute_point` tasks in this process, a local process pool or a Dask cluster.

    Parameters
    ----------
    workers
        Local worker processes (default: all cores this process may use). ``1`` runs the points in
        this process, one after the other.
    scheduler
        A Dask scheduler address (``"tcp://host:8786"``), a :class:`distributed.Client`, or a cluster
        object (``LocalCluster``, dask-jobqueue's ``SLURMCluster`` …). Overrides ``workers``.
    scheduler_file
        A Dask scheduler file (``dask scheduler --scheduler-file …``, dask-mpi).

    A runner can be reused for several sweeps (the pool or the client stay open); use it as a
    context manager or call :meth:`close`.
    """

    def __init__(
        self, workers: int | None = None, *, scheduler: Any = None, scheduler_file: str | None = None
    ):
        if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
            raise ParameterError(f"workers must be a whole number >= 1, got {workers!r}")
        self.workers = int(workers) if workers is not None else _local_cores()
        self.scheduler = scheduler
        self.scheduler_file = scheduler_file
        self._pool = None
        self._client = None
        self._own_client = False

    # ---- description
    @property
    def kind(self) -> str:
        if self.scheduler is not None or self.scheduler_file is not None:
            return "dask"
        return "serial" if self.workers == 1 else "pool"

    def describe(self) -> str:
        if self.kind == "dask":
            where = (
                self.scheduler_file or getattr(self.scheduler, "scheduler_address", None) or self.scheduler
            )
            if hasattr(self.scheduler, "scheduler") and hasattr(self.scheduler.scheduler, "address"):
                where = self.scheduler.scheduler.address
            return f"dask cluster at {where}"
        if self.kind == "serial":
            return "this process"
        return f"{self.workers} local worker processes"

    # ---- lifecycle
    def __enter__(self) -> SweepRunner:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self._client is not None and self._own_client:
            self._client.close()
        self._client = None

    def _abandon_pool(self, terminate: bool = False) -> None:
        """Drop the pool; with ``terminate`` its workers get SIGTERM (they checkpoint and exit)."""
        if self._pool is not None:
            procs = list(getattr(self._pool, "_processes", {}).values()) if terminate else []
            self._pool.shutdown(wait=False, cancel_futures=True)
            for p in procs:
                with contextlib.suppress(Exception):
                    p.terminate()
            self._pool = None

    def _get_pool(self):
        if self._pool is None:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            # spawn: a fresh interpreter per worker (no fork of a process with threads)
            self._pool = ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=multiprocessing.get_context("spawn"),
                initializer=_worker_init,
            )
        return self._pool

    def _get_client(self):
        if self._client is None:
            from distributed import Client

            sch = self.scheduler
            if sch is not None and hasattr(sch, "submit") and hasattr(sch, "gather"):
                self._client, self._own_client = sch, False  # a Client
            elif self.scheduler_file is not None:
                self._client, self._own_client = Client(scheduler_file=str(self.scheduler_file)), True
            else:
                self._client, self._own_client = Client(sch), True  # an address or a cluster object
        return self._client

    # ---- running
    def map(self, tasks: Sequence[Mapping[str, Any]]) -> Iterator[tuple[Mapping[str, Any], Any]]:
        """Yield ``(task, result)`` as tasks finish; ``result`` is the dict of :func:`compute_point`
        or an exception (e.g. :class:`WorkerCrash`) for a task that could not run."""
        if not tasks:
            return
        if self.kind == "serial" or (self.kind == "pool" and len(tasks) == 1 and self._pool is None):
            for t in tasks:
                yield t, compute_point(t)
        elif self.kind == "pool":
            yield from self._map_pool(list(tasks))
        else:
            yield from self._map_dask(list(tasks))

    def _map_pool(self, tasks: list[Mapping[str, Any]]):
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        crashes: dict[str, int] = {}
        queue = list(tasks)
        with _single_threaded_children():
            while queue:
                pool = self._get_pool()
                futures = {pool.submit(compute_point, t): t for t in queue}
                queue = []
                broken = False
                try:
                    pending = set(futures)
                    while pending:
                        done, pending = wait(pending, return_when=FIRST_COMPLETED)
                        for fut in done:
                            t = futures[fut]
                            try:
                                yield t, fut.result()
                            except BrokenProcessPool:
                                broken = True
                                crashes[t["key"]] = crashes.get(t["key"], 0) + 1
                                if crashes[t["key"]] >= 2:
                                    yield (
                                        t,
                                        WorkerCrash(
                                            "a worker process died twice while computing this point "
                                            "(killed, out of memory or a crash in compiled code)"
                                        ),
                                    )
                                else:
                                    queue.append(t)
                            except Exception as exc:
                                yield t, exc
                except BaseException:
                    self._abandon_pool(terminate=True)
                    raise
                if broken:
                    log.warning("a worker process died; restarting the pool for %d point(s)", len(queue))
                    self._abandon_pool()

    def _map_dask(self, tasks: list[Mapping[str, Any]]):
        from distributed import as_completed

        client = self._get_client()
        futures = {}
        for t in tasks:
            fut = client.submit(
                compute_point,
                dict(t),
                key=f"elastoquincke-point-{t['key']}-{uuid.uuid4().hex[:6]}",
                pure=False,
            )
            futures[fut] = t
        try:
            for fut in as_completed(list(futures)):
                t = futures[fut]
                try:
                    yield t, fut.result()
                except Exception as exc:  # KilledWorker, a lost connection …
                    yield t, exc
        except BaseException:
            client.cancel(list(futures))
            raise


@contextlib.contextmanager
def _single_threaded_children():
    """Worker processes inherit one BLAS/OpenMP/numba thread each (no oversubscription)."""
    old = {k: os.environ.get(k) for k in _THREAD_ENV}
    for k in _THREAD_ENV:
        os.environ.setdefault(k, "1")
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


# --------------------------------------------------------------------------------------------------
# driving a list of points
# --------------------------------------------------------------------------------------------------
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
                raise KeyboardInterrupt(res.get("message", "interrupted"))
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


# --------------------------------------------------------------------------------------------------
# sweeps: grid + manifest + table
# --------------------------------------------------------------------------------------------------
def _pending_row(point: Point) -> dict[str, Any]:
    row: dict[str, Any] = {**point.values(), "model": point.model}
    for k in SUMMARY_COLUMNS:
        row[k] = "" if k in ("regime", "reason") else math.nan
    row.update(
        status="pending",
        run_status="",
        message="not computed yet",
        wall_time_s=math.nan,
        t_reached=math.nan,
        key=point.key,
    )
    return row


def build_table(points: Sequence[Point], rows: Mapping[str, Mapping[str, Any]]):
    """A :class:`pandas.DataFrame` with one row per point (in order) and :data:`TABLE_COLUMNS`."""
    import pandas as pd

    records = []
    for p in points:
        r = rows.get(p.key)
        if r is None:
            records.append(_pending_row(p))
        else:
            rec = {**p.values(), "model": p.model}
            rec.update({k: r.get(k) for k in SUMMARY_COLUMNS + STATUS_COLUMNS})
            rec["key"] = p.key
            records.append(rec)
    return pd.DataFrame.from_records(records, columns=list(TABLE_COLUMNS))


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.parent / f".{path.name}.{uuid.uuid4().hex[:8]}.tmp"
    tmp.write_text(text)
    os.replace(tmp, path)


def write_table(
    out_dir: str | os.PathLike, table, *, attrs: Mapping[str, Any] | None = None
) -> tuple[Path, Path]:
    """Write ``summary.csv`` and ``summary.nc`` (dimension ``point``) atomically; return their paths."""
    import xarray as xr

    out_dir = Path(out_dir)
    csv = out_dir / "summary.csv"
    nc = out_dir / "summary.nc"
    text = table.to_csv(index=False, float_format="%.10g")
    if nc.exists() and csv.exists() and csv.read_text() == text:
        return csv, nc  # nothing changed since the last write (a sweep that found every point done)
    _atomic_write_text(csv, text)
    df = table.copy()
    for c in ("regime", "reason", "status", "run_status", "message", "key", "model", "scheme"):
        if c in df:
            df[c] = df[c].fillna("").astype(str)
    df["filament"] = df["filament"].astype(int)
    ds = xr.Dataset.from_dataframe(df.rename_axis("point"))
    for name in ds.data_vars:
        ds[name].attrs["units"] = "1" if ds[name].dtype.kind in "fiu" and name != "wall_time_s" else ""
    ds["wall_time_s"].attrs["units"] = "s"
    ds.attrs.update(
        {
            k: (json.dumps(_json_safe(v)) if isinstance(v, (dict, list)) else v)
            for k, v in (attrs or {}).items()
        }
    )
    ds.attrs["elastoquincke_version"] = __version__
    tmp = out_dir / f".summary.nc.{uuid.uuid4().hex[:8]}.tmp"
    try:
        ds.to_netcdf(tmp, engine="h5netcdf")
        os.replace(tmp, nc)
    finally:
        if tmp.exists():
            tmp.unlink()
    return csv, nc


def load_table(out_dir: str | os.PathLike):
    """The table ``summary.csv`` of a sweep directory as a DataFrame."""
    import pandas as pd

    path = Path(out_dir) / "summary.csv"
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist: run the sweep first")
    df = pd.read_csv(path, keep_default_na=False, na_values=["", "nan", "NaN"])
    for c in ("regime", "reason", "status", "run_status", "message", "key", "model", "scheme"):
        if c in df:
            df[c] = df[c].fillna("").astype(str)
    for c in AXIS_NAMES:  # the CSV writes 600.0 as 600: give every parameter its own type back
        if c not in df:
            continue
        if c == "n":
            df[c] = df[c].astype(int)
        elif c == "filament":
            df[c] = df[c].astype(str).str.lower().isin(["true", "1"])
        elif c != "scheme":
            df[c] = df[c].astype(float)
    return df


def gridded(table, axes: Sequence[str] | None = None):
    """The table as an :class:`xarray.Dataset` on the swept axes (e.g. ``ds.omega_amplitude.sel(E=1.5)``)."""
    import xarray as xr

    if axes is None:
        axes = [c for c in AXIS_NAMES if c in table and table[c].nunique() > 1]
    df = table.set_index(list(axes)) if axes else table
    return xr.Dataset.from_dataframe(df)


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
        "axes": {k: _axis_values(k, axes[k]) for k in AXIS_NAMES if k in axes and axes[k] is not None},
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
