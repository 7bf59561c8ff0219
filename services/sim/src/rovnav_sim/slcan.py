"""Lawicel/SLCAN device side (pure): ASCII commands in, replies and CAN frames out.

What python-can's ``slcan`` interface sends (can/interfaces/slcan.py, v4): at open ``C``, the
bitrate ``S5`` (250 kbit/s), an empty data-bitrate command (a bare CR), then ``O``; ``t``/``T``
frames to transmit; ``V``/``N`` for versions; ``C`` at shutdown. It treats every CR- or
BEL-terminated chunk as one message and parses ``tIIIL<data>`` frames (an optional 4-digit
timestamp after the data is ignored). Unknown or malformed commands get BEL (0x07).
"""

from __future__ import annotations

OK = b"\r"
ERROR = b"\a"
MAX_LINE = 64  # longest valid line is 'T' + 8 + 1 + 16 + 4 = 30 characters
VERSION = b"V1013"
SERIAL_NUMBER = b"NSIM1"


def format_frame(frame_id: int, data: bytes, timestamp_ms: int | None = None) -> bytes:
    """``tIIIL<data>[TTTT]\\r`` for a standard frame, ``TIIIIIIIIL...`` for extended ids."""
    if frame_id > 0x7FF:
        head = b"T%08X%d" % (frame_id, len(data))
    else:
        head = b"t%03X%d" % (frame_id, len(data))
    line = head + bytes(data).hex().upper().encode("ascii")
    if timestamp_ms is not None:
        line += b"%04X" % (timestamp_ms % 60000)
    return line + OK


def parse_frame(line: bytes) -> tuple[int, bytes]:
    """``(id, data)`` of a ``t``/``T`` line (without CR); ValueError if malformed."""
    kind = line[:1]
    id_len = 3 if kind == b"t" else 8 if kind == b"T" else 0
    if not id_len:
        raise ValueError("not a data frame")
    frame_id = int(line[1:1 + id_len], 16)
    dlc = int(line[1 + id_len:2 + id_len], 10)
    hex_data = line[2 + id_len:]
    if not 0 <= dlc <= 8 or len(hex_data) != 2 * dlc or (id_len == 3 and frame_id > 0x7FF):
        raise ValueError("bad length or id")
    return frame_id, bytes.fromhex(hex_data.decode("ascii"))


class SlcanDevice:
    """Byte-fed SLCAN command interpreter. ``feed`` returns ``(reply_bytes, frames)``: the
    frames ``(id, data)`` the host transmitted onto the bus."""

    def __init__(self) -> None:
        self._buf = bytearray()
        self._overlong = False
        self.is_open = False
        self.listen_only = False
        self.timestamps = False
        self.bitrate_code = b"5"
        self.errors = 0
        self.frames_in = 0

    def feed(self, data: bytes) -> tuple[bytes, list[tuple[int, bytes]]]:
        replies = bytearray()
        frames: list[tuple[int, bytes]] = []
        for b in data:
            if b == 0x0D:
                if self._overlong:
                    reply, frame = b"", None
                else:
                    reply, frame = self._line(bytes(self._buf))
                self._buf.clear()
                self._overlong = False
                replies += reply
                if frame is not None:
                    frames.append(frame)
            elif b == 0x0A:
                continue  # tolerate CR LF from terminal programs
            elif self._overlong:
                continue
            elif len(self._buf) >= MAX_LINE:
                # garbage without a CR: drop it, answer once, skip to the next CR
                self.errors += 1
                replies += ERROR
                self._buf.clear()
                self._overlong = True
            else:
                self._buf.append(b)
        return bytes(replies), frames

    def _line(self, line: bytes) -> tuple[bytes, tuple[int, bytes] | None]:
        if not line:
            return OK, None
        cmd, arg = line[:1], line[1:]
        if cmd in (b"t", b"T", b"r", b"R"):
            if not self.is_open or self.listen_only:
                return self._error()
            if cmd in (b"r", b"R"):
                return (b"z" if cmd == b"r" else b"Z") + OK, None  # no remote frames on our bus
            try:
                frame = parse_frame(line)
            except ValueError:
                return self._error()
            self.frames_in += 1
            return (b"z" if cmd == b"t" else b"Z") + OK, frame
        if cmd == b"S" and len(arg) == 1 and arg in b"012345678":
            if self.is_open:
                return self._error()
            self.bitrate_code = arg
            return OK, None
        if cmd == b"s" and len(arg) == 4:
            return (OK, None) if not self.is_open else self._error()
        if cmd in (b"O", b"L") and not arg:
            self.is_open, self.listen_only = True, cmd == b"L"
            return OK, None
        if cmd == b"C" and not arg:
            self.is_open = False
            return OK, None
        if cmd == b"V" and not arg:
            return VERSION + OK, None
        if cmd == b"N" and not arg:
            return SERIAL_NUMBER + OK, None
        if cmd == b"F" and not arg:
            return b"F00" + OK, None
        if cmd == b"Z" and arg in (b"0", b"1"):
            self.timestamps = arg == b"1"
            return OK, None
        if cmd in (b"M", b"m") and len(arg) == 8:
            return OK, None
        return self._error()

    def _error(self) -> tuple[bytes, None]:
        self.errors += 1
        return ERROR, None
