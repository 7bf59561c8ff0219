"""Mission files: JSON or TOML text <-> the pilot's ``mission`` request (pure).

A mission file holds ``name`` and ``waypoints``, each with ``x_m``, ``y_m`` (T frame, m: x north,
y east), ``z_m`` (depth, m, positive down) and ``radius_m`` (acceptance radius, m)::

    name = "pier survey"
    [[waypoints]]
    x_m = 5.0
    y_m = 0.0
    z_m = 1.5
    radius_m = 1.0

The checks are the pilot's mission rules from docs/api.md, so a bad file is refused here with a
message naming the waypoint and field, before anything is sent.
"""

from __future__ import annotations

import json
import math
import tomllib
from typing import Any

from rovnav.errors import RequestError

MAX_WAYPOINTS = 1000
MAX_RADIUS_M = 50.0
MAX_DEPTH_M = 58.5
FIELDS = ("x_m", "y_m", "z_m", "radius_m")


def validate_mission(data: Any) -> dict:
    """A clean ``{"name", "waypoints"}`` map, or RequestError saying what is wrong."""
    if not isinstance(data, dict):
        raise RequestError("a mission must be a map with 'name' and 'waypoints'")
    name = data.get("name", "mission")
    if not isinstance(name, str) or not name.strip():
        raise RequestError("mission 'name' must be a non-empty string")
    wps = data.get("waypoints")
    if not isinstance(wps, list) or not 1 <= len(wps) <= MAX_WAYPOINTS:
        raise RequestError(f"a mission needs 1 to {MAX_WAYPOINTS} waypoints")
    clean = []
    for i, wp in enumerate(wps):
        if not isinstance(wp, dict):
            raise RequestError(f"waypoint {i} must be a map with {', '.join(FIELDS)}")
        out = {}
        for f in FIELDS:
            v = wp.get(f)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise RequestError(f"waypoint {i}: {f} must be a finite number, got {v!r}")
            out[f] = float(v)
        if not 0.0 < out["radius_m"] <= MAX_RADIUS_M:
            raise RequestError(f"waypoint {i}: radius_m must be > 0 and <= {MAX_RADIUS_M}")
        if not 0.0 <= out["z_m"] <= MAX_DEPTH_M:
            raise RequestError(f"waypoint {i}: z_m must be between 0 and {MAX_DEPTH_M} m")
        clean.append(out)
    return {"name": name.strip(), "waypoints": clean}


def parse_mission(text: str, filename: str = "") -> dict:
    """Parse a mission file; JSON if it looks like JSON (or ends .json), else TOML."""
    stripped = text.lstrip()
    as_json = filename.lower().endswith(".json") or stripped.startswith("{")
    try:
        data = json.loads(text) if as_json else tomllib.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as err:
        raise RequestError(f"not a valid {'JSON' if as_json else 'TOML'} mission file: {err}") from err
    return validate_mission(data)


def _toml_string(s: str) -> str:
    return json.dumps(s, ensure_ascii=False)  # a JSON string is a valid TOML basic string


def format_toml(mission: Any) -> str:
    """TOML text of a (validated) mission."""
    m = validate_mission(mission)
    lines = [f"name = {_toml_string(m['name'])}", ""]
    for wp in m["waypoints"]:
        lines.append("[[waypoints]]")
        lines.extend(f"{f} = {wp[f]!r}" for f in FIELDS)
        lines.append("")
    return "\n".join(lines)


def format_json(mission: Any) -> str:
    return json.dumps(validate_mission(mission), indent=2) + "\n"
