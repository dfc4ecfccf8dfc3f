"""Where points run: this process, a local process pool or a Dask cluster (:class:`SweepRunner`)."""

from __future__ import annotations

import contextlib
import logging
import os
import uuid
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

from ..params import ParameterError
from .worker import _worker_init, compute_point

__all__ = ["SweepRunner", "WorkerCrash"]

log = logging.getLogger("elastoquincke.sweep")

_THREAD_ENV = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMBA_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
)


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
