"""The ICB's RS-232 on a TCP port, in real time at 9600 8N1 (pyserial ``socket://HOST:PORT``).

The socket is read as soon as it has bytes (never a queue: a reader that sleeps lets the
socket hold seconds of old commands, which the real line cannot); each chunk goes, with its
arrival time, to :class:`~rovnav_sim.icb_line.IcbLine`, which models the line, the ICB's
polling and its small receive FIFO with overrun (see that module). The same server thread
advances the line when something is due and sends each reply when its 7 bytes would have been
shifted out, and only once everything the PC has sent so far has been read: after a stall the
newest bytes are in the FIFO before the ICB acts on any. A new connection power-cycles the ICB
through ``on_connect`` (the 5 s computer-control window starts again).
"""

from __future__ import annotations

import time
from typing import Callable

from rovnav.protocol import rovcom

from rovnav_sim.icb_line import BYTE_S, IcbLine  # noqa: F401  (BYTE_S re-exported)
from rovnav_sim.tcp import SingleClientServer


class IcbServer:
    def __init__(self, host: str, port: int, receive: Callable[[bytes], bytes],
                 on_connect: Callable[[], None] | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 on_overrun: Callable[[], None] | None = None):
        self._on_connect_cb = on_connect
        self._clock = clock
        self.line = IcbLine(receive, on_overrun=on_overrun)  # used by the server thread only
        self.replies = 0
        self._server = SingleClientServer("icb", host, port, self._on_data, self._on_connect,
                                          on_idle=self._on_idle)
        self.host, self.port = self._server.host, self._server.port

    def start(self) -> IcbServer:
        self._server.start()
        return self

    def stop(self) -> None:
        self._server.stop()

    def counters(self) -> dict:
        return {"bytes_in": self.line.bytes_in, "bytes_overrun": self.line.bytes_overrun,
                "replies": self.replies, "connections": self._server.connections}

    def inject(self, data: bytes) -> bool:
        """Write ``data`` into the reply stream as line noise (fault injection); False if no
        PC is connected. Never inside a reply: each send is whole."""
        return self._server.send(bytes(data))

    def _on_connect(self) -> None:
        self.line.reset()
        if self._on_connect_cb is not None:
            self._on_connect_cb()

    def _on_data(self, data: bytes) -> None:
        self.line.arrive(self._clock(), data)  # stamped and handed over: never waits

    def _on_idle(self) -> float | None:
        now = self._clock()
        for reply in self.line.advance(now):
            if self._server.send(reply):
                self.replies += len(reply) // rovcom.REPLY_LEN
        due = self.line.next_due_s()
        return None if due is None else due - now
