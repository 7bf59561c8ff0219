"""QGC WPL 110 text files <-> the mission contract (mavlink.io "Mission Plain-Text File Format").

The first line is ``QGC WPL 110``; each further line is one item, tab-separated::

    INDEX CURRENT FRAME COMMAND PARAM1 PARAM2 PARAM3 PARAM4 X/LAT Y/LON Z/ALT AUTOCONTINUE

Item 0 is home (as QGC and ArduPilot write it: frame GLOBAL, altitude AMSL); it becomes the
file's home, not a waypoint. The other items follow the ``.plan`` rules
(:mod:`rovnav.mission.qgc`): NAV_WAYPOINT in GLOBAL (0) or GLOBAL_RELATIVE_ALT (3) frames,
altitude as negative depth, param1 (hold) 0, param2 the acceptance radius.
"""

from __future__ import annotations

from rovnav.errors import RequestError
from rovnav.mission.document import MissionFile
from rovnav.mission.geodetic import Origin
from rovnav.mission.qgc import FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT, NAV_WAYPOINT, _simple_waypoint

HEADER = "QGC WPL 110"
FIELDS = 12


def _row(line_no: int, line: str) -> list[float]:
    parts = line.split()
    if len(parts) != FIELDS:
        raise RequestError(f"WPL line {line_no}: {len(parts)} fields, expected {FIELDS}")
    try:
        return [float(p) for p in parts]
    except ValueError as err:
        raise RequestError(f"WPL line {line_no}: {err}") from err


def parse_wpl(text: str, default_name: str = "mission") -> MissionFile:
    """A MissionFile of QGC WPL 110 text; RequestError naming the line at fault."""
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if not lines or lines[0].split()[:3] != HEADER.split():
        raise RequestError(f"not a WPL file: the first line must be {HEADER!r}")
    rows = [(n + 2, _row(n + 2, ln)) for n, ln in enumerate(lines[1:])]
    home = None
    if rows and int(rows[0][1][0]) == 0:
        _, r = rows.pop(0)
        try:
            home = Origin(r[8], r[9], r[10] if int(r[2]) == FRAME_GLOBAL else 0.0)
        except ValueError as err:
            raise RequestError(f"WPL home (item 0): {err}") from err
    if not rows:
        raise RequestError("WPL file has no waypoints after home (item 0)")
    home_alt_m = home.alt_m if home is not None else 0.0
    waypoints = []
    for line_no, r in rows:
        item = {"command": int(r[3]), "frame": int(r[2]), "params": r[4:11]}
        try:
            waypoints.append(_simple_waypoint(int(r[0]), item, home_alt_m))
        except RequestError as err:
            raise RequestError(f"WPL line {line_no}: {err}") from err
    mf = MissionFile(default_name, waypoints=tuple(waypoints), home=home)
    mf.mission(home or Origin(0.0, 0.0))  # refuse a bad file now, not when it is flown
    return mf


def _fmt(value: float) -> str:
    return repr(float(value)) if value != int(value) else str(int(value))


def format_wpl(mf: MissionFile, origin: Origin | None = None) -> str:
    """WPL 110 text: item 0 home at ``origin`` (else the file's home), then the waypoints."""
    where = origin if origin is not None else mf.home
    if where is None:
        raise RequestError("a WPL file is geodetic: it needs a vehicle origin "
                           "(origin_lat_deg/origin_lon_deg)")
    rows = [[0, 1, FRAME_GLOBAL, NAV_WAYPOINT, 0, 0, 0, 0, where.lat_deg, where.lon_deg, where.alt_m, 1]]
    for k, wp in enumerate(mf.mission(where).waypoints):
        lat, lon = where.to_geodetic(wp.x_m, wp.y_m)
        rows.append([k + 1, 0, FRAME_GLOBAL_RELATIVE_ALT, NAV_WAYPOINT, 0, wp.radius_m, 0, 0,
                     lat, lon, -wp.z_m, 1])
    return "\n".join([HEADER, *("\t".join(_fmt(v) for v in r) for r in rows)]) + "\n"
