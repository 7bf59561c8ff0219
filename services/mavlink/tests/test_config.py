"""Configuration, command line and the geodetic origin: bad values stop start-up with a reason."""

from __future__ import annotations

import math

import pymap3d
import pytest

from rovnav.config import build
from rovnav.errors import ConfigError
from rovnav_mavlink.config import MavlinkConfig, parse_endpoints
from rovnav_mavlink.geodetic import Origin
from rovnav_mavlink.main import build_parser, config_from, main


def test_defaults_send_where_qgc_listens():
    cfg = build(MavlinkConfig, {})
    assert parse_endpoints(cfg.endpoints) == ("udpout:127.0.0.1:14550",)
    assert (cfg.fs_gcs_timeout_s, cfg.fs_gcs_action) == (5.0, "hold")


def test_flags_set_origin_endpoints_and_key():
    args = build_parser().parse_args(["--origin", "47.5, 8.25,406", "--endpoints",
                                      "udpin:0.0.0.0:14550,tcpin:127.0.0.1:5760",
                                      "--set", "fs_gcs_action=idle"])
    cfg = config_from(args)
    assert (cfg.origin_lat_deg, cfg.origin_lon_deg, cfg.origin_alt_m) == (47.5, 8.25, 406.0)
    assert parse_endpoints(cfg.endpoints) == ("udpin:0.0.0.0:14550", "tcpin:127.0.0.1:5760")
    assert cfg.fs_gcs_action == "idle"


@pytest.mark.parametrize("argv", [
    ["--origin", "91,0"], ["--origin", "1"], ["--origin", "nan,0"], ["--endpoints", "serial:/dev/x"],
    ["--endpoints", "udpout:14550"], ["--endpoints", " , "], ["--set", "fs_gcs_action=land"],
    ["--set", "fs_gcs_timeout_s=-1"], ["--signing-key-file", "/nonexistent/key"],
])
def test_bad_settings_exit_2_before_any_link(argv, capsys):
    assert main([*argv, "--connect", "tcp/127.0.0.1:1"]) == 2


def test_origin_refuses_impossible_coordinates():
    for lat, lon in ((90.5, 0.0), (0.0, 181.0), (math.nan, 0.0), (0.0, math.inf)):
        with pytest.raises(ValueError):
            Origin(lat, lon)
    with pytest.raises(ConfigError):
        build(MavlinkConfig, {"origin_alt_m": math.nan})


def test_local_and_geodetic_round_trip_on_the_ellipsoid():
    origin = Origin(-33.8568, 151.2153, 0.0)  # Sydney: southern and eastern hemisphere signs
    lat, lon = origin.to_geodetic(250.0, -120.0, 10.0)
    assert lat > origin.lat_deg and lon < origin.lon_deg
    assert origin.to_local(lat, lon, 10.0) == pytest.approx((250.0, -120.0), abs=1e-6)
    # against pymap3d's own great-circle figures: 1 km east is about 1 km on the ground
    _, east_lon = origin.to_geodetic(0.0, 1000.0, 0.0)
    n, e, _ = pymap3d.geodetic2ned(origin.lat_deg, east_lon, 0.0, origin.lat_deg, origin.lon_deg, 0.0)
    assert e == pytest.approx(1000.0, abs=0.1) and abs(n) < 0.2
