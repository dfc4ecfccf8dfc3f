"""A live explorer in the browser: ``elastoquincke explore`` (docs/explore.md).

The simulation runs in this process with the simulator's compiled stepper (:mod:`.engine`); a small
web server of the standard library (:mod:`.server`) sends its frames to one static page
(``index.html``) as server-sent events and takes the page's controls as JSON; :mod:`.export` writes the
current parameters as a TOML file and an ``elastoquincke run`` command. No dependency beyond the core.

    from elastoquincke.explore import Explorer, make_server
    server = make_server(Explorer(speed=20.0), port=8765)
    print(server.url); server.serve_forever()
"""

from .engine import DEFAULT_NUMERICS, DEFAULT_PARAMS, Explorer
from .export import to_command, to_toml
from .server import ExplorerServer, make_server

__all__ = ["Explorer", "ExplorerServer", "make_server", "to_toml", "to_command", "DEFAULT_PARAMS",
           "DEFAULT_NUMERICS"]
