"""Run the console's ASGI app with uvicorn in a background thread (tests, benchmark)."""

from __future__ import annotations

import contextlib
import threading
import time
from typing import Iterator

import uvicorn

from rovnav.errors import LinkError


class ShellServer(uvicorn.Server):
    """A uvicorn server that leaves signals to the service shell: uvicorn would otherwise catch
    SIGTERM and re-raise it after shutdown, killing the process before the Zenoh session is
    closed. Stop it by setting ``should_exit``."""

    @contextlib.contextmanager
    def capture_signals(self) -> Iterator[None]:
        yield


class BackgroundServer:
    """``with BackgroundServer(app, port=p) as srv: ... srv.url``; stops on exit."""

    def __init__(self, app, host: str = "127.0.0.1", port: int = 8080,
                 tls_cert: str | None = None, tls_key: str | None = None):
        self.host, self.port = host, port
        self.scheme = "https" if tls_cert else "http"
        config = uvicorn.Config(app, host=host, port=port, log_level="warning", ws_ping_interval=None,
                                ssl_certfile=tls_cert, ssl_keyfile=tls_key)
        self.server = ShellServer(config)
        self._thread = threading.Thread(target=self.server.run, name="console-http", daemon=True)

    @property
    def url(self) -> str:
        return f"{self.scheme}://{self.host}:{self.port}"

    def start(self, timeout_s: float = 10.0) -> BackgroundServer:
        self._thread.start()
        deadline = time.monotonic() + timeout_s
        while not self.server.started:
            if not self._thread.is_alive() or time.monotonic() > deadline:
                raise LinkError(f"console http server did not start on {self.url}")
            time.sleep(0.02)
        return self

    def stop(self) -> None:
        self.server.should_exit = True
        self._thread.join(timeout=5.0)

    def __enter__(self) -> BackgroundServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
