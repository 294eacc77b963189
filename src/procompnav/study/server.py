"""The study's web server (standard library only): the page, its JSON API and the episode's pictures.

It binds 127.0.0.1 unless told otherwise. On loopback it also refuses requests whose ``Host`` is
not a loopback name (a web page elsewhere cannot reach it through DNS rebinding) and POSTs from
another origin. Routes:

``GET /``                        the page (``page.html``, plain HTML and JavaScript)
``GET /api/state?v=N&page=ID``   the page's view; waits up to 20 s for a version after N
``POST /api/enter``              ``{"participant": ID}``: start or resume a participant
``POST /api/begin``              ``{"consent": bool}``: leave the instructions, play
``POST /api/answer``             ``{"qid": Q, "answer": "yes" | "no" | "dont_know" | text}``
``POST /api/next``               after a result: the next episode
``POST /api/pause``, ``/api/resume``, ``/api/leave`` (end the participant's session)
``GET /file/target/T.png``, ``/file/collage/T/ID.png``   the episode's target image and collages
"""

from __future__ import annotations

import ipaddress
import json
import logging
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any
from urllib.parse import parse_qs, urlsplit

from procompnav.errors import ConfigError, ProCompNavError
from procompnav.study.session import Study

__all__ = ["DEFAULT_HOST", "LONG_POLL_S", "StudyServer", "is_loopback"]

logger = logging.getLogger(__name__)

DEFAULT_HOST = "127.0.0.1"
#: How long a ``/api/state`` request waits for a change before it answers anyway.
LONG_POLL_S = 20.0
_MAX_BODY = 64 * 1024
_LOOPBACK_NAMES = ("localhost",)


def is_loopback(host: str) -> bool:
    """Whether ``host`` (an address or ``localhost``) is this machine's loopback interface.

    Example:
        >>> is_loopback("127.0.0.1"), is_loopback("localhost"), is_loopback("0.0.0.0")
        (True, True, False)
    """
    if host.strip("[]").lower() in _LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def _page() -> bytes:
    return (resources.files("procompnav.study") / "page.html").read_bytes()


class _Server(ThreadingHTTPServer):
    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, address: tuple[str, int], study: Study, page: bytes) -> None:
        self.study = study
        self.page = page
        self.loopback_only = is_loopback(address[0])
        super().__init__(address, _Handler)


class _Handler(BaseHTTPRequestHandler):
    server: _Server
    server_version = "procompnav-study"

    def log_message(self, format: str, *args: Any) -> None:
        logger.debug("%s %s", self.address_string(), format % args)

    # -- guards ---------------------------------------------------------------------------------
    def _host_ok(self) -> bool:
        if not self.server.loopback_only:
            return True
        host = urlsplit(f"//{self.headers.get('Host', '')}").hostname or ""
        if is_loopback(host):
            return True
        self._json({"error": "this server answers only on its loopback address"}, HTTPStatus.FORBIDDEN)
        return False

    def _origin_ok(self) -> bool:
        origin = self.headers.get("Origin")
        if origin is None or urlsplit(origin).netloc == self.headers.get("Host", ""):
            return True
        self._json({"error": "cross-origin requests are refused"}, HTTPStatus.FORBIDDEN)
        return False

    # -- replies --------------------------------------------------------------------------------
    def _send(self, body: bytes, content_type: str, status: HTTPStatus = HTTPStatus.OK) -> None:
        try:
            self.send_response(status)
            self.send_header("Content-Type", content_type)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.send_header("X-Content-Type-Options", "nosniff")
            self.end_headers()
            self.wfile.write(body)
        except (BrokenPipeError, ConnectionResetError):  # a page that reloaded mid long-poll
            logger.debug("the page left before its answer was sent")

    def _json(self, data: Any, status: HTTPStatus = HTTPStatus.OK) -> None:
        self._send(json.dumps(data).encode("utf-8"), "application/json; charset=utf-8", status)

    # -- routes ---------------------------------------------------------------------------------
    def do_GET(self) -> None:
        if not self._host_ok():
            return
        url = urlsplit(self.path)
        study = self.server.study
        if url.path == "/":
            self._send(self.server.page, "text/html; charset=utf-8")
        elif url.path == "/api/state":
            query = parse_qs(url.query)
            since = query.get("v", [""])[0]
            page = query.get("page", [""])[0][:64]
            wait = LONG_POLL_S if since.lstrip("-").isdigit() else 0.0
            self._json(study.view(int(since) if wait else None, page, wait))
        elif url.path.startswith("/file/") and url.path.endswith(".png"):
            parts = url.path[len("/file/") : -len(".png")].split("/")
            path = None
            if len(parts) == 2 and parts[0] == "target":
                path = study.file("target", parts[1], "")
            elif len(parts) == 3 and parts[0] == "collage":
                path = study.file("collage", parts[1], parts[2])
            if path is None or not path.is_file():
                self._json({"error": "no such picture"}, HTTPStatus.NOT_FOUND)
            else:
                self._send(path.read_bytes(), "image/png")
        else:
            self._json({"error": "not found"}, HTTPStatus.NOT_FOUND)

    def do_POST(self) -> None:
        if not (self._host_ok() and self._origin_ok()):
            return
        length = int(self.headers.get("Content-Length") or 0)
        if length > _MAX_BODY:
            self._json({"error": "request too large"}, HTTPStatus.REQUEST_ENTITY_TOO_LARGE)
            return
        try:
            body = json.loads(self.rfile.read(length) or b"{}")
            if not isinstance(body, dict):
                raise ValueError("not an object")
        except ValueError:
            self._json({"error": "the request body must be a JSON object"}, HTTPStatus.BAD_REQUEST)
            return
        study = self.server.study
        actions = {
            "/api/enter": lambda: study.enter(str(body.get("participant", ""))),
            "/api/begin": lambda: study.begin(bool(body.get("consent", False))),
            "/api/answer": lambda: study.answer(str(body.get("qid", "")), str(body.get("answer", ""))),
            "/api/next": study.next,
            "/api/pause": study.pause,
            "/api/resume": study.resume,
            "/api/leave": study.leave,
        }
        action = actions.get(urlsplit(self.path).path)
        if action is None:
            self._json({"error": "not found"}, HTTPStatus.NOT_FOUND)
            return
        try:
            action()
        except ConfigError as exc:  # a bad participant id
            self._json({"error": str(exc)}, HTTPStatus.BAD_REQUEST)
        except ProCompNavError as exc:  # a stale page, another study in that directory
            self._json({"error": str(exc)}, HTTPStatus.CONFLICT)
        else:
            self._json({"ok": True})


class StudyServer:
    """The HTTP server of a :class:`~procompnav.study.session.Study` on ``host:port`` (0: a free port).

    Raises:
        ConfigError: the address cannot be bound (in use, or not this machine's).
    """

    def __init__(self, study: Study, host: str = DEFAULT_HOST, port: int = 0) -> None:
        try:
            self._httpd = _Server((host, int(port)), study, _page())
        except OSError as exc:
            raise ConfigError(
                f"cannot serve on {host}:{port} ({exc.strerror or exc}); choose another --port"
            ) from None
        self.study = study
        self._thread: threading.Thread | None = None

    @property
    def address(self) -> tuple[str, int]:
        """The bound (host, port)."""
        host, port = self._httpd.server_address[:2]
        return str(host), int(port)

    @property
    def url(self) -> str:
        """The page's URL."""
        host, port = self.address
        return f"http://{f'[{host}]' if ':' in host else host}:{port}/"

    def serve_forever(self) -> None:
        """Serve until :meth:`shutdown` (from another thread) or an interrupt."""
        self._httpd.serve_forever(poll_interval=0.2)

    def start(self) -> None:
        """Serve in a background thread (tests, embedding)."""
        self._thread = threading.Thread(target=self.serve_forever, name="procompnav-study-http", daemon=True)
        self._thread.start()

    def shutdown(self) -> None:
        """Stop serving and close the socket (the study itself is closed by its owner)."""
        if self._thread is not None:
            self._httpd.shutdown()
            self._thread.join(5)
        self._httpd.server_close()
