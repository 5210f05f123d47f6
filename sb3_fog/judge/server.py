"""Serve a study to participants: the page, its anonymous media and ``POST /answer``; nothing else.

What a participant's browser (or anyone who can reach the port) gets:

- ``GET /`` and ``GET /index.html``: the page; ``GET /media/<random name>.gif``: a file the key lists;
- ``POST /answer``: a JSON answer (``Content-Type: application/json``, at most
  :data:`MAX_BODY_BYTES`), checked against the study (:func:`~sb3_fog.judge.answers.validate_answer`)
  and answered ``204`` only once it is on disk; ``400`` (not an answer of this study), ``411`` (no
  length), ``413`` (too long) or ``415`` (not JSON) otherwise, with ``{"error": ...}``;
- ``404`` for everything else: no key, no answers, no directory listings.

The server is threaded, with a listen backlog of :data:`LISTEN_BACKLOG` (socketserver's 5 dropped
answers of a burst of clicks), and a client that stops sending is dropped after
:data:`CLIENT_TIMEOUT_S`.
"""

from __future__ import annotations

import json
import socket
import sys
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any
from urllib.parse import unquote, urlsplit

from sb3_fog.judge.answers import AnswerError, AnswerLog, validate_answer
from sb3_fog.judge.study import ANSWERS_FILE, PUBLIC_DIR, check_servable, load_key, page_path, pair_media

MAX_BODY_BYTES = 4096
LISTEN_BACKLOG = 128
CLIENT_TIMEOUT_S = 10.0
_DRAIN_BYTES = 1 << 20  # read and dropped before closing, at most
_DRAIN_TIMEOUT_S = 0.5
_SECURITY_HEADERS = {"X-Content-Type-Options": "nosniff", "Referrer-Policy": "no-referrer", "Cache-Control": "no-store"}


class StudyServer(ThreadingHTTPServer):
    """A threaded HTTP server of one study folder.

    :param address: ``(host, port)``; port 0 picks a free one.
    :param folder: the exported study.
    """

    request_queue_size = LISTEN_BACKLOG
    daemon_threads = True

    def __init__(self, address: tuple[str, int], folder: str | Path) -> None:
        self.folder = Path(folder)
        check_servable(self.folder)
        key = load_key(self.folder)
        self.pair_numbers = frozenset(pair["pair"] for pair in key["pairs"])
        # URL path -> file: the page and the media of the pairs, nothing else is ever read.
        public = self.folder / PUBLIC_DIR
        self.files = {"/": page_path(self.folder), "/index.html": page_path(self.folder)}
        self.files.update({f"/{name}": public / name for name in pair_media(key)})
        self.answers = AnswerLog(self.folder / ANSWERS_FILE)
        super().__init__(address, StudyHandler)

    def shutdown_request(self, request: Any) -> None:
        """Close after reading (a bounded part of) what the client still sends: closing a socket with
        unread data resets the connection, and the client might lose the 4xx it was sent."""
        try:
            request.shutdown(socket.SHUT_WR)
            request.settimeout(_DRAIN_TIMEOUT_S)
            drained = 0
            while drained < _DRAIN_BYTES and (chunk := request.recv(65536)):
                drained += len(chunk)
        except OSError:
            pass
        self.close_request(request)

    def handle_error(self, request: Any, client_address: Any) -> None:
        """A client that hangs up or stalls costs its own request only, without a traceback."""
        error = sys.exc_info()[1]
        if not isinstance(error, (ConnectionError, TimeoutError)):
            print(f"judge server: {type(error).__name__}: {error} (from {client_address[0]})", file=sys.stderr)


class StudyHandler(BaseHTTPRequestHandler):
    """The routes of :class:`StudyServer` (see the module docstring)."""

    server: StudyServer
    timeout = CLIENT_TIMEOUT_S

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 (http.server's signature)
        pass  # quiet: a study runs for hours

    def do_GET(self) -> None:  # noqa: N802 (http.server's naming)
        path = self.server.files.get(unquote(urlsplit(self.path).path))
        if path is None or not path.is_file():
            self._reply(HTTPStatus.NOT_FOUND, {"error": "not found"})
            return
        content_type = "text/html; charset=utf-8" if path.suffix == ".html" else "image/gif"
        self._send(HTTPStatus.OK, path.read_bytes(), content_type)

    def do_POST(self) -> None:  # noqa: N802
        if urlsplit(self.path).path != "/answer":
            self._reply(HTTPStatus.NOT_FOUND, {"error": "not found"})
            return
        try:
            answer = validate_answer(self._json_body(), self.server.pair_numbers)
        except _Refused as refusal:
            self._reply(refusal.status, {"error": refusal.message})
            return
        except AnswerError as error:
            self._reply(HTTPStatus.BAD_REQUEST, {"error": str(error)})
            return
        self.server.answers.append(answer)
        self._send(HTTPStatus.NO_CONTENT, b"", None)

    def _json_body(self) -> Any:
        """The request's JSON body, read only when its declared length is within bounds."""
        content_type = self.headers.get("Content-Type", "").split(";")[0].strip().lower()
        if content_type != "application/json":
            raise _Refused(HTTPStatus.UNSUPPORTED_MEDIA_TYPE, "send the answer as Content-Type: application/json")
        length = self.headers.get("Content-Length")
        if self.headers.get("Transfer-Encoding") or length is None:
            raise _Refused(HTTPStatus.LENGTH_REQUIRED, "send a Content-Length (chunked bodies are not taken)")
        if not length.isdigit():
            raise _Refused(HTTPStatus.BAD_REQUEST, "Content-Length must be a number of bytes")
        if int(length) > MAX_BODY_BYTES:
            raise _Refused(HTTPStatus.REQUEST_ENTITY_TOO_LARGE, f"an answer is at most {MAX_BODY_BYTES} bytes")
        body = self.rfile.read(int(length))
        if len(body) < int(length):
            raise _Refused(HTTPStatus.BAD_REQUEST, "the body is shorter than its Content-Length")
        try:
            return json.loads(body, parse_constant=_no_constant)
        except (UnicodeDecodeError, ValueError, RecursionError) as error:  # RecursionError: deeply nested JSON
            raise _Refused(HTTPStatus.BAD_REQUEST, f"the body is not JSON ({type(error).__name__})") from None

    def _reply(self, status: HTTPStatus, body: dict[str, str]) -> None:
        self._send(status, json.dumps(body).encode(), "application/json")

    def _send(self, status: HTTPStatus, body: bytes, content_type: str | None) -> None:
        self.close_connection = True  # one request per connection: an unread body cannot be taken for a request
        self.send_response(status)
        for name, value in _SECURITY_HEADERS.items():
            self.send_header(name, value)
        if content_type is not None:
            self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Connection", "close")
        self.end_headers()
        if body:
            self.wfile.write(body)


class _Refused(Exception):
    def __init__(self, status: HTTPStatus, message: str) -> None:
        super().__init__(message)
        self.status = status
        self.message = message


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not JSON")


def serve_questionnaire(folder: str | Path, host: str = "127.0.0.1", port: int = 0) -> tuple[StudyServer, str]:
    """Serve a study folder in a background thread; answers are appended to ``answers.jsonl``.

    :param folder: an exported study.
    :param host: the address to listen on (default: this machine only).
    :param port: the port (0: a free one).
    :return: the server (call ``shutdown()``) and the page's URL.
    :raises FileNotFoundError: the folder holds no exported study.
    """
    server = StudyServer((host, port), folder)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://{host}:{server.server_address[1]}/index.html"
