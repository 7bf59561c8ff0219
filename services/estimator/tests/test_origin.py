"""The vehicle origin on the estimator: config, and lat/lon on every published state."""

from __future__ import annotations

import math
import time

import pymap3d
import pytest
from rovnav.config import load
from rovnav.errors import ConfigError
from rovnav.keys import VehicleKeys
from rovnav.messages import EstimatorState, decode, encode
from rovnav.service import ServiceShell
from rovnav.session import SessionOptions
from rovnav.testing import wait_for

from rovnav_estimator import Estimator, EstimatorParams
from rovnav_estimator.origin import with_geodetic
from rovnav_estimator.service import wire

KEYS = VehicleKeys("videoray")


def test_origin_is_optional_set_together_and_in_range(tmp_path):
    assert EstimatorParams().origin() is None
    cfg = tmp_path / "rovnav.toml"
    cfg.write_text("[estimator]\norigin_lat_deg = 44.65\norigin_lon_deg = -63.57\n")
    p = load(EstimatorParams, file=cfg, section="estimator")
    assert (p.origin().lat_deg, p.origin().lon_deg) == (44.65, -63.57)
    env = {"ROVNAV_ESTIMATOR_ORIGIN_LAT_DEG": "nan", "ROVNAV_ESTIMATOR_ORIGIN_LON_DEG": "nan"}
    assert load(EstimatorParams, file=cfg, section="estimator", env_prefix="ROVNAV_ESTIMATOR",
                env=env).origin() is None  # NaN unsets
    with pytest.raises(ConfigError, match="set together"):
        load(EstimatorParams, overrides={"origin_lat_deg": "44.65"})
    with pytest.raises(ConfigError, match=r"origin_lon_deg must be in \[-180.0, 180.0\]"):
        load(EstimatorParams, overrides={"origin_lat_deg": 1.0, "origin_lon_deg": 200.0})
    with pytest.raises(ConfigError, match="must be finite"):
        load(EstimatorParams, overrides={"surge_speed_m_s": "nan"})  # only origins may be unset


def test_state_position_is_pymap3d_of_the_local_one():
    state = EstimatorState(t=0.0, seq=0, roll_rad=0, pitch_rad=0, yaw_rad=0, x_m=100.0, y_m=-50.0, z_m=3.0)
    assert math.isnan(state.lat_deg) and math.isnan(state.origin_lat_deg)
    assert with_geodetic(state, None) is state
    origin = load(EstimatorParams, overrides={"origin_lat_deg": 44.65, "origin_lon_deg": -63.57}).origin()
    out = with_geodetic(state, origin)
    lat, lon, _ = pymap3d.ned2geodetic(100.0, -50.0, 3.0, 44.65, -63.57, 0.0)
    assert (out.lat_deg, out.lon_deg) == pytest.approx((lat, lon), abs=1e-9)
    assert (out.origin_lat_deg, out.origin_lon_deg) == (44.65, -63.57)
    assert out.lat_deg > 44.65 and out.lon_deg < -63.57  # north and west of the origin


def test_published_states_carry_the_origin_set_at_run_time(session_factory, zenoh_router, rest_samples):
    shell = ServiceShell("estimator", SessionOptions(connect=[zenoh_router]), session=session_factory())
    # the synthetic samples start at t = 0, not at the wall clock: no clock gate here
    service = wire(shell, Estimator(EstimatorParams(align_window_s=0.1)), max_clock_offset_s=None)
    client = session_factory()
    states: list[EstimatorState] = []
    sub = client.declare_subscriber(KEYS.estimator_state,
                                    lambda s: states.append(decode(EstimatorState, s.payload.to_bytes())))
    time.sleep(0.3)
    pub = client.declare_publisher(KEYS.navmodule)
    samples = rest_samples(40)
    try:
        for s in samples[:20]:
            pub.put(encode(s))
        assert wait_for(lambda: len(states) >= 20)
        assert math.isnan(states[-1].lat_deg) and math.isnan(states[-1].lon_deg)
        reply = service.handle_params({"origin_lat_deg": 44.65, "origin_lon_deg": -63.57})
        assert reply["params"]["origin_lat_deg"] == 44.65
        for s in samples[20:]:
            pub.put(encode(s))
        assert wait_for(lambda: len(states) >= 40)
        last = states[-1]
        assert last.origin_lat_deg == 44.65 and last.lat_deg == pytest.approx(44.65, abs=1e-4)
    finally:
        pub.undeclare()
        sub.undeclare()
        client.close()
        shell.close()
