"""Search patterns as waypoint missions (IAMSAR, see reference/models.md "Guidance").

Every pattern starts at ``start`` (x_m north, y_m east, T frame) and its first leg points along
``heading_deg`` (0 = north, clockwise positive). Turns are to starboard (clockwise seen from
above) unless ``turn="left"``. The start point itself is not a waypoint: the vehicle is assumed to
be there when the mission begins, so the first waypoint is the end of the first leg (for the
lawnmower, the commence-search point S/2 inside the area corner).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from rovnav.errors import RequestError
from rovnav.mission.geodetic import Origin
from rovnav.mission.model import MAX_WAYPOINTS, Mission, Waypoint

PATTERN_TYPES = ("square", "line", "lawnmower", "expanding_square")
MAX_EXTENT_M = 10_000.0  # far beyond the 76 m tether; stops absurd values early


class Frame:
    """Start point and unit vectors of a pattern: ``fwd`` along the first leg, ``side`` towards
    the turn direction; ``at(a, c)`` is the T-frame point a m along and c m across."""

    def __init__(self, x0_m: float, y0_m: float, heading_deg: float, turn: str = "right"):
        h = math.radians(heading_deg)
        sign = 1.0 if turn == "right" else -1.0
        self.x0_m, self.y0_m = x0_m, y0_m
        self.fwd = (math.cos(h), math.sin(h))
        # Starboard of heading h is h + 90 deg: (cos(h + pi/2), sin(h + pi/2)) = (-sin h, cos h).
        self.side = (-sign * math.sin(h), sign * math.cos(h))

    def at(self, along_m: float, across_m: float) -> tuple[float, float]:
        return (self.x0_m + along_m * self.fwd[0] + across_m * self.side[0],
                self.y0_m + along_m * self.fwd[1] + across_m * self.side[1])


def _mission(name: str, points: list[tuple[float, float]], z_m: float, radius_m: float) -> Mission:
    return Mission(name, tuple(Waypoint(x, y, z_m, radius_m) for x, y in points))


def square(frame: Frame, side_m: float, z_m: float, radius_m: float, name: str = "square") -> Mission:
    """Four legs of ``side_m`` with 90 deg turns, ending back at the start (thesis chapter 7)."""
    pts = [frame.at(side_m, 0.0), frame.at(side_m, side_m), frame.at(0.0, side_m), frame.at(0.0, 0.0)]
    return _mission(name, pts, z_m, radius_m)


def line(frame: Frame, length_m: float, z_m: float, radius_m: float, name: str = "line") -> Mission:
    """Out ``length_m`` along the heading, then back to the start (a 180 deg turn)."""
    return _mission(name, [frame.at(length_m, 0.0), frame.at(0.0, 0.0)], z_m, radius_m)


def lawnmower(frame: Frame, width_m: float, length_m: float, spacing_m: float, z_m: float,
              radius_m: float, name: str = "lawnmower") -> Mission:
    """IAMSAR parallel track over a ``length_m`` (along the heading) x ``width_m`` (towards the
    turn side) area whose corner is the start point. Legs are ``spacing_m`` apart, the first at
    spacing/2 inside the side boundary; each leg runs from spacing/2 inside one end boundary to
    spacing/2 inside the other, so the swept strips just cover the area."""
    if spacing_m > width_m:
        raise RequestError(f"spacing_m ({spacing_m:g}) must not exceed width_m ({width_m:g})")
    if spacing_m >= length_m:
        raise RequestError(f"spacing_m ({spacing_m:g}) must be less than length_m ({length_m:g})")
    legs = int(math.floor(width_m / spacing_m + 1e-9))
    if 2 * legs > MAX_WAYPOINTS:
        raise RequestError(f"lawnmower would need {2 * legs} waypoints (max {MAX_WAYPOINTS})")
    near, far = spacing_m / 2.0, length_m - spacing_m / 2.0
    pts = []
    for k in range(legs):
        across = (k + 0.5) * spacing_m
        a, b = (near, far) if k % 2 == 0 else (far, near)
        pts += [frame.at(a, across), frame.at(b, across)]
    return _mission(name, pts, z_m, radius_m)


def expanding_square(frame: Frame, spacing_m: float, legs: int, z_m: float, radius_m: float,
                     name: str = "expanding_square") -> Mission:
    """IAMSAR expanding square from the datum: legs S, S, 2S, 2S, 3S, ... each turned 90 deg."""
    if not 1 <= legs <= MAX_WAYPOINTS:
        raise RequestError(f"legs must be 1 to {MAX_WAYPOINTS}, got {legs}")
    along = across = 0.0
    # Leg directions in the pattern frame, cycling fwd, side, -fwd, -side.
    dirs = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))
    pts = []
    for k in range(legs):
        length = spacing_m * (k // 2 + 1)
        da, dc = dirs[k % 4]
        along, across = along + da * length, across + dc * length
        pts.append(frame.at(along, across))
    return _mission(name, pts, z_m, radius_m)


# --- request parsing ---------------------------------------------------------------------------


def _num(req: Mapping[str, Any], name: str, default: float | None = None, positive: bool = False) -> float:
    if name not in req:
        if default is None:
            raise RequestError(f"pattern lacks {name}")
        return default
    value = req[name]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise RequestError(f"pattern {name} must be a finite number, got {value!r}")
    if positive and not 0.0 < value <= MAX_EXTENT_M:
        raise RequestError(f"pattern {name} must be > 0 and <= {MAX_EXTENT_M:g} m, got {value!r}")
    return float(value)


def _start_xy(start: Mapping[str, Any], origin: Origin | None) -> tuple[float, float]:
    """The pattern's start in the T frame: ``{x_m, y_m}`` or ``{lat_deg, lon_deg}`` (WGS-84,
    placed with the vehicle ``origin``)."""
    if "lat_deg" not in start and "lon_deg" not in start:
        return _num(start, "x_m"), _num(start, "y_m")
    lat, lon = _num(start, "lat_deg"), _num(start, "lon_deg")
    if origin is None:
        raise RequestError("pattern start lat_deg/lon_deg need a vehicle origin "
                           "(estimator origin_lat_deg/origin_lon_deg)")
    try:
        return origin.to_local(lat, lon)
    except ValueError as err:
        raise RequestError(f"pattern start: {err}") from err


def pattern_from_request(req: Any, origin: Origin | None = None) -> Mission:
    """A Mission from the ``pattern`` RPC map (also the ``[pattern]`` table of a mission file):
    ``type``, ``start {x_m, y_m}`` (default origin), ``z_m``, ``radius_m``, ``heading_deg``
    (default 0), optional ``turn`` (``right``/``left``) and ``name``, plus the type's parameters.
    A geodetic ``start {lat_deg, lon_deg}`` is placed with ``origin``."""
    if not isinstance(req, Mapping):
        raise RequestError(f"pattern must be a map, got {type(req).__name__}")
    kind = req.get("type")
    if kind not in PATTERN_TYPES:
        raise RequestError(f"pattern type must be one of {', '.join(PATTERN_TYPES)}, got {kind!r}")
    start = req.get("start", {"x_m": 0.0, "y_m": 0.0})
    if not isinstance(start, Mapping):
        raise RequestError("pattern start must be a map {x_m, y_m} or {lat_deg, lon_deg}")
    turn = req.get("turn", "right")
    if turn not in ("right", "left"):
        raise RequestError(f"pattern turn must be 'right' or 'left', got {turn!r}")
    frame = Frame(*_start_xy(start, origin), _num(req, "heading_deg", 0.0), turn)
    z_m, radius_m = _num(req, "z_m"), _num(req, "radius_m")
    name = req.get("name", kind)
    if kind == "square":
        return square(frame, _num(req, "side_m", positive=True), z_m, radius_m, name)
    if kind == "line":
        return line(frame, _num(req, "length_m", positive=True), z_m, radius_m, name)
    if kind == "lawnmower":
        return lawnmower(frame, _num(req, "width_m", positive=True), _num(req, "length_m", positive=True),
                         _num(req, "spacing_m", positive=True), z_m, radius_m, name)
    legs = req.get("legs")
    if isinstance(legs, bool) or not isinstance(legs, int):
        raise RequestError(f"pattern legs must be an integer, got {legs!r}")
    return expanding_square(frame, _num(req, "spacing_m", positive=True), legs, z_m, radius_m, name)
