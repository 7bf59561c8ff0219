"""The pilot's mission and pattern RPCs take lat/lon, placed with the estimator's origin."""

from __future__ import annotations

import math
import threading

import pymap3d
import pytest

from rovnav.errors import RequestError
from rovnav.messages import EstimatorState
from rovnav_pilot.pilot import Pilot
from rovnav_pilot.rpcs import PilotRpcs

LAT0, LON0 = 44.65, -63.57


def rpcs_with_state(lat0: float, lon0: float) -> PilotRpcs:
    pilot = Pilot()
    pilot.on_state(EstimatorState(t=0.0, seq=0, roll_rad=0, pitch_rad=0, yaw_rad=0, x_m=0, y_m=0,
                                  z_m=0, origin_lat_deg=lat0, origin_lon_deg=lon0), 0.0)
    return PilotRpcs(pilot, threading.Lock(), lambda: 0.0)


def test_lat_lon_waypoints_become_local_metres():
    rpcs = rpcs_with_state(LAT0, LON0)
    lat, lon, _ = pymap3d.ned2geodetic(12.0, -7.0, 0.0, LAT0, LON0, 0.0)
    reply = rpcs.mission({"name": "geo", "waypoints": [
        {"lat_deg": lat, "lon_deg": lon, "z_m": 2.0, "radius_m": 1.0},
        {"x_m": 0.0, "y_m": 0.0, "z_m": 2.0, "radius_m": 1.0}]})  # local and geodetic may mix
    assert reply == {"name": "geo", "waypoints_total": 2}
    wp = rpcs.mission(None)["waypoints"][0]
    assert (wp["x_m"], wp["y_m"]) == pytest.approx((12.0, -7.0), abs=1e-6)
    pattern = rpcs.pattern({"type": "line", "start": {"lat_deg": lat, "lon_deg": lon}, "z_m": 1.0,
                            "radius_m": 1.0, "length_m": 5.0})
    assert pattern["waypoints"][1]["x_m"] == pytest.approx(12.0, abs=1e-6)


def test_without_an_origin_lat_lon_is_refused_and_the_mission_kept():
    rpcs = rpcs_with_state(math.nan, math.nan)
    rpcs.mission({"name": "local", "waypoints": [{"x_m": 1, "y_m": 0, "z_m": 1, "radius_m": 1}]})
    with pytest.raises(RequestError, match="need a vehicle origin"):
        rpcs.mission({"waypoints": [{"lat_deg": LAT0, "lon_deg": LON0, "z_m": 1, "radius_m": 1}]})
    assert rpcs.mission(None)["name"] == "local"


def test_the_declared_request_schema_takes_lat_lon_and_its_ranges():
    from rovnav.requests import REQUESTS, validate

    schema = REQUESTS[("pilot", "mission")]
    validate(schema, {"waypoints": [{"lat_deg": LAT0, "lon_deg": LON0, "z_m": 1.0, "radius_m": 1.0}]})
    with pytest.raises(RequestError, match="lat_deg"):
        validate(schema, {"waypoints": [{"lat_deg": 91.0, "lon_deg": 0.0, "z_m": 1.0, "radius_m": 1.0}]})
    validate(REQUESTS[("pilot", "pattern")], {"type": "line", "start": {"lat_deg": LAT0, "lon_deg": LON0}})
