"""Waypoint missions: the validated data the guidance follows.

A waypoint is a point in the T frame (x north, y east, z down, metres from the mission origin)
with an acceptance radius (m, horizontal). Requests and files may give a waypoint as
``lat_deg``/``lon_deg`` (WGS-84) instead of ``x_m``/``y_m``: it is converted to the T frame with
the vehicle origin (:class:`rovnav.mission.geodetic.Origin`) and refused without one.
A :class:`Mission` is immutable and always valid: its constructor applies the rules of
docs/api.md (1 to 1000 waypoints, finite numbers, 0 < radius_m <= 50, 0 <= z_m <= 58.5, the
pressure sensor's range) and raises
:class:`rovnav.errors.RequestError` naming the waypoint and field, so a refused mission can never
reach the pilot and the current one stays in force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Mapping

from rovnav.errors import RequestError
from rovnav.mission.geodetic import Origin

MAX_WAYPOINTS = 1000
MAX_RADIUS_M = 50.0
# 19C100PA4K range through the INA155/10-bit chain of thesis 5.1.6 (reference/models.md).
MAX_DEPTH_M = 58.5
MAX_NAME_LEN = 100
WAYPOINT_FIELDS = ("x_m", "y_m", "z_m", "radius_m")
# What the pilot does in AUTO while the estimator's position sigma exceeds the mission's limit.
POSITION_LOST_ACTIONS = ("hold", "surface")


@dataclass(frozen=True)
class Waypoint:
    """One waypoint: position in the T frame (m) and horizontal acceptance radius (m)."""

    x_m: float
    y_m: float
    z_m: float
    radius_m: float

    def as_dict(self) -> dict:
        return {"x_m": self.x_m, "y_m": self.y_m, "z_m": self.z_m, "radius_m": self.radius_m}


def _check_waypoint(index: int, wp: Waypoint) -> None:
    for name in WAYPOINT_FIELDS:
        value = getattr(wp, name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise RequestError(f"waypoint {index}: {name} must be a number, got {value!r}")
        if not math.isfinite(value):
            raise RequestError(f"waypoint {index}: {name} must be finite, got {value!r}")
    if not 0.0 < wp.radius_m <= MAX_RADIUS_M:
        raise RequestError(f"waypoint {index}: radius_m must be > 0 and <= {MAX_RADIUS_M:g} m, "
                           f"got {wp.radius_m!r}")
    if not 0.0 <= wp.z_m <= MAX_DEPTH_M:
        raise RequestError(f"waypoint {index}: z_m must be between 0 and {MAX_DEPTH_M:g} m "
                           f"(pressure sensor range), got {wp.z_m!r}")


@dataclass(frozen=True)
class Mission:
    """A named, validated list of waypoints (tuple, in the order they are flown).

    ``max_position_sigma_m``: the largest position 1-sigma (m, the estimator's
    ``position_sigma_m``) the mission may be flown with; None = no limit. Beyond it the pilot
    stops surging and does ``position_lost_action``: ``hold`` (depth and heading) or
    ``surface``, until the sigma is back below 80 % of the limit (e.g. after a fix).
    """

    name: str
    waypoints: tuple[Waypoint, ...]
    max_position_sigma_m: float | None = None
    position_lost_action: str = "hold"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise RequestError(f"mission name must be a non-empty string, got {self.name!r}")
        if len(self.name) > MAX_NAME_LEN:
            raise RequestError(f"mission name is longer than {MAX_NAME_LEN} characters")
        if not isinstance(self.waypoints, tuple):
            object.__setattr__(self, "waypoints", tuple(self.waypoints))
        count = len(self.waypoints)
        if not 1 <= count <= MAX_WAYPOINTS:
            raise RequestError(f"a mission needs 1 to {MAX_WAYPOINTS} waypoints, got {count}")
        for index, wp in enumerate(self.waypoints):
            if not isinstance(wp, Waypoint):
                raise RequestError(f"waypoint {index}: not a Waypoint ({type(wp).__name__})")
            _check_waypoint(index, wp)
        limit = self.max_position_sigma_m
        if limit is not None and (isinstance(limit, bool) or not isinstance(limit, (int, float))
                                  or not math.isfinite(limit) or limit <= 0.0):
            raise RequestError(f"max_position_sigma_m must be a number > 0, got {limit!r}")
        if self.position_lost_action not in POSITION_LOST_ACTIONS:
            raise RequestError(f"position_lost_action must be one of "
                               f"{', '.join(POSITION_LOST_ACTIONS)}, got {self.position_lost_action!r}")

    def as_dict(self) -> dict:
        """The RPC/TOML shape: ``{"name", "waypoints": [{x_m, y_m, z_m, radius_m}, ...]}`` plus
        the position limit when set."""
        out: dict = {"name": self.name, "waypoints": [wp.as_dict() for wp in self.waypoints]}
        if self.max_position_sigma_m is not None:
            out.update(max_position_sigma_m=self.max_position_sigma_m,
                       position_lost_action=self.position_lost_action)
        return out


def with_limits(mission: Mission, fields: Mapping[str, Any]) -> Mission:
    """``mission`` with ``max_position_sigma_m``/``position_lost_action`` from ``fields`` (a
    request map or the ``[mission]`` table) when present; RequestError if bad."""
    changes = {k: fields[k] for k in ("max_position_sigma_m", "position_lost_action") if k in fields}
    return replace(mission, **changes) if changes else mission


def _number(index: int, raw: Mapping[str, Any], name: str) -> float:
    if name not in raw:
        raise RequestError(f"waypoint {index}: missing {name}")
    value = raw[name]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RequestError(f"waypoint {index}: {name} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise RequestError(f"waypoint {index}: {name} must be finite, got {value!r}")
    return float(value)


def _local_xy(index: int, raw: Mapping[str, Any], origin: Origin | None) -> tuple[float, float]:
    """(x_m, y_m) of a waypoint given in metres or as lat_deg/lon_deg (not both)."""
    geodetic = "lat_deg" in raw or "lon_deg" in raw
    if not geodetic:
        return _number(index, raw, "x_m"), _number(index, raw, "y_m")
    if "x_m" in raw or "y_m" in raw:
        raise RequestError(f"waypoint {index}: give x_m/y_m or lat_deg/lon_deg, not both")
    lat, lon = _number(index, raw, "lat_deg"), _number(index, raw, "lon_deg")
    if origin is None:
        raise RequestError(f"waypoint {index}: lat_deg/lon_deg need a vehicle origin "
                           "(estimator origin_lat_deg/origin_lon_deg)")
    try:
        return origin.to_local(lat, lon)
    except ValueError as err:
        raise RequestError(f"waypoint {index}: {err}") from err


def waypoints_from_list(items: Any, origin: Origin | None = None) -> tuple[Waypoint, ...]:
    """Waypoints from a list of ``{x_m, y_m, z_m, radius_m}`` (or ``{lat_deg, lon_deg, z_m,
    radius_m}`` with an ``origin``) maps; RequestError if malformed."""
    if not isinstance(items, (list, tuple)):
        raise RequestError(f"waypoints must be a list, got {type(items).__name__}")
    if not 1 <= len(items) <= MAX_WAYPOINTS:
        raise RequestError(f"a mission needs 1 to {MAX_WAYPOINTS} waypoints, got {len(items)}")
    out = []
    for index, raw in enumerate(items):
        if not isinstance(raw, Mapping):
            raise RequestError(f"waypoint {index}: must be a map with {', '.join(WAYPOINT_FIELDS)}")
        x_m, y_m = _local_xy(index, raw, origin)
        out.append(Waypoint(x_m, y_m, _number(index, raw, "z_m"), _number(index, raw, "radius_m")))
    return tuple(out)


def mission_from_request(request: Any, origin: Origin | None = None) -> Mission:
    """A Mission from the ``mission`` RPC map ``{"name": str, "waypoints": [...]}``; geodetic
    waypoints are placed with ``origin``."""
    if not isinstance(request, Mapping):
        raise RequestError(f"mission must be a map, got {type(request).__name__}")
    if "waypoints" not in request:
        raise RequestError("mission lacks 'waypoints'")
    name = request.get("name", "mission")
    return with_limits(Mission(name, waypoints_from_list(request["waypoints"], origin)), request)
