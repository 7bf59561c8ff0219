"""Wire codecs checked against the thesis's own numbers."""

import math

import numpy as np
import pytest

from rovnav.errors import ProtocolError
from rovnav.protocol import adis16354, navmodule, os4000, pressure, rovcom
from rovnav.protocol.frames import r_body_from_sensor, rotation_zyx, unwrap_to, wrap_pi


# --- pressure chain (thesis 5.1.6, 5.4) ---------------------------------------------------

def test_pressure_resolution_is_a_tenth_of_a_psi_and_range_58_5_m():
    assert pressure.PA_PER_COUNT == pytest.approx(0.1 * 6894, rel=2e-3)
    assert pressure.PA_PER_COUNT / pressure.SEAWATER_GAMMA_N_M3 == pytest.approx(0.0686, abs=2e-4)
    assert pressure.MAX_DEPTH_M == pytest.approx(58.5, abs=0.05)


def test_equation_5_3_matches_its_expanded_form():
    adc, patm = 620, 101500.0
    expanded = adc * 2.56 * 100 * 6894 / (1023 * 50 * 0.050 * 10050) - patm / 10050
    assert pressure.depth_m(adc, patm) == pytest.approx(expanded, rel=1e-12)


@pytest.mark.parametrize("depth", [0.20, 0.50, 0.70, 0.90])
def test_thesis_depth_table_within_one_count(depth):
    patm = 101325.0
    adc = pressure.pa_to_adc(patm + depth * pressure.SEAWATER_GAMMA_N_M3)
    # one count is 6.87 cm; the surface reading is quantized too
    surface = pressure.adc_to_pa(pressure.pa_to_adc(patm))
    assert abs(pressure.depth_m(adc, surface) - depth) <= 0.0687 + 1e-9


def test_adc_saturates_at_999_counts():
    assert pressure.pa_to_adc(10e6) == 999
    assert pressure.pa_to_adc(-5.0) == 0


# --- ADIS16354 ----------------------------------------------------------------------------

def test_adis_word_sign_extension_and_flags():
    assert adis16354.decode_word(0x8000 | 0x1FFF) == (8191, True, False)
    assert adis16354.decode_word(0x8000 | 0x2000) == (-8192, True, False)
    assert adis16354.decode_word(0x4000 | 0x3FFF) == (-1, False, True)
    for v in (-8192, -1, 0, 1, 1234, 8191):
        assert adis16354.decode_word(adis16354.encode_word(v, True, True)) == (v, True, True)
    with pytest.raises(ProtocolError):
        adis16354.decode_word(0x10000)


def test_adis_scales_from_thesis():
    assert adis16354.ACCEL_M_S2_PER_LSB == pytest.approx(0.4625e-3 * 9.80665)
    assert adis16354.gyro_scale_rad_s(0) == pytest.approx(math.radians(0.07326))
    assert adis16354.gyro_scale_rad_s(1) == pytest.approx(math.radians(0.03663))
    assert adis16354.gyro_scale_rad_s(2) == pytest.approx(math.radians(0.01832))
    with pytest.raises(ProtocolError):
        adis16354.gyro_scale_rad_s(3)
    # 1 g is about 2162 counts; the 1.7 g range saturates
    assert adis16354.accel_counts(9.80665) == 2162
    assert adis16354.accel_counts(100.0) == round(1700 / 0.4625)
    assert adis16354.accel_counts(-100.0) == -round(1700 / 0.4625)
    # words and gyro counts saturate at the 14-bit range; an unknown range code is refused
    assert adis16354.decode_word(adis16354.encode_word(9000))[0] == 8191
    assert adis16354.decode_word(adis16354.encode_word(-9000))[0] == -8192
    assert adis16354.gyro_counts(math.radians(0.07326) * 100.4, 0) == 100
    assert adis16354.gyro_counts(-1e3, 0) == -8192 and adis16354.gyro_counts(1e3, 2) == 8191
    with pytest.raises(ProtocolError):
        adis16354.gyro_counts(0.1, 3)


def test_sensor_to_body_flips_x_and_z():
    R = r_body_from_sensor()
    assert (R @ [1, 2, 3]).tolist() == [-1, 2, -3]


def test_rotation_zyx_is_orthonormal_and_yaw_points_north_to_east():
    R = rotation_zyx(0.1, -0.2, 0.3)
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert (rotation_zyx(0, 0, math.pi / 2) @ [1, 0, 0]) == pytest.approx([0, 1, 0], abs=1e-12)
    assert wrap_pi(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert unwrap_to(math.radians(1), math.radians(359)) == pytest.approx(math.radians(361))


# --- navigation-module frames -------------------------------------------------------------

def _triplet(seq=0, **kw):
    base = dict(seq=seq, accel_counts=[10, -20, 2162], gyro_counts=[1, -2, 3], imu_new_data=True,
                imu_alarm=False, heading_tenths=1063, temperature_tenths=-55, pressure_adc=147,
                compass_fresh=True, compass_valid=True, gyro_range_code=1)
    base.update(kw)
    return navmodule.RawTriplet(**base)


def test_triplet_frames_are_6_bytes_so_905_samples_fit_250_kbit():
    frames = navmodule.encode_triplet(_triplet())
    assert [fid for fid, _ in frames] == [0x101, 0x102, 0x103]
    assert all(len(d) == 6 for _, d in frames)
    bits_per_frame = 44 + 6 * 8
    assert bits_per_frame == 92 and int(250_000 / (3 * bits_per_frame)) == 905


def test_triplet_round_trip_and_scaling():
    tr = _triplet(seq=7)
    asm = navmodule.TripletAssembler()
    out = [asm.feed(fid, d, 0.0) for fid, d in navmodule.encode_triplet(tr)]
    got = out[-1]
    assert got.seq == 7 and got.accel_counts == tr.accel_counts and got.gyro_counts == tr.gyro_counts
    assert got.heading_tenths == 1063 and got.temperature_tenths == -55
    si = navmodule.scale_triplet(got, navmodule.Scaling())
    # S z axis points up: +1 g in counts becomes -9.81 m/s^2 along BODY z (specific force)
    assert si["accel_body_m_s2"][2] == pytest.approx(-2162 * adis16354.ACCEL_M_S2_PER_LSB)
    assert si["accel_body_m_s2"][0] == pytest.approx(-10 * adis16354.ACCEL_M_S2_PER_LSB)
    assert si["gyro_body_rad_s"][1] == pytest.approx(-2 * math.radians(0.03663))
    assert si["gyro_range_deg_s"] == 150 and si["heading_deg"] == pytest.approx(106.3)
    assert si["pressure_adc"] == 147 and si["pressure_pa"] == pytest.approx(pressure.adc_to_pa(147))
    assert "depth_m" not in si  # depth needs the surface pressure: the estimator's


def test_assembler_counts_loss_orphans_and_corruption():
    asm = navmodule.TripletAssembler()
    period = 0.01
    done = 0
    for k in range(40):
        frames = navmodule.encode_triplet(_triplet(seq=k % 16))
        if k in (5, 6):
            continue  # two whole samples lost
        if k == 10:
            frames = frames[:2]  # aux frame lost: two orphans, one sample lost
        if k == 12:
            frames = [(0x101, frames[0][1][:5])] + frames[1:]  # wrong length
        for fid, d in frames:
            if asm.feed(fid, d, k * period):
                done += 1
    assert done == 40 - 2 - 1 - 1
    assert asm.triplets_dropped == 4
    assert asm.frames_orphaned == 2 + 2
    assert asm.frames_corrupt == 1


def test_bursty_arrival_times_are_not_counted_as_losses():
    # after a host stall frames arrive in a burst with equal stamps, then a long pause
    asm = navmodule.TripletAssembler()
    t = 0.0
    for k in range(400):
        t += 0.0 if k % 50 < 45 else 0.2
        for fid, d in navmodule.encode_triplet(_triplet(seq=k % 16)):
            asm.feed(fid, d, t)
    assert asm.completed == 400 and asm.triplets_dropped == 0


def test_commands_and_ack_round_trip():
    fid, data = navmodule.encode_reset(7)
    assert fid == 0x10 and navmodule.decode(fid, data) == {"TOKEN": 7, "MAGIC": 0xA5}
    fid, data = navmodule.encode_config_sampling(9, 905)
    assert navmodule.decode(fid, data)["RATE_HZ"] == 905
    fid, data = navmodule.encode_ack(9, 0x13, "out_of_range", 100)
    ack = navmodule.decode_ack(data)
    assert ack.command == "config_sampling" and not ack.accepted and ack.value == 100
    with pytest.raises(ProtocolError):
        navmodule.decode(0x101, b"\x00" * 8)
    with pytest.raises(ProtocolError):
        navmodule.decode(0x555, b"")


def test_decode_gives_what_cantools_gives_for_every_frame_and_payload():
    # decode() reads the DBC's little-endian signals with shifts and masks; cantools, which
    # walks the DBC per frame, is the reference for random payloads and the extremes
    import random

    rng = random.Random(5)
    for msg in navmodule.database().messages:
        payloads = [bytes(msg.length), b"\xff" * msg.length]
        payloads += [bytes(rng.getrandbits(8) for _ in range(msg.length)) for _ in range(300)]
        for data in payloads:
            want = msg.decode(data, scaling=False, decode_choices=False)
            got = navmodule.decode(msg.frame_id, data)
            assert got == want and list(got) == list(want), (msg.name, data.hex())
            assert all(type(v) is int for v in got.values())


# --- VideoRay RS-232 (Appendix A) -----------------------------------------------------------

def test_rovcom_command_bytes():
    # direction-bit terms: the sign is the bit (Appendix A's D4/D5/D6), not a force direction
    raw = rovcom.encode_command(rovcom.Command(port=1.0, starboard=-0.5, vertical=0.25, lights=1.0))
    assert raw[:2] == b"\x23\x31" and len(raw) == 8
    assert raw[2] == 220 and raw[3] == 110 and raw[4] == 55 and raw[5] == 200
    assert raw[7] == 0x10 | 0x40  # D4 and D6 set, D5 clear
    assert raw[7] & rovcom.PORT_BIT and not raw[7] & rovcom.STBD_BIT and raw[7] & rovcom.VERTICAL_BIT
    back = rovcom.decode_command(raw)
    assert (back.port, back.starboard, back.vertical, back.lights) == (1.0, -0.5, 0.25, 1.0)
    assert rovcom.encode_command(rovcom.NEUTRAL) == b"\x23\x31\x00\x00\x00\x00\x00\x00"
    with pytest.raises(ProtocolError):
        rovcom.encode_command(rovcom.Command(port=float("nan")))
    assert rovcom.encode_command(rovcom.Command(port=3.0))[2] == 220  # saturates


def test_rovcom_exchange_timing_limits_rate_to_64_per_second():
    assert rovcom.EXCHANGE_S == pytest.approx(0.0156, abs=1e-4)
    assert int(rovcom.MAX_EXCHANGE_RATE_HZ) == 64


@pytest.mark.parametrize("orientation,heading",
                         [(0, 270), (90, 180), (180, 90), (270, 0), (271, 359), (359, 271)])
def test_orientation_mirror_and_shift(orientation, heading):
    assert rovcom.orientation_to_heading_deg(orientation) == heading
    assert rovcom.heading_to_orientation(heading) == orientation % 360


def test_reply_framer_resynchronises_after_garbage():
    framer = rovcom.ReplyFramer()
    good = rovcom.encode_reply(rovcom.Reply(orientation_raw=300, depth_raw=1000))
    replies = framer.feed(b"\x00\xff\x40\x40" + good[:4]) + framer.feed(good[4:] + good)
    assert [r.orientation_raw for r in replies] == [300, 300]
    assert framer.bytes_discarded == 4
    assert rovcom.depth_raw_to_m(1017) == 0.0
    assert rovcom.depth_raw_to_m(313) == pytest.approx(50 * 6894.757 / 10050)


# --- OS4000-T -----------------------------------------------------------------------------

def test_compass_reference_vector_from_models_md():
    s = os4000.parse_sentence(b"$C106.3P-15.6R46.0T20.4*0A\r\n")
    assert (s.heading_tenths, s.pitch_tenths, s.roll_tenths, s.temperature_tenths) == (1063, -156, 460, 204)
    assert os4000.format_sentence(s) == b"$C106.3P-15.6R46.0T20.4*0A\r\n"


def test_thesis_example_sentence_has_a_wrong_checksum():
    # Thesis 5.2 prints "$C120.5T25.4*20"; the XOR of "C120.5T25.4" is 0x22.
    with pytest.raises(ProtocolError, match="checksum"):
        os4000.parse_sentence(b"$C120.5T25.4*20")
    assert os4000.parse_sentence(b"$C120.5T25.4*22").temperature_tenths == 254


def test_sentence_framer_survives_garbage_and_counts_bad_ones():
    fr = os4000.SentenceFramer()
    stream = (b"\x00garbage$C1" + b"$C10.0T1.0*00\r\n" + b"$" + b"9" * 100
              + os4000.format_sentence(os4000.Sentence(3599, temperature_tenths=215)))
    out = fr.feed(stream)
    assert [s.heading_tenths for s in out] == [3599]
    assert fr.bad_sentences == 2 and fr.overlong == 1
    with pytest.raises(ProtocolError):
        os4000.parse_sentence(b"$C400.0*" + f"{os4000.checksum(b'C400.0'):02X}".encode())
