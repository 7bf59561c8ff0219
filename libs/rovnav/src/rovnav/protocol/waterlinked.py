"""Water Linked device protocols: the DVL A50/A125 TCP JSON API and the Underwater GPS HTTP API.

DVL (docs.waterlinked.com, "DVL A50/A125 TCP JSON API", json_v3.1/json_v3.2): a TCP server on
port 16171 sends one JSON object per line (newline delimited). ``"type": "velocity"`` is the
velocity-and-transducer report, 2-15 Hz depending on altitude: ``time`` (ms since the last
report), ``vx``/``vy``/``vz`` (m/s), ``fom`` (m/s), ``covariance`` (3x3, (m/s)^2), ``altitude``
(m), ``transducers`` (id 0-3, velocity, distance, rssi, nsd, beam_valid), ``velocity_valid``,
``status``, ``time_of_validity`` and ``time_of_transmission`` (Unix time in microseconds),
``format``, ``type``. ``"type": "position_local"`` is the dead-reckoning report (5 Hz): ``ts``
(Unix s), ``x``/``y``/``z`` (m), ``std`` (m), ``roll``/``pitch``/``yaw`` (deg), ``status``.
Commands come back as ``"type": "response"``.

Frames: the DVL's velocities are in its vehicle frame, x forward, y right, z down, which is
rovnav's BODY frame when the DVL is mounted level, transducers down, with the mounting rotation
offset set for its yaw. So ``vx, vy, vz`` map to BODY unchanged.

Underwater GPS (the API's swagger, ``GET /api/v1/position/acoustic/raw`` and ``.../filtered``,
"Expected update frequency: 4 Hz"): a JSON object ``x``, ``y`` (m, acoustic frame: x along the
topside's forward mark, y to its right), ``z`` (m, depth), ``std`` (m, position accuracy),
``temp`` (C), and on newer releases ``position_valid`` and per-receiver lists
(``receiver_distance``, ``receiver_rssi``, ``receiver_nsd``, ``receiver_valid``). The reply
carries no time stamp: the fix is as old as the device's processing latency.

Parsers raise :class:`rovnav.errors.MessageError` for anything malformed (not JSON, not an
object, a missing or non-finite number), so a driver can count and drop it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

from rovnav.errors import MessageError

DVL_TCP_PORT = 16171
DVL_FORMAT = "json_v3.2"
UGPS_RAW_PATH = "/api/v1/position/acoustic/raw"
UGPS_FILTERED_PATH = "/api/v1/position/acoustic/filtered"
MAX_LINE_BYTES = 65536  # a velocity report is about 1 kB; longer is line noise


@dataclass
class DvlVelocityReport:
    """A ``"type": "velocity"`` report, in the protocol's units except times (seconds)."""

    vx_m_s: float
    vy_m_s: float
    vz_m_s: float
    fom_m_s: float
    altitude_m: float
    velocity_valid: bool
    status: int
    time_of_validity_s: float
    time_of_transmission_s: float
    time_since_last_ms: float
    covariance: list[list[float]] | None = None
    transducers: list[dict] = field(default_factory=list)
    format: str = DVL_FORMAT


@dataclass
class DvlPositionReport:
    """A ``"type": "position_local"`` dead-reckoning report."""

    ts_s: float
    x_m: float
    y_m: float
    z_m: float
    std_m: float
    roll_deg: float
    pitch_deg: float
    yaw_deg: float
    status: int


@dataclass
class UgpsAcousticPosition:
    """``/api/v1/position/acoustic/{raw,filtered}``: acoustic frame, metres."""

    x_m: float
    y_m: float
    z_m: float
    std_m: float
    temp_c: float
    position_valid: bool = True
    receivers: dict = field(default_factory=dict)


def _number(obj: dict, name: str) -> float:
    v = obj.get(name)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise MessageError(f"field {name!r} must be a number, got {v!r}"[:120])
    v = float(v)
    if not math.isfinite(v):
        raise MessageError(f"field {name!r} is not finite: {v!r}")
    return v


def _flag(obj: dict, name: str, default: bool | None = None) -> bool:
    v = obj.get(name, default)
    if not isinstance(v, bool):
        raise MessageError(f"field {name!r} must be true or false, got {v!r}"[:120])
    return v


def _status(obj: dict) -> int:
    v = obj.get("status", 0)
    if isinstance(v, bool) or not isinstance(v, int):
        raise MessageError(f"field 'status' must be an integer, got {v!r}"[:120])
    return v


def _reject_constant(token: str) -> float:
    # Python's json accepts NaN/Infinity; the protocol is JSON, which has neither.
    raise MessageError(f"not JSON: {token}")


def loads_object(text: str | bytes) -> dict:
    """One JSON object; MessageError for anything else (including NaN/Infinity)."""
    try:
        obj = json.loads(text, parse_constant=_reject_constant)
    except (ValueError, UnicodeDecodeError) as err:
        raise MessageError(f"not JSON: {err}") from err
    if not isinstance(obj, dict):
        raise MessageError(f"not a JSON object: {type(obj).__name__}")
    return obj


def report_type(obj: dict) -> str:
    kind = obj.get("type")
    if not isinstance(kind, str):
        raise MessageError("report has no 'type'")
    return kind


def parse_dvl_velocity(obj: dict) -> DvlVelocityReport:
    """A velocity report from a decoded JSON object."""
    transducers = obj.get("transducers", [])
    if not isinstance(transducers, list) or not all(isinstance(t, dict) for t in transducers):
        raise MessageError("field 'transducers' must be a list of objects")
    cov = obj.get("covariance")
    if cov is not None and not (isinstance(cov, list) and len(cov) == 3 and all(
            isinstance(r, list) and len(r) == 3 and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in r)
            for r in cov)):
        raise MessageError("field 'covariance' must be a 3x3 matrix")
    fmt = obj.get("format", DVL_FORMAT)
    return DvlVelocityReport(
        vx_m_s=_number(obj, "vx"), vy_m_s=_number(obj, "vy"), vz_m_s=_number(obj, "vz"),
        fom_m_s=_number(obj, "fom"), altitude_m=_number(obj, "altitude"),
        velocity_valid=_flag(obj, "velocity_valid"), status=_status(obj),
        time_of_validity_s=_number(obj, "time_of_validity") / 1e6,
        time_of_transmission_s=_number(obj, "time_of_transmission") / 1e6,
        time_since_last_ms=_number(obj, "time"), covariance=cov, transducers=transducers,
        format=fmt if isinstance(fmt, str) else DVL_FORMAT)


def parse_dvl_position(obj: dict) -> DvlPositionReport:
    return DvlPositionReport(
        ts_s=_number(obj, "ts"), x_m=_number(obj, "x"), y_m=_number(obj, "y"),
        z_m=_number(obj, "z"), std_m=_number(obj, "std"), roll_deg=_number(obj, "roll"),
        pitch_deg=_number(obj, "pitch"), yaw_deg=_number(obj, "yaw"), status=_status(obj))


def dvl_velocity_json(r: DvlVelocityReport) -> dict:
    """The report as the device sends it (field names and units of the protocol)."""
    return {
        "time": r.time_since_last_ms, "vx": r.vx_m_s, "vy": r.vy_m_s, "vz": r.vz_m_s,
        "fom": r.fom_m_s,
        "covariance": r.covariance if r.covariance is not None else
        [[r.fom_m_s ** 2 if i == j else 0.0 for j in range(3)] for i in range(3)],
        "altitude": r.altitude_m, "transducers": r.transducers,
        "velocity_valid": r.velocity_valid, "status": r.status, "tracking_mode": "bottom",
        "format": r.format, "type": "velocity",
        "time_of_validity": round(r.time_of_validity_s * 1e6),
        "time_of_transmission": round(r.time_of_transmission_s * 1e6),
    }


def dvl_position_json(r: DvlPositionReport) -> dict:
    return {"ts": r.ts_s, "x": r.x_m, "y": r.y_m, "z": r.z_m, "std": r.std_m,
            "roll": r.roll_deg, "pitch": r.pitch_deg, "yaw": r.yaw_deg,
            "type": "position_local", "status": r.status, "format": DVL_FORMAT}


def dvl_line(obj: dict) -> bytes:
    """One protocol line: compact JSON and the newline that delimits it."""
    return json.dumps(obj, separators=(",", ":"), allow_nan=False).encode() + b"\n"


def parse_ugps_position(obj: dict) -> UgpsAcousticPosition:
    receivers = {k: obj[k] for k in ("receiver_distance", "receiver_rssi", "receiver_nsd",
                                     "receiver_valid") if isinstance(obj.get(k), list)}
    return UgpsAcousticPosition(
        x_m=_number(obj, "x"), y_m=_number(obj, "y"), z_m=_number(obj, "z"),
        std_m=_number(obj, "std"), temp_c=_number(obj, "temp") if "temp" in obj else math.nan,
        position_valid=_flag(obj, "position_valid", True), receivers=receivers)


def ugps_position_json(p: UgpsAcousticPosition) -> dict:
    out = {"x": p.x_m, "y": p.y_m, "z": p.z_m, "std": p.std_m, "temp": p.temp_c,
           "position_valid": p.position_valid}
    out.update(p.receivers)
    return out
