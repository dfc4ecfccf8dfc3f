"""SIGTERM as a clean interruption: a terminated run stops like Ctrl-C (status ``interrupted``)."""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator

__all__ = ["sigterm_as_interrupt"]


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt("terminated by signal")


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises ``KeyboardInterrupt("terminated by signal")``.

    The previous handler is restored on exit. Outside the main thread (where handlers cannot be set,
    e.g. under some test runners) the block runs unchanged.
    """
    try:
        previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    except ValueError:  # not in the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
