"""navmodule RPC request validation: every bad request is refused before anything is sent."""

from __future__ import annotations

import pytest

from rovnav.errors import RequestError
from rovnav.protocol import navmodule as nm

from rovnav_gateway.navmodule_requests import command_frame


def test_each_command_encodes():
    f = command_frame({"command": "reset"}, 300)
    assert (f.frame_id, f.token) == (nm.MSG_RESET, 300 & 0xFF)
    assert nm.decode(nm.MSG_RESET, f.data) == {"TOKEN": 44, "MAGIC": nm.RESET_MAGIC}
    f = command_frame({"command": "config_sampling", "rate_hz": 905}, 1)
    assert nm.decode(f.frame_id, f.data)["RATE_HZ"] == 905
    f = command_frame({"command": "config_imu", "gyro_range_deg_s": 75, "filter_taps_log2": 4,
                       "bias_null": True, "smpl_prd": 10}, 2)
    sig = nm.decode(f.frame_id, f.data)
    assert (sig["GYRO_RANGE"], sig["FILTER_TAPS_LOG2"], sig["BIAS_NULL"], sig["SMPL_PRD"]) == (2, 4, 1, 10)
    f = command_frame({"command": "config_compass", "action": "set_declination", "arg": -35}, 3)
    sig = nm.decode(f.frame_id, f.data)
    assert (sig["ACTION"], sig["ARG"]) == (4, -35)
    f = command_frame({"command": "config_compass", "action": "cal_start"}, 3)
    assert nm.decode(f.frame_id, f.data)["ACTION"] == 1


@pytest.mark.parametrize("request_", [
    None, {}, {"command": "explode"}, {"command": 3},
    {"command": "config_sampling"}, {"command": "config_sampling", "rate_hz": 0},
    {"command": "config_sampling", "rate_hz": 906}, {"command": "config_sampling", "rate_hz": 10.5},
    {"command": "config_sampling", "rate_hz": "100"}, {"command": "config_sampling", "rate_hz": True},
    {"command": "config_imu"}, {"command": "config_imu", "gyro_range_deg_s": 200},
    {"command": "config_imu", "gyro_range_deg_s": 300, "filter_taps_log2": 5},
    {"command": "config_imu", "gyro_range_deg_s": 300, "smpl_prd": 0},
    {"command": "config_imu", "gyro_range_deg_s": 300, "bias_null": 1},
    {"command": "config_compass", "action": "dance"},
    {"command": "config_compass", "action": "set_rate"},
    {"command": "config_compass", "action": "set_rate", "arg": 41},
    {"command": "config_compass", "action": "set_declination", "arg": 1801},
])
def test_bad_requests_are_refused(request_):
    with pytest.raises(RequestError):
        command_frame(request_, 0)
