"""python-can's ``slcan`` bus, counting the lines it cannot parse instead of failing or hiding them.

python-can's slcan parser (4.x) meets line noise on the adapter's stream in three ways, none of
them a count: a line that is not UTF-8 raises ``CanOperationError`` and stays in its buffer (every
later read fails on it until the bus is reopened: a gap of seconds); a truncated frame line
(``t10``) raises ``IndexError``; a line that starts with no frame letter is dropped silently. This
subclass splits what it reads into lines itself and checks each before it is parsed: a frame line
(``t``/``T``/``r``/``R``) must have a hexadecimal id, a DLC digit and its data bytes; any other
line must be one of the adapter's replies (empty = OK, ``z``/``Z`` transmit acknowledgements,
``Vhhhh``/``vhhhh`` version, ``Nxxxx`` serial number, ``Fhh`` status flags). Everything else is counted in
:attr:`lines_garbled` and skipped, and reading goes on with the next line. FD lines
(``d``/``D``/``b``/``B``) are left to python-can (its ValueError is counted by the gateway, or
by :meth:`CountingSlcanBus.recv_many` itself). A line not UTF-8 is one garbled line, no more.

:func:`open_bus` is the gateway's ``can.Bus``: the same configuration (python-can's config files
and environment fill what is not given), this class when the interface is ``slcan``.
"""

from __future__ import annotations

import binascii
import re
import time
from collections import deque
from typing import Any

import can
import serial
from can.interfaces.slcan import slcanBus
from can.exceptions import error_check

_FRAME = {
    "t": re.compile(r"t[0-9A-Fa-f]{3}([0-8])"),
    "T": re.compile(r"T[0-9A-Fa-f]{8}([0-8])"),
    "r": re.compile(r"r[0-9A-Fa-f]{3}[0-8]"),
    "R": re.compile(r"R[0-9A-Fa-f]{8}[0-8]"),
}
_HEX = re.compile(r"[0-9A-Fa-f]*")
_FD = frozenset("dDbB")
# the adapter's replies other than frames: transmit acks, version, serial number, status flags
_REPLY = re.compile(r"[zZ]|[Vv][0-9A-Fa-f]{4}|N[0-9A-Za-z]{4}|F[0-9A-Fa-f]{2}")
_TIMESTAMP_CHARS = 4  # an adapter with timestamps on (Z1) adds 4 hex digits after the data


def line_is_valid(line: str) -> bool:
    """Whether one line (without its CR/BEL terminator) is an SLCAN frame or adapter reply."""
    body = line.rstrip("\r\a")
    if not body or body[0] in _FD:
        return True
    kind = body[0]
    pattern = _FRAME.get(kind)
    if pattern is None:
        return _REPLY.fullmatch(body) is not None
    m = pattern.match(body)
    if m is None:
        return False
    if kind in "rR":
        rest = body[m.end():]
    else:
        data_chars = 2 * int(m.group(1))
        data = body[m.end():m.end() + data_chars]
        if len(data) != data_chars or not _HEX.fullmatch(data):
            return False
        rest = body[m.end() + data_chars:]
    return rest == "" or (len(rest) == _TIMESTAMP_CHARS and _HEX.fullmatch(rest) is not None)


_LINE = re.compile(rb"[^\r\a]*[\r\a]")  # one line with its terminator (CR = OK, BEL = ERROR)
# a standard data frame, terminator included: the gateway's hot path, parsed without python-can
_STD_FRAME = re.compile(rb"t([0-9A-Fa-f]{3})([0-8])[0-9A-Fa-f]*[\r\a]")
MAX_LINE_BYTES = 1024  # the longest SLCAN line (an FD frame with timestamp) is 143 bytes


class CountingSlcanBus(slcanBus):
    """python-can's slcan bus; unparseable lines are counted in :attr:`lines_garbled`.

    python-can reads the port one byte per call (some 70 Python calls per CAN frame, most of
    the gateway's CPU at 3620 triplets/s); this bus reads everything the port holds in one call
    and splits it into lines, and parses standard data frames (``t``, all the navigation module
    sends) itself, into the same :class:`can.Message` python-can would build. Every other line
    is checked as above and handed to python-can's own parser.
    """

    def __init__(self, *args: Any, **kwargs: Any):
        self.lines_garbled = 0
        self._rx = bytearray()  # bytes read after the last complete line
        self._lines: deque[bytes] = deque()  # complete lines not yet returned
        super().__init__(*args, **kwargs)

    def _fill(self, timeout: float | None) -> None:
        """Read until at least one complete line is buffered or ``timeout`` expires."""
        port, rx, lines = self.serialPortOrig, self._rx, self._lines
        deadline = serial.Timeout(timeout)  # type: ignore[arg-type]  # None (block) is valid
        with error_check("Could not read from serial device"):
            while True:
                waiting = port.in_waiting
                # nothing waiting: read(1) blocks for the port's own timeout (1 ms by default)
                data = port.read(waiting or 1)
                if data:
                    rx += data
                    end = max(rx.rfind(b"\r"), rx.rfind(b"\a")) + 1
                    if end:
                        lines.extend(_LINE.findall(rx, 0, end))
                        del rx[:end]
                        return
                    if len(rx) > MAX_LINE_BYTES:  # noise without a terminator: one garbled line
                        rx.clear()
                        self.lines_garbled += 1
                if deadline.expired():
                    return

    def _next_line(self) -> str | None:
        """The next buffered line that is valid (decoded), counting and skipping the others."""
        lines = self._lines
        while lines:
            raw = lines.popleft()
            try:
                line = raw.decode()
            except UnicodeDecodeError:
                self.lines_garbled += 1
                continue
            if line_is_valid(line):
                return line
            self.lines_garbled += 1
        return None

    def _read(self, timeout: float | None) -> str | None:
        if not self._lines:
            self._fill(timeout)
        return self._next_line()

    def _parse_std(self, raw: bytes) -> can.Message | None:
        """A standard data frame line as python-can would build it; None for any other line."""
        if _STD_FRAME.fullmatch(raw) is None:
            return None
        dlc = raw[4] - 0x30
        end = 5 + 2 * dlc
        # data, then the terminator or a 4-digit timestamp (Z1) and the terminator
        if len(raw) != end + 1 and len(raw) != end + 1 + _TIMESTAMP_CHARS:
            return None
        return can.Message(arbitration_id=int(raw[1:4], 16), is_extended_id=False,
                           timestamp=time.time(), dlc=dlc,
                           data=bytearray(binascii.unhexlify(raw[5:end])))

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        if self._queue.qsize():  # lines a version or serial-number query set aside
            return super()._recv_internal(timeout)
        lines = self._lines
        if not lines:
            self._fill(timeout)
        while lines:
            msg = self._parse_std(lines[0])
            if msg is not None:
                lines.popleft()
                return msg, False
            line = self._next_line()
            if line is None:
                break
            self._queue.put_nowait(line)  # python-can parses every other kind of line
            return super()._recv_internal(0.0)
        return None, False

    def recv_many(self, timeout: float | None) -> list[can.Message]:
        """Every message the port holds, waiting up to ``timeout`` for the first: the batch
        form of :meth:`recv` (same messages, same filters) without its per-frame overhead.
        A line python-can's parser rejects is counted in :attr:`lines_garbled`, not raised, so
        the messages read with it are not lost."""
        lines = self._lines
        if not lines and not self._queue.qsize():
            self._fill(timeout)
        out: list[can.Message] = []
        matches = self._matches_filters
        while self._queue.qsize() or lines:  # (no port read: something is buffered)
            try:
                msg = self._recv_internal(0.0)[0]
            except (ValueError, IndexError):  # python-can's parser on an FD line
                self.lines_garbled += 1
                continue
            if msg is not None and matches(msg):
                out.append(msg)
        return out

    def flush(self) -> None:
        self._rx.clear()
        self._lines.clear()
        super().flush()


def open_bus(**kwargs: Any) -> can.BusABC:
    """``can.Bus(**kwargs)``, but a :class:`CountingSlcanBus` for the ``slcan`` interface."""
    config = can.util.load_config(config=dict(kwargs))
    if config.get("interface") != "slcan":
        return can.Bus(**kwargs)
    config.pop("interface")
    channel = config.pop("channel", None)
    return CountingSlcanBus(channel, **config)
