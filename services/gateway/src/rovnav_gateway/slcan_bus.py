"""python-can's ``slcan`` bus, counting the lines it cannot parse instead of failing or hiding them.

python-can's slcan parser (4.x) meets line noise on the adapter's stream in three ways, none of
them a count: a line that is not UTF-8 raises ``CanOperationError`` and stays in its buffer (every
later read fails on it until the bus is reopened: a gap of seconds); a truncated frame line
(``t10``) raises ``IndexError``; a line that starts with no frame letter is dropped silently. This
subclass checks every line :meth:`_read` returns before python-can parses it: a frame line
(``t``/``T``/``r``/``R``) must have a hexadecimal id, a DLC digit and its data bytes; any other
line must be one of the adapter's replies (empty = OK, ``z``/``Z`` transmit acknowledgements,
``Vhhhh``/``vhhhh`` version, ``Nxxxx`` serial number, ``Fhh`` status flags). Everything else is counted in
:attr:`lines_garbled` and skipped, and reading goes on with the next line. FD lines
(``d``/``D``/``b``/``B``) are left to python-can (its ValueError is counted by the gateway).

:func:`open_bus` is the gateway's ``can.Bus``: the same configuration (python-can's config files
and environment fill what is not given), this class when the interface is ``slcan``.
"""

from __future__ import annotations

import re
from typing import Any

import can
from can.interfaces.slcan import slcanBus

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


class CountingSlcanBus(slcanBus):
    """python-can's slcan bus; unparseable lines are counted in :attr:`lines_garbled`."""

    def __init__(self, *args: Any, **kwargs: Any):
        self.lines_garbled = 0
        super().__init__(*args, **kwargs)

    def _read(self, timeout: float | None) -> str | None:
        try:
            line = super()._read(timeout)
        except can.CanOperationError as err:
            if not isinstance(err.__cause__, UnicodeDecodeError):
                raise
            # python-can raised before clearing its buffer: drop the undecodable line, or every
            # later read would fail on it too
            self._buffer.clear()
            self.lines_garbled += 1
            return None
        if line is not None and not line_is_valid(line):
            self.lines_garbled += 1
            return None
        return line


def open_bus(**kwargs: Any) -> can.BusABC:
    """``can.Bus(**kwargs)``, but a :class:`CountingSlcanBus` for the ``slcan`` interface."""
    config = can.util.load_config(config=dict(kwargs))
    if config.get("interface") != "slcan":
        return can.Bus(**kwargs)
    config.pop("interface")
    channel = config.pop("channel", None)
    return CountingSlcanBus(channel, **config)
