"""The bridge takes the vehicle origin from the estimator state when it has one."""

from __future__ import annotations

import math

import pymap3d
import pytest
from mavtest import of_type
from pymavlink.dialects.v20 import ardupilotmega as mav

from rovnav.config import build
from rovnav.messages import EstimatorState
from rovnav_mavlink.bridge import Bridge
from rovnav_mavlink.config import MavlinkConfig
from test_mission import item, upload

CFG = build(MavlinkConfig, {"origin_lat_deg": 10.0, "origin_lon_deg": 20.0, "origin_alt_m": 5.0})
LAT0, LON0 = 44.65, -63.57  # the estimator's


def state(origin: bool) -> EstimatorState:
    lat0, lon0 = (LAT0, LON0) if origin else (math.nan, math.nan)
    return EstimatorState(t=0.0, seq=0, roll_rad=0.0, pitch_rad=0.0, yaw_rad=0.0, x_m=0.0, y_m=0.0,
                          z_m=1.0, origin_lat_deg=lat0, origin_lon_deg=lon0)


def test_without_an_estimator_origin_the_configured_one_is_used(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    bridge.on_state(state(origin=False), 0.0)
    (origin,) = of_type([m for _, m in bridge.tick(0.0)], "GPS_GLOBAL_ORIGIN")
    assert (origin.latitude, origin.longitude, origin.altitude) == (100000000, 200000000, 5000)


def test_the_estimator_origin_wins_for_telemetry_and_missions(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    bridge.tick(0.0)  # the configured origin went out; the estimator's goes out at once
    bridge.on_state(state(origin=True), 0.5)
    out = [m for _, m in bridge.tick(0.5)]
    (origin,) = of_type(out, "GPS_GLOBAL_ORIGIN")
    assert (origin.latitude, origin.longitude) == (446500000, -635700000)
    assert origin.altitude == 5000  # the surface altitude stays the bridge's setting
    (pos,) = of_type(out, "GLOBAL_POSITION_INT")
    assert (pos.lat, pos.lon) == (446500000, -635700000)
    lat, lon, _ = pymap3d.ned2geodetic(30.0, 0.0, 0.0, LAT0, LON0, 5.0)
    home = item(0, LAT0, LON0, 5.0, frame=mav.MAV_FRAME_GLOBAL_INT)
    (ack,) = of_type(upload(bridge, [home, item(1, lat, lon, -2.0)]), "MISSION_ACK")
    assert ack.type == mav.MAV_MISSION_ACCEPTED
    (wp,) = pilot.pilot.mission.as_dict()["waypoints"]
    assert (wp["x_m"], wp["y_m"], wp["z_m"]) == pytest.approx((30.0, 0.0, 2.0), abs=0.02)
