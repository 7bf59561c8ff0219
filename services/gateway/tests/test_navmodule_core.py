"""NavModuleDecoder: triplet assembly, counters, scaling against hand-computed thesis numbers."""

from __future__ import annotations

import math

import pytest

from rovnav.messages import NavModuleAck, NavModuleSample
from rovnav.protocol import navmodule as nm

from rovnav_gateway.navmodule_core import NavModuleDecoder

PERIOD_S = 1 / 200


def raw(seq: int, **kw) -> nm.RawTriplet:
    base = dict(seq=seq, accel_counts=[100, -200, 2162], gyro_counts=[100, -50, 25], imu_new_data=True,
                imu_alarm=False, heading_tenths=1234, temperature_tenths=-52, pressure_adc=200,
                compass_fresh=True, compass_valid=True, gyro_range_code=0)
    base.update(kw)
    return nm.RawTriplet(**base)


def feed_all(dec: NavModuleDecoder, frames, t0: float = 0.0):
    return [out for fid, data in frames if (out := dec.feed(fid, data, t0)) is not None]


def test_one_triplet_scaled_like_the_thesis():
    dec = NavModuleDecoder()
    out = feed_all(dec, nm.encode_triplet(raw(3)))
    assert len(out) == 1
    s = out[0]
    assert isinstance(s, NavModuleSample)
    g = 9.80665
    # 0.4625 mg/LSB; S -> BODY is a half turn about y: x_b = -x_s, y_b = y_s, z_b = -z_s
    assert s.accel_body_m_s2 == pytest.approx([-100 * 0.4625e-3 * g, -200 * 0.4625e-3 * g,
                                               -2162 * 0.4625e-3 * g], rel=1e-9)
    assert s.accel_body_m_s2[2] == pytest.approx(-9.8059, abs=1e-4)  # about -1 g at rest, level
    # 0.07326 deg/s/LSB at +-300 deg/s
    assert s.gyro_body_rad_s == pytest.approx([math.radians(-7.326), math.radians(-3.663),
                                               math.radians(-1.8315)], rel=1e-9)
    # the pressure chain of thesis 5.1.6: ADC*2.56*100*6894/(1023*50*0.05) Pa, 0.1 psi/count
    assert s.pressure_pa == pytest.approx(200 * 2.56 * 100 * 6894 / (1023 * 50 * 0.05), rel=1e-12)
    assert s.pressure_pa == pytest.approx(200 * 690.0739, rel=1e-6)
    assert "depth_m" not in s.extra  # depth is the estimator's (eq. 5.3 with its surface_pa)
    assert s.heading_deg == pytest.approx(123.4)
    assert s.temperature_c == pytest.approx(-5.2)
    assert (s.module_seq, s.gyro_range_deg_s, s.pressure_adc) == (3, 300, 200)
    assert s.accel_counts == [100, -200, 2162] and s.gyro_counts == [100, -50, 25]
    assert s.imu_new_data and not s.imu_alarm and s.compass_fresh and s.compass_valid
    assert (s.triplets_dropped, s.frames_corrupt, s.frames_orphaned) == (0, 0, 0)


def test_gyro_range_75():
    dec = NavModuleDecoder()
    (s,) = feed_all(dec, nm.encode_triplet(raw(0, gyro_range_code=2, pressure_adc=146)))
    assert s.gyro_range_deg_s == 75
    assert s.gyro_body_rad_s[0] == pytest.approx(-math.radians(100 * 0.01832), rel=1e-9)
    assert s.pressure_adc == 146 and s.pressure_pa == pytest.approx(146 * 690.0739, rel=1e-6)


def test_reordered_frames_within_a_triplet_still_assemble():
    dec = NavModuleDecoder()
    a, g, x = nm.encode_triplet(raw(5))
    out = feed_all(dec, [x, a, g])
    assert len(out) == 1 and out[0].module_seq == 5
    assert dec.counters()["frames_orphaned"] == 0


def test_lost_triplet_counts_as_dropped():
    dec = NavModuleDecoder()
    out = []
    for seq in (0, 1, 3, 4):  # seq 2 lost on the bus
        out += [o for fid, d in nm.encode_triplet(raw(seq)) if (o := dec.feed(fid, d, seq * PERIOD_S))]
    assert [s.module_seq for s in out] == [0, 1, 3, 4]
    assert out[-1].triplets_dropped == 1


def test_lost_frame_orphans_the_rest_of_its_triplet():
    dec = NavModuleDecoder()
    f1 = nm.encode_triplet(raw(1))
    f2 = nm.encode_triplet(raw(2))
    out = feed_all(dec, f1[:2] + f2)  # NAV_AUX of seq 1 lost
    assert [s.module_seq for s in out] == [2]
    assert out[0].frames_orphaned == 2
    assert out[0].triplets_dropped == 0  # the first completed one sets the reference


def test_wrong_length_and_unknown_ids_are_counted_not_raised():
    dec = NavModuleDecoder()
    a, g, x = nm.encode_triplet(raw(7))
    assert dec.feed(nm.NAV_ACCEL, a[1][:5], 0.0) is None  # 5 bytes instead of 6
    assert dec.feed(nm.NAV_GYRO, g[1] + b"\x00", 0.0) is None  # 7 bytes
    assert dec.feed(0x7FF, b"\x01\x02", 0.0) is None
    assert dec.feed(nm.MSG_ACK, b"\x00\x01", 0.0) is None  # short ack
    assert dec.feed(nm.MSG_HELLO, b"", 0.0) is None
    c = dec.counters()
    assert c["frames_corrupt"] == 4 and c["frames_unknown"] == 1
    out = feed_all(dec, [a, g, x])
    assert len(out) == 1 and out[0].frames_corrupt == 4


def test_garbage_bytes_never_raise():
    import random

    rng = random.Random(1)
    dec = NavModuleDecoder()
    for _ in range(2000):
        fid = rng.choice([*nm.TRIPLET_IDS, nm.MSG_ACK, nm.MSG_HELLO, 0x000, 0x555])
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(9)))
        out = dec.feed(fid, data, 0.0)
        assert out is None or isinstance(out, (NavModuleSample, NavModuleAck))


def test_ack_and_hello_frames():
    dec = NavModuleDecoder()
    fid, data = nm.encode_ack(42, nm.MSG_CONFIG_SAMPLING, "accepted", 200)
    ack = dec.feed(fid, data, 1.5)
    assert isinstance(ack, NavModuleAck)
    assert (ack.command, ack.token, ack.accepted, ack.result, ack.value, ack.t) == \
        ("config_sampling", 42, True, "accepted", 200, 1.5)
    fid, data = nm.encode_ack(7, nm.MSG_CONFIG_IMU, "out_of_range", 0)
    ack = dec.feed(fid, data, 2.0)
    assert not ack.accepted and ack.result == "out_of_range" and ack.command == "config_imu"
    hello = dec.feed(nm.MSG_HELLO, nm.encode(nm.MSG_HELLO, {"FW_MAJOR": 1, "FW_MINOR": 2, "RESET_CAUSE": 8,
                                                            "RATE_HZ_DIV4": 50}), 3.0)
    assert (hello.command, hello.value, hello.reset_cause) == ("hello", 200, 8)
    assert dec.counters()["acks"] == 2 and dec.counters()["hellos"] == 1
