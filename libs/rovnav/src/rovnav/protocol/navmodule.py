"""Navigation-module CAN frames, defined in ``navmodule.dbc`` and coded with cantools
(:func:`decode` reads the DBC's little-endian integer frames with a function generated from
it, the same values as cantools gives at a fraction of the cost).

One sample is a triplet of 6-byte frames (NAV_ACCEL, NAV_GYRO, NAV_AUX) that share a 4-bit
``SEQ``. Six data bytes keep each frame at the thesis's 92 bits, so 250 kbit/s still carries
905 samples/s: the 14-bit IMU values leave room for the counter and status bits. Commands
(MSG_RESET, MSG_CONFIG_*) are answered by MSG_ACK; MSG_HELLO announces a (re)boot.

:class:`TripletAssembler` reassembles triplets by sequence number and counts what it drops;
:func:`scale_triplet` turns one into SI units in BODY.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import cantools

from rovnav.errors import ProtocolError
from rovnav.protocol import adis16354, pressure
from rovnav.protocol.rotation import Rows, apply, mounting_rows

DBC_PATH = Path(__file__).with_name("navmodule.dbc")

MSG_RESET, MSG_CONFIG_COMPASS, MSG_CONFIG_IMU, MSG_CONFIG_SAMPLING = 0x010, 0x011, 0x012, 0x013
MSG_ACK, MSG_HELLO = 0x020, 0x021
NAV_ACCEL, NAV_GYRO, NAV_AUX = 0x101, 0x102, 0x103
TRIPLET_IDS = (NAV_ACCEL, NAV_GYRO, NAV_AUX)
COMMAND_IDS = {MSG_RESET: "reset", MSG_CONFIG_COMPASS: "config_compass",
               MSG_CONFIG_IMU: "config_imu", MSG_CONFIG_SAMPLING: "config_sampling"}

RESET_MAGIC = 0xA5
SEQ_MODULO = 16
SAMPLING_RATE_MIN_HZ, SAMPLING_RATE_MAX_HZ = 1, 905
COMPASS_ACTIONS = {1: "cal_start", 2: "cal_stop", 3: "set_rate", 4: "set_declination"}
COMPASS_RATE_HZ_RANGE = (1, 40)
DECLINATION_TENTHS_RANGE = (-1800, 1800)
ACK_RESULTS = {0: "accepted", 1: "out_of_range", 2: "bad_length", 3: "unknown_action",
               4: "busy", 5: "bad_magic"}
ACK_RESULT_CODES = {v: k for k, v in ACK_RESULTS.items()}


@functools.lru_cache(maxsize=1)
def database() -> cantools.database.can.Database:
    db = cantools.database.load_file(str(DBC_PATH))
    if not isinstance(db, cantools.database.can.Database):  # a .dbc file always loads as CAN
        raise TypeError(f"{DBC_PATH} is not a CAN database")
    return db


@functools.cache
def _message(frame_id: int):
    return database().get_message_by_frame_id(frame_id)


def encode(frame_id: int, signals: dict) -> bytes:
    """Encode raw (unscaled, integer) signal values of one frame."""
    try:
        return bytes(_message(frame_id).encode(signals, scaling=False, strict=True))
    except (KeyError, cantools.database.errors.EncodeError, ValueError) as err:
        raise ProtocolError(f"cannot encode frame 0x{frame_id:03x}: {err}") from err


_FAST: dict[int, tuple[int, Callable[[int], dict]]] = {}  # frame id -> (length, decoder) once seen


@functools.cache
def _fast_decoder(frame_id: int) -> Callable[[int], dict] | None:
    """``f(int.from_bytes(data, "little")) -> signals`` for a frame whose signals are all
    little-endian integers (every frame of this DBC), else None (cantools decodes it).
    cantools walks its signal objects per frame; the gateway decodes three frames per sample,
    up to 3 620 samples a second. The function is generated from the DBC's start bits,
    lengths and signedness, with one shift and mask per signal."""
    msg = _message(frame_id)
    if msg.is_multiplexed() or any(sig.byte_order != "little_endian" or sig.conversion.is_float
                                   for sig in msg.signals):
        return None
    lines, fields = [], []
    for i, sig in enumerate(msg.signals):
        lines.append(f"    v{i} = (bits >> {sig.start}) & {(1 << sig.length) - 1:#x}")
        # two's complement: a set sign bit means value - 2^length
        fields.append(f"{sig.name!r}: v{i} - {1 << sig.length:#x} if v{i} & {1 << (sig.length - 1):#x} "
                      f"else v{i}" if sig.is_signed else f"{sig.name!r}: v{i}")
    source = "def decode(bits):\n" + "\n".join(lines) + "\n    return {" + ", ".join(fields) + "}\n"
    namespace: dict = {}
    exec(compile(source, f"<decode 0x{frame_id:03x}>", "exec"), namespace)  # noqa: S102 - our DBC
    return namespace["decode"]


def decode(frame_id: int, data: bytes | bytearray) -> dict:
    """Raw (unscaled) signals of one frame; ProtocolError for unknown id or wrong length."""
    fast = _FAST.get(frame_id)
    if fast is not None and len(data) == fast[0]:  # (what cantools gives: a test compares)
        return fast[1](int.from_bytes(data, "little"))
    try:
        msg = _message(frame_id)
    except KeyError as err:
        raise ProtocolError(f"unknown frame id 0x{frame_id:03x}") from err
    if len(data) != msg.length:
        raise ProtocolError(f"frame 0x{frame_id:03x} must have {msg.length} bytes, got {len(data)}")
    decoder = _fast_decoder(frame_id)
    if decoder is not None:
        _FAST[frame_id] = (msg.length, decoder)
        return decoder(int.from_bytes(data, "little"))
    try:
        return msg.decode(bytes(data), scaling=False, decode_choices=False)
    except cantools.database.errors.DecodeError as err:
        raise ProtocolError(f"cannot decode frame 0x{frame_id:03x}: {err}") from err


@dataclass
class RawTriplet:
    """One sample as the module measured it, in integer units and the S frame."""

    seq: int
    accel_counts: list[int]  # S frame
    gyro_counts: list[int]  # S frame
    imu_new_data: bool
    imu_alarm: bool
    heading_tenths: int
    temperature_tenths: int
    pressure_adc: int
    compass_fresh: bool
    compass_valid: bool
    gyro_range_code: int
    t: float = 0.0  # receipt time of the frame that completed it


def encode_triplet(tr: RawTriplet) -> list[tuple[int, bytes]]:
    """The three frames (id, data) of a triplet, in transmission order."""
    nd, ea, seq = int(tr.imu_new_data), int(tr.imu_alarm), tr.seq % SEQ_MODULO
    ax, ay, az = tr.accel_counts
    gx, gy, gz = tr.gyro_counts
    return [
        (NAV_ACCEL, encode(NAV_ACCEL, {"ACCEL_XS": ax, "ACCEL_YS": ay, "ACCEL_ZS": az,
                                       "SEQ": seq, "IMU_ND": nd, "IMU_EA": ea})),
        (NAV_GYRO, encode(NAV_GYRO, {"GYRO_XS": gx, "GYRO_YS": gy, "GYRO_ZS": gz,
                                     "SEQ": seq, "IMU_ND": nd, "IMU_EA": ea})),
        (NAV_AUX, encode(NAV_AUX, {"HEADING": tr.heading_tenths, "TEMPERATURE": tr.temperature_tenths,
                                   "PRESSURE_ADC": tr.pressure_adc, "SEQ": seq,
                                   "COMPASS_FRESH": int(tr.compass_fresh),
                                   "COMPASS_VALID": int(tr.compass_valid),
                                   "GYRO_RANGE": tr.gyro_range_code})),
    ]


@dataclass
class TripletAssembler:
    """Reassembles triplets from frames in any order within one sequence number.

    Counters: ``completed``; ``triplets_dropped`` (samples missing between completed ones, from
    the 4-bit counter, modulo 16);
    ``frames_orphaned`` (frames of a triplet that never completed); ``frames_corrupt`` (wrong
    length, undecodable) and ``frames_other`` (ids that are not triplet frames).
    """

    completed: int = 0
    triplets_dropped: int = 0
    frames_orphaned: int = 0
    frames_corrupt: int = 0
    frames_other: int = 0
    _seq: int | None = None
    _parts: dict = field(default_factory=dict)
    _last_seq: int | None = None
    _last_t: float | None = None

    def feed(self, frame_id: int, data: bytes | bytearray, t: float = 0.0) -> RawTriplet | None:
        if frame_id not in TRIPLET_IDS:
            self.frames_other += 1
            return None
        try:
            sig = decode(frame_id, data)
        except ProtocolError:
            self.frames_corrupt += 1
            return None
        seq = sig["SEQ"]
        if self._seq is not None and (seq != self._seq or frame_id in self._parts):
            self.frames_orphaned += len(self._parts)
            self._parts = {}
        self._seq = seq
        self._parts[frame_id] = sig
        if len(self._parts) < 3:
            return None
        parts, self._parts, self._seq = self._parts, {}, None
        self._count_gap(seq, t)
        a, g, x = parts[NAV_ACCEL], parts[NAV_GYRO], parts[NAV_AUX]
        self.completed += 1
        return RawTriplet(
            seq=seq,
            accel_counts=[a["ACCEL_XS"], a["ACCEL_YS"], a["ACCEL_ZS"]],
            gyro_counts=[g["GYRO_XS"], g["GYRO_YS"], g["GYRO_ZS"]],
            imu_new_data=bool(a["IMU_ND"] and g["IMU_ND"]),
            imu_alarm=bool(a["IMU_EA"] or g["IMU_EA"]),
            heading_tenths=x["HEADING"], temperature_tenths=x["TEMPERATURE"],
            pressure_adc=x["PRESSURE_ADC"], compass_fresh=bool(x["COMPASS_FRESH"]),
            compass_valid=bool(x["COMPASS_VALID"]), gyro_range_code=x["GYRO_RANGE"], t=t,
        )

    def _count_gap(self, seq: int, t: float) -> None:
        # Only the counter is trusted: host receive stamps jitter and arrive in bursts after a
        # stall, so inferring lost wraps from arrival times counts losses that never happened.
        # The price: 16 consecutive lost samples look like none (a silence that long shows in
        # the sample times instead).
        if self._last_seq is not None:
            self.triplets_dropped += (seq - self._last_seq - 1) % SEQ_MODULO
        self._last_seq, self._last_t = seq, t

    def counters(self) -> dict:
        return {"completed": self.completed, "triplets_dropped": self.triplets_dropped,
                "frames_orphaned": self.frames_orphaned, "frames_corrupt": self.frames_corrupt,
                "frames_other": self.frames_other}


@dataclass(frozen=True)
class Scaling:
    """How counts become SI: the IMU mounting (S in BODY). Depth is not scaled here: it needs
    the surface pressure, which the estimator owns (its calibration measures it)."""

    r_body_from_sensor: Rows = field(default_factory=mounting_rows)


def scale_triplet(tr: RawTriplet, scaling: Scaling) -> dict:
    """SI fields of a :class:`rovnav.messages.NavModuleSample` for one triplet."""
    accel_s = [c * adis16354.ACCEL_M_S2_PER_LSB for c in tr.accel_counts]
    gyro_scale = adis16354.gyro_scale_rad_s(tr.gyro_range_code)
    gyro_s = [c * gyro_scale for c in tr.gyro_counts]
    R = scaling.r_body_from_sensor
    p_pa = pressure.adc_to_pa(tr.pressure_adc)
    return {
        # The IMU senses specific force f = a - g; at rest, level, it reads -g along z_b (up).
        "accel_body_m_s2": apply(R, accel_s),
        "gyro_body_rad_s": apply(R, gyro_s),
        "heading_deg": tr.heading_tenths / 10.0,
        "temperature_c": tr.temperature_tenths / 10.0,
        "pressure_adc": tr.pressure_adc,
        "pressure_pa": p_pa,
        "module_seq": tr.seq,
        "accel_counts": list(tr.accel_counts),
        "gyro_counts": list(tr.gyro_counts),
        "gyro_range_deg_s": adis16354.gyro_range_deg_s(tr.gyro_range_code),
        "imu_new_data": tr.imu_new_data,
        "imu_alarm": tr.imu_alarm,
        "compass_fresh": tr.compass_fresh,
        "compass_valid": tr.compass_valid,
    }


# --- commands ---------------------------------------------------------------------------------

def encode_reset(token: int) -> tuple[int, bytes]:
    return MSG_RESET, encode(MSG_RESET, {"TOKEN": token & 0xFF, "MAGIC": RESET_MAGIC})


def encode_config_sampling(token: int, rate_hz: int) -> tuple[int, bytes]:
    return MSG_CONFIG_SAMPLING, encode(MSG_CONFIG_SAMPLING, {"TOKEN": token & 0xFF, "RATE_HZ": rate_hz})


def encode_config_imu(token: int, gyro_range_code: int, filter_taps_log2: int = 0,
                      bias_null: bool = False, smpl_prd: int = 1) -> tuple[int, bytes]:
    return MSG_CONFIG_IMU, encode(MSG_CONFIG_IMU, {
        "TOKEN": token & 0xFF, "GYRO_RANGE": gyro_range_code, "FILTER_TAPS_LOG2": filter_taps_log2,
        "BIAS_NULL": int(bias_null), "SMPL_PRD": smpl_prd})


def encode_config_compass(token: int, action: int, arg: int = 0) -> tuple[int, bytes]:
    return MSG_CONFIG_COMPASS, encode(MSG_CONFIG_COMPASS,
                                      {"TOKEN": token & 0xFF, "ACTION": action, "ARG": arg})


@dataclass(frozen=True)
class Ack:
    token: int
    command_id: int
    result: str
    value: int

    @property
    def command(self) -> str:
        return COMMAND_IDS.get(self.command_id, f"0x{self.command_id:03x}")

    @property
    def accepted(self) -> bool:
        return self.result == "accepted"


def encode_ack(token: int, command_id: int, result: str, value: int = 0) -> tuple[int, bytes]:
    return MSG_ACK, encode(MSG_ACK, {"TOKEN": token & 0xFF, "COMMAND": command_id,
                                     "RESULT": ACK_RESULT_CODES[result], "VALUE": value & 0xFFFF})


def decode_ack(data: bytes) -> Ack:
    s = decode(MSG_ACK, data)
    return Ack(token=s["TOKEN"], command_id=s["COMMAND"],
               result=ACK_RESULTS.get(s["RESULT"], f"code_{s['RESULT']}"), value=s["VALUE"])
