"""The declared shape of every RPC request: each field's type and range, next to the registry.

:data:`REQUESTS` maps ``(service, rpc name)`` to the request's :class:`Record`;
:func:`rovnav.rpc.handle` checks every request against it before the handler runs (the
:class:`rovnav.service.ServiceShell` looks the schema up for every RPC it serves), so a request
with an unknown field, a wrong type, a value out of range or too many waypoints gets
``{"ok": false, "error": ...}`` whose text starts with the field (``waypoints[3].z_m must be in
[0, 58.5] m, got 99``) and changes nothing. An empty request (no
payload or ``{}``) is a read and is not checked. The handlers keep their own checks of
cross-field rules (a pattern's type decides which lengths it needs).

Three RPCs set a service's configuration: their fields are that service's config dataclass,
declared with :func:`rovnav.config.param` (unit, range, choices beside each default), so the
ranges live in one place; :data:`CONFIG_RPCS` names them and the serving shell passes the class
(:func:`config_record`). A test checks that every numeric field of those classes has a range.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from typing import Any

from rovnav.errors import RequestError
from rovnav.protocol.pressure import MAX_DEPTH_M  # the pressure sensor's range, ~58.5 m

MAX_POSITION_M = 10_000.0  # |x|, |y| in the T frame: a tethered vehicle works within its tether
MAX_RADIUS_M = 50.0  # a waypoint's acceptance radius
MAX_WAYPOINTS = 1000
MAX_TEXT = 128  # characters of a free-text field (a mission name)


@dataclass(frozen=True)
class Num:
    """A finite number in ``[min, max]`` (``integer``: an int; bools are never numbers)."""

    min: float
    max: float
    unit: str = ""
    integer: bool = False
    exclusive_min: bool = False


@dataclass(frozen=True)
class Flag:
    """true or false."""


@dataclass(frozen=True)
class Text:
    """A string, one of ``choices`` when given, at most ``max_len`` characters."""

    choices: tuple[str, ...] | None = None
    max_len: int = MAX_TEXT


@dataclass(frozen=True)
class Items:
    """A list of ``min_len``..``max_len`` items, each an ``item``."""

    item: Spec
    max_len: int
    min_len: int = 0


@dataclass(frozen=True)
class Record:
    """A map with these fields only; ``required`` ones must be present."""

    fields: dict[str, Spec] = field(default_factory=dict)
    required: tuple[str, ...] = ()


@dataclass(frozen=True)
class _NumberOrList:
    """A config list: a list of up to 16 numbers, or one number (a shorthand for all)."""

    item: Num


Spec = Num | Flag | Text | Items | Record | _NumberOrList


def _xy() -> dict[str, Spec]:
    return {"x_m": Num(-MAX_POSITION_M, MAX_POSITION_M, "m"),
            "y_m": Num(-MAX_POSITION_M, MAX_POSITION_M, "m")}


def _geo() -> dict[str, Spec]:
    """A point given as WGS-84 latitude/longitude instead of x_m/y_m (rovnav.mission places it
    with the vehicle origin; which of the two pairs is given is the handler's cross-field rule)."""
    return {"lat_deg": Num(-90.0, 90.0, "deg"), "lon_deg": Num(-180.0, 180.0, "deg")}


_DEPTH = Num(0.0, MAX_DEPTH_M, "m")
_RADIUS = Num(0.0, MAX_RADIUS_M, "m", exclusive_min=True)
_LENGTH = Num(0.0, 2 * MAX_POSITION_M, "m", exclusive_min=True)
_WAYPOINT = Record({**_xy(), **_geo(), "z_m": _DEPTH, "radius_m": _RADIUS}, ("z_m", "radius_m"))
_LIMITS: dict[str, Spec] = {"max_position_sigma_m": Num(0.0, 1e4, "m", exclusive_min=True),
                            "position_lost_action": Text(("hold", "surface"))}
_UNIT = Num(-1.0, 1.0)
_COUNT = Num(0, 10_000, integer=True)

# Config RPCs: fields from the service's config class (see config_record).
CONFIG_RPCS = (("pilot", "gains"), ("estimator", "params"))

REQUESTS: dict[tuple[str, str], Record] = {
    ("pilot", "mission"): Record({"name": Text(), "waypoints": Items(_WAYPOINT, MAX_WAYPOINTS, 1),
                                  **_LIMITS}, ("waypoints",)),
    ("pilot", "pattern"): Record({
        "type": Text(("square", "line", "lawnmower", "expanding_square")),
        "start": Record({**_xy(), **_geo()}), "z_m": _DEPTH, "radius_m": _RADIUS,
        "heading_deg": Num(-360.0, 360.0, "deg"), "turn": Text(("right", "left")), "name": Text(),
        "side_m": _LENGTH, "length_m": _LENGTH, "width_m": _LENGTH, "spacing_m": _LENGTH,
        "legs": Num(1, MAX_WAYPOINTS - 1, integer=True), "upload": Flag(), **_LIMITS},
        ("type",)),
    ("pilot", "mode"): Record({"mode": Text(("idle", "manual", "auto", "hold", "motor_test"))},
                              ("mode",)),
    ("pilot", "arm"): Record({"operator": Text(max_len=100)}),
    ("pilot", "disarm"): Record(),
    ("pilot", "manual"): Record({"surge": _UNIT, "yaw": _UNIT, "heave": _UNIT,
                                 "lights": Num(0.0, 1.0)}, ("surge", "yaw", "heave")),
    ("pilot", "motor_test"): Record({"thruster": Text(("port", "starboard", "vertical")),
                                     "thrust": _UNIT, "seconds": Num(0.0, 5.0, "s", exclusive_min=True)},
                                    ("thruster", "thrust", "seconds")),
    ("estimator", "calibrate"): Record({"duration_s": Num(0.05, 60.0, "s"), "reset_position": Flag()}),
    ("estimator", "run"): Record({"running": Flag()}, ("running",)),
    ("estimator", "position"): Record({**_xy(), "sigma_m": Num(0.0, 1e4, "m")}, ("x_m", "y_m")),
    ("gateway", "navmodule"): Record({
        "command": Text(("reset", "config_sampling", "config_imu", "config_compass")),
        "rate_hz": Num(1, 905, "Hz", integer=True), "gyro_range_deg_s": Num(75, 300, "deg/s", integer=True),
        "filter_taps_log2": Num(0, 4, integer=True), "bias_null": Flag(),
        "smpl_prd": Num(1, 255, integer=True), "action": Text(max_len=32),
        "arg": Num(-32768, 32767, integer=True)}, ("command",)),
    ("gateway", "status"): Record(),
    ("sim", "environment"): Record({"current_north_m_s": Num(-2.0, 2.0, "m/s"),
                                    "current_east_m_s": Num(-2.0, 2.0, "m/s"),
                                    "tether_length_m": Num(0.0, 76.2, "m"), "tether_enabled": Flag()}),
    ("sim", "reset"): Record({**_xy(), "z_m": _DEPTH,
                              "yaw_rad": Num(-4 * math.pi, 4 * math.pi, "rad")}),
    ("sim", "fault"): Record({"can_garbage_lines": _COUNT, "can_bad_frames": _COUNT,
                              "icb_garbage_bytes": _COUNT}),
    ("video", "settings"): Record({"quality": Num(1, 100, integer=True),
                                   "rate_hz": Num(0.5, 25.0, "Hz")}),
    ("tracker", "calibration"): Record(),
    ("mavlink", "status"): Record(),
    ("recorder", "recording"): Record({"recording": Flag()}, ("recording",)),
}


def config_record(cls: type) -> Record:
    """The request schema of a config RPC: every field of ``cls`` (made with ``param``), optional,
    with its type, range and choices. A list field takes a list of up to 16 numbers (or, for
    ``q_diag``-style shorthands, one number: the service expands it)."""
    hints = typing.get_type_hints(cls)
    out: dict[str, Spec] = {}
    for f in dataclasses.fields(cls):
        meta = f.metadata
        lo = meta.get("min")
        hi = meta.get("max")
        hint = hints[f.name]
        if hint is bool:
            out[f.name] = Flag()
        elif hint is str:
            out[f.name] = Text(tuple(meta["choices"]) if meta.get("choices") else None)
        elif hint in (int, float):
            out[f.name] = Num(-math.inf if lo is None else lo, math.inf if hi is None else hi,
                              meta.get("unit", ""), integer=hint is int)
        elif typing.get_origin(hint) is list:
            item = Num(-math.inf if lo is None else lo, math.inf if hi is None else hi,
                       meta.get("unit", ""))
            out[f.name] = _NumberOrList(item)
    return Record(out)


def validate(schema: Record, request: Any, where: str = "") -> None:
    """RequestError naming the first field of ``request`` that ``schema`` does not allow."""
    _check(schema, request, where)


def _name(where: str) -> str:
    return where or "request"


def _check(spec: Any, value: Any, where: str) -> None:
    if isinstance(spec, Record):
        if not isinstance(value, dict):
            raise RequestError(f"{_name(where)} must be a map, got {type(value).__name__}")
        prefix = f"{where}." if where else ""
        unknown = sorted(str(k) for k in value if k not in spec.fields)
        if unknown:
            known = ", ".join(spec.fields) or "none"
            raise RequestError(f"unknown field {prefix}{unknown[0]} (known: {known})")
        missing = [k for k in spec.required if k not in value]
        if missing:
            raise RequestError(f"missing field {prefix}{missing[0]}")
        for key, item in value.items():
            _check(spec.fields[key], item, f"{prefix}{key}")
    elif isinstance(spec, Num):
        _check_number(spec, value, where)
    elif isinstance(spec, Flag):
        if not isinstance(value, bool):
            _refuse(where, "must be true or false", value)
    elif isinstance(spec, Text):
        if not isinstance(value, str):
            _refuse(where, "must be a string", value)
        if spec.choices is not None and value not in spec.choices:
            _refuse(where, f"must be one of {', '.join(spec.choices)}", value)
        if len(value) > spec.max_len:
            _refuse(where, f"must be at most {spec.max_len} characters", f"{len(value)} characters")
    elif isinstance(spec, Items):
        if not isinstance(value, (list, tuple)):
            _refuse(where, "must be a list", type(value).__name__)
        if not spec.min_len <= len(value) <= spec.max_len:
            _refuse(where, f"must have {spec.min_len} to {spec.max_len} items", f"{len(value)} items")
        for i, item in enumerate(value):
            _check(spec.item, item, f"{where}[{i}]")
    elif isinstance(spec, _NumberOrList):
        if isinstance(value, (list, tuple)):
            if len(value) > 16:
                _refuse(where, "must have at most 16 values", f"{len(value)} values")
            for i, item in enumerate(value):
                _check_number(spec.item, item, f"{where}[{i}]")
        else:
            _check_number(spec.item, value, where)


def _check_number(spec: Num, value: Any, where: str) -> None:
    if spec.integer:
        if isinstance(value, bool) or not isinstance(value, int):
            _refuse(where, "must be an integer", value)
    elif isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        _refuse(where, "must be a finite number", value)
    low_ok = value > spec.min if spec.exclusive_min else value >= spec.min
    if not (low_ok and value <= spec.max):
        unit = f" {spec.unit}" if spec.unit else ""
        bracket = "(" if spec.exclusive_min else "["
        _refuse(where, f"must be in {bracket}{spec.min:g}, {spec.max:g}]{unit}", value)


def _refuse(where: str, what: str, value: Any) -> typing.NoReturn:
    shown = repr(value)
    if len(shown) > 60:
        shown = shown[:57] + "..."
    raise RequestError(f"{_name(where)} {what}, got {shown}")


def schema_for(service: str, name: str, config: type | None = None) -> Record | None:
    """The request schema of ``service``'s RPC ``name`` (``config``: the class of a config RPC),
    None if undeclared (then only the structural bounds of :mod:`rovnav.bounds` apply)."""
    if (service, name) in CONFIG_RPCS:
        return config_record(config) if config is not None else None
    return REQUESTS.get((service, name))
