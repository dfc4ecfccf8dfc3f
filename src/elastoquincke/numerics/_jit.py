"""numba compilation of the hot kernels, and the package's one-time warnings.

Kernel modules decorate their functions with :func:`njit`, i.e. ``numba.njit(cache=True)``: machine
code cached on disk next to the module, so a new process only loads it. numba is a declared
dependency; importing this module imports it (the kernel modules are imported only when a stepper is
built, never on ``import elastoquincke``). With numba's own switch ``NUMBA_DISABLE_JIT=1`` the kernels
run as plain Python — correct, orders of magnitude slower — and :data:`COMPILED` is False so that the
steppers can say so (the paper scheme then uses its NumPy reference).
"""

from __future__ import annotations

import logging

import numba as _numba

log = logging.getLogger("elastoquincke.numerics")

#: False when numba's JIT is disabled (``NUMBA_DISABLE_JIT``): the kernels are then plain Python.
COMPILED = not _numba.config.DISABLE_JIT

_warned: set[str] = set()


def njit(fn):
    """``numba.njit(cache=True)``.

    ``error_model="numpy"``: a division by zero gives inf/nan (which the run control reports as a
    blow-up) instead of raising, and divisions need no zero test.
    """
    return _numba.njit(cache=True, nogil=True, error_model="numpy")(fn)


def warn_once(key: str, message: str) -> None:
    """Log ``message`` as a warning the first time ``key`` is seen in this process."""
    if key not in _warned:
        _warned.add(key)
        log.warning(message)
