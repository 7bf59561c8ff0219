"""The world drives the real firmware (software in the loop): triplets at the rate with SEQ,
commands acked or refused, reset through the bootloader."""

import pytest

from rovnav.protocol import navmodule as nm
from rovnav.protocol import os4000

from rovnav_sim.config import SimConfig
from rovnav_sim.world import World


def world(**kw) -> World:
    return World(SimConfig(**kw))


def acks(frames):
    return [nm.decode_ack(d) for _, i, d in frames if i == nm.MSG_ACK]


def triplets(frames):
    asm = nm.TripletAssembler()
    out = [asm.feed(i, d, t) for t, i, d in frames]
    return [tr for tr in out if tr is not None], asm


def test_boot_says_hello_then_triplets_at_100_hz_with_seq():
    w = world()
    frames = w.step(2.0)
    assert frames[0][1] == nm.MSG_HELLO
    hello = nm.decode(nm.MSG_HELLO, frames[0][2])
    assert hello["RESET_CAUSE"] == 1 and hello["RATE_HZ_DIV4"] == 25
    trs, asm = triplets(frames[1:])
    assert len(trs) == 200 and asm.triplets_dropped == 0 and asm.frames_orphaned == 0
    assert [tr.seq for tr in trs[:18]] == list(range(16)) + [0, 1]
    times = [t for t, i, _ in frames if i == nm.NAV_AUX]
    assert times[1] - times[0] == pytest.approx(0.01, abs=1e-9)
    sample = nm.scale_triplet(trs[-1], nm.Scaling())
    assert sample["accel_body_m_s2"][2] == pytest.approx(-9.81, abs=0.05)
    assert sample["compass_valid"] and trs[-1].imu_new_data
    assert sum(tr.compass_fresh for tr in trs) == pytest.approx(20, abs=1)  # 10 Hz compass


def test_config_sampling_accepted_and_out_of_range_refused_never_clamped():
    w = world()
    w.step(0.1)
    w.can_receive(*nm.encode_config_sampling(7, 250))
    (ack,) = acks(w.take_frames())
    assert ack.accepted and ack.token == 7 and ack.value == 250 and ack.command == "config_sampling"
    trs, _ = triplets(w.step(1.0))
    assert len(trs) == pytest.approx(250, abs=1)
    for bad in (0, 906, 5000):
        w.can_receive(*nm.encode_config_sampling(8, bad))
        (ack,) = acks(w.take_frames())
        assert ack.result == "out_of_range" and ack.value == 250
    assert w.navmodule.rate_hz == 250


def test_reset_needs_the_magic_then_reboots_to_defaults():
    w = world()
    w.step(0.5)
    w.can_receive(*nm.encode_config_sampling(1, 50))
    w.can_receive(nm.MSG_RESET, nm.encode(nm.MSG_RESET, {"TOKEN": 3, "MAGIC": 0x5A}))
    frames = w.take_frames()
    assert [a.result for a in acks(frames)] == ["accepted", "bad_magic"]
    assert w.navmodule.rate_hz == 50
    w.step(0.3)
    w.can_receive(*nm.encode_reset(4))
    frames = w.take_frames()
    assert acks(frames)[0].result == "accepted" and acks(frames)[0].token == 4
    # the watchdog reset lands in the bootloader: READY, no triplets, for 3 s
    assert [i for _, i, _ in frames] == [nm.MSG_ACK, 0x7E1] and frames[1][2][0] == 1
    assert w.navmodule.mode == "bootloader"
    frames = w.step(2.9)
    assert {i for _, i, _ in frames} == {0x7E1} and w.navmodule.mode == "bootloader"
    frames = w.step(0.2)
    hello_at = [k for k, (_, i, _) in enumerate(frames) if i == nm.MSG_HELLO]
    assert len(hello_at) == 1
    hello_t, _, hello = frames[hello_at[0]]
    assert nm.decode(nm.MSG_HELLO, hello)["RESET_CAUSE"] == 8
    assert hello_t == pytest.approx(0.8 + 3.0, abs=0.03)
    trs, _ = triplets(frames[hello_at[0] + 1:] + w.step(0.1))
    assert trs[0].seq == 0  # the application starts afresh, with its defaults: 100 Hz
    assert trs[1].t - trs[0].t == pytest.approx(0.01, abs=1e-6)
    assert w.navmodule.rate_hz == 100


def test_bad_length_and_foreign_frames():
    w = world()
    w.step(0.05)
    w.can_receive(nm.MSG_CONFIG_SAMPLING, b"\x09\x01")
    (ack,) = acks(w.take_frames())
    assert ack.result == "bad_length" and ack.token == 9
    w.can_receive(0x7FF, b"\xff" * 8)  # not a command: ignored silently
    w.can_receive(nm.NAV_ACCEL, b"\x00" * 6)
    assert w.take_frames() == []


def test_config_imu_range_and_refusals():
    w = world()
    w.step(0.05)
    w.can_receive(*nm.encode_config_imu(1, 2, filter_taps_log2=2, bias_null=True, smpl_prd=1))
    (ack,) = acks(w.take_frames())
    assert ack.accepted and ack.value == 75
    trs, _ = triplets(w.step(0.1))
    assert trs[-1].gyro_range_code == 2 and w.imu.gyro_range_code == 2 and w.imu.filter_taps_log2 == 2
    assert max(abs(b) for b in w.imu.gyro_bias_rad_s()) < 1e-4  # nulled; only the wander left
    for args in ((3, 0, False, 1), (0, 5, False, 1), (0, 0, False, 0)):
        w.can_receive(*nm.encode_config_imu(2, *args))
        (ack,) = acks(w.take_frames())
        assert ack.result == "out_of_range" and ack.value == 75
    assert w.imu.gyro_range_code == 2


def test_config_compass_forwards_text_commands_and_the_compass_obeys_rate():
    w = world()
    w.step(0.05)
    w.can_receive(*nm.encode_config_compass(1, 3, 20))
    w.can_receive(*nm.encode_config_compass(2, 4, -35))
    w.can_receive(*nm.encode_config_compass(3, 3, 41))
    w.can_receive(*nm.encode_config_compass(4, 9, 0))
    assert [a.result for a in acks(w.take_frames())] == \
        ["accepted", "accepted", "out_of_range", "unknown_action"]
    assert w.compass.rate_hz == 20 and w.compass.declination_tenths == -35
    trs, _ = triplets(w.step(2.0))
    assert sum(tr.compass_fresh for tr in trs) == pytest.approx(40, abs=1)


def test_compass_garbage_is_counted_and_validity_lapses():
    w = world()
    w.step(1.0)
    w.navmodule.on_compass_bytes(b"$C10.0T20.0*00\r\n\xff\xfe garbage\r\n")
    assert w.navmodule.compass_bad_sentences >= 1
    good = os4000.format_sentence(os4000.Sentence(1234, temperature_tenths=215))
    w.navmodule.on_compass_bytes(good)
    w.navmodule.tick()
    trs, _ = triplets(w.take_frames())
    assert trs[0].heading_tenths == 1234 and trs[0].compass_fresh and trs[0].temperature_tenths == 215
    w.compass.rate_hz = 1.0  # now only one sentence a second: validity lapses between them
    w.compass._next_t = w.t + 1.0  # noqa: SLF001
    trs, _ = triplets(w.step(0.9))
    assert not trs[-1].compass_valid


def test_truth_and_icb_thrusters():
    from rovnav.protocol import rovcom
    w = world(tether_enabled=False)
    # full surge as the thesis writes it in direction-bit terms (u_starboard = +1, u_port = -1)
    reply = w.icb_exchange(rovcom.encode_command(rovcom.Command(port=-1.0, starboard=1.0)))
    assert rovcom.decode_reply(reply).depth_raw == rovcom.DEPTH_RAW_SURFACE
    w.step(20.0)
    truth = w.truth()
    assert truth["u_m_s"] == pytest.approx(1.29, abs=0.01)
    assert truth["thrusters"] == {"port": 1.0, "starboard": 1.0, "vertical": 0.0}
    from rovnav.messages import SimTruth, decode, encode
    assert decode(SimTruth, encode(truth)).x_m == truth["x_m"]


def test_deterministic_for_a_seed():
    a, b, c = world(seed=5), world(seed=5), world(seed=6)
    fa, fb, fc = a.step(1.0), b.step(1.0), c.step(1.0)
    assert fa == fb and fa != fc


def test_two_minutes_of_lockstep_give_every_frame():
    # how much faster than real time this runs is a figure of `make bench` (rovnav_lab.cpu_bench)
    w = world()
    n = 0
    while w.t < 120.0 - 1e-6:
        n += len(w.step(0.05))
    assert n == 3 * 12000 + 1
    assert w.t == pytest.approx(120.0)


def test_rate_from_config_and_out_of_range_refused():
    w = world(navmodule_rate_hz=50)
    frames = w.step(2.0)
    assert frames[0][1] == nm.MSG_HELLO
    trs, asm = triplets(frames[1:])
    assert len(trs) == pytest.approx(100, abs=1) and asm.triplets_dropped == 0
    assert nm.scale_triplet(trs[-1], nm.Scaling())["accel_body_m_s2"][2] == pytest.approx(-9.81, abs=0.1)
    w.can_receive(*nm.encode_config_sampling(1, 906))
    (ack,) = acks(w.take_frames())
    assert ack.result == "out_of_range" and ack.value == 50
    # what the firmware answers is the DBC's MSG_ACK, byte for byte
    w.can_receive(*nm.encode_config_sampling(2, 200))
    assert [(i, d) for _, i, d in w.take_frames()] == [
        nm.encode_ack(2, nm.MSG_CONFIG_SAMPLING, "accepted", 200)]
