"""The simulated aiding devices on their real interfaces.

:class:`DvlServer`: the Water Linked DVL A50's TCP JSON API (the real one listens on port
16171): every connected client gets every report line; a client's command lines are answered to
that client. :class:`UgpsServer`: the Water Linked Underwater GPS HTTP API's acoustic position
(``GET /api/v1/position/acoustic/raw`` and ``/filtered``), JSON, 500 until the first fix (the
real topside answers 500 while it hears no locator).
"""

from __future__ import annotations

import json
import logging
import math
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

from rovnav.errors import LinkError
from rovnav.protocol import waterlinked as wl

from rovnav_sim.aiding import UsblMeasurement
from rovnav_sim.dvl_device import DvlDevice
from rovnav_sim.tcp import MultiClientServer

log = logging.getLogger("rovnav.sim.aiding")

FILTER_GAIN = 0.3  # the stand-in for the topside's own Kalman filter on the filtered endpoint


class DvlServer:
    def __init__(self, host: str, port: int, device: DvlDevice | None = None):
        self.device = device or DvlDevice()
        self._buffers: dict[int, bytes] = {}
        self._lock = threading.Lock()
        self.lines_sent = 0
        self._server = MultiClientServer("dvl", host, port, self._on_data, self._on_connect,
                                         self._on_disconnect)
        self.host, self.port = self._server.host, self._server.port

    def start(self) -> DvlServer:
        self._server.start()
        return self

    def stop(self) -> None:
        self._server.stop()

    def broadcast(self, line: bytes) -> int:
        """Send one report line to every client; how many got it."""
        n = sum(self._server.send(cid, line) for cid in self._server.clients())
        self.lines_sent += 1
        return n

    def _on_connect(self, cid: int) -> None:
        self._buffers[cid] = b""

    def _on_disconnect(self, cid: int) -> None:
        self._buffers.pop(cid, None)

    def _on_data(self, cid: int, data: bytes) -> None:
        buf = self._buffers.get(cid, b"") + data
        *lines, rest = buf.split(b"\n")
        self._buffers[cid] = rest[-wl.MAX_LINE_BYTES:]
        for line in lines:
            if line.strip():
                with self._lock:
                    reply = self.device.command(line)
                self._server.send(cid, reply)


class UgpsState:
    """The topside's latest acoustic positions (acoustic frame), thread-safe."""

    def __init__(self, topside_x_m: float = 0.0, topside_y_m: float = 0.0,
                 heading_deg: float = 0.0):
        self.topside_x_m, self.topside_y_m = topside_x_m, topside_y_m
        self.heading_rad = math.radians(heading_deg)
        self._lock = threading.Lock()
        self.raw: dict | None = None
        self.filtered: dict | None = None

    def acoustic_xy(self, x_m: float, y_m: float) -> tuple[float, float]:
        """T frame (north, east) to the acoustic frame (topside forward, its right)."""
        dn, de = x_m - self.topside_x_m, y_m - self.topside_y_m
        c, s = math.cos(self.heading_rad), math.sin(self.heading_rad)
        return c * dn + s * de, -s * dn + c * de

    def update(self, m: UsblMeasurement) -> None:
        ax, ay = self.acoustic_xy(m.x_m, m.y_m)
        raw = wl.UgpsAcousticPosition(
            x_m=ax, y_m=ay, z_m=m.z_m, std_m=m.sigma_m, temp_c=12.0, position_valid=m.valid,
            receivers={"receiver_valid": [True] * 4})
        with self._lock:
            self.raw = wl.ugps_position_json(raw)
            f = self.filtered
            if f is None:
                self.filtered = dict(self.raw)
            else:
                for k in ("x", "y", "z"):
                    f[k] += FILTER_GAIN * (self.raw[k] - f[k])
                f["std"] = m.sigma_m * math.sqrt(FILTER_GAIN / (2.0 - FILTER_GAIN))

    def get(self, path: str) -> tuple[int, dict]:
        with self._lock:
            if path.rstrip("/") == wl.UGPS_RAW_PATH:
                body = self.raw
            elif path.rstrip("/") == wl.UGPS_FILTERED_PATH:
                body = self.filtered
            else:
                return 404, {"error": "not found"}
            if body is None:
                return 500, {"error": "no acoustic position: no locator heard"}
            return 200, dict(body)


class UgpsServer:
    def __init__(self, host: str, port: int, state: UgpsState):
        self.state = state

        class Handler(BaseHTTPRequestHandler):
            def do_GET(self) -> None:
                code, body = state.get(self.path.split("?", 1)[0])
                data = json.dumps(body).encode()
                self.send_response(code)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

            def log_message(self, fmt: str, *args) -> None:
                log.debug("ugps http: " + fmt, *args)

        try:
            self._httpd = ThreadingHTTPServer((host, port), Handler)
        except OSError as err:
            raise LinkError(f"ugps: cannot listen on {host}:{port}: {err}") from err
        self._httpd.daemon_threads = True
        self.host, self.port = self._httpd.server_address[:2]
        self._thread = threading.Thread(target=self._httpd.serve_forever, kwargs={
            "poll_interval": 0.1}, name="sim-ugps", daemon=True)

    def start(self) -> UgpsServer:
        self._thread.start()
        return self

    def stop(self) -> None:
        if self._thread.is_alive():
            self._httpd.shutdown()
        self._httpd.server_close()
