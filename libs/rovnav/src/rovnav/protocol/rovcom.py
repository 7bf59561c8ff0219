"""VideoRay Pro III RS-232 protocol (thesis Appendix A, "revised 11/04/06 by Marcus Kolb").

9600 8N1. The PC sends 8 bytes, the ICB answers 7; the PC sends the next 8 as soon as the 7
arrive (the ICB polls). One exchange is 15 bytes x 10 bits = 15.6 ms, so at most 64 per second.
At power-on the ICB waits 5 s for any byte to enter computer-control mode.

This module is the wire codec only, in *direction-bit terms*: a :class:`Command`'s port,
starboard and vertical are signed in [-1, 1] with the sign the thruster's direction bit (positive =
bit 1) and the magnitude its current / 220. Appendix A labels the bits D4 "port forward", D5
"STBD forward", D6 "vertical down", but on the vehicle the port propeller is mounted the other
way (thesis 5.5: identical inputs yaw it; surge is u_starboard = +Kpx, u_port = -Kpx), so a
bit is not a force direction. Which way each bit pushes the vehicle is the vehicle file's
business (``vehicles/*.toml``, :mod:`rovnav.vehicle`), mapped in one place, the gateway's
``rovnav_gateway.thrust_map``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rovnav.errors import ProtocolError

BAUD = 9600
COMMAND_LEN = 8
REPLY_LEN = 7
COMMAND_HEADER = b"\x23\x31"
REPLY_HEADER = b"\x40\x31\x02"
THRUST_MAX = 220
LIGHTS_MAX = 200
EXCHANGE_S = (COMMAND_LEN + REPLY_LEN) * 10 / BAUD  # 15.6 ms
MAX_EXCHANGE_RATE_HZ = 1.0 / EXCHANGE_S
CONTROL_MODE_WINDOW_S = 5.0

# byte 8 bits
TILT_DOWN, TILT_ENABLE, FOCUS_FAR, FOCUS_ENABLE = 0x01, 0x02, 0x04, 0x08
# D4, D5, D6: the thrusters' direction bits (Appendix A's labels: port/STBD "forward",
# vertical "down"; see the module docstring for why they are not force directions)
PORT_BIT, STBD_BIT, VERTICAL_BIT = 0x10, 0x20, 0x40
# byte 7 bits
MANIP_OPEN, MANIP_ENABLE, REAR_CAMERA = 0x01, 0x02, 0x40


@dataclass(frozen=True)
class Command:
    """One command in direction-bit terms: sign = direction bit (positive = 1), magnitude =
    current / 220 (lights: current / 200)."""

    port: float = 0.0
    starboard: float = 0.0
    vertical: float = 0.0
    lights: float = 0.0
    manipulator_open: bool = False
    manipulator_enable: bool = False
    rear_camera: bool = False
    tilt_down: bool = False
    tilt_enable: bool = False
    focus_far: bool = False
    focus_enable: bool = False


NEUTRAL = Command()


def _magnitude(value: float, name: str) -> tuple[int, bool]:
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ProtocolError(f"{name} must be a finite number, got {value!r}")
    v = max(-1.0, min(1.0, float(value)))
    return round(abs(v) * THRUST_MAX), v > 0


def encode_command(cmd: Command) -> bytes:
    """The 8 command bytes for ``cmd`` (direction-bit terms; outside [-1, 1] saturates; NaN raises)."""
    port, port_bit = _magnitude(cmd.port, "port")
    stbd, stbd_bit = _magnitude(cmd.starboard, "starboard")
    vert, vert_bit = _magnitude(cmd.vertical, "vertical")
    if not isinstance(cmd.lights, (int, float)) or not math.isfinite(cmd.lights):
        raise ProtocolError(f"lights must be a finite number, got {cmd.lights!r}")
    lights = round(max(0.0, min(1.0, float(cmd.lights))) * LIGHTS_MAX)
    b7 = (MANIP_OPEN if cmd.manipulator_open else 0) | (MANIP_ENABLE if cmd.manipulator_enable else 0) \
        | (REAR_CAMERA if cmd.rear_camera else 0)
    b8 = (TILT_DOWN if cmd.tilt_down else 0) | (TILT_ENABLE if cmd.tilt_enable else 0) \
        | (FOCUS_FAR if cmd.focus_far else 0) | (FOCUS_ENABLE if cmd.focus_enable else 0) \
        | (PORT_BIT if port_bit else 0) | (STBD_BIT if stbd_bit else 0) \
        | (VERTICAL_BIT if vert_bit else 0)
    return COMMAND_HEADER + bytes([port, stbd, vert, lights, b7, b8])


def decode_command(data: bytes) -> Command:
    """Inverse of :func:`encode_command`: the currents and direction bits in 8 bytes."""
    if len(data) != COMMAND_LEN or data[:2] != COMMAND_HEADER:
        raise ProtocolError(f"not a Pro III command: {bytes(data).hex()}")
    port, stbd, vert, lights, b7, b8 = data[2:]
    if max(port, stbd, vert) > THRUST_MAX or lights > LIGHTS_MAX:
        raise ProtocolError(f"command value out of range: {bytes(data).hex()}")

    def signed(mag: int, positive: bool) -> float:
        return (mag / THRUST_MAX) * (1.0 if positive else -1.0)

    return Command(
        port=signed(port, bool(b8 & PORT_BIT)),
        starboard=signed(stbd, bool(b8 & STBD_BIT)),
        vertical=signed(vert, bool(b8 & VERTICAL_BIT)),
        lights=lights / LIGHTS_MAX,
        manipulator_open=bool(b7 & MANIP_OPEN), manipulator_enable=bool(b7 & MANIP_ENABLE),
        rear_camera=bool(b7 & REAR_CAMERA), tilt_down=bool(b8 & TILT_DOWN),
        tilt_enable=bool(b8 & TILT_ENABLE), focus_far=bool(b8 & FOCUS_FAR),
        focus_enable=bool(b8 & FOCUS_ENABLE),
    )


@dataclass(frozen=True)
class Reply:
    orientation_raw: int  # 0-359 as sent, before the mirror-and-shift
    depth_raw: int  # 0-1023

    @property
    def heading_deg(self) -> float:
        return orientation_to_heading_deg(self.orientation_raw)

    @property
    def depth_m(self) -> float:
        return depth_raw_to_m(self.depth_raw)


def orientation_to_heading_deg(orientation: int) -> int:
    """Appendix A: real = 360 - o; if real < 90: real += 270 else real -= 90."""
    real = 360 - orientation
    if real < 90:
        real = 270 + real
    else:
        real = real - 90
    return real % 360


def heading_to_orientation(heading_deg: float) -> int:
    """The raw orientation the ICB sends for a heading (inverse of the conversion above)."""
    h = round(heading_deg) % 360
    real_pre = h - 270 if h >= 270 else h + 90
    return (360 - real_pre) % 360


# LABUST's driver: raw 1017 -> 0 psi (surface), raw 313 -> 50 psi, linear (gauge pressure).
DEPTH_RAW_SURFACE = 1017
DEPTH_RAW_50PSI = 313
_PSI_PER_RAW = 50.0 / (DEPTH_RAW_SURFACE - DEPTH_RAW_50PSI)
_PA_PER_PSI = 6894.757


def depth_raw_to_m(raw: int, gamma_n_m3: float = 10050.0) -> float:
    return (DEPTH_RAW_SURFACE - raw) * _PSI_PER_RAW * _PA_PER_PSI / gamma_n_m3


def depth_m_to_raw(depth_m: float, gamma_n_m3: float = 10050.0) -> int:
    raw = DEPTH_RAW_SURFACE - depth_m * gamma_n_m3 / _PA_PER_PSI / _PSI_PER_RAW
    return max(0, min(1023, round(raw)))


def encode_reply(reply: Reply) -> bytes:
    o, d = reply.orientation_raw, reply.depth_raw
    if not (0 <= o <= 0xFFFF and 0 <= d <= 0xFFFF):
        raise ProtocolError("reply values must be 16-bit")
    return REPLY_HEADER + bytes([o & 0xFF, o >> 8, d & 0xFF, d >> 8])


def decode_reply(data: bytes) -> Reply:
    if len(data) != REPLY_LEN or data[:3] != REPLY_HEADER:
        raise ProtocolError(f"not a Pro III reply: {bytes(data).hex()}")
    return Reply(orientation_raw=data[3] | data[4] << 8, depth_raw=data[5] | data[6] << 8)


class ReplyFramer:
    """Finds 7-byte replies in a byte stream, skipping garbage (counted) to resynchronise."""

    def __init__(self) -> None:
        self._buf = bytearray()
        self.bytes_discarded = 0
        self.bad_replies = 0

    def feed(self, data: bytes) -> list[Reply]:
        self._buf += data
        out: list[Reply] = []
        while True:
            start = self._buf.find(REPLY_HEADER)
            if start < 0:
                # keep a possible header prefix at the end
                keep = (2 if self._buf[-2:] == REPLY_HEADER[:2]
                        else 1 if self._buf[-1:] == REPLY_HEADER[:1] else 0)
                drop = len(self._buf) - keep
                if drop:
                    self.bytes_discarded += drop
                    self.bad_replies += 1
                    del self._buf[:drop]
                return out
            if start:
                self.bytes_discarded += start
                self.bad_replies += 1
                del self._buf[:start]
            if len(self._buf) < REPLY_LEN:
                return out
            out.append(decode_reply(bytes(self._buf[:REPLY_LEN])))
            del self._buf[:REPLY_LEN]

    def reset(self) -> None:
        self._buf.clear()
