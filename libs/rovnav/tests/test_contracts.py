import math
from dataclasses import dataclass

import pytest

from rovnav import config, messages
from rovnav.config import param
from rovnav.errors import ConfigError, MessageError
from rovnav.keys import VehicleKeys, parse_alive
from rovnav.messages import EstimatorState, NavModuleSample, decode, encode
from rovnav.session import SessionOptions, options_from


def test_keys_follow_the_documented_layout():
    k = VehicleKeys()
    assert k.estimator_state == "rov/videoray/estimator/state"
    assert k.rpc("pilot", "mission") == "rov/videoray/@rpc/pilot/mission"
    assert k.alive("gateway") == "rov/videoray/@alive/gateway"
    assert k.video_jpeg("front") == "rov/videoray/video/front/jpeg"
    assert parse_alive("rov/br2/@alive/pilot") == ("br2", "pilot")
    with pytest.raises(ValueError):
        VehicleKeys("bad/vehicle")


def test_message_round_trip_keeps_extra_fields():
    s = EstimatorState(t=1.5, seq=3, roll_rad=0.1, pitch_rad=-0.2, yaw_rad=7.0, x_m=1, y_m=2, z_m=0.5,
                       extra={"vendor_field": 42})
    back = decode(EstimatorState, encode(s))
    assert back.yaw_rad == 7.0 and back.x_m == 1.0 and back.extra == {"vendor_field": 42}


def test_decode_refuses_malformed_payloads():
    with pytest.raises(MessageError):
        decode(EstimatorState, b"\xc1")
    with pytest.raises(MessageError, match="lacks field 'yaw_rad'"):
        decode(EstimatorState, messages.pack({"t": 0.0, "seq": 0, "roll_rad": 0.0, "pitch_rad": 0.0,
                                              "x_m": 0.0, "y_m": 0.0, "z_m": 0.0}))
    bad = messages.to_dict(EstimatorState(0.0, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    bad["x_m"] = "north"
    with pytest.raises(MessageError, match="x_m"):
        decode(EstimatorState, messages.pack(bad))
    with pytest.raises(MessageError):
        decode(NavModuleSample, messages.pack([1, 2, 3]))




@dataclass
class DemoConfig:
    gain: float = param(0.3, unit="1/rad", min=0.0, max=5.0, help="a gain")
    rate_hz: int = param(100, unit="Hz", min=1, max=905)
    mode: str = param("auto", choices=("auto", "manual"))
    diag: list[float] = param([0.015, 0.015], min=0.0)


def test_config_layers_and_validation(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[demo]\ngain = 1.5\nrate_hz = 200\n")
    cfg = config.load(DemoConfig, file=f, section="demo", env_prefix="DEMO",
                      env={"DEMO_RATE_HZ": "300"}, overrides={"mode": "manual"})
    assert (cfg.gain, cfg.rate_hz, cfg.mode) == (1.5, 300, "manual")
    with pytest.raises(ConfigError, match=r"rate_hz must be in \[1, 905\] Hz"):
        config.load(DemoConfig, overrides={"rate_hz": 1000})
    with pytest.raises(ConfigError, match="finite"):
        config.updated(cfg, {"gain": math.nan})
    with pytest.raises(ConfigError, match="unknown setting"):
        config.updated(cfg, {"gian": 1.0})
    with pytest.raises(ConfigError, match=r"diag\[1\]"):
        config.updated(cfg, {"diag": [0.1, -1.0]})
    assert cfg.gain == 1.5  # untouched by refused updates


def test_session_options_precedence():
    opts = options_from(None, env={"ROVNAV_CONNECT": "tcp/10.0.0.2:7447,tcp/10.0.0.3:7447",
                                   "ROVNAV_VEHICLE": "vr2"})
    assert opts.connect == ["tcp/10.0.0.2:7447", "tcp/10.0.0.3:7447"] and opts.vehicle == "vr2"
    with pytest.raises(ConfigError):
        SessionOptions(mode="bogus").validate()
    with pytest.raises(ConfigError):
        SessionOptions(connect=["localhost"]).validate()
