"""Optional numba compilation of the hot kernels, with a plain-Python fallback.

Kernel modules decorate their functions with :func:`njit`. When numba imports, that is
``numba.njit(cache=True)`` (machine code cached on disk next to the module, so a new process only
loads it); when it does not, the functions stay plain Python — correct, but orders of magnitude
slower — and :data:`HAVE_NUMBA` is False so that the steppers can pick their NumPy path and say so.
"""

from __future__ import annotations

import logging

log = logging.getLogger("elastoquincke.numerics")

try:  # pragma: no branch - which branch runs depends on the environment
    import numba as _numba
except ImportError:  # numba is a declared dependency, but a broken install must not stop the package
    _numba = None

#: True when numba imported (compilation itself may still fail; the steppers check that too).
HAVE_NUMBA = _numba is not None

_warned: set[str] = set()


def njit(fn):
    """``numba.njit(cache=True)`` when numba is importable, else the function unchanged.

    ``error_model="numpy"``: a division by zero gives inf/nan (which the run control reports as a
    blow-up) instead of raising, and divisions need no zero test.
    """
    if _numba is None:
        return fn
    return _numba.njit(cache=True, nogil=True, error_model="numpy")(fn)


def warn_once(key: str, message: str) -> None:
    """Log ``message`` as a warning the first time ``key`` is seen in this process."""
    if key not in _warned:
        _warned.add(key)
        log.warning(message)
