"""The simulated navigation module's CAN bus as an SLCAN (Lawicel) adapter on a TCP port.

python-can opens it with ``can.Bus(interface="slcan", channel="socket://HOST:PORT",
bitrate=250000)``. Frames the host transmits go to ``on_frame(id, data)``; the module's frames
are sent with :meth:`SlcanServer.send_frame` while the channel is open (``O``), as an adapter
only forwards bus traffic when open. One client at a time; a new connection replaces the old.
"""

from __future__ import annotations

import threading
import time
from typing import Callable

from rovnav_sim.slcan import SlcanDevice, format_frame
from rovnav_sim.tcp import SingleClientServer


class SlcanServer:
    def __init__(self, host: str, port: int, on_frame: Callable[[int, bytes], None]):
        self._on_frame = on_frame
        self._lock = threading.Lock()
        self.device = SlcanDevice()
        self.frames_out = 0
        self.frames_lost = 0
        self._t0 = time.monotonic()
        self._server = SingleClientServer("slcan", host, port, self._on_data, self._on_connect)
        self.host, self.port = self._server.host, self._server.port

    def start(self) -> "SlcanServer":
        self._server.start()
        return self

    def stop(self) -> None:
        self._server.stop()

    @property
    def connected(self) -> bool:
        return self._server.connected

    def _on_connect(self) -> None:
        with self._lock:
            self.device = SlcanDevice()  # a fresh adapter: closed until the host sends O

    def _on_data(self, data: bytes) -> None:
        with self._lock:
            replies, frames = self.device.feed(data)
        if replies:
            self._server.send(replies)
        for frame_id, payload in frames:
            self._on_frame(frame_id, payload)

    def send_frame(self, frame_id: int, data: bytes) -> bool:
        """Put one module frame on the line; False when no open channel takes it."""
        with self._lock:
            dev = self.device
            if not dev.is_open:
                self.frames_lost += 1
                return False
            stamp = int((time.monotonic() - self._t0) * 1000) if dev.timestamps else None
        if self._server.send(format_frame(frame_id, data, stamp)):
            self.frames_out += 1
            return True
        self.frames_lost += 1
        return False

    def counters(self) -> dict:
        return {"connections": self._server.connections, "frames_in": self.device.frames_in,
                "frames_out": self.frames_out, "frames_lost": self.frames_lost,
                "errors": self.device.errors, "handler_errors": self._server.handler_errors}
