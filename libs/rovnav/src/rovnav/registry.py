"""The contracts of a rovnav system in one table: which key carries which schema, who publishes
it and who subscribes, and every RPC with its request and reply fields.

The recorder takes its key -> schema map from here, :class:`rovnav.service.ServiceShell`
refuses to publish or serve what a rovnav service has not declared here, and a test checks that
``docs/api.md`` documents every key, field and RPC listed here.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass

from rovnav import messages as m
from rovnav.keys import ROOT, SERVICES

SIM, GATEWAY, ESTIMATOR, PILOT = "sim", "gateway", "estimator", "pilot"
VIDEO, CONSOLE, RECORDER, DVL, USBL = "video", "console", "recorder", "dvl", "usbl"
MAVLINK, TRACKER = "mavlink", "tracker"
OPERATOR = "operator"  # a role, not a service: whoever commands (console, mavlink, the CLI)
OPERATOR_SERVICES = (CONSOLE, MAVLINK)  # the rovnav services that put operator samples

_CHUNK = "<camera>"  # the one variable chunk a key suffix may have


@dataclass(frozen=True)
class Topic:
    """One sample key: ``rov/<v>/<suffix>``; ``<camera>`` in the suffix stands for one chunk."""

    suffix: str
    schema: type
    publisher: str
    subscribers: tuple[str, ...]

    @property
    def pattern(self) -> str:
        """The key as docs/api.md writes it: ``rov/<v>/<suffix>``."""
        return f"{ROOT}/<v>/{self.suffix}"

    def matches(self, suffix: str) -> bool:
        regex = "^" + re.escape(self.suffix).replace(re.escape(_CHUNK), "[^/]+") + "$"
        return re.match(regex, suffix) is not None

    def fields(self) -> tuple[str, ...]:
        """The schema's field names (``extra`` excluded)."""
        return tuple(f.name for f in dataclasses.fields(self.schema) if f.name != "extra")


@dataclass(frozen=True)
class Rpc:
    """One queryable ``rov/<v>/@rpc/<service>/<name>``. ``request``/``reply`` name the fields
    (nested ones too, e.g. a waypoint's ``x_m``); every reply also has ``ok`` and, when refused,
    ``error``.

    ``read``: an empty request only reads the current value and changes nothing. Only such RPCs
    may be forwarded without an operator login (the console), and only with an empty body; every
    other RPC is a command whatever its body (an empty ``calibrate`` calibrates)."""

    service: str
    name: str
    request: tuple[str, ...]
    reply: tuple[str, ...]
    read: bool = False


_ALL_READERS = (CONSOLE, RECORDER)  # the console shows every sample, the recorder keeps them

TOPICS: tuple[Topic, ...] = (
    Topic("gateway/navmodule", m.NavModuleSample, GATEWAY, (ESTIMATOR, *_ALL_READERS)),
    Topic("gateway/navmodule_ack", m.NavModuleAck, GATEWAY, _ALL_READERS),
    Topic("gateway/icb", m.IcbStatus, GATEWAY, _ALL_READERS),
    Topic("gateway/thrusters", m.ThrustersWritten, GATEWAY, (ESTIMATOR, *_ALL_READERS)),
    Topic("estimator/state", m.EstimatorState, ESTIMATOR, (PILOT, MAVLINK, *_ALL_READERS)),
    Topic("pilot/thrusters", m.ThrusterDemand, PILOT, (GATEWAY, ESTIMATOR, *_ALL_READERS)),
    Topic("pilot/status", m.PilotStatus, PILOT, (MAVLINK, *_ALL_READERS)),
    Topic("operator/heartbeat", m.OperatorHeartbeat, OPERATOR, (PILOT, *_ALL_READERS)),
    Topic("sim/truth", m.SimTruth, SIM, _ALL_READERS),
    Topic("dvl/velocity", m.DvlVelocity, DVL, (ESTIMATOR, *_ALL_READERS)),
    Topic("usbl/fix", m.UsblFix, USBL, (ESTIMATOR, *_ALL_READERS)),
    Topic("tracker/position", m.TrackerPosition, TRACKER, (ESTIMATOR, *_ALL_READERS)),
    # the tracker's annotated overhead view; listed before the video service's cameras
    Topic("video/overhead/jpeg", m.VideoFrame, TRACKER, (CONSOLE,)),
    Topic("video/<camera>/jpeg", m.VideoFrame, VIDEO, _ALL_READERS),
    Topic("video/status", m.VideoStatus, VIDEO, _ALL_READERS),
    Topic("console/control", m.ConsoleControl, CONSOLE, _ALL_READERS),
)

_WAYPOINT = ("x_m", "y_m", "z_m", "radius_m")

RPCS: tuple[Rpc, ...] = (
    Rpc(PILOT, "mission", ("name", "waypoints", *_WAYPOINT),
        ("name", "waypoints_total", "waypoints", *_WAYPOINT), read=True),
    Rpc(PILOT, "pattern", ("type", "start", "x_m", "y_m", "z_m", "radius_m", "heading_deg", "turn",
                           "name", "side_m", "length_m", "width_m", "spacing_m", "legs", "upload"),
        ("name", "waypoints", *_WAYPOINT, "uploaded")),
    Rpc(PILOT, "mode", ("mode",), ("mode",), read=True),
    Rpc(PILOT, "arm", ("operator",), ("armed", "check", "reason")),
    Rpc(PILOT, "disarm", (), ("armed", "reason")),
    Rpc(PILOT, "gains", ("yaw_kp", "yaw_ki", "depth_kp", "depth_ki", "surge", "yaw_gate_deg",
                         "integral_limit", "guidance", "los_lookahead_m", "ilos_kappa",
                         "los_turn_radius_m", "los_min_speed_m_s", "los_surge_max"),
        ("gains",), read=True),
    Rpc(PILOT, "manual", ("surge", "yaw", "heave", "lights"), ()),
    Rpc(PILOT, "motor_test", ("thruster", "thrust", "seconds"),
        ("mode", "motor_test", "id", "thruster", "thrust", "seconds", "remaining_s", "ran_s", "running",
         "outcome"), read=True),
    Rpc(ESTIMATOR, "params", (), ("params",), read=True),  # request: any EstimatorParams field
    Rpc(ESTIMATOR, "calibrate", ("duration_s", "reset_position"),
        ("surface_pa", "gyro_bias_rad_s", "roll_rad", "pitch_rad", "yaw_rad", "yaw_from_compass",
         "samples")),
    Rpc(ESTIMATOR, "run", ("running",), ("running",), read=True),
    Rpc(ESTIMATOR, "position", ("x_m", "y_m", "sigma_m"), ("x_m", "y_m"), read=True),
    Rpc(GATEWAY, "navmodule", ("command", "rate_hz", "gyro_range_deg_s", "filter_taps_log2",
                               "bias_null", "smpl_prd", "action", "arg"),
        ("command", "result", "value", "token")),
    Rpc(GATEWAY, "status", (), ("can", "icb", "dropped_samples"), read=True),
    Rpc(SIM, "environment", ("current_north_m_s", "current_east_m_s", "tether_length_m",
                             "tether_enabled"), ("environment",), read=True),
    Rpc(SIM, "reset", ("x_m", "y_m", "z_m", "yaw_rad"), ("pose", "x_m", "y_m", "z_m", "yaw_rad")),
    Rpc(SIM, "fault", ("can_garbage_lines", "can_bad_frames", "icb_garbage_bytes"),
        ("injected", "receivers", "can_adapters", "icb")),
    Rpc(VIDEO, "settings", ("quality", "rate_hz"), ("quality", "rate_hz"), read=True),
    Rpc(TRACKER, "calibration", (), ("points", "rms_error_m", "rms_error_px", "max_error_m",
                                     "pixel_from_world", "image_width", "image_height", "source",
                                     "camera", "pairs", "u_px", "v_px", "x_m", "y_m", "error_m",
                                     "frames", "frames_lost", "online"), read=True),
    Rpc(MAVLINK, "status", (), ("links", "url", "open", "bad_data", "send_errors",
                                "uploads_accepted", "uploads_refused", "manual_forwarded",
                                "manual_ignored", "failsafes", "owned_mode", "ignored",
                                "dropped_samples", "statustext_dropped"), read=True),
    Rpc(RECORDER, "recording", ("recording",), ("recording", "file", "size_bytes"), read=True),
)


def topic_for(key: str) -> Topic | None:
    """The topic of a sample key ``rov/<v>/...``, None for a key rovnav does not define."""
    parts = str(key).split("/", 2)
    if len(parts) < 3 or parts[0] != ROOT:
        return None
    for topic in TOPICS:
        if topic.matches(parts[2]):
            return topic
    return None


def schema_class(key: str) -> type | None:
    """The payload dataclass of ``key``, or None (third-party keys carry no rovnav schema)."""
    topic = topic_for(key)
    return None if topic is None else topic.schema


def is_read(service: str, name: str) -> bool:
    """True if an empty request to ``service``/``name`` only reads (``Rpc.read``); False for
    commands and for RPCs the registry does not know (unknown means command)."""
    return any(r.service == service and r.name == name and r.read for r in RPCS)


def rpcs_of(service: str) -> tuple[Rpc, ...]:
    return tuple(r for r in RPCS if r.service == service)


def check_publisher(service: str, key: str) -> None:
    """ValueError unless ``service`` (a rovnav service) is the declared publisher of ``key``.
    Names that are not rovnav services (a third-party tool, a test) are not checked."""
    if service not in SERVICES:
        return
    topic = topic_for(key)
    if topic is not None and topic.publisher == OPERATOR and service in OPERATOR_SERVICES:
        return
    if topic is None or topic.publisher != service:
        raise ValueError(f"{service} does not publish {key} in rovnav.registry; declare it there "
                         f"(and in docs/api.md) first")


def check_rpc(service: str, name: str) -> None:
    """ValueError unless ``service`` (a rovnav service) declares the RPC ``name``."""
    if service not in SERVICES:
        return
    if all(r.name != name for r in rpcs_of(service)):
        raise ValueError(f"{service} has no RPC {name!r} in rovnav.registry; declare it there "
                         f"(and in docs/api.md) first")
