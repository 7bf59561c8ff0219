"""QGroundControl ``.plan`` files <-> the mission contract (QGC's "Plan File Format").

A plan is JSON: ``{"fileType": "Plan", "version": 1, "mission": {"items": [...],
"plannedHomePosition": [lat, lon, alt_amsl], ...}, "geoFence": ..., "rallyPoints": ...}``.

- ``SimpleItem`` MAV_CMD_NAV_WAYPOINT (16) items become geodetic waypoints. ``params`` are
  MISSION_ITEM param1..4, x (lat), y (lon), z (altitude); older plans carry a 4-element
  ``params`` plus ``coordinate [lat, lon, alt]``. Frames: GLOBAL_RELATIVE_ALT (3), where a
  submarine's altitude is the negative depth (ArduSub in QGC), and GLOBAL (0), altitude AMSL
  (depth = home altitude - altitude). param1 (hold time) must be 0: the pilot does not hold at
  waypoints; param2 is the acceptance radius (0 = :data:`DEFAULT_RADIUS_M`).
- The ``Survey`` ComplexItem becomes our lawnmower: transects along ``angle`` (deg from north,
  clockwise) ``TransectStyleComplexItem.CameraCalc.AdjustedFootprintSide`` apart at
  ``DistanceToSurface`` (relative altitude: negative depth), acceptance radius from the first
  generated waypoint in ``Items`` (else min(1 m, spacing/2)), over the polygon's bounding
  rectangle in the transect direction (the whole polygon is covered; a non-rectangular one is
  covered by more than its area). A plan holding only a survey is a ``[pattern]``; a survey among
  other items is expanded to waypoints.

Other commands and complex items are refused with the item's number, not skipped: a plan is
flown as written or not at all.
"""

from __future__ import annotations

import json
import math
from typing import Any, Mapping

from rovnav.errors import RequestError
from rovnav.mission.document import MissionFile
from rovnav.mission.geodetic import Origin
from rovnav.mission.patterns import Frame

NAV_WAYPOINT = 16
FRAME_GLOBAL = 0
FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_AUTOPILOT_ARDUPILOTMEGA = 3  # what the MAVLink bridge says it is
MAV_TYPE_SUBMARINE = 12
ALTITUDE_MODE_RELATIVE = 1
DEFAULT_RADIUS_M = 1.0


def _num(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise RequestError(f"{what} must be a finite number, got {value!r}")
    return float(value)


def _depth(alt: float, frame: int, home_alt_m: float, what: str) -> float:
    depth = -alt if frame == FRAME_GLOBAL_RELATIVE_ALT else home_alt_m - alt
    if depth < 0.0:
        raise RequestError(f"{what}: altitude {alt:g} m is above the surface (a submarine's plan "
                           "gives depth as negative altitude)")
    return depth


def _simple_waypoint(index: int, item: Mapping[str, Any], home_alt_m: float) -> dict:
    what = f"plan item {index}"
    command = item.get("command")
    if command != NAV_WAYPOINT:
        raise RequestError(f"{what}: only MAV_CMD_NAV_WAYPOINT (16) is flown, got command {command!r}")
    frame = item.get("frame")
    if frame not in (FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT):
        raise RequestError(f"{what}: frame {frame!r} is not GLOBAL (0) or GLOBAL_RELATIVE_ALT (3)")
    params = item.get("params")
    if not isinstance(params, list):
        raise RequestError(f"{what}: params must be a list")
    if len(params) == 7:
        lat, lon, alt = params[4:7]
    elif len(params) == 4 and isinstance(item.get("coordinate"), list) and len(item["coordinate"]) == 3:
        lat, lon, alt = item["coordinate"]  # plans written before params held x, y, z
    else:
        raise RequestError(f"{what}: params must hold 7 values (or 4 with a coordinate)")
    hold_s = _num(params[0] if params[0] is not None else 0.0, f"{what} hold time (param1)")
    if hold_s != 0.0:
        raise RequestError(f"{what}: the pilot cannot hold at a waypoint (param1 must be 0)")
    radius_m = _num(params[1] if params[1] is not None else 0.0, f"{what} acceptance radius (param2)")
    alt_m = _num(alt, f"{what} altitude")
    return {"lat_deg": _num(lat, f"{what} latitude"), "lon_deg": _num(lon, f"{what} longitude"),
            "z_m": _depth(alt_m, frame, home_alt_m, what), "radius_m": radius_m or DEFAULT_RADIUS_M}


def _survey_pattern(index: int, item: Mapping[str, Any]) -> dict:
    """The ``[pattern]`` (geodetic start) of a Survey ComplexItem."""
    what = f"plan item {index} (survey)"
    polygon = item.get("polygon")
    if not isinstance(polygon, list) or len(polygon) < 3:
        raise RequestError(f"{what}: polygon needs at least 3 [lat, lon] vertices")
    transect = item.get("TransectStyleComplexItem", {})
    calc = transect.get("CameraCalc", {}) if isinstance(transect, Mapping) else {}
    if not isinstance(calc, Mapping):
        raise RequestError(f"{what}: TransectStyleComplexItem.CameraCalc must be a map")
    spacing_m = _num(calc.get("AdjustedFootprintSide"), f"{what} AdjustedFootprintSide (transect spacing)")
    alt_m = _num(calc.get("DistanceToSurface"), f"{what} DistanceToSurface")
    heading_deg = _num(item.get("angle", 0.0), f"{what} angle")
    radius_m = min(DEFAULT_RADIUS_M, spacing_m / 2.0)
    inner = transect.get("Items") if isinstance(transect, Mapping) else None
    if isinstance(inner, list) and inner and isinstance(inner[0], Mapping):
        params = inner[0].get("params")  # the generated waypoints carry the acceptance radius
        if isinstance(params, list) and len(params) > 1 and params[1]:
            radius_m = _num(params[1], f"{what} Items[0] acceptance radius (param2)")
    try:
        vertices = [(_num(v[0], f"{what} vertex latitude"), _num(v[1], f"{what} vertex longitude"))
                    for v in polygon]
        anchor = Origin(*vertices[0])
        local = [anchor.to_local(lat, lon) for lat, lon in vertices]
    except (TypeError, IndexError, ValueError) as err:
        raise RequestError(f"{what}: polygon vertices must be [lat, lon]: {err}") from err
    frame = Frame(0.0, 0.0, heading_deg)
    along = [x * frame.fwd[0] + y * frame.fwd[1] for x, y in local]
    across = [x * frame.side[0] + y * frame.side[1] for x, y in local]
    corner_x, corner_y = frame.at(min(along), min(across))
    start_lat, start_lon = anchor.to_geodetic(corner_x, corner_y)
    return {"type": "lawnmower", "start": {"lat_deg": start_lat, "lon_deg": start_lon},
            "heading_deg": heading_deg, "z_m": _depth(alt_m, FRAME_GLOBAL_RELATIVE_ALT, 0.0, what),
            # to the cm: vertices stored to 1e-7 deg (about 1 cm) must not lose a transect
            "radius_m": radius_m, "width_m": round(max(across) - min(across), 2),
            "length_m": round(max(along) - min(along), 2), "spacing_m": spacing_m}


def _pattern_waypoints(pattern: dict) -> list[dict]:
    """A geodetic pattern expanded to geodetic waypoints (placed around its own start)."""
    start = pattern["start"]
    anchor = Origin(start["lat_deg"], start["lon_deg"])
    mission = MissionFile("survey", pattern=pattern).mission(anchor)
    out = []
    for wp in mission.waypoints:
        lat, lon = anchor.to_geodetic(wp.x_m, wp.y_m)
        out.append({"lat_deg": lat, "lon_deg": lon, "z_m": wp.z_m, "radius_m": wp.radius_m})
    return out


def plan_to_file(plan: Any, default_name: str = "mission") -> MissionFile:
    """A MissionFile of a parsed ``.plan`` document; RequestError naming the item at fault."""
    if not isinstance(plan, Mapping) or plan.get("fileType") != "Plan":
        raise RequestError("not a QGroundControl plan: fileType must be \"Plan\"")
    mission = plan.get("mission")
    if not isinstance(mission, Mapping) or not isinstance(mission.get("items"), list):
        raise RequestError("plan has no mission items")
    items = mission["items"]
    if not items:
        raise RequestError("plan has no mission items")
    home, home_alt_m = None, 0.0
    planned = mission.get("plannedHomePosition")
    if isinstance(planned, list) and len(planned) >= 2 and None not in planned[:2]:
        if len(planned) > 2 and planned[2] is not None:
            home_alt_m = _num(planned[2], "plannedHomePosition altitude")
        try:
            home = Origin(_num(planned[0], "plannedHomePosition latitude"),
                          _num(planned[1], "plannedHomePosition longitude"), home_alt_m)
        except ValueError as err:
            raise RequestError(f"plannedHomePosition: {err}") from err
    waypoints: list[dict] = []
    patterns: list[dict] = []
    for index, item in enumerate(items):
        if not isinstance(item, Mapping):
            raise RequestError(f"plan item {index} must be a map")
        if item.get("type") == "SimpleItem":
            waypoints.append(_simple_waypoint(index, item, home_alt_m))
        elif item.get("type") == "ComplexItem" and str(item.get("complexItemType", "")).lower() == "survey":
            pattern = _survey_pattern(index, item)
            patterns.append(pattern)
            waypoints.extend(_pattern_waypoints(pattern))
        else:
            raise RequestError(f"plan item {index}: {item.get('type')!r} "
                               f"{item.get('complexItemType', '')!r} is not flown (only NAV_WAYPOINT "
                               "SimpleItems and Survey ComplexItems)")
    if len(patterns) == 1 and len(items) == 1:
        return MissionFile(default_name, pattern=patterns[0], home=home)
    return MissionFile(default_name, waypoints=tuple(waypoints), home=home)


def parse_plan(text: str, default_name: str = "mission") -> MissionFile:
    try:
        plan = json.loads(text)
    except json.JSONDecodeError as err:
        raise RequestError(f"not a valid QGroundControl plan (JSON): {err}") from err
    mf = plan_to_file(plan, default_name)
    mf.mission(mf.home or Origin(0.0, 0.0))  # refuse a bad plan now, not when it is flown
    return mf


# --- writing -----------------------------------------------------------------------------------


def _simple_item(jump_id: int, lat: float, lon: float, depth_m: float, radius_m: float) -> dict:
    return {"AMSLAltAboveTerrain": None, "Altitude": -depth_m, "AltitudeMode": ALTITUDE_MODE_RELATIVE,
            "autoContinue": True, "command": NAV_WAYPOINT, "doJumpId": jump_id,
            "frame": FRAME_GLOBAL_RELATIVE_ALT,
            "params": [0, radius_m, 0, None, lat, lon, -depth_m], "type": "SimpleItem"}


def _survey_item(pattern: dict, origin: Origin, first_jump_id: int) -> tuple[dict, int]:
    """A Survey ComplexItem of a lawnmower pattern, with its generated waypoints as Items."""
    mf = MissionFile("survey", pattern=pattern)
    mission = mf.mission(origin)
    start = pattern.get("start", {"x_m": 0.0, "y_m": 0.0})
    if "lat_deg" in start:
        x0, y0 = origin.to_local(start["lat_deg"], start["lon_deg"])
    else:
        x0, y0 = float(start["x_m"]), float(start["y_m"])
    frame = Frame(x0, y0, float(pattern.get("heading_deg", 0.0)), pattern.get("turn", "right"))
    length_m, width_m = float(pattern["length_m"]), float(pattern["width_m"])
    corners = [frame.at(a, c) for a, c in ((0, 0), (length_m, 0), (length_m, width_m), (0, width_m))]
    polygon = [list(origin.to_geodetic(x, y)) for x, y in corners]
    depth_m = float(pattern["z_m"])
    points = [origin.to_geodetic(w.x_m, w.y_m) for w in mission.waypoints]
    inner = [_simple_item(first_jump_id + k, lat, lon, depth_m, w.radius_m)
             for k, ((lat, lon), w) in enumerate(zip(points, mission.waypoints))]
    spacing_m = float(pattern["spacing_m"])
    calc = {"AdjustedFootprintFrontal": spacing_m, "AdjustedFootprintSide": spacing_m,
            "CameraName": "Manual (no camera specs)", "DistanceMode": ALTITUDE_MODE_RELATIVE,
            "DistanceToSurface": -depth_m, "version": 2}
    item = {"TransectStyleComplexItem": {
                "CameraCalc": calc, "CameraShots": 0, "CameraTriggerInTurnAround": False,
                "HoverAndCapture": False, "Items": inner, "Refly90Degrees": False,
                "TurnAroundDistance": 0, "VisualTransectPoints": [list(p) for p in points],
                "version": 2},
            "angle": float(pattern.get("heading_deg", 0.0)), "complexItemType": "survey",
            "entryLocation": 0, "flyAlternateTransects": False, "polygon": polygon,
            "splitConcavePolygons": False, "type": "ComplexItem", "version": 5}
    return item, first_jump_id + len(inner)


def file_to_plan(mf: MissionFile, origin: Origin | None = None) -> dict:
    """The ``.plan`` document of a mission file, geodetic with ``origin`` (else its home)."""
    where = origin if origin is not None else mf.home
    if where is None:
        raise RequestError("a .plan is geodetic: it needs a vehicle origin "
                           "(origin_lat_deg/origin_lon_deg)")
    items: list[dict] = []
    if mf.pattern is not None and mf.pattern.get("type") == "lawnmower":
        items.append(_survey_item(mf.pattern, where, 1)[0])
    else:
        for k, wp in enumerate(mf.mission(where).waypoints):
            lat, lon = where.to_geodetic(wp.x_m, wp.y_m)
            items.append(_simple_item(k + 1, lat, lon, wp.z_m, wp.radius_m))
    return {"fileType": "Plan", "geoFence": {"circles": [], "polygons": [], "version": 2},
            "groundStation": "rovnav",
            "mission": {"cruiseSpeed": 0.5, "firmwareType": MAV_AUTOPILOT_ARDUPILOTMEGA,
                        "globalPlanAltitudeMode": ALTITUDE_MODE_RELATIVE, "hoverSpeed": 0.5,
                        "items": items,
                        "plannedHomePosition": [where.lat_deg, where.lon_deg, where.alt_m],
                        "vehicleType": MAV_TYPE_SUBMARINE, "version": 2},
            "rallyPoints": {"points": [], "version": 2}, "version": 1}


def format_plan(mf: MissionFile, origin: Origin | None = None) -> str:
    return json.dumps(file_to_plan(mf, origin), indent=4) + "\n"
