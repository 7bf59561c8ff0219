"""Mission files <-> the pilot's ``mission`` request, through the one mission contract (pure).

Every format of :mod:`rovnav.mission.document` is read: TOML and JSON (``[mission]``,
``[[waypoints]]`` or ``[pattern]``, ``[sim]`` ignored here), QGroundControl ``.plan`` and QGC
WPL 110 text. A pattern is expanded to its waypoints, geodetic waypoints are placed with the
vehicle origin (``{"lat_deg", "lon_deg"}`` as ``estimator/state`` carries it) or, without one,
the file's own home. The result is the pilot's ``mission`` map, checked by the pilot's own rules,
so a bad file is refused here with a message naming the waypoint and field, before anything is
sent.
"""

from __future__ import annotations

import math
from typing import Any

from rovnav.errors import RequestError
from rovnav.mission import qgc, wpl
from rovnav.mission.document import from_mission, parse_mission_text
from rovnav.mission.document import format_json as _json
from rovnav.mission.document import format_toml as _toml
from rovnav.mission.geodetic import Origin
from rovnav.mission.model import mission_from_request

FORMATS = {"json": "application/json", "toml": "application/toml", "plan": "application/json",
           "wpl": "text/plain"}


def origin_from(value: Any) -> Origin | None:
    """The origin of a request's ``{"lat_deg", "lon_deg"}`` (None when absent or NaN/null)."""
    if value is None:
        return None
    if not isinstance(value, dict):
        raise RequestError("origin must be {\"lat_deg\": ..., \"lon_deg\": ...}")
    lat, lon = value.get("lat_deg"), value.get("lon_deg")
    if lat is None or lon is None or (isinstance(lat, float) and math.isnan(lat)):
        return None
    if isinstance(lat, bool) or isinstance(lon, bool) or not isinstance(lat, (int, float)) \
            or not isinstance(lon, (int, float)):
        raise RequestError(f"origin lat_deg/lon_deg must be numbers, got {lat!r}, {lon!r}")
    try:
        return Origin(float(lat), float(lon))
    except ValueError as err:
        raise RequestError(f"origin: {err}") from err


def validate_mission(data: Any, origin: Origin | None = None) -> dict:
    """The pilot's clean ``mission`` map of a request map, or RequestError saying what is wrong."""
    if not isinstance(data, dict):
        raise RequestError("a mission must be a map with 'name' and 'waypoints'")
    return mission_from_request(data, origin).as_dict()


def parse_mission(text: str, filename: str = "", origin: Origin | None = None) -> dict:
    """The pilot's ``mission`` map of a file in any of the four formats."""
    try:
        return parse_mission_text(text, filename).mission(origin).as_dict()
    except ValueError as err:  # RequestError, or an origin/point out of range
        raise RequestError(str(err)) from err


def format_mission(mission: Any, fmt: str, origin: Origin | None = None) -> tuple[str, str]:
    """(text, media type) of a mission map as ``json``, ``toml``, ``plan`` or ``wpl`` (the last
    two are geodetic and need ``origin``)."""
    if fmt not in FORMATS:
        raise RequestError(f"format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    mf = from_mission(mission_from_request(mission, origin) if isinstance(mission, dict)
                      else _refuse(mission))
    if fmt == "plan":
        text = qgc.format_plan(mf, origin)
    elif fmt == "wpl":
        text = wpl.format_wpl(mf, origin)
    else:
        text = _toml(mf) if fmt == "toml" else _json(mf)
    return text, FORMATS[fmt]


def _refuse(mission: Any) -> Any:
    raise RequestError("a mission must be a map with 'name' and 'waypoints'")


def format_toml(mission: Any) -> str:
    """TOML text of a (validated) mission."""
    return format_mission(mission, "toml")[0]


def format_json(mission: Any) -> str:
    return format_mission(mission, "json")[0]
