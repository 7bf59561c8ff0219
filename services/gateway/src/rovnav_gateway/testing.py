"""Loopback stand-ins for the far side of the gateway's links, for tests and examples.

:class:`FakeIcb` is a minimal ICB on a TCP socket (reach it with pyserial ``socket://``);
:class:`FakeNavModule` answers command frames on a python-can bus; :class:`FakeSlcan` is a
Lawicel device on a TCP socket for python-can's ``slcan`` interface. They are deliberately tiny:
the simulator (``services/sim``) provides the full devices.
"""

from __future__ import annotations

import socket
import threading
import time

import can

from rovnav.protocol import navmodule as nm
from rovnav.protocol import rovcom
from rovnav.testing import wait_for  # noqa: F401 - the fakes' tests poll with it

REPLY = rovcom.encode_reply(rovcom.Reply(orientation_raw=rovcom.heading_to_orientation(90), depth_raw=1000))


class LoopbackDevice:
    """A TCP server on a free loopback port that serves one connection at a time in a thread:
    ``_session(conn)`` serves it (``connections`` counts them). Set ``hang_up`` to end the
    current session; the next connection is accepted. A subclass sets its own state, then
    starts ``_thread``."""

    def __init__(self):
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        self.connections = 0
        self.hang_up = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)

    def _serve(self):
        self.server.settimeout(0.05)
        while not self._stop.is_set():
            try:
                conn, _ = self.server.accept()
            except TimeoutError:
                continue
            self.connections += 1
            self.hang_up.clear()
            self._session(conn)

    def _session(self, conn: socket.socket) -> None:
        raise NotImplementedError

    def _chunks(self, conn: socket.socket, size: int):
        """Yield what ``conn`` receives (up to ``size`` bytes a read) until the peer closes, the
        socket fails, :meth:`close` or ``hang_up``; read timeouts only re-check the last two."""
        while not self._stop.is_set() and not self.hang_up.is_set():
            try:
                chunk = conn.recv(size)
            except TimeoutError:
                continue
            except OSError:
                return
            if not chunk:
                return
            yield chunk

    def close(self):
        self._stop.set()
        self._thread.join(1)
        self.server.close()


class FakeIcb(LoopbackDevice):
    """A TCP server (free loopback port, ``url`` for pyserial) answering every 8 command bytes
    with a 7-byte reply (heading 90 deg, depth_raw 1000) after about 5 ms.

    ``commands``: ``(monotonic_s, rovcom.Command)`` as received (direction-bit terms). Set
    ``garbage`` to bytes sent before the next reply; set ``hang_up`` to drop the connection (the
    next one is accepted)."""

    def __init__(self):
        super().__init__()
        self.url = f"socket://127.0.0.1:{self.port}"
        self.commands: list[tuple[float, rovcom.Command]] = []
        self.garbage = b""
        self._thread.start()

    def _session(self, conn: socket.socket) -> None:
        with conn:
            conn.settimeout(0.05)
            buf = b""
            for chunk in self._chunks(conn, 64):
                buf += chunk
                while len(buf) >= 8:
                    cmd, buf = buf[:8], buf[8:]
                    self.commands.append((time.monotonic(), rovcom.decode_command(cmd)))
                    out, self.garbage = self.garbage + REPLY, b""
                    time.sleep(0.005)  # the wire takes 7.3 ms for 7 bytes
                    try:
                        conn.sendall(out)
                    except OSError:
                        break


class FakeNavModule:
    """Answers command frames on ``bus`` like the firmware; rates above 500 Hz are refused.

    ``silent`` records commands but never acks. Received commands are in ``commands``."""

    def __init__(self, bus: can.BusABC, silent: bool = False):
        self.bus, self.silent = bus, silent
        self.commands: list[can.Message] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        while not self._stop.is_set():
            msg = self.bus.recv(0.05)
            if msg is None or msg.arbitration_id not in nm.COMMAND_IDS:
                continue
            self.commands.append(msg)
            if self.silent:
                continue
            sig = nm.decode(msg.arbitration_id, msg.data)
            result, value = "accepted", 0
            if msg.arbitration_id == nm.MSG_CONFIG_SAMPLING:
                value = sig["RATE_HZ"]
                if value > 500:
                    result, value = "out_of_range", 200
            fid, data = nm.encode_ack(sig["TOKEN"], msg.arbitration_id, result, value)
            self.bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=False))

    def close(self):
        self._stop.set()
        self._thread.join(1)


class FakeSlcan(LoopbackDevice):
    """A Lawicel/SLCAN device on a TCP socket, as python-can's ``slcan`` interface reaches it
    with ``channel=socket://127.0.0.1:PORT``. Commands are acknowledged with CR; frames the host
    transmits go to ``on_frame(frame_id, data)``; :meth:`send_frame` puts one on the host's bus.
    Set ``hang_up`` to drop the connection (the device "goes away"; the next one is accepted)."""

    def __init__(self, on_frame=None):
        super().__init__()
        self.channel = f"socket://127.0.0.1:{self.port}"
        self.on_frame = on_frame
        self.commands: list[str] = []
        self._conn: socket.socket | None = None
        self._opened = False
        self._lock = threading.Lock()
        self._thread.start()

    @property
    def is_open(self) -> bool:
        """The host has sent ``O`` on the current connection."""
        return self._conn is not None and self._opened

    def send_frame(self, frame_id: int, data: bytes) -> None:
        self.send_frames([(frame_id, data)])

    def send_frames(self, frames: list[tuple[int, bytes]]) -> None:
        """Put ``(frame_id, data)`` frames on the host's bus in one TCP write (a burst)."""
        self.send_raw(b"".join(f"t{fid:03X}{len(d)}{bytes(d).hex().upper()}\r".encode()
                               for fid, d in frames))

    def send_raw(self, lines: bytes) -> None:
        """Write bytes to the host as they are (line noise, for fault tests)."""
        with self._lock:
            if self._conn is None:
                raise OSError("no host connected")
            self._conn.sendall(lines)

    def _session(self, conn: socket.socket) -> None:
        self._opened = False
        conn.settimeout(0.05)
        with self._lock:
            self._conn = conn
        buf = b""
        for chunk in self._chunks(conn, 256):
            buf += chunk
            while b"\r" in buf:
                line, buf = buf.split(b"\r", 1)
                self._handle(conn, line.decode("ascii", "replace"))
        with self._lock:
            self._conn = None
        conn.close()

    def _handle(self, conn: socket.socket, line: str) -> None:
        if line.startswith("t") and len(line) >= 5:
            frame_id, dlc = int(line[1:4], 16), int(line[4])
            if self.on_frame is not None:
                self.on_frame(frame_id, bytes.fromhex(line[5:5 + 2 * dlc]))
        else:
            self.commands.append(line)
            self._opened = self._opened or line == "O"
        with self._lock:
            conn.sendall(b"\r")
