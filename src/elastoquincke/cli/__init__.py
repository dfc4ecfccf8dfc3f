"""Command-line interface: ``elastoquincke <command>``.

:data:`main` is the click group of :mod:`._app`; the commands live in the modules of this package and
are imported on demand from the table :data:`._app.COMMANDS`, so ``elastoquincke --help`` stays fast.
"""

from ._app import COMMANDS, main

__all__ = ["COMMANDS", "main"]
