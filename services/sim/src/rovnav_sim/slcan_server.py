"""The simulated navigation module's CAN bus, with SLCAN (Lawicel) adapters on one TCP port.

python-can opens an adapter with ``can.Bus(interface="slcan", channel="socket://HOST:PORT",
bitrate=250000)``. The bus is multi-drop, as the real one is: every TCP client is an
independent adapter on it, with its own open/closed state, bitrate and timestamp setting.

* The module's frames (:meth:`SlcanServer.send_frame`) reach every open adapter (an adapter
  only forwards bus traffic while open, ``O`` or ``L``).
* A frame one adapter transmits goes to ``on_frame(id, data)`` (the module) and to every other
  open adapter; an adapter does not hear its own frames back, as a Lawicel device does not.
* A client disconnecting removes only its adapter.

Fault injection (:meth:`inject_garbage_lines`, :meth:`inject_bad_frames`) writes line noise or
malformed module frames into every open adapter's stream, for whole-system robustness tests.
"""

from __future__ import annotations

import random
import threading
import time
from typing import Callable

from rovnav_sim.slcan import SlcanDevice, format_frame
from rovnav_sim.tcp import MultiClientServer

# what the module sends, with the length each must have (bootloader frames left out: their
# receiver is the flasher, which checks them itself)
MODULE_FRAME_LENGTHS = {0x101: 6, 0x102: 6, 0x103: 6, 0x020: 5, 0x021: 4}
_HEX = b"0123456789ABCDEF"
_NOISE = bytes(b for b in range(256) if b not in (0x07, 0x0A, 0x0D))
_NOISE_FIRST = bytes(b for b in _NOISE if b not in b"tTzZ")  # never a frame nor a transmit ack


def garbage_line(rng: random.Random) -> bytes:
    """One line of noise ending in CR: random bytes, or a ``t`` line that does not parse."""
    kind = rng.randrange(4)
    if kind == 0:  # raw noise: one line (no CR/BEL/LF inside), never a frame (no t/T first)
        # nor a bare transmit ack (z/Z); random bytes that read as an adapter reply (V1013) are
        # vanishingly rare, so every line is garbage to the gateway, which counts each
        body = bytes([rng.choice(_NOISE_FIRST)]) + bytes(rng.choice(_NOISE)
                                                         for _ in range(rng.randint(0, 29)))
    elif kind == 1:  # id that is not hexadecimal
        body = b"t1G%d" % rng.randint(0, 8) + bytes(rng.choice(_HEX) for _ in range(4))
    elif kind == 2:  # DLC that is not a digit, or too short a line
        body = rng.choice([b"t101", b"t10", b"t", b"t101X" + b"00" * 6])
    else:  # data that is not hexadecimal
        body = b"t1036" + bytes(rng.choice(b"GHIJKLMNOP") for _ in range(12))
    return body + b"\r"


def bad_frame(rng: random.Random) -> tuple[int, bytes]:
    """A frame with a module id but a length its decoder must refuse."""
    frame_id = rng.choice(list(MODULE_FRAME_LENGTHS))
    want = MODULE_FRAME_LENGTHS[frame_id]
    length = rng.choice([n for n in range(9) if n != want])
    return frame_id, bytes(rng.randrange(256) for _ in range(length))


class SlcanServer:
    """``on_frame(id, data)``: a frame an adapter put on the bus, for the module."""

    def __init__(self, host: str, port: int, on_frame: Callable[[int, bytes], None]):
        self._on_frame = on_frame
        self._lock = threading.Lock()
        self._adapters: dict[int, SlcanDevice] = {}
        self._closed: dict[str, int] = {"frames_in": 0, "errors": 0}  # of adapters gone
        self.frames_out = 0
        self.frames_lost = 0
        self.frames_relayed = 0
        self.injected_lines = 0
        self.injected_frames = 0
        self._t0 = time.monotonic()
        self._server = MultiClientServer("slcan", host, port, self._on_data, self._on_connect,
                                         self._on_disconnect)
        self.host, self.port = self._server.host, self._server.port

    def start(self) -> SlcanServer:
        self._server.start()
        return self

    def stop(self) -> None:
        self._server.stop()

    @property
    def connected(self) -> bool:
        return self._server.connected

    def adapters(self) -> dict[int, dict]:
        """Per client id: ``open``, ``listen_only``, ``bitrate_code``, ``frames_in``, ``errors``."""
        with self._lock:
            return {cid: {"open": d.is_open, "listen_only": d.listen_only,
                          "bitrate_code": d.bitrate_code.decode(), "frames_in": d.frames_in,
                          "errors": d.errors} for cid, d in self._adapters.items()}

    def _on_connect(self, cid: int) -> None:
        with self._lock:
            self._adapters[cid] = SlcanDevice()  # a fresh adapter: closed until the host sends O

    def _on_disconnect(self, cid: int) -> None:
        with self._lock:
            dev = self._adapters.pop(cid, None)
            if dev is not None:
                self._closed["frames_in"] += dev.frames_in
                self._closed["errors"] += dev.errors

    def _on_data(self, cid: int, data: bytes) -> None:
        with self._lock:
            dev = self._adapters.get(cid)
            if dev is None:
                return
            replies, frames = dev.feed(data)
        if replies:
            self._server.send(cid, replies)
        for frame_id, payload in frames:
            # on the wire first (the other adapters see it as the module does), then the module
            self.frames_relayed += self._broadcast(frame_id, payload, exclude=cid)
            self._on_frame(frame_id, payload)

    def _open_adapters(self, exclude: int | None = None) -> list[tuple[int, bool]]:
        with self._lock:
            return [(cid, d.timestamps) for cid, d in self._adapters.items()
                    if d.is_open and cid != exclude]

    def _broadcast(self, frame_id: int, data: bytes, exclude: int | None = None) -> int:
        """The frame to every open adapter but ``exclude``; how many took it."""
        stamp = int((time.monotonic() - self._t0) * 1000)
        plain = format_frame(frame_id, data)
        stamped = format_frame(frame_id, data, stamp)
        return sum(self._server.send(cid, stamped if ts else plain)
                   for cid, ts in self._open_adapters(exclude))

    def send_frame(self, frame_id: int, data: bytes) -> bool:
        """Put one module frame on the bus; False when no open adapter takes it."""
        if self._broadcast(frame_id, bytes(data)):
            self.frames_out += 1
            return True
        self.frames_lost += 1
        return False

    # --- fault injection ------------------------------------------------------------------------
    def inject_garbage_lines(self, n: int, rng: random.Random) -> int:
        """``n`` lines of noise into every open adapter's stream; how many adapters got them."""
        lines = b"".join(garbage_line(rng) for _ in range(n))
        got = sum(self._server.send(cid, lines) for cid, _ in self._open_adapters()) if n else 0
        self.injected_lines += n
        return got

    def inject_bad_frames(self, n: int, rng: random.Random) -> int:
        """``n`` well-formed SLCAN lines carrying module ids with wrong lengths, to every open
        adapter; how many adapters got them."""
        lines = b"".join(format_frame(*bad_frame(rng)) for _ in range(n))
        got = sum(self._server.send(cid, lines) for cid, _ in self._open_adapters()) if n else 0
        self.injected_frames += n
        return got

    def counters(self) -> dict:
        with self._lock:
            frames_in = self._closed["frames_in"] + sum(d.frames_in for d in self._adapters.values())
            errors = self._closed["errors"] + sum(d.errors for d in self._adapters.values())
            clients = len(self._adapters)
        return {"connections": self._server.connections, "clients": clients,
                "frames_in": frames_in, "frames_out": self.frames_out,
                "frames_lost": self.frames_lost, "frames_relayed": self.frames_relayed,
                "errors": errors, "handler_errors": self._server.handler_errors,
                "injected_lines": self.injected_lines, "injected_frames": self.injected_frames}
