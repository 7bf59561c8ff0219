"""The pure driver: the manufacturer's example lines, framing, and bad input counted and dropped."""

from __future__ import annotations

import pytest
from rovnav.messages import DvlVelocity, decode, encode
from rovnav_dvl.driver import DvlDriver


def test_the_specs_velocity_report_becomes_a_body_frame_message(spec):
    d = DvlDriver()
    (msg,) = d.feed(spec.velocity, now_s=1638191471.8)
    assert msg.vx_m_s == pytest.approx(-3.713480691658333e-05)
    assert msg.vy_m_s == pytest.approx(5.703703573090024e-05)
    assert msg.vz_m_s == pytest.approx(2.4990416932269e-05)
    assert msg.valid and msg.fom_m_s == pytest.approx(0.00016016385052353144)
    assert msg.altitude_m == pytest.approx(0.4949815273284912)
    # receipt time less the report's own age (transmission - validity: 189.319 ms)
    assert msg.measured_t == pytest.approx(1638191471.8 - 0.189319, abs=1e-6)
    assert msg.t == 1638191471.8
    assert msg.device_time_of_validity_s == pytest.approx(1638191471.563017)
    assert msg.time_of_transmission_s == pytest.approx(1638191471.752336)
    assert msg.beams_valid == [True] * 4
    again = decode(DvlVelocity, encode(msg))  # the published payload is the schema
    assert again.vx_m_s == msg.vx_m_s and again.measured_t == msg.measured_t


def test_reports_split_anywhere_across_reads_are_reassembled(spec):
    d = DvlDriver()
    stream = spec.dead_reckoning + spec.velocity * 3 + spec.response
    got = []
    for i in range(0, len(stream), 7):
        got += d.feed(stream[i:i + 7], now_s=0.0)
    assert len(got) == 3
    assert d.counts["velocity"] == 3 and d.counts["dead_reckoning"] == 1
    assert d.counts["responses"] == 1 and d.counts["bad_lines"] == 0
    assert d.last_dead_reckoning.x_m == pytest.approx(12.43563613697886467)


def test_bad_lines_are_counted_and_dropped_and_good_ones_still_pass(spec):
    d = DvlDriver()
    got = d.feed(b"".join(spec.bad) + spec.velocity, now_s=0.0)
    assert len(got) == 1 and got[0].valid
    assert d.counts["bad_lines"] == len(spec.bad)
    assert got[0].bad_lines == len(spec.bad)


def test_an_overlong_line_is_dropped_without_growing_the_buffer(spec):
    d = DvlDriver()
    for _ in range(20):
        assert d.feed(b"x" * 10000, now_s=0.0) == []
    assert d.counts["bad_lines"] >= 1
    assert len(d._buf) <= 65536
    d.reset()
    assert len(d.feed(spec.velocity, now_s=0.0)) == 1


def test_an_invalid_report_is_published_with_valid_false(spec):
    d = DvlDriver()
    line = spec.velocity.replace(b'"velocity_valid":true', b'"velocity_valid":false')
    (msg,) = d.feed(line, now_s=0.0)
    assert msg.valid is False and d.counts["invalid"] == 1


def test_water_tracking_reports_are_not_bottom_track(spec):
    d = DvlDriver()
    line = spec.velocity.replace(b'"type":"velocity"', b'"type":"velocity_water"')
    assert d.feed(line, now_s=0.0) == [] and d.counts["other_reports"] == 1


def test_device_time_source_takes_the_dvls_time_of_validity(spec):
    (msg,) = DvlDriver("device").feed(spec.velocity, now_s=5.0)  # an unsynced surface clock
    assert msg.measured_t == pytest.approx(1638191471.563017)
    with pytest.raises(ValueError):
        DvlDriver("gps")


def test_a_report_stamped_out_of_order_counts_and_keeps_the_receipt_time(spec):
    d = DvlDriver()
    line = spec.velocity.replace(b'"time_of_transmission":1638191471752336',
                                 b'"time_of_transmission":1638191471000000')
    (msg,) = d.feed(line, now_s=100.0)
    assert msg.measured_t == 100.0 and d.counts["bad_time_stamps"] == 1
