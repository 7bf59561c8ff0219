"""The ICB's RS-232 on a TCP port, paced like 9600 8N1 (pyserial ``socket://HOST:PORT``).

Bytes from the PC are delivered to ``receive(bytes) -> reply bytes`` no faster than the line
carries them (10 bits per byte: 8 command bytes take 8.3 ms); a reply is sent once its 7 bytes
would have been shifted out (7.3 ms), and the ICB reads nothing while it answers (it polls), so
an exchange takes at least 15.6 ms: at most 64 per second. A new connection power-cycles the
ICB through ``on_connect`` (the 5 s computer-control window starts again).
"""

from __future__ import annotations

import time
from typing import Callable

from rovnav.protocol import rovcom

from rovnav_sim.tcp import SingleClientServer

BYTE_S = 10.0 / rovcom.BAUD


class IcbServer:
    def __init__(self, host: str, port: int, receive: Callable[[bytes], bytes],
                 on_connect: Callable[[], None] | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep):
        self._receive = receive
        self._on_connect_cb = on_connect
        self._clock, self._sleep = clock, sleep
        self._line_free_t = 0.0  # when the ICB can take the next byte
        self.replies = 0
        self._server = SingleClientServer("icb", host, port, self._on_data, self._on_connect)
        self.host, self.port = self._server.host, self._server.port

    def start(self) -> IcbServer:
        self._server.start()
        return self

    def stop(self) -> None:
        self._server.stop()

    def inject(self, data: bytes) -> bool:
        """Write ``data`` into the reply stream as line noise (fault injection); False if no
        PC is connected. Never inside a reply: each send is whole."""
        return self._server.send(bytes(data))

    def _on_connect(self) -> None:
        self._line_free_t = 0.0
        if self._on_connect_cb is not None:
            self._on_connect_cb()

    def _wait_until(self, t: float) -> None:
        delay = t - self._clock()
        if delay > 0:
            self._sleep(delay)

    def _on_data(self, data: bytes) -> None:
        # Account each byte's 1.04 ms on the line; wait only where a reply is due, so the
        # reply leaves after the 8th command byte has arrived and its own 7 bytes are out.
        arrival = self._clock()
        for i in range(len(data)):
            self._line_free_t = max(self._line_free_t, arrival) + BYTE_S
            reply = self._receive(data[i:i + 1])
            if not reply:
                continue
            self._wait_until(self._line_free_t)
            self._line_free_t += len(reply) * BYTE_S
            self._wait_until(self._line_free_t)
            self._server.send(reply)
            self.replies += len(reply) // rovcom.REPLY_LEN
