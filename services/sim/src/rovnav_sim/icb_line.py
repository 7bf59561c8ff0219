"""The PC -> ICB RS-232 line in real time, clock-injected and pure: what a socket must not be.

A TCP socket is a queue: bytes written while the far end is not reading wait there, in order,
for as long as it takes. The wire between a PC and the VideoRay ICB stores nothing, and the
ICB's UART holds only a few bytes, so the ICB acts on what the PC sends *now*. This model puts
the socket's bytes back on such a line, keyed on the time each chunk arrived:

* **The line** carries one byte per :data:`BYTE_S` (10 bits at 9600 baud). Bytes of a chunk
  are serialised from its arrival (or from when the line is next free), so a command's eighth
  byte completes 8.3 ms after it arrived.
* **The ICB reads nothing while it answers** (it polls): a reply's 7 bytes take 7.3 ms to shift
  out, and the next received byte completes no earlier. An exchange is thus at least 15.6 ms
  (at most 64 per second), as on the real link.
* **Receive FIFO with overrun**: at most :data:`RX_FIFO_BYTES` bytes can be waiting for the ICB
  (in flight on the wire or in its UART). Bytes beyond that arrived faster than a 9600-baud line
  can carry them: the PC wrote without waiting for the reply, or they sat in the socket while
  the simulator was not running. On the real line they would not be waiting: each would have
  been received in its time and superseded by the next (or, from a PC that outruns the line,
  never sent on time). The model drops the *oldest* such bytes (counted in ``bytes_overrun``),
  so that what the ICB receives next is the newest the PC wrote, and the ICB can never be more
  than one command behind the PC. An overrun is reported (``on_overrun``, the UART's error
  flag) so that the ICB drops the command it was collecting: the protocol has no checksum, and
  the head of a cut command glued to the next one would read as a wrong but valid command.

Replies are due at a time (:meth:`IcbLine.next_due_s`), never produced by blocking: the server
reads its socket eagerly and, once it has read everything, sends what :meth:`IcbLine.advance`
returns.
"""

from __future__ import annotations

from collections import deque
from typing import Callable

from rovnav.protocol import rovcom

BYTE_S = 10.0 / rovcom.BAUD
RX_FIFO_BYTES = rovcom.COMMAND_LEN  # one command: the ICB is never more than one behind


class IcbLine:
    """``receive(bytes) -> reply bytes`` is the ICB (called for each byte as it completes).

    Call :meth:`arrive` for each chunk read from the socket and :meth:`advance` at (or after)
    :meth:`next_due_s`; :meth:`advance` returns the replies whose last bit is out by then."""

    def __init__(self, receive: Callable[[bytes], bytes], rx_fifo_bytes: int = RX_FIFO_BYTES,
                 on_overrun: Callable[[], None] | None = None):
        if rx_fifo_bytes < 1:
            raise ValueError(f"rx_fifo_bytes must be >= 1, got {rx_fifo_bytes!r}")
        self._receive = receive
        self._on_overrun = on_overrun
        self.rx_fifo_bytes = rx_fifo_bytes
        self.bytes_in = 0
        self.bytes_overrun = 0  # dropped: more than the FIFO was waiting (oldest first)
        self.replies_out = 0
        # while ``receive`` runs: when the byte it is given completed on the line (the time the
        # real ICB would have it; later than that only if the simulator itself ran late)
        self.receiving_s = 0.0
        self._pending: deque[tuple[float, int]] = deque()  # (arrival_s, byte) not yet received
        self._line_free_s = 0.0  # when the ICB can complete the next byte
        self._replies: deque[tuple[float, bytes]] = deque()  # (due_s, reply bytes)

    def reset(self) -> None:
        """A new connection: nothing on the line, nothing due."""
        self._pending.clear()
        self._replies.clear()
        self._line_free_s = 0.0

    def arrive(self, now_s: float, data: bytes) -> None:
        """``data`` read from the socket at ``now_s``. Bytes still pending are not received
        here, even those due by now: the ICB takes bytes only when it runs (:meth:`advance`), so
        after a stall new bytes overrun old ones the ICB never got to."""
        self.bytes_in += len(data)
        self._pending.extend((now_s, b) for b in data)
        excess = len(self._pending) - self.rx_fifo_bytes
        if excess > 0:  # (pending bytes have not occupied the line yet: no timing to undo)
            self.bytes_overrun += excess
            for _ in range(excess):
                self._pending.popleft()
            if self._on_overrun is not None:
                self._on_overrun()

    def next_due_s(self) -> float | None:
        """When :meth:`advance` next has something to do (None: nothing pending)."""
        times = []
        if self._replies:
            times.append(self._replies[0][0])
        if self._pending:
            # every pending byte completes by then unless a reply intervenes (then: later)
            start = max(self._line_free_s, self._pending[0][0])
            times.append(start + len(self._pending) * BYTE_S)
        return min(times) if times else None

    def advance(self, now_s: float) -> list[bytes]:
        """Receive the bytes complete by ``now_s``; the replies fully sent by ``now_s``."""
        self._complete(now_s)
        out = []
        while self._replies and self._replies[0][0] <= now_s:
            out.append(self._replies.popleft()[1])
        self.replies_out += len(out)
        return out

    def _complete(self, now_s: float) -> None:
        pending = self._pending
        while pending:
            arrival_s, byte = pending[0]
            line_free_s = self._line_free_s
            done_s = (line_free_s if line_free_s >= arrival_s else arrival_s) + BYTE_S  # max()
            if done_s > now_s:
                return
            pending.popleft()
            self._line_free_s = done_s
            self.receiving_s = done_s
            reply = self._receive(bytes([byte]))
            if reply:
                # shifted out after the command's last byte; nothing is read meanwhile
                self._line_free_s = done_s + len(reply) * BYTE_S
                self._replies.append((self._line_free_s, reply))
