"""The explorer's web server: the standard library's threading HTTP server, server-sent events.

Endpoints (all on ``127.0.0.1`` by default; nothing here is meant to face a network):

``GET /``
    The page (``index.html`` of this package: one static HTML + JavaScript file).
``GET /events``
    Server-sent events (``text/event-stream``): one ``data:`` line of JSON per frame, at most ``fps``
    per second — the filament r(s) − x_p (in 3D with its x component too, and e_p, Ω as 3-vectors), θ,
    Ω, the new (t, Ω) samples of the trace (3D: |Ω|), the mode (motion, eps_P_out, scheme), the measurements
    (:meth:`.engine.Explorer.metrics`), the measured simulated-time rate, pause state and message.
``GET /state``
    One JSON object: parameters, numerics, speed, t, measurements (:meth:`.engine.Explorer.snapshot`).
``POST /control``
    A JSON object ``{"action": "set", "values": {"mu": "2000", ...}}`` (values as numbers or text;
    ``E``, ``mu``, ``alpha``, ``n``, ``dt``, ``speed``, ``motion`` (``"planar"`` or ``"3d"``),
    ``eps_P_out``; the last four restart the run), or ``{"action": "pause" | "resume" | "toggle" |
    "reset" | "perturb"}``. Answers ``{"ok": true, ...}``, or status 400 with ``{"ok": false,
    "error": "<the ParameterError text>"}`` — invalid input changes nothing and the server keeps running.
``GET /export``
    ``{"toml": ..., "command": ...}``: the current parameters as a TOML file for
    ``elastoquincke run --config`` and as an ``elastoquincke run`` command (:mod:`.export`).
``GET /export.toml``
    The same TOML as a file download.
"""

from __future__ import annotations

import json
import logging
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any

from .._json import json_safe
from ..params import ParameterError
from .engine import Explorer
from .export import to_command, to_toml

__all__ = ["ExplorerServer", "make_server", "page_html"]

log = logging.getLogger(__name__)

#: Largest request body accepted by POST /control (bytes).
MAX_BODY = 64 * 1024


def page_html() -> bytes:
    """The page, ``index.html`` shipped in this package."""
    return resources.files(__package__).joinpath("index.html").read_bytes()


def _dumps(obj: Any) -> bytes:
    return json.dumps(json_safe(obj), allow_nan=False, separators=(",", ":")).encode()


class _Handler(BaseHTTPRequestHandler):
    server: ExplorerServer
    server_version = "elastoquincke-explore"
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002  (the base class's name)
        log.debug("%s - %s", self.address_string(), format % args)

    # ---- helpers
    def _send(self, status: int, body: bytes, content_type: str, extra: dict[str, str] | None = None) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        for k, v in (extra or {}).items():
            self.send_header(k, v)
        self.end_headers()
        self.wfile.write(body)

    def _json(self, status: int, obj: Any) -> None:
        self._send(status, _dumps(obj), "application/json")

    # ---- GET
    def do_GET(self) -> None:  # noqa: N802  (the base class's name)
        path = self.path.split("?", 1)[0]
        ex = self.server.explorer
        if path in ("/", "/index.html"):
            self._send(200, page_html(), "text/html; charset=utf-8")
        elif path == "/events":
            self._events()
        elif path == "/state":
            self._json(200, ex.snapshot())
        elif path == "/export":
            self._json(200, {"toml": to_toml(ex.params, ex.numerics),
                             "command": to_command(ex.params, ex.numerics)})
        elif path == "/export.toml":
            self._send(200, to_toml(ex.params, ex.numerics).encode(), "application/toml; charset=utf-8",
                       {"Content-Disposition": 'attachment; filename="explore.toml"'})
        else:
            self._json(404, {"ok": False, "error": f"no such page: {path}"})

    def _events(self) -> None:
        ex = self.server.explorer
        self.send_response(200)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.send_header("Connection", "close")
        self.end_headers()
        self.close_connection = True
        seq, index = 0, 0
        first = True
        try:
            while not ex.stopped and not self.server.closing.is_set():
                frame = ex.wait_frame(seq, timeout=1.0)
                if frame is None:
                    self.wfile.write(b": keep-alive\n\n")
                    self.wfile.flush()
                    continue
                seq = frame.seq
                if first:  # a new page gets the recent trace too
                    index, first = max(0, frame.n_samples - 4000), False
                index, trace = ex.samples_since(index)
                self.wfile.write(b"data: " + _dumps(ex.frame_dict(frame, trace)) + b"\n\n")
                self.wfile.flush()
        except (BrokenPipeError, ConnectionResetError, ConnectionAbortedError):
            pass  # the page went away

    # ---- POST
    def do_POST(self) -> None:  # noqa: N802
        path = self.path.split("?", 1)[0]
        if path != "/control":
            self._json(404, {"ok": False, "error": f"no such endpoint: {path}"})
            return
        try:
            length = int(self.headers.get("Content-Length") or 0)
        except ValueError:
            length = -1
        if not 0 <= length <= MAX_BODY:
            self._json(400, {"ok": False, "error": f"request body must be 0 to {MAX_BODY} bytes"})
            return
        try:
            msg = json.loads(self.rfile.read(length) or b"{}")
            if not isinstance(msg, dict):
                raise ValueError("not an object")
        except ValueError as exc:
            self._json(400, {"ok": False, "error": f"the request is not a JSON object ({exc})"})
            return
        try:
            self._json(200, {"ok": True, **self.server.control(msg)})
        except ParameterError as exc:
            self._json(400, {"ok": False, "error": str(exc).splitlines()[0] if str(exc) else repr(exc)})


class ExplorerServer(ThreadingHTTPServer):
    """A :class:`ThreadingHTTPServer` serving one :class:`.engine.Explorer` (module docstring)."""

    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, explorer: Explorer, host: str = "127.0.0.1", port: int = 0) -> None:
        self.explorer = explorer
        self.closing = threading.Event()
        self._serving = False
        super().__init__((host, port), _Handler)

    def serve_forever(self, poll_interval: float = 0.5) -> None:
        self._serving = True
        super().serve_forever(poll_interval)

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        return f"http://{host}:{port}/"

    def control(self, msg: dict[str, Any]) -> dict[str, Any]:
        """Apply one control message; ParameterError for anything invalid (nothing changed then)."""
        ex = self.explorer
        action = msg.get("action", "set")
        if action == "set":
            values = msg.get("values", {})
            if not isinstance(values, dict):
                raise ParameterError(f"values must be an object of name: value, got {values!r}")
            settings = ex.set(values)
            return {"settings": settings}
        simple = {"pause": ex.pause, "resume": ex.resume, "toggle": ex.toggle_pause,
                  "reset": ex.reset, "perturb": ex.perturb}
        if action not in simple:
            raise ParameterError(f"unknown action {action!r}; known: set, {', '.join(simple)}")
        simple[action]()
        return {}

    def serve_in_thread(self) -> threading.Thread:
        """Serve requests in a daemon thread (for tests and notebooks); returns the thread."""
        th = threading.Thread(target=self.serve_forever, name="elastoquincke-explore-http", daemon=True)
        th.start()
        return th

    def close(self) -> None:
        """Stop serving, the simulation and every event stream."""
        self.closing.set()
        self.explorer.stop()
        if self._serving:  # shutdown() waits for serve_forever() to return: only if it ever ran
            self.shutdown()
        self.server_close()


def make_server(explorer: Explorer | None = None, *, host: str = "127.0.0.1",
                port: int = 0) -> ExplorerServer:
    """A server for ``explorer`` (default: a new :class:`Explorer`) on ``host:port`` (0: a free port),
    its simulation started; call ``serve_forever()`` or :meth:`ExplorerServer.serve_in_thread`."""
    explorer = (explorer or Explorer()).start()
    try:
        return ExplorerServer(explorer, host, port)
    except Exception:
        explorer.stop()
        raise
