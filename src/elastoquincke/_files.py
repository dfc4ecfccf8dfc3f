"""Small file helpers shared by every writer: atomic write-then-rename and the one-writer lock of a run.

* :func:`atomic_path` / :func:`atomic_write_text`: write under a temporary name in the same directory,
  then ``os.replace`` it onto the final name (atomic on POSIX): a file is either whole or absent, and
  the temporary file is removed whatever goes wrong (a full disk, a bug, Ctrl-C).
* :class:`RunLock`: an exclusive, non-blocking ``fcntl.flock`` on ``<output>.lock`` held for the
  whole of a run, so that two processes never write the same run; a second writer is refused before it
  touches anything.
"""

from __future__ import annotations

import contextlib
import os
import uuid
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_path", "atomic_write_text", "RunLock", "lock_path", "is_locked"]


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, hidden: bool = False,
                keep_suffix: bool = False) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it onto ``path``, else remove it.

    ``hidden=False`` names the temporary ``<name>.tmp`` (one writer at a time, e.g. under a
    :class:`RunLock`); ``hidden=True`` names it ``.<name>.<random>.tmp`` (safe with concurrent writers).
    ``keep_suffix=True`` names it ``.<stem>.<random><suffix>`` instead, for writers that choose the
    format from the extension (matplotlib's ``savefig``, Pillow).
    """
    path = Path(path)
    if keep_suffix:
        tmp = path.parent / f".{path.stem}.{uuid.uuid4().hex[:8]}{path.suffix}"
    elif hidden:
        tmp = path.parent / f".{path.name}.{uuid.uuid4().hex[:8]}.tmp"
    else:
        tmp = path.with_name(path.name + ".tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (temporary file + rename)."""
    path = Path(path)
    with atomic_path(path, hidden=True) as tmp:
        tmp.write_text(text)
    return path


def lock_path(path: str | os.PathLike) -> Path:
    """The lock file of a run's output: ``<name>.lock`` beside it."""
    path = Path(path)
    return path.with_name(path.name + ".lock")


class RunLock:
    """Exclusive ownership of a run's output ``path`` for as long as the lock is held.

    ``acquire()`` takes a non-blocking ``fcntl.flock`` on ``<path>.lock`` and raises
    :class:`BlockingIOError` when another process holds it. ``release()`` removes the lock file and
    releases it. The lock is bound to the open file: a killed process releases it, so a stale lock
    file never blocks a later run.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = lock_path(path)
        self._fd: int | None = None

    def acquire(self) -> RunLock:
        import fcntl

        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                raise BlockingIOError(f"{self.path} is held by another process") from None
            # the holder before us may have removed the file between our open and our lock: then we
            # hold a lock on a file nobody else can see; try again on the current one
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                self._fd = fd
                os.ftruncate(fd, 0)
                os.write(fd, f"{os.getpid()}\n".encode())
                return self
            os.close(fd)

    def release(self) -> None:
        if self._fd is None:
            return
        with contextlib.suppress(OSError):
            self.path.unlink()
        os.close(self._fd)
        self._fd = None

    @property
    def held(self) -> bool:
        return self._fd is not None

    def __enter__(self) -> RunLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


def is_locked(path: str | os.PathLike) -> bool:
    """Whether a live process holds the run lock of ``path`` (its run is still being written)."""
    import fcntl

    lp = lock_path(path)
    try:
        fd = os.open(lp, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except OSError:
        return True
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return False
    finally:
        os.close(fd)
