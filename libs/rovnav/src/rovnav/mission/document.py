"""The one mission contract: a mission file as the pilot, console, lab and MAVLink bridge read it.

Four formats carry the same :class:`MissionFile`:

- TOML (``examples/missions``): ``[mission]`` (``name``, optional ``max_position_sigma_m`` and
  ``position_lost_action``), then either ``[[waypoints]]`` or one ``[pattern]`` table (the
  pilot's ``pattern`` RPC fields), optionally ``[sim]`` (simulated conditions that only the
  lab reads) and ``[home]`` (``lat_deg``, ``lon_deg``, ``alt_m``: where geodetic points go when
  the vehicle has no origin). A top-level ``name`` is accepted too (older console files).
- JSON: the pilot's ``mission`` RPC map (``{"name", "waypoints"}``, the limits beside them) or
  ``pattern`` in place of ``waypoints``, ``sim`` and ``home`` as in TOML; a ``mission`` object
  (``[mission]``) is read too.
- QGroundControl ``.plan`` (:mod:`rovnav.mission.qgc`) and QGC WPL 110 text
  (:mod:`rovnav.mission.wpl`).

Waypoints and a pattern's start may be local (``x_m``/``y_m``, T frame) or geodetic
(``lat_deg``/``lon_deg``, WGS-84); :meth:`MissionFile.mission` places geodetic ones with the
vehicle origin, or, without one, the file's own home (a ``.plan``'s planned home, a WPL file's
item 0).
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from rovnav.errors import ConfigError, RequestError
from rovnav.mission.geodetic import Origin
from rovnav.mission.model import Mission, waypoints_from_list, with_limits
from rovnav.mission.patterns import pattern_from_request

FORMATS = ("toml", "json", "plan", "wpl")
LIMIT_KEYS = ("max_position_sigma_m", "position_lost_action")


@dataclass(frozen=True)
class MissionFile:
    """A mission as a file holds it: ``waypoints`` (raw maps, local or geodetic) xor ``pattern``
    (the ``pattern`` RPC map), the ``[mission]`` limits, the lab's ``sim`` table and the file's
    ``home`` (None for TOML/JSON). Resolve it to the pilot's :class:`Mission` with
    :meth:`mission`."""

    name: str
    waypoints: tuple[dict, ...] | None = None
    pattern: dict | None = None
    limits: dict = field(default_factory=dict)
    sim: dict = field(default_factory=dict)
    home: Origin | None = None

    def __post_init__(self) -> None:
        if (self.waypoints is None) == (self.pattern is None):
            raise RequestError("a mission file needs exactly one of [[waypoints]] or [pattern]")

    def mission(self, origin: Origin | None = None) -> Mission:
        """The validated Mission; geodetic points placed with ``origin`` (else ``home``)."""
        where = origin if origin is not None else self.home
        if self.waypoints is not None:
            return with_limits(Mission(self.name, waypoints_from_list(list(self.waypoints), where)),
                               self.limits)
        return with_limits(pattern_from_request({"name": self.name, **(self.pattern or {})}, where),
                           self.limits)

    def document(self) -> dict:
        """The TOML/JSON document of this file (``[mission]``, waypoints or pattern, ``[sim]``)."""
        doc: dict[str, Any] = {"mission": {"name": self.name, **self.limits}}
        if self.waypoints is not None:
            doc["waypoints"] = [dict(w) for w in self.waypoints]
        else:
            doc["pattern"] = dict(self.pattern or {})
        if self.sim:
            doc["sim"] = dict(self.sim)
        if self.home is not None:
            doc["home"] = {"lat_deg": self.home.lat_deg, "lon_deg": self.home.lon_deg,
                           "alt_m": self.home.alt_m}
        return doc


def from_document(data: Any, default_name: str = "mission") -> MissionFile:
    """A MissionFile from a parsed TOML/JSON document; RequestError says what is wrong."""
    if not isinstance(data, Mapping):
        raise RequestError("a mission must be a map with [mission] and [[waypoints]] or [pattern]")
    header = data.get("mission", {})
    if not isinstance(header, Mapping):
        raise RequestError("[mission] must be a table")
    unknown = sorted(set(header) - {"name", *LIMIT_KEYS})
    if unknown:
        raise RequestError(f"[mission] has unknown key(s) {', '.join(unknown)}")
    name = header.get("name", data.get("name", default_name))
    limits = {k: header[k] if k in header else data[k] for k in LIMIT_KEYS if k in header or k in data}
    sim = data.get("sim", {})
    if not isinstance(sim, Mapping):
        raise RequestError("[sim] must be a table")
    home = _home(data.get("home"))
    has_wps, has_pattern = "waypoints" in data, "pattern" in data
    if has_wps == has_pattern:
        raise RequestError("a mission file needs exactly one of [[waypoints]] or [pattern]")
    if has_wps:
        wps = data["waypoints"]
        if not isinstance(wps, list) or not all(isinstance(w, Mapping) for w in wps):
            raise RequestError("waypoints must be a list of maps")
        out = MissionFile(name, waypoints=tuple(dict(w) for w in wps), limits=limits, sim=dict(sim),
                          home=home)
    else:
        pattern = data["pattern"]
        if not isinstance(pattern, Mapping):
            raise RequestError("[pattern] must be a table")
        out = MissionFile(name, pattern=dict(pattern), limits=limits, sim=dict(sim), home=home)
    _check_local(out)
    return out


def _home(table: Any) -> Origin | None:
    """The optional ``[home]`` table ``{lat_deg, lon_deg, alt_m}``: where geodetic points are
    placed when the vehicle has no origin (written for files imported from ``.plan``/WPL)."""
    if table is None:
        return None
    if not isinstance(table, Mapping) or "lat_deg" not in table or "lon_deg" not in table:
        raise RequestError("[home] must be a table with lat_deg and lon_deg (alt_m optional)")
    values = [table["lat_deg"], table["lon_deg"], table.get("alt_m", 0.0)]
    if any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in values):
        raise RequestError(f"[home] lat_deg, lon_deg, alt_m must be numbers, got {values!r}")
    try:
        return Origin(*(float(v) for v in values))
    except ValueError as err:
        raise RequestError(f"[home]: {err}") from err


def _check_local(mf: MissionFile) -> None:
    """Refuse a bad file at once: everything but the placing of geodetic points is checked."""
    try:
        mf.mission(Origin(0.0, 0.0))  # any origin: the checks do not depend on where it is
    except ValueError as err:
        raise RequestError(str(err)) from err


def detect_format(text: str, filename: str = "") -> str:
    """``toml``, ``json``, ``plan`` or ``wpl`` from the file name, else from the text."""
    suffix = Path(filename).suffix.lower().lstrip(".")
    if suffix in ("plan", "json", "toml"):
        return suffix
    if suffix in ("waypoints", "wpl", "txt", "mission"):
        return "wpl"
    head = text.lstrip()
    if head.startswith("QGC WPL"):
        return "wpl"
    if head.startswith("{"):
        return "plan" if '"fileType"' in head[:4096] and '"Plan"' in head else "json"
    return "toml"


def parse_mission_text(text: str, filename: str = "") -> MissionFile:
    """Parse any of the four formats; RequestError naming the format and what is wrong."""
    from rovnav.mission import qgc, wpl  # they build on this module

    fmt = detect_format(text, filename)
    default_name = Path(filename).stem or "mission"
    if fmt == "plan":
        return qgc.parse_plan(text, default_name)
    if fmt == "wpl":
        return wpl.parse_wpl(text, default_name)
    try:
        data = json.loads(text) if fmt == "json" else tomllib.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as err:
        raise RequestError(f"not a valid {fmt.upper()} mission file: {err}") from err
    return from_document(data, default_name)


def read_mission_file(path: str | Path) -> MissionFile:
    """Read a mission file of any format; ConfigError naming the file if it is bad."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"cannot read mission file {path}: {err}") from err
    try:
        return parse_mission_text(text, path.name)
    except RequestError as err:
        raise ConfigError(f"mission file {path}: {err}") from err


def load_mission_file(path: str | Path, origin: Origin | None = None) -> Mission:
    """The Mission of a file of any format (geodetic points placed with ``origin``, else the
    file's home); ConfigError naming the file (and waypoint) if it is bad."""
    mf = read_mission_file(path)
    try:
        return mf.mission(origin)
    except RequestError as err:
        raise ConfigError(f"mission file {path}: {err}") from err


def mission_from_table(data: Mapping[str, Any], default_name: str = "mission") -> Mission:
    """The local Mission of a parsed TOML document (no geodetic points without an origin)."""
    return from_document(data, default_name).mission()


# --- writing -----------------------------------------------------------------------------------


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(float(value)) if isinstance(value, float) else str(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # a JSON string is a TOML basic string
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise RequestError(f"cannot write {value!r} to TOML")


def format_toml(mf: MissionFile) -> str:
    """TOML text of a mission file (reads back to an equal MissionFile)."""
    doc = mf.document()
    lines = ["[mission]", *(f"{k} = {_toml_value(v)}" for k, v in doc["mission"].items()), ""]
    if "pattern" in doc:
        lines += ["[pattern]", *(f"{k} = {_toml_value(v)}" for k, v in doc["pattern"].items()), ""]
    for wp in doc.get("waypoints", []):
        lines += ["[[waypoints]]", *(f"{k} = {_toml_value(v)}" for k, v in wp.items()), ""]
    for table in ("sim", "home"):
        if table in doc:
            lines += [f"[{table}]", *(f"{k} = {_toml_value(v)}" for k, v in doc[table].items()), ""]
    return "\n".join(lines)


def format_json(mf: MissionFile) -> str:
    """JSON text of a mission file: the pilot's ``mission`` request shape (``name`` and the
    limits at the top) with ``waypoints`` or ``pattern``, ``sim`` and ``home`` beside them."""
    doc = mf.document()
    header = doc.pop("mission")
    return json.dumps({**header, **doc}, indent=2) + "\n"


def from_mission(mission: Mission) -> MissionFile:
    """A waypoint MissionFile of a resolved Mission (local metres)."""
    limits = {k: v for k, v in mission.as_dict().items() if k in LIMIT_KEYS}
    return MissionFile(mission.name, waypoints=tuple(w.as_dict() for w in mission.waypoints),
                       limits=limits)
