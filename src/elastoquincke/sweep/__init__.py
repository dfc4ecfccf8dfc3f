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
  model; minimal-model points: the fields the two-rod model reads and its integrator's method, rtol,
  atol, max_step, see :func:`point_key`), so the same point always has the same file, whatever
  grid it belongs to: grids that overlap share their points.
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

Layout of this package (arrows point down: each module imports only those below it):

* :mod:`.driver` — :func:`run_sweep`, :func:`resume_sweep`, :func:`run_points`, the manifest;
* :mod:`.runners` — :class:`SweepRunner` (this process, a local pool, a Dask cluster);
* :mod:`.worker` — :func:`compute_point`, the unit of work (runs one point, writes its file);
* :mod:`.table` — :func:`build_table`, :func:`write_table`, :func:`load_table`, :func:`gridded`;
* :mod:`.store` — :class:`Store`, point files, their locks and the log;
* :mod:`.points` — the axes, :class:`Point`, :func:`point_key`, :func:`grid`.
"""

from . import store
from .driver import RunStats, SweepResult, load_manifest, resume_sweep, run_points, run_sweep
from .points import (
    AXIS_NAMES,
    DEFAULT_SERIES_SAMPLES,
    INTEGRATOR_NAMES,
    INTEGRATOR_ONLY_NAMES,
    MANIFEST_FORMAT,
    MAX_POINTS,
    MINIMAL_NUMERIC_NAMES,
    MODELS,
    NUMERIC_NAMES,
    PARAM_NAMES,
    SERIES_VARIABLES,
    STATUS_COLUMNS,
    STORE_VERSION,
    STREAM_MIN_STEPS,
    SUMMARY_COLUMNS,
    TABLE_COLUMNS,
    TABLE_INTERVAL_S,
    Point,
    allowed_names,
    canonical,
    default_cache_dir,
    grid,
    point_key,
)
from .runners import SweepRunner, WorkerCrash
from .store import Store, decimate_indices, read_point_row, record_point
from .table import build_table, gridded, load_table, write_table
from .worker import compute_point

# older import path of two shared helpers (their home: elastoquincke._json, elastoquincke._files)
_atomic_write_text = store._atomic_write_text
_json_safe = store._json_safe

__all__ = [
    "PARAM_NAMES",
    "NUMERIC_NAMES",
    "AXIS_NAMES",
    "INTEGRATOR_NAMES",
    "INTEGRATOR_ONLY_NAMES",
    "allowed_names",
    "MINIMAL_NUMERIC_NAMES",
    "TABLE_COLUMNS",
    "SUMMARY_COLUMNS",
    "STATUS_COLUMNS",
    "MODELS",
    "Point",
    "point_key",
    "grid",
    "Store",
    "SweepRunner",
    "WorkerCrash",
    "SweepResult",
    "RunStats",
    "compute_point",
    "record_point",
    "read_point_row",
    "run_points",
    "run_sweep",
    "resume_sweep",
    "load_manifest",
    "load_table",
    "write_table",
    "build_table",
    "gridded",
    "decimate_indices",
    "DEFAULT_SERIES_SAMPLES",
    "SERIES_VARIABLES",
    "STREAM_MIN_STEPS",
    "STORE_VERSION",
    "MANIFEST_FORMAT",
    "MAX_POINTS",
    "TABLE_INTERVAL_S",
    "default_cache_dir",
    "canonical",
]
