import math
from pathlib import Path

import pytest

from rovnav.errors import ConfigError, RequestError
from rovnav_pilot.mission import load_mission_file, mission_from_request

EXAMPLES = Path(__file__).resolve().parents[3] / "examples" / "missions"


def wp(**over):
    return {"x_m": 1.0, "y_m": 2.0, "z_m": 0.5, "radius_m": 0.4, **over}


def test_good_request_round_trips():
    m = mission_from_request({"name": "a", "waypoints": [wp(), wp(x_m=-3)]})
    assert m.name == "a" and len(m.waypoints) == 2
    assert mission_from_request(m.as_dict()) == m


@pytest.mark.parametrize("request_, match", [
    ({"name": "a", "waypoints": []}, "1 to 1000"),
    ({"name": "a"}, "waypoints"),
    ({"name": "a", "waypoints": "abc"}, "list"),
    ({"name": "a", "waypoints": [wp(), wp(x_m=float("nan"))]}, r"waypoint 1: x_m must be finite"),
    ({"name": "a", "waypoints": [wp(y_m="north")]}, r"waypoint 0: y_m must be a number"),
    ({"name": "a", "waypoints": [wp(z_m=True)]}, r"waypoint 0: z_m must be a number"),
    ({"name": "a", "waypoints": [wp(), wp(), wp(radius_m=-1)]}, r"waypoint 2: radius_m"),
    ({"name": "a", "waypoints": [wp(radius_m=0)]}, r"waypoint 0: radius_m"),
    ({"name": "a", "waypoints": [wp(radius_m=51)]}, r"waypoint 0: radius_m"),
    ({"name": "a", "waypoints": [wp(z_m=58.6)]}, r"waypoint 0: z_m .* 58.5"),
    ({"name": "a", "waypoints": [wp(z_m=-0.1)]}, r"waypoint 0: z_m"),
    ({"name": "a", "waypoints": [wp(x_m=math.inf)]}, r"waypoint 0: x_m"),
    ({"name": "a", "waypoints": [{"x_m": 1, "y_m": 1, "z_m": 1}]}, r"waypoint 0: missing radius_m"),
    ({"name": "a", "waypoints": [7]}, r"waypoint 0"),
    ({"name": "a", "waypoints": [wp()] * 1001}, "1 to 1000"),
    ({"name": 5, "waypoints": [wp()]}, "name"),
    ({"name": "", "waypoints": [wp()]}, "name"),
    ("not a map", "map"),
])
def test_bad_missions_refused_and_old_mission_kept(armed_pilot, request_, match):
    p = armed_pilot()
    old = mission_from_request({"name": "old", "waypoints": [wp()]})
    p.set_mission(old)
    with pytest.raises(RequestError, match=match):
        p.set_mission(mission_from_request(request_))
    assert p.mission is old


def test_limits_are_inclusive():
    m = mission_from_request({"name": "edge", "waypoints": [wp(z_m=0.0, radius_m=50.0),
                                                            wp(z_m=58.5)] * 500})
    assert len(m.waypoints) == 1000


EXPECTED = {
    "thesis-square.toml": ("thesis-square", 4),
    "square.toml": ("square", 4),
    "line.toml": ("line", 2),
    "lawnmower.toml": ("lawnmower", 8),
    "expanding-square.toml": ("expanding-square", 8),
    "lawnmower-40x30.toml": ("lawnmower-40x30", 12),
    "lawnmower-40x30-current.toml": ("lawnmower-40x30-current", 12),
}


@pytest.mark.parametrize("filename", sorted(EXPECTED))
def test_every_shipped_example_loads(filename):
    m = load_mission_file(EXAMPLES / filename)
    assert (m.name, len(m.waypoints)) == EXPECTED[filename]


def test_every_file_in_examples_is_covered():
    assert {p.name for p in EXAMPLES.glob("*.toml")} == set(EXPECTED)


def test_thesis_square_is_the_chapter_7_tank_test():
    m = load_mission_file(EXAMPLES / "thesis-square.toml")
    pts = [(0.0, 0.0)] + [(w.x_m, w.y_m) for w in m.waypoints]
    assert [math.dist(a, b) for a, b in zip(pts, pts[1:])] == pytest.approx([2.5] * 4)
    assert pts[-1] == (0.0, 0.0)
    assert all(w.z_m == 0.5 and w.radius_m == 0.4 for w in m.waypoints)


def test_bad_files_give_config_errors_naming_the_file(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ConfigError, match=r"nope\.toml"):
        load_mission_file(missing)
    garbage = tmp_path / "garbage.toml"
    garbage.write_bytes(b"\xff\x00 not toml [[[")
    with pytest.raises(ConfigError, match=r"garbage\.toml"):
        load_mission_file(garbage)
    both = tmp_path / "both.toml"
    both.write_text('[mission]\nname="x"\n[pattern]\ntype="line"\n[[waypoints]]\nx_m=1\n')
    with pytest.raises(ConfigError, match="exactly one"):
        load_mission_file(both)
    deep = tmp_path / "deep.toml"
    deep.write_text('[mission]\nname="x"\n[[waypoints]]\nx_m=1\ny_m=0\nz_m=80\nradius_m=1\n')
    with pytest.raises(ConfigError, match="waypoint 0: z_m"):
        load_mission_file(deep)


def test_file_without_name_uses_its_stem(tmp_path):
    f = tmp_path / "harbour-survey.toml"
    f.write_text('[pattern]\ntype="line"\nz_m=1.0\nradius_m=0.5\nlength_m=5.0\n')
    assert load_mission_file(f).name == "harbour-survey"


def test_position_limit_from_file_request_and_pattern_and_sim_table_ignored():
    m = load_mission_file(EXAMPLES / "lawnmower-40x30-current.toml")  # has a [sim] table
    assert (m.max_position_sigma_m, m.position_lost_action) == (5.0, "hold")
    r = mission_from_request({"name": "a", "waypoints": [wp()], "max_position_sigma_m": 3,
                              "position_lost_action": "surface"})
    assert (r.max_position_sigma_m, r.position_lost_action) == (3, "surface")
    assert mission_from_request(r.as_dict()) == r
    assert mission_from_request({"name": "a", "waypoints": [wp()]}).max_position_sigma_m is None


@pytest.mark.parametrize("extra, match", [
    ({"max_position_sigma_m": 0.0}, "max_position_sigma_m"),
    ({"max_position_sigma_m": "far"}, "max_position_sigma_m"),
    ({"max_position_sigma_m": math.nan}, "max_position_sigma_m"),
    ({"position_lost_action": "panic"}, "position_lost_action"),
])
def test_bad_position_limit_is_refused(extra, match):
    with pytest.raises(RequestError, match=match):
        mission_from_request({"name": "a", "waypoints": [wp()], **extra})
