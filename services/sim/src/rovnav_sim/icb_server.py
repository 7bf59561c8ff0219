"""The ICB's RS-232 on a TCP port, in real time at 9600 8N1 (pyserial ``socket://HOST:PORT``).

The socket is read as soon as it has bytes (never a queue: a reader that sleeps lets the
socket hold seconds of old commands, which the real line cannot); each chunk goes, with its
arrival time, to :class:`~rovnav_sim.icb_line.IcbLine`, which models the line, the ICB's
polling and its small receive FIFO with overrun (see that module). A timer thread sends each
reply when its 7 bytes would have been shifted out. A new connection power-cycles the ICB
through ``on_connect`` (the 5 s computer-control window starts again).
"""

from __future__ import annotations

import threading
import time
from typing import Callable

from rovnav.protocol import rovcom

from rovnav_sim.icb_line import BYTE_S, IcbLine  # noqa: F401  (BYTE_S re-exported)
from rovnav_sim.tcp import SingleClientServer

IDLE_WAIT_S = 0.5  # the timer thread's wait when nothing is due (it is woken on arrival)


class IcbServer:
    def __init__(self, host: str, port: int, receive: Callable[[bytes], bytes],
                 on_connect: Callable[[], None] | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 on_overrun: Callable[[], None] | None = None):
        self._on_connect_cb = on_connect
        self._clock = clock
        self.line = IcbLine(receive, on_overrun=on_overrun)
        self._cond = threading.Condition()  # guards ``line``
        self._stopping = False
        self.replies = 0
        self._server = SingleClientServer("icb", host, port, self._on_data, self._on_connect)
        self.host, self.port = self._server.host, self._server.port
        self._timer = threading.Thread(target=self._run_timer, name="sim-icb-line", daemon=True)

    def start(self) -> IcbServer:
        self._timer.start()
        self._server.start()
        return self

    def stop(self) -> None:
        with self._cond:
            self._stopping = True
            self._cond.notify()
        self._server.stop()
        if self._timer.is_alive():
            self._timer.join(timeout=2.0)

    def counters(self) -> dict:
        with self._cond:
            return {"bytes_in": self.line.bytes_in, "bytes_overrun": self.line.bytes_overrun,
                    "replies": self.replies, "connections": self._server.connections}

    def inject(self, data: bytes) -> bool:
        """Write ``data`` into the reply stream as line noise (fault injection); False if no
        PC is connected. Never inside a reply: each send is whole."""
        return self._server.send(bytes(data))

    def _on_connect(self) -> None:
        with self._cond:
            self.line.reset()
        if self._on_connect_cb is not None:
            self._on_connect_cb()

    def _on_data(self, data: bytes) -> None:
        # the reader thread only stamps and hands over: it never waits for the line
        with self._cond:
            self.line.arrive(self._clock(), data)
            self._cond.notify()

    def _run_timer(self) -> None:
        while True:
            with self._cond:
                if self._stopping:
                    return
                due = self.line.next_due_s()
                now = self._clock()
                if due is None or due > now:
                    self._cond.wait(IDLE_WAIT_S if due is None else due - now)
                    continue
                replies = self.line.advance(now)
            for reply in replies:  # outside the lock: a slow client must not stall the reader
                if self._server.send(reply):
                    self.replies += len(reply) // rovcom.REPLY_LEN
