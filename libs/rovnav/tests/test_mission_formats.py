"""The one mission contract: every shipped file, the four formats and geodetic placement."""

from __future__ import annotations

import json
from pathlib import Path

import pymap3d
import pytest

from rovnav.errors import ConfigError, RequestError
from rovnav.mission import qgc, wpl
from rovnav.mission.document import (format_json, format_toml, load_mission_file,
                                     parse_mission_text, read_mission_file)
from rovnav.mission.geodetic import Origin
from rovnav.mission.model import mission_from_request

MISSIONS = Path(__file__).resolve().parents[3] / "examples" / "missions"
EXAMPLES = sorted(p.name for p in MISSIONS.iterdir())
SITE = Origin(47.36, 8.541, 406.0)


def _same(a, b, tol_m=1e-3):
    assert len(a.waypoints) == len(b.waypoints)
    for p, q in zip(a.waypoints, b.waypoints):
        assert abs(p.x_m - q.x_m) < tol_m and abs(p.y_m - q.y_m) < tol_m
        assert p.z_m == pytest.approx(q.z_m) and p.radius_m == pytest.approx(q.radius_m)


def test_every_shipped_file_loads_in_every_format():
    assert {"lake-square.plan", "lake-survey.plan", "thesis-square.toml"} <= set(EXAMPLES)
    for name in EXAMPLES:
        mf = read_mission_file(MISSIONS / name)
        mission = mf.mission(SITE)
        assert parse_mission_text(format_toml(mf), "m.toml") == mf
        assert parse_mission_text(format_json(mf), "m.json") == mf
        _same(qgc.parse_plan(qgc.format_plan(mf, SITE)).mission(SITE), mission)
        _same(wpl.parse_wpl(wpl.format_wpl(mf, SITE)).mission(SITE), mission)


def test_toml_header_name_limits_and_sim_table_kept():
    mf = read_mission_file(MISSIONS / "lawnmower-40x30-current.toml")
    assert mf.name == "lawnmower-40x30-current" and mf.pattern["type"] == "lawnmower"
    assert mf.sim["tether_length_m"] == 76.0
    m = mf.mission()
    assert m.max_position_sigma_m == 5.0 and len(m.waypoints) == 12


def test_plan_waypoints_are_placed_with_pymap3d_and_depth_is_minus_altitude():
    mf = read_mission_file(MISSIONS / "lake-square.plan")
    assert mf.home == Origin(47.36, 8.541, 406.0) and mf.name == "lake-square"
    plan = json.loads((MISSIONS / "lake-square.plan").read_text())
    first = plan["mission"]["items"][0]["params"]
    north, east, _ = pymap3d.geodetic2ned(first[4], first[5], 406.0, 47.36, 8.541, 406.0)
    wp = mf.mission().waypoints[0]
    assert (wp.x_m, wp.y_m) == pytest.approx((north, east), abs=1e-6)
    assert wp.x_m == pytest.approx(6.0, abs=0.02) and wp.z_m == 2.0 and wp.radius_m == 0.8
    # another vehicle origin 10 m south: the same absolute points are 10 m further north
    south = Origin(*pymap3d.ned2geodetic(-10.0, 0.0, 0.0, 47.36, 8.541, 406.0)[:2], 406.0)
    assert mf.mission(south).waypoints[0].x_m == pytest.approx(wp.x_m + 10.0, abs=1e-3)


def test_survey_is_our_lawnmower():
    survey = read_mission_file(MISSIONS / "lake-survey.plan")
    toml = read_mission_file(MISSIONS / "lawnmower.toml")
    p = survey.pattern
    assert p["type"] == "lawnmower" and p["heading_deg"] == 0.0 and p["spacing_m"] == 3.0
    assert (p["length_m"], p["width_m"], p["z_m"]) == (20.0, 12.0, 3.0)
    # lawnmower.toml is the same area at the origin (radius 0.8 there, QGC's default 1 m here)
    got, want = survey.mission(), toml.mission()
    assert len(got.waypoints) == len(want.waypoints) == 8
    for a, b in zip(got.waypoints, want.waypoints):
        assert (a.x_m, a.y_m) == pytest.approx((b.x_m, b.y_m), abs=0.02)


def test_exported_survey_keeps_angle_radius_and_generated_items():
    mf = parse_mission_text('[mission]\nname = "s"\n[pattern]\ntype = "lawnmower"\nheading_deg = 30.0\n'
                            'z_m = 2.0\nradius_m = 0.6\nwidth_m = 9.0\nlength_m = 15.0\nspacing_m = 3.0\n')
    plan = qgc.file_to_plan(mf, SITE)
    (item,) = plan["mission"]["items"]
    assert item["complexItemType"] == "survey" and item["angle"] == 30.0
    assert item["TransectStyleComplexItem"]["CameraCalc"]["DistanceToSurface"] == -2.0
    assert len(item["TransectStyleComplexItem"]["Items"]) == 6 and len(item["polygon"]) == 4
    back = qgc.plan_to_file(plan)
    assert back.pattern["radius_m"] == 0.6
    _same(back.mission(SITE), mf.mission(SITE), tol_m=0.02)


def test_old_plan_format_with_coordinate_is_read():
    plan = {"fileType": "Plan", "mission": {"items": [
        {"autoContinue": True, "command": 16, "coordinate": [47.3601, 8.541, -1.5], "doJumpId": 1,
         "frame": 3, "params": [0, 0, 0, None], "type": "SimpleItem"}],
        "plannedHomePosition": [47.36, 8.541, 406.0]}, "version": 1}
    wp = qgc.plan_to_file(plan).mission().waypoints[0]
    assert wp.x_m == pytest.approx(11.1, abs=0.1) and wp.z_m == 1.5 and wp.radius_m == 1.0


@pytest.mark.parametrize("change, words", [
    ({"command": 22}, "item 0: only MAV_CMD_NAV_WAYPOINT"),
    ({"frame": 10}, "item 0: frame 10"),
    ({"params": [5, 0, 0, None, 47.36, 8.541, -2]}, "cannot hold"),
    ({"params": [0, 0, 0, None, 47.36, 8.541, 3]}, "above the surface"),
    ({"params": [0, 0, 0, None, 47.36, 8.541, -80]}, "z_m must be between"),
    ({"type": "ComplexItem", "complexItemType": "CorridorScan"}, "not flown"),
])
def test_bad_plans_are_refused_naming_the_item(change, words):
    plan = json.loads((MISSIONS / "lake-square.plan").read_text())
    plan["mission"]["items"][0].update(change)
    with pytest.raises(RequestError, match=words):
        qgc.parse_plan(json.dumps(plan))


def test_wpl_text_item_zero_is_home():
    text = ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.36\t8.541\t406\t1\n"
            "1\t0\t3\t16\t0\t0.5\t0\t0\t47.3601\t8.541\t-2.5\t1\n"
            "2\t0\t0\t16\t0\t0\t0\t0\t47.36\t8.5411\t403\t1\n")
    mf = parse_mission_text(text, "dive.waypoints")
    assert mf.home == SITE and mf.name == "dive"
    a, b = mf.mission().waypoints
    assert a.x_m == pytest.approx(11.1, abs=0.1) and (a.z_m, a.radius_m) == (2.5, 0.5)
    assert b.y_m == pytest.approx(7.5, abs=0.1) and b.z_m == 3.0  # AMSL frame: 406 - 403
    with pytest.raises(RequestError, match="WPL line 2: 3 fields"):
        parse_mission_text("QGC WPL 110\n1 0 3\n", "x.waypoints")


def test_geodetic_requests_need_an_origin():
    req = {"name": "g", "waypoints": [{"lat_deg": 47.3601, "lon_deg": 8.541, "z_m": 1.0, "radius_m": 1.0}]}
    with pytest.raises(RequestError, match="waypoint 0: lat_deg/lon_deg need a vehicle origin"):
        mission_from_request(req)
    assert mission_from_request(req, SITE).waypoints[0].x_m == pytest.approx(11.1, abs=0.1)
    both = {"name": "g", "waypoints": [{**req["waypoints"][0], "x_m": 1.0}]}
    with pytest.raises(RequestError, match="not both"):
        mission_from_request(both, SITE)
    with pytest.raises(RequestError, match="latitude"):
        mission_from_request({"waypoints": [{"lat_deg": 91.0, "lon_deg": 0.0, "z_m": 1.0,
                                             "radius_m": 1.0}]}, SITE)


def test_bad_files_name_the_file(tmp_path):
    bad = tmp_path / "bad.plan"
    bad.write_text('{"fileType": "Fence"}')
    with pytest.raises(ConfigError, match=r"bad\.plan.*fileType"):
        load_mission_file(bad)
    geo = tmp_path / "geo.toml"
    geo.write_text('[[waypoints]]\nlat_deg = 47.0\nlon_deg = 8.0\nz_m = 1.0\nradius_m = 1.0\n')
    with pytest.raises(ConfigError, match=r"geo\.toml.*need a vehicle origin"):
        load_mission_file(geo)
    assert load_mission_file(geo, SITE).waypoints[0].x_m == pytest.approx(-40_000, rel=0.01)
