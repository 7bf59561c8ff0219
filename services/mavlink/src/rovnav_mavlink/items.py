"""One MAVLink mission item <-> one rovnav waypoint (``x_m``, ``y_m``, ``z_m``, ``radius_m``).

Waypoints are MAV_CMD_NAV_WAYPOINT (param1 hold time, param2 acceptance radius, param5/6/7
position). Frames: GLOBAL(_INT) with z as altitude above mean sea level, GLOBAL_RELATIVE_ALT(_INT)
with z above the surface at the origin (so depth is -z), LOCAL_NED with x north, y east and z
down (depth) in metres. MISSION_ITEM_INT carries lat/lon as degE7 and local x/y as metres*1e4
(MAVLink's MISSION_ITEM_INT definition); MISSION_ITEM carries them as floats.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mav

from rovnav_mavlink.geodetic import Origin

GLOBAL_AMSL = (mav.MAV_FRAME_GLOBAL, mav.MAV_FRAME_GLOBAL_INT)
GLOBAL_RELATIVE = (mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
LOCAL = (mav.MAV_FRAME_LOCAL_NED,)


class ItemError(ValueError):
    """An item the bridge refuses; ``result`` is the MAV_MISSION_RESULT for the MISSION_ACK."""

    def __init__(self, result: int, message: str):
        super().__init__(message)
        self.result = result


@dataclass(frozen=True)
class Item:
    """A mission item as MISSION_ITEM_INT carries it (x/y already integers for INT frames)."""

    seq: int
    frame: int
    command: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: float
    y: float
    z: float
    autocontinue: int = 1
    is_int: bool = True  # came as (or goes out as) MISSION_ITEM_INT

    @classmethod
    def from_message(cls, msg: Any) -> Item:
        is_int = msg.get_type() == "MISSION_ITEM_INT"
        return cls(seq=int(msg.seq), frame=int(msg.frame), command=int(msg.command),
                   param1=float(msg.param1), param2=float(msg.param2), param3=float(msg.param3),
                   param4=float(msg.param4), x=float(msg.x), y=float(msg.y), z=float(msg.z),
                   autocontinue=int(msg.autocontinue), is_int=is_int)

    def message(self, target_system: int, target_component: int, as_int: bool) -> Any:
        """This item as MISSION_ITEM_INT (``as_int``) or MISSION_ITEM, scaled for the frame."""
        x, y = self.x, self.y
        if as_int != self.is_int:
            scale = 1e4 if self.frame in LOCAL else 1e7
            x, y = (x * scale, y * scale) if as_int else (x / scale, y / scale)
        cls = mav.MAVLink_mission_item_int_message if as_int else mav.MAVLink_mission_item_message
        if as_int:
            x, y = int(round(x)), int(round(y))
        return cls(target_system, target_component, self.seq, self.frame, self.command, 0,
                   self.autocontinue, self.param1, self.param2, self.param3, self.param4, x, y,
                   self.z, mav.MAV_MISSION_TYPE_MISSION)

    def degrees_or_metres(self) -> tuple[float, float]:
        """x, y in degrees (global frames) or metres (local), whatever message carried them."""
        if not self.is_int:
            return self.x, self.y
        scale = 1e4 if self.frame in LOCAL else 1e7
        return self.x / scale, self.y / scale


def _finite(value: float, result: int, what: str) -> float:
    if not math.isfinite(value):
        raise ItemError(result, f"{what} must be a finite number, got {value!r}")
    return value


def to_waypoint(item: Item, origin: Origin, default_radius_m: float) -> dict:
    """The rovnav waypoint of a mission item; ItemError says why not (range checks on depth
    and radius are the pilot's: its mission RPC refuses them with its own words)."""
    if item.command != mav.MAV_CMD_NAV_WAYPOINT:
        raise ItemError(mav.MAV_MISSION_UNSUPPORTED,
                        f"item {item.seq}: only NAV_WAYPOINT (16) is flown, got command {item.command}")
    hold_s = _finite(item.param1, mav.MAV_MISSION_INVALID_PARAM1, f"item {item.seq} hold time")
    if hold_s != 0.0:
        raise ItemError(mav.MAV_MISSION_INVALID_PARAM1,
                        f"item {item.seq}: the pilot cannot hold at a waypoint (param1 must be 0)")
    radius_m = _finite(item.param2, mav.MAV_MISSION_INVALID_PARAM2, f"item {item.seq} radius")
    if radius_m < 0.0:
        raise ItemError(mav.MAV_MISSION_INVALID_PARAM2,
                        f"item {item.seq}: acceptance radius must not be negative")
    radius_m = radius_m or default_radius_m
    a, b = item.degrees_or_metres()
    a = _finite(a, mav.MAV_MISSION_INVALID_PARAM5_X, f"item {item.seq} x/latitude")
    b = _finite(b, mav.MAV_MISSION_INVALID_PARAM6_Y, f"item {item.seq} y/longitude")
    z = _finite(item.z, mav.MAV_MISSION_INVALID_PARAM7, f"item {item.seq} z/altitude")
    if item.frame in LOCAL:
        return {"x_m": a, "y_m": b, "z_m": z, "radius_m": radius_m}
    if item.frame in GLOBAL_AMSL:
        depth_m = origin.alt_m - z
    elif item.frame in GLOBAL_RELATIVE:
        depth_m = -z
    else:
        raise ItemError(mav.MAV_MISSION_UNSUPPORTED_FRAME,
                        f"item {item.seq}: frame {item.frame} is not GLOBAL(_INT), "
                        "GLOBAL_RELATIVE_ALT(_INT) or LOCAL_NED")
    if not (-90.0 <= a <= 90.0):
        raise ItemError(mav.MAV_MISSION_INVALID_PARAM5_X, f"item {item.seq}: latitude {a} out of range")
    if not (-180.0 <= b <= 180.0):
        raise ItemError(mav.MAV_MISSION_INVALID_PARAM6_Y, f"item {item.seq}: longitude {b} out of range")
    x_m, y_m = origin.to_local(a, b, depth_m)
    return {"x_m": x_m, "y_m": y_m, "z_m": depth_m, "radius_m": radius_m}


def from_waypoint(seq: int, waypoint: dict, origin: Origin) -> Item:
    """A pilot waypoint as a GLOBAL_RELATIVE_ALT_INT NAV_WAYPOINT (z = -depth)."""
    depth_m = float(waypoint["z_m"])
    lat, lon = origin.to_geodetic(float(waypoint["x_m"]), float(waypoint["y_m"]), depth_m)
    return Item(seq=seq, frame=mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, command=mav.MAV_CMD_NAV_WAYPOINT,
                param1=0.0, param2=float(waypoint["radius_m"]), param3=0.0, param4=0.0,
                x=int(round(lat * 1e7)), y=int(round(lon * 1e7)), z=-depth_m)


def home_item(origin: Origin) -> Item:
    """Item 0 as ArduPilot sends it: home, absolute altitude (here: the origin at the surface)."""
    return Item(seq=0, frame=mav.MAV_FRAME_GLOBAL_INT, command=mav.MAV_CMD_NAV_WAYPOINT,
                param1=0.0, param2=0.0, param3=0.0, param4=0.0,
                x=int(round(origin.lat_deg * 1e7)), y=int(round(origin.lon_deg * 1e7)), z=origin.alt_m)
