"""OceanServer OS4000-T ``$C`` sentences: ``$C<heading>P<pitch>R<roll>T<temp>*hh\\r\\n``.

Fields after C are optional by configuration (the thesis uses C and T). ``hh`` is the XOR of
every byte strictly between ``$`` and ``*`` as two hex digits. Values are kept as integer tenths,
as the firmware does (no floating point on the AVR).
"""

from __future__ import annotations

from dataclasses import dataclass

from rovnav.errors import ProtocolError

MAX_SENTENCE = 64
FIELDS = "CPRT"


def checksum(body: bytes) -> int:
    x = 0
    for b in body:
        x ^= b
    return x


@dataclass(frozen=True)
class Sentence:
    heading_tenths: int
    pitch_tenths: int | None = None
    roll_tenths: int | None = None
    temperature_tenths: int | None = None

    @property
    def heading_deg(self) -> float:
        return self.heading_tenths / 10.0

    @property
    def temperature_c(self) -> float | None:
        return None if self.temperature_tenths is None else self.temperature_tenths / 10.0


def _tenths(value: int) -> str:
    sign = "-" if value < 0 else ""
    v = abs(int(value))
    return f"{sign}{v // 10}.{v % 10}"


def format_sentence(s: Sentence) -> bytes:
    body = "C" + _tenths(s.heading_tenths)
    for letter, value in (("P", s.pitch_tenths), ("R", s.roll_tenths), ("T", s.temperature_tenths)):
        if value is not None:
            body += letter + _tenths(value)
    raw = body.encode("ascii")
    return b"$" + raw + b"*" + f"{checksum(raw):02X}".encode("ascii") + b"\r\n"


def _parse_tenths(text: str, letter: str) -> int:
    neg = text.startswith("-")
    digits = text[1:] if neg else text
    whole, dot, frac = digits.partition(".")
    if not whole.isdigit() or (dot and (len(frac) != 1 or not frac.isdigit())):
        raise ProtocolError(f"field {letter} is not a number with one decimal: {text!r}")
    value = int(whole) * 10 + (int(frac) if dot else 0)
    return -value if neg else value


def parse_sentence(line: bytes) -> Sentence:
    """Parse one sentence (with or without CR/LF); ProtocolError if malformed or bad checksum."""
    line = line.strip(b"\r\n")
    if len(line) > MAX_SENTENCE:
        raise ProtocolError("sentence too long")
    if not line.startswith(b"$") or b"*" not in line:
        raise ProtocolError(f"not a $C sentence: {line!r}")
    body, _, hh = line[1:].rpartition(b"*")
    try:
        expected = int(hh.decode("ascii"), 16)
    except ValueError as err:
        raise ProtocolError(f"bad checksum field {hh!r}") from err
    if len(hh) != 2:
        raise ProtocolError(f"bad checksum field {hh!r}")
    if checksum(body) != expected:
        raise ProtocolError(f"checksum mismatch: computed {checksum(body):02X}, sentence says {hh.decode()}")
    text = body.decode("ascii", errors="replace")
    if not text.startswith("C"):
        raise ProtocolError(f"sentence does not start with C: {text!r}")
    values: dict[str, int] = {}
    current, start = None, 0
    for i, ch in enumerate(text + "\0"):
        if ch in FIELDS or ch == "\0":
            if current is not None:
                if current in values:
                    raise ProtocolError(f"field {current} repeated")
                values[current] = _parse_tenths(text[start:i], current)
            current, start = ch, i + 1
    heading = values["C"]
    if not 0 <= heading <= 3599:
        raise ProtocolError(f"heading out of range: {heading / 10}")
    return Sentence(heading, values.get("P"), values.get("R"), values.get("T"))


class SentenceFramer:
    """Byte-fed framer: yields parsed sentences, counts and skips garbage and bad checksums."""

    def __init__(self) -> None:
        self._buf = bytearray()
        self._in_sentence = False
        self.bad_sentences = 0
        self.overlong = 0

    def feed(self, data: bytes) -> list[Sentence]:
        out = []
        for b in data:
            if b == 0x24:  # '$' always restarts
                if self._in_sentence and self._buf:
                    self.bad_sentences += 1
                self._buf = bytearray(b"$")
                self._in_sentence = True
            elif not self._in_sentence:
                continue
            elif b in (0x0D, 0x0A):
                try:
                    out.append(parse_sentence(bytes(self._buf)))
                except ProtocolError:
                    self.bad_sentences += 1
                self._buf.clear()
                self._in_sentence = False
            else:
                self._buf.append(b)
                if len(self._buf) > MAX_SENTENCE:
                    self.overlong += 1
                    self._buf.clear()
                    self._in_sentence = False
        return out
