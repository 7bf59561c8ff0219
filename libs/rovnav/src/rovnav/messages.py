"""Payload schemas and the msgpack codec.

Every sample is a msgpack map with ``t`` (seconds, clock of the source) and ``seq`` (counter of
the publisher, from 0). Field names carry their unit (``depth_m``, ``yaw_rad``); vectors name their
frame (``accel_body_m_s2`` is [x, y, z] in BODY). Positions are in the T frame: x north, y east,
z down, metres from the mission origin. Every field a rovnav service publishes is declared here
(and listed in :mod:`rovnav.registry` and docs/api.md). Undeclared fields are still allowed on
the wire and are kept in ``extra`` when decoding, so a newer publisher never breaks an older
subscriber.

``encode(msg)`` gives bytes; ``decode(cls, data)`` checks the schema and raises
:class:`rovnav.errors.MessageError` for anything malformed (never a bare KeyError/TypeError).
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from typing import Any, Callable, TypeVar

import msgpack

from rovnav.errors import MessageError

T = TypeVar("T")

MODES = ("idle", "manual", "auto", "hold", "motor_test")  # motor_test: pilot's motor_test RPC only


def pack(obj: Any) -> bytes:
    """msgpack-encode a plain value (maps, lists, numbers, str, bytes)."""
    return msgpack.packb(obj, use_bin_type=True)


def unpack(data: bytes | bytearray | memoryview) -> Any:
    """msgpack-decode bytes; raises MessageError for anything that is not one msgpack value."""
    try:
        return msgpack.unpackb(bytes(data), raw=False, strict_map_key=False)
    except (msgpack.ExtraData, msgpack.FormatError, msgpack.StackError, ValueError, TypeError) as err:
        raise MessageError(f"payload is not valid msgpack: {err}") from err


# ------------------------------------------------------------------------------------------
# Schemas
# ------------------------------------------------------------------------------------------


@dataclass
class NavModuleSample:
    """One navigation-module triplet (accel + gyro + aux frames), scaled to SI in BODY."""

    t: float
    seq: int
    accel_body_m_s2: list[float]
    gyro_body_rad_s: list[float]
    heading_deg: float
    temperature_c: float
    pressure_adc: int
    pressure_pa: float  # absolute; depth is the estimator's (estimator/state z_m)
    module_seq: int = 0  # the 4-bit sequence counter carried in the CAN frames
    accel_counts: list[int] = field(default_factory=lambda: [0, 0, 0])  # S frame, raw 14-bit
    gyro_counts: list[int] = field(default_factory=lambda: [0, 0, 0])  # S frame, raw 14-bit
    gyro_range_deg_s: int = 300
    imu_new_data: bool = True
    imu_alarm: bool = False
    compass_fresh: bool = False
    compass_valid: bool = False
    triplets_dropped: int = 0  # whole samples lost, from sequence gaps
    frames_corrupt: int = 0  # wrong id/length or undecodable
    frames_orphaned: int = 0  # frames of incomplete triplets
    publish_t: float = 0.0  # wall s when the gateway published it (t is the CAN receipt)
    extra: dict = field(default_factory=dict)


@dataclass
class NavModuleAck:
    """The module's answer to a command frame."""

    t: float
    seq: int
    command: str  # reset | config_compass | config_imu | config_sampling
    token: int
    accepted: bool
    result: str  # accepted | out_of_range | bad_length | unknown_action | busy
    value: int = 0
    fw_major: int = 0  # these three: only in a "hello" (the module (re)booted)
    fw_minor: int = 0
    reset_cause: int = 0
    extra: dict = field(default_factory=dict)


@dataclass
class IcbStatus:
    """VideoRay's own 7-byte reply and the health of the RS-232 link."""

    t: float
    seq: int
    heading_deg: float
    depth_raw: int
    depth_m: float
    link_ok: bool
    exchanges: int = 0
    exchange_rate_hz: float = 0.0
    bad_replies: int = 0  # replies with a wrong header, counted and resynchronised past
    timeouts: int = 0
    bytes_discarded: int = 0
    # age of the last acknowledged command's content at its reply (None before the first)
    command_age_s: float | None = None
    extra: dict = field(default_factory=dict)


@dataclass
class ThrusterDemand:
    """Normalized thruster demand, the pilot's output.

    port/starboard: [-1, 1], positive = forward force. vertical: [-1, 1], positive = downward
    force. lights: [0, 1].
    """

    t: float
    seq: int
    port: float
    starboard: float
    vertical: float
    lights: float = 0.0
    mode: str = "idle"
    armed: bool = False  # the gateway writes neutral unless the demand is armed
    extra: dict = field(default_factory=dict)


@dataclass
class ThrustersWritten:
    """What the gateway actually wrote on the RS-232 link."""

    t: float
    seq: int
    port: float
    starboard: float
    vertical: float
    lights: float
    raw: bytes
    reason: str  # demand | stale | startup | shutdown
    demand_age_s: float = 0.0
    extra: dict = field(default_factory=dict)


@dataclass
class EstimatorState:
    """The estimated vehicle state in the T frame (x north, y east, z down)."""

    t: float
    seq: int
    roll_rad: float
    pitch_rad: float
    yaw_rad: float  # unwrapped: continuous, not limited to (-pi, pi]
    x_m: float
    y_m: float
    z_m: float
    roll_unfiltered_rad: float = 0.0  # accelerometer roll, eq. 2.5
    pitch_unfiltered_rad: float = 0.0  # accelerometer pitch, eq. 2.6
    yaw_unfiltered_rad: float = 0.0  # compass heading, unwrapped
    gyro_bias_rad_s: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    covariance_diag: list[float] = field(default_factory=lambda: [0.0] * 6)
    position_sigma_m: float = 0.0  # 1-sigma horizontal uncertainty; grows without a fix
    time_since_fix_s: float = 0.0
    speed_m_s: float = 0.0  # the surge speed the position estimate assumed
    calibrated: bool = False
    source_t: float = 0.0  # t of the navmodule sample this state came from
    # The attitude filter's latest innovations y = z - h(x) and their variances diag(S): the
    # accelerometer's specific force (BODY; zeros with the thesis filter) and the heading.
    accel_innovation_m_s2: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    accel_innovation_var: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # (m/s^2)^2
    heading_innovation_rad: float = 0.0
    heading_innovation_var_rad2: float = 0.0
    # Navigation filter (position = "model"; zero from the thesis dead reckoning): the 2x2
    # horizontal position covariance [Pxx, Pxy, Pyy] (m^2, T frame; position_sigma_m is
    # sqrt((Pxx + Pyy) / 2)), velocity through the water (BODY surge/sway) and water current
    # (T frame), each with its 1-sigma.
    position_cov_m2: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    u_water_m_s: float = 0.0
    v_water_m_s: float = 0.0
    u_water_sigma_m_s: float = 0.0
    v_water_sigma_m_s: float = 0.0
    current_north_m_s: float = 0.0
    current_east_m_s: float = 0.0
    current_north_sigma_m_s: float = 0.0
    current_east_sigma_m_s: float = 0.0
    aligned: bool = False  # the filter runs (coarse alignment or calibration done)
    compass_used: bool = False  # this step's compass heading went into the filter
    samples_dropped: int = 0  # inputs refused so far (non-finite, time not increasing, ...)
    thrusters_source: str = ""  # the surge thrusters came from: written | demand | held | none
    resets: int = 0  # re-alignments after a non-finite or diverged state (no restart needed)
    reset_reason: str = ""  # why the latest re-alignment: non_finite | diverged | filter_error
    # navmodule samples integrated so far; with state_rate_hz > 0 states are fewer than samples
    samples_taken: int = 0
    publish_t: float = 0.0  # wall s when the estimator published it
    # WGS-84 position of (x_m, y_m) and the origin of the T frame (deg); NaN without an origin
    # (estimator origin_lat_deg/origin_lon_deg unset).
    lat_deg: float = math.nan
    lon_deg: float = math.nan
    origin_lat_deg: float = math.nan
    origin_lon_deg: float = math.nan
    extra: dict = field(default_factory=dict)


@dataclass
class PilotStatus:
    t: float
    seq: int
    mode: str  # idle | manual | auto | hold | motor_test
    mission_name: str
    waypoint_index: int
    waypoints_total: int
    mission_complete: bool
    yaw_setpoint_rad: float = 0.0
    depth_setpoint_m: float = 0.0
    yaw_error_rad: float = 0.0
    depth_error_m: float = 0.0
    state_age_s: float = math.inf
    state_stale: bool = True
    reason: str = ""
    # signed distance (m) from the current leg's line (+ = starboard of it); 0 outside AUTO
    cross_track_error_m: float = 0.0
    surge: float = 0.0  # normalized forward thrust asked for
    distance_to_waypoint_m: float = 0.0
    yaw_integral: float = 0.0  # the PI integrators' contributions (normalized)
    depth_integral: float = 0.0
    states_rejected: int = 0  # estimator states refused (non-finite, old)
    guidance: str = ""  # the heading law in use: thesis | los | ilos
    los_integral_m: float = 0.0  # the integral LOS state
    position_sigma_m: float = 0.0  # the state's position sigma the mission's limit is checked on
    position_lost: bool = False  # AUTO paused: position sigma beyond max_position_sigma_m
    motor_test: dict = field(default_factory=dict)  # the running or last motor test; {} if none
    armed: bool = False
    arming_reason: str = ""  # e.g. "armed by console", "disarmed: operator heartbeat lost (...)"
    extra: dict = field(default_factory=dict)


@dataclass
class OperatorHeartbeat:
    """An operator's "I am here", 1/s while they command (the console while someone is logged
    in, the MAVLink bridge while its ground station's heartbeats arrive, CLI commands). The
    pilot disarms when none came for its operator timeout (ArduSub's FS_GCS)."""

    t: float
    seq: int
    operator: str  # who: console user, mavlink system id, cli
    extra: dict = field(default_factory=dict)


@dataclass
class SimTruth:
    """The simulator's true state (T frame) and what the ICB received on the wire."""

    t: float
    seq: int
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    x_m: float
    y_m: float
    z_m: float
    thrusters: dict  # {port, starboard, vertical} decoded from the RS-232 bytes
    u_m_s: float = 0.0  # surge speed through the water, BODY
    v_m_s: float = 0.0
    w_m_s: float = 0.0
    r_rad_s: float = 0.0
    current_north_m_s: float = 0.0
    current_east_m_s: float = 0.0
    tether_length_m: float = 0.0
    tether_force_n: list[float] = field(default_factory=lambda: [0.0, 0.0])  # T frame, N and E
    sim_t_s: float = 0.0  # simulation time (t is wall time in the live simulator)
    yaw_wrapped_rad: float = 0.0  # yaw_rad in (-pi, pi]
    icb_mode: str = ""  # panel | computer
    gyro_bias_body_rad_s: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # true
    pressure_pa: float = 0.0  # true absolute pressure at the vehicle
    icb_command_hex: str = ""  # the 8 command bytes the ICB applies (live simulator)
    icb_command_t: float = 0.0  # wall s they completed on the simulated line; 0: none yet
    # what the simulated propellers make of the command: force per thruster (N, + = the
    # vehicle's forward/down), and the wire's currents (0-220) and direction bits as received
    thrust_n: dict = field(default_factory=dict)
    icb_currents: list[int] = field(default_factory=list)
    icb_direction_bits: list[bool] = field(default_factory=list)
    extra: dict = field(default_factory=dict)


@dataclass
class DvlVelocity:
    """One bottom-track velocity report of a DVL.

    Velocity over ground in BODY (x forward, y starboard, z down), m/s, valid at ``measured_t``
    (time of validity, s, source clock). ``fom_m_s`` is the device's figure of merit, a
    1-sigma-like uncertainty of each component. ``valid`` false: no bottom lock, the velocity
    and altitude must not be used.
    """

    t: float
    seq: int
    vx_m_s: float
    vy_m_s: float
    vz_m_s: float
    valid: bool
    fom_m_s: float
    altitude_m: float
    measured_t: float
    device_time_of_validity_s: float = 0.0  # the DVL's own clock
    time_of_transmission_s: float = 0.0  # the DVL's own clock
    status: int = 0  # the device's status mask
    beams_valid: list[bool] = field(default_factory=lambda: [False] * 4)
    bad_lines: int = 0  # malformed device lines dropped so far
    format: str = ""  # the device's report format tag
    extra: dict = field(default_factory=dict)


@dataclass
class UsblFix:
    """One acoustic position fix (USBL or similar).

    Position in the T frame (x north, y east, z down, m) at ``measured_t`` (s, source clock):
    the fix arrives later than it was measured. ``sigma_m`` is the 1-sigma horizontal
    uncertainty. ``valid`` false: the device reports no usable position.
    """

    t: float
    seq: int
    x_m: float
    y_m: float
    z_m: float
    sigma_m: float
    measured_t: float
    valid: bool
    acoustic_x_m: float = 0.0  # the position in the device's own frame
    acoustic_y_m: float = 0.0
    temperature_c: float | None = None  # None when the device reports none
    http_errors: int = 0  # polls that failed so far
    bad_replies: int = 0  # replies that could not be parsed so far
    extra: dict = field(default_factory=dict)


@dataclass
class TrackerPosition:
    """One overhead-camera position of the vehicle (thesis Appendix C, section 7.1).

    ``x_m``/``y_m``: T frame (x north, y east), the image point ``u_px``/``v_px`` (column, row
    from the top-left corner) mapped through the calibration homography. ``sigma_m``: 1-sigma
    horizontal uncertainty. ``confidence`` in [0, 1]; ``valid`` false: the target is lost and
    the position is the last one known (do not use it). ``t`` is the frame's capture time.
    """

    t: float
    seq: int
    x_m: float
    y_m: float
    sigma_m: float
    u_px: float
    v_px: float
    confidence: float
    valid: bool
    extra: dict = field(default_factory=dict)


@dataclass
class VideoFrame:
    t: float
    seq: int
    camera: str
    width: int
    height: int
    jpeg: bytes
    quality: int = 0  # JPEG quality 1..100
    extra: dict = field(default_factory=dict)


@dataclass
class VideoStatus:
    t: float
    seq: int
    camera: str
    source: str
    online: bool
    fps: float
    quality: int
    rate_hz: float
    subscribers: bool
    error: str = ""
    state: str = ""  # idle | opening | streaming | stalled | retrying
    frames_grabbed: int = 0
    frames_published: int = 0
    open_attempts: int = 0
    failures: int = 0
    retry_in_s: float = 0.0
    extra: dict = field(default_factory=dict)


@dataclass
class ConsoleControl:
    """Who holds control of the vehicle among the consoles. Each console announces it on every
    take, release or handover and once a second while one of its operators holds control."""

    t: float
    seq: int
    console: str  # the announcing console's instance id
    holder_console: str  # "" when nobody holds control
    holder_session: str  # the public session id of the holding operator on that console
    holder_name: str  # what the others show: who and where
    since_t: float  # wall time of the take (or of the release); the newest take wins
    reason: str = ""  # take | release | gone | held
    extra: dict = field(default_factory=dict)


SCHEMAS = (
    NavModuleSample,
    NavModuleAck,
    IcbStatus,
    ThrusterDemand,
    ThrustersWritten,
    EstimatorState,
    PilotStatus,
    OperatorHeartbeat,
    SimTruth,
    DvlVelocity,
    UsblFix,
    TrackerPosition,
    VideoFrame,
    VideoStatus,
    ConsoleControl,
)

# ------------------------------------------------------------------------------------------
# Codec
# ------------------------------------------------------------------------------------------

def _fail(name: str, what: str, value: Any) -> MessageError:
    return MessageError(f"field {name!r} must be {what}, got {type(value).__name__}")


def _number(name: str, v: Any) -> float:
    t = type(v)
    if t is float:
        return v
    if t is int:
        return float(v)
    raise _fail(name, "a number", v)


def _integer(name: str, v: Any) -> int:
    if type(v) is int:
        return v
    raise _fail(name, "an integer", v)


def _boolean(name: str, v: Any) -> bool:
    if type(v) is bool:
        return v
    raise _fail(name, "a boolean", v)


def _string(name: str, v: Any) -> str:
    if isinstance(v, str):
        return v
    raise _fail(name, "a string", v)


def _binary(name: str, v: Any) -> bytes:
    if isinstance(v, (bytes, bytearray)):
        return bytes(v)
    raise _fail(name, "bytes", v)


def _mapping(name: str, v: Any) -> dict:
    if isinstance(v, dict):
        return v
    raise _fail(name, "a map", v)


_SCALAR_CHECKS = {float: _number, int: _integer, bool: _boolean, str: _string, bytes: _binary,
                  dict: _mapping}


def _checker(hint: Any) -> Callable[[str, Any], Any]:
    """A function ``(field name, value) -> checked value`` for a type hint, built once."""
    if hint in _SCALAR_CHECKS:
        return _SCALAR_CHECKS[hint]
    origin = typing.get_origin(hint)
    if origin is dict:
        return _mapping
    if origin is list:
        (item,) = typing.get_args(hint) or (Any,)
        item_check = None if item is Any else _checker(item)

        def check_list(name: str, v: Any) -> list:
            if not isinstance(v, (list, tuple)):
                raise _fail(name, "a list", v)
            if item_check is None:
                return list(v)
            return [item_check(f"{name}[{i}]", x) for i, x in enumerate(v)]

        return check_list
    return lambda name, v: v


class _Plan:
    """How to check and build one schema class, worked out once per class: per-sample code
    runs up to 905 times a second, so no type introspection happens per call."""

    def __init__(self, cls: type):
        hints = typing.get_type_hints(cls)
        fields = [f for f in dataclasses.fields(cls)]
        self.cls = cls
        self.names = tuple(f.name for f in fields if f.name != "extra")
        self.known = frozenset(f.name for f in fields)
        self.has_extra = "extra" in self.known
        self.checks = tuple(
            (f.name, _checker(hints[f.name]),
             f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING)
            for f in fields if f.name != "extra")


_PLANS: dict[type, _Plan] = {}


def _plan(cls: type) -> _Plan:
    plan = _PLANS.get(cls)
    if plan is None:
        plan = _PLANS[cls] = _Plan(cls)
    return plan


def to_dict(msg: Any) -> dict:
    """A schema instance as a plain map, with its ``extra`` fields merged in."""
    plan = _plan(type(msg))
    out = {name: getattr(msg, name) for name in plan.names}
    extra = getattr(msg, "extra", None)
    if extra:
        for k, v in extra.items():
            out.setdefault(k, v)
    return out


def encode(msg: Any) -> bytes:
    """msgpack bytes of a schema instance (or of a plain dict)."""
    if isinstance(msg, dict):
        return pack(msg)
    return pack(to_dict(msg))


def from_dict(cls: type[T], data: Any) -> T:
    """Build a schema instance from a decoded map, checking every field."""
    if not isinstance(data, dict):
        raise MessageError(f"{cls.__name__} payload must be a map, got {type(data).__name__}")
    plan = _plan(cls)
    kwargs: dict[str, Any] = {}
    for name, check, required in plan.checks:
        if name in data:
            kwargs[name] = check(name, data[name])
        elif required:
            raise MessageError(f"{cls.__name__} payload lacks field {name!r}")
    if plan.has_extra and len(data) > len(kwargs):
        known = plan.known
        kwargs["extra"] = {k: v for k, v in data.items() if k not in known}
    return cls(**kwargs)


def decode(cls: type[T], data: bytes | bytearray | memoryview) -> T:
    """Decode msgpack bytes into a schema instance; MessageError if malformed."""
    return from_dict(cls, unpack(data))
