"""The pure USBL driver: the API's acoustic position, frames, time of validity, bad replies."""

from __future__ import annotations

import json
import math

import pytest
from rovnav.messages import UsblFix, decode, encode
from rovnav_usbl.driver import UsblDriver, UsblDriverConfig

# The acoustic position with the fields the API's swagger names (x, y, z, std, temp) and the
# newer release's position_valid and per-receiver lists.
REPLY = {"position_valid": True, "receiver_distance": [21.5, 21.9, 22.1, 21.7],
         "receiver_nsd": [-90.1, -91.0, -89.5, -90.7], "receiver_rssi": [-40.2, -41.1, -39.9, -40.8],
         "receiver_valid": [True, True, True, True], "std": 1.3, "temp": 11.5,
         "x": 12.25, "y": -3.5, "z": 8.0}


def body(**changes) -> bytes:
    return json.dumps({**REPLY, **changes}).encode()


def test_a_reply_becomes_a_t_frame_fix_with_its_estimated_time_of_validity():
    d = UsblDriver(UsblDriverConfig(latency_s=0.5, poll_hz=4.0))
    fix = d.on_reply(200, body(), now_s=100.0)
    assert (fix.x_m, fix.y_m, fix.z_m, fix.sigma_m, fix.valid) == (12.25, -3.5, 8.0, 1.3, True)
    assert fix.t == 100.0 and fix.measured_t == pytest.approx(100.0 - 0.5 - 0.125)
    assert fix.temperature_c == 11.5
    again = decode(UsblFix, encode(fix))
    assert again.x_m == fix.x_m and again.measured_t == fix.measured_t


@pytest.mark.parametrize("heading_deg, acoustic, t_frame", [
    (0.0, (10.0, 0.0), (105.0, 50.0)),      # forward mark north: acoustic x is north
    (90.0, (10.0, 0.0), (95.0, 60.0)),      # forward mark east: acoustic x is east
    (90.0, (0.0, 10.0), (85.0, 50.0)),      # ...and its right is south
    (180.0, (3.0, 4.0), (92.0, 46.0)),
])
def test_the_acoustic_frame_is_rotated_and_offset_into_t(heading_deg, acoustic, t_frame):
    d = UsblDriver(UsblDriverConfig(origin_x_m=95.0, origin_y_m=50.0, heading_deg=heading_deg))
    fix = d.on_reply(200, body(x=acoustic[0], y=acoustic[1]), now_s=0.0)
    assert (fix.x_m, fix.y_m) == pytest.approx(t_frame, abs=1e-9)


def test_the_same_fix_again_is_a_repeat_not_a_new_fix():
    d = UsblDriver()
    assert d.on_reply(200, body(), 1.0) is not None
    assert d.on_reply(200, body(), 1.25) is None
    assert d.on_reply(200, body(x=12.5), 1.5) is not None
    assert (d.counts["fixes"], d.counts["repeats"], d.counts["polls"]) == (2, 1, 3)


def test_an_invalid_position_is_published_with_valid_false():
    d = UsblDriver()
    fix = d.on_reply(200, body(position_valid=False), 1.0)
    assert fix.valid is False and d.counts["invalid"] == 1


@pytest.mark.parametrize("status, raw", [
    (500, b""), (0, b""), (404, b"not found"),
    (200, b"<html>oops</html>"), (200, b'{"x": 1.0, "y": 2.0'), (200, b"[]"),
    (200, body(x=float("nan"))), (200, body(std=-1.0)), (200, body(z="deep")),
    (200, json.dumps({k: v for k, v in REPLY.items() if k != "std"}).encode()),
])
def test_errors_and_bad_replies_are_counted_and_dropped(status, raw):
    d = UsblDriver()
    assert d.on_reply(status, raw, 1.0) is None
    assert d.counts["http_errors"] + d.counts["bad_replies"] == 1
    fix = d.on_reply(200, body(), 2.0)  # and the next good one still passes
    assert fix is not None and fix.http_errors + fix.bad_replies == 1


@pytest.mark.parametrize("kw", [{"latency_s": -1.0}, {"poll_hz": 0.0}, {"heading_deg": math.inf}])
def test_bad_settings_are_refused(kw):
    with pytest.raises(ValueError):
        UsblDriver(UsblDriverConfig(**kw))
