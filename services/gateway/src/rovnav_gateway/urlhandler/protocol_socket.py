"""``socket://HOST:PORT`` with a receive buffer: pyserial's port, minus a syscall pair per byte.

python-can's ``slcan`` interface reads its ASCII lines one ``read(1)`` at a time, and pyserial's
stock ``socket://`` port answers each with a ``select()`` and a ``recv()`` of one byte, while its
``in_waiting`` says only 0 or 1. At the bus limit (905 triplets/s, about 49 000 SLCAN bytes/s)
that is some 100 000 system calls a second and most of the gateway's CPU. This port takes
whatever the socket holds in one ``recv()`` into a buffer, serves ``read()`` from it and counts
it in ``in_waiting``; opening, timeouts and the "socket disconnected" error are pyserial's own.

Writing differs from pyserial's in one way: pyserial's ``write`` with a write timeout waits for
the socket to be writable again *after* sending, and raises ``SerialTimeoutException`` if it is
not within the timeout even when every byte went out; here the wait (and the timeout) applies
only while bytes remain unsent. ``reset_output_buffer`` has nothing to discard: this port keeps
no output of its own, and what the kernel holds cannot be recalled (pyserial's logs "ignored").
"""

from __future__ import annotations

import errno
import select
import socket
from typing import TYPE_CHECKING

from serial.serialutil import PortNotOpenError, SerialException, SerialTimeoutException, Timeout
from serial.urlhandler import protocol_socket as stock

if TYPE_CHECKING:
    from typing_extensions import Buffer  # collections.abc.Buffer from Python 3.12

RECV_CHUNK_BYTES = 65536
_RETRY_ERRNOS = (errno.EAGAIN, errno.EALREADY, errno.EWOULDBLOCK, errno.EINPROGRESS, errno.EINTR)


class Serial(stock.Serial):
    """pyserial's ``socket://`` port with received bytes buffered in user space."""

    _socket: socket.socket  # pyserial's connection, set by open()

    def __init__(self, *args, **kwargs):
        self._rx = bytearray()
        super().__init__(*args, **kwargs)

    def _fill(self, timeout_s: float | None) -> bool:
        """Wait up to ``timeout_s`` (None: forever) for data and append all that is there.
        True if bytes arrived; SerialException if the peer closed the connection."""
        try:
            ready, _, _ = select.select([self._socket], [], [], timeout_s)
            if not ready:
                return False
            data = self._socket.recv(RECV_CHUNK_BYTES)
        except OSError as err:
            if err.errno in _RETRY_ERRNOS:
                return False
            raise SerialException(f"read failed: {err}") from err
        if not data:
            raise SerialException("socket disconnected")
        self._rx += data
        return True

    @property
    def in_waiting(self) -> int:
        """Bytes ready to read without blocking: the buffer, or what the socket holds when the
        buffer is empty (no system call while buffered bytes remain: python-can asks per line)."""
        if not self.is_open:
            raise PortNotOpenError()
        if not self._rx:
            self._fill(0)
        return len(self._rx)

    def read(self, size: int = 1) -> bytes:
        """Up to ``size`` bytes, waiting at most the port's timeout (as pyserial's ``read``)."""
        if not self.is_open:
            raise PortNotOpenError()
        if len(self._rx) < size:
            timeout = Timeout(self.timeout)  # type: ignore[arg-type]  # None (block) is valid here
            while len(self._rx) < size:
                self._fill(timeout.time_left())
                if timeout.expired():
                    break
        out = bytes(self._rx[:size])
        del self._rx[:size]
        return out

    def write(self, data: Buffer, /) -> int:
        """Send ``data``; wait (up to the write timeout) only while the socket has no room."""
        if not self.is_open:
            raise PortNotOpenError()
        view = memoryview(bytes(data))
        total = len(view)
        timeout = Timeout(self.write_timeout)  # type: ignore[arg-type]  # None (block) is valid
        while view:
            try:
                view = view[self._socket.send(view):]
                continue
            except OSError as err:
                if err.errno not in _RETRY_ERRNOS:
                    raise SerialException(f"write failed: {err}") from err
            if timeout.is_non_blocking:
                return total - len(view)
            if timeout.expired():
                raise SerialTimeoutException("Write timeout")
            _, ready, _ = select.select([], [self._socket], [], timeout.time_left())
            if not ready:
                raise SerialTimeoutException("Write timeout")
        return total

    def reset_output_buffer(self) -> None:
        """Nothing to discard (see the module docstring)."""
        if not self.is_open:
            raise PortNotOpenError()

    def reset_input_buffer(self) -> None:
        self._rx.clear()
        super().reset_input_buffer()

    def close(self) -> None:
        self._rx.clear()
        super().close()
