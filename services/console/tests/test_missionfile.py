"""Mission files: JSON/TOML round trip and the pilot's mission rules."""

from __future__ import annotations

import pytest

from rovnav.errors import RequestError
from rovnav_console.missionfile import format_json, format_toml, parse_mission, validate_mission

MISSION = {"name": "pier \"A\"", "waypoints": [
    {"x_m": 5, "y_m": 0.0, "z_m": 1.5, "radius_m": 1.0},
    {"x_m": 5.0, "y_m": -3.25, "z_m": 0.0, "radius_m": 50.0},
]}


def test_toml_and_json_round_trip():
    clean = validate_mission(MISSION)
    assert parse_mission(format_toml(MISSION), "m.toml") == clean
    assert parse_mission(format_json(MISSION), "m.json") == clean
    assert parse_mission(format_json(MISSION)) == clean  # sniffed from the leading brace
    assert clean["waypoints"][0]["x_m"] == 5.0 and isinstance(clean["waypoints"][0]["x_m"], float)


@pytest.mark.parametrize("bad, words", [
    ({"name": "m", "waypoints": []}, "1 to 1000"),
    ({"name": "m", "waypoints": [{"x_m": 0, "y_m": 0, "z_m": 1}]}, "waypoint 0: missing radius_m"),
    ({"name": "m", "waypoints": [{"x_m": float("nan"), "y_m": 0, "z_m": 1, "radius_m": 1}]}, "finite"),
    ({"name": "m", "waypoints": [{"x_m": 0, "y_m": 0, "z_m": 60, "radius_m": 1}]}, "z_m must be between"),
    ({"name": "m", "waypoints": [{"x_m": 0, "y_m": 0, "z_m": 1, "radius_m": 0}]}, "radius_m must be > 0"),
    ({"name": "m", "waypoints": [{"x_m": True, "y_m": 0, "z_m": 1, "radius_m": 1}]}, "x_m must be a number"),
    ({"name": "", "waypoints": [{"x_m": 0, "y_m": 0, "z_m": 1, "radius_m": 1}]}, "name"),
    ([1, 2], "map"),
])
def test_rules(bad, words):
    with pytest.raises(RequestError, match=words):
        validate_mission(bad)


def test_garbage_files_get_clear_errors():
    with pytest.raises(RequestError, match="not a valid TOML"):
        parse_mission("name = \n[[", "m.toml")
    with pytest.raises(RequestError, match="not a valid JSON"):
        parse_mission("{nope", "m.json")
