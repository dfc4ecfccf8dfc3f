"""Command-line interface: ``elastoquincke <command>``.

The commands live in the modules of this package, each adding to the group :data:`main`.
"""

from importlib import import_module

from ._app import main

# Each module registers its commands on import.
for _name in ("run", "theory", "minimal", "stability", "sweep", "figures", "ehd"):
    try:
        import_module(f"{__name__}.{_name}")
    except ModuleNotFoundError as _exc:  # a module not written yet
        if _exc.name != f"{__name__}.{_name}":
            raise

__all__ = ["main"]
