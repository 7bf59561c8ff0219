"""The firmware compiled for the host (libnavmodule.so) behind FirmwareNavModule: frames
byte-for-byte against the Python cantools codec, command answers against the DBC's MSG_ACK as
``rovnav.protocol.navmodule`` encodes it."""

from __future__ import annotations

import random

import pytest
from firmware_testlib import needs_cc

from rovnav.errors import ConfigError
from rovnav.protocol import adis16354 as adis
from rovnav.protocol import navmodule as nm
from rovnav.protocol.os4000 import Sentence, format_sentence

pytestmark = needs_cc


class FakeImu:
    """Register model: output words set by the test; writes recorded."""

    def __init__(self):
        self.words = {addr: adis.encode_word(0) for addr in adis.BURST_ORDER}
        self.writes: list[tuple[int, int]] = []

    def read(self, addr: int) -> int:
        return self.words.get(addr, 0)

    def write(self, addr: int, value: int) -> None:
        self.writes.append((addr, value))


class Rig:
    def __init__(self, cls, **kwargs):
        self.imu = FakeImu()
        self.adc = 0
        self.frames: list[tuple[int, bytes]] = []
        self.compass: list[bytes] = []
        self.module = cls(self.imu, lambda: self.adc, lambda i, d: self.frames.append((i, bytes(d))),
                          self.compass.append, **kwargs)

    def take(self) -> list[tuple[int, bytes]]:
        out, self.frames = self.frames, []
        return out


@pytest.fixture
def fw():
    from rovnav_sim.firmware_module import FirmwareNavModule

    rig = Rig(FirmwareNavModule)
    rig.module.boot()
    yield rig
    rig.module.close()


def test_hello_and_imu_setup_on_boot(fw):
    frames = fw.take()
    assert frames[0][0] == nm.MSG_HELLO
    hello = nm.decode(nm.MSG_HELLO, frames[0][1])
    assert hello == {"FW_MAJOR": 1, "FW_MINOR": 0, "RESET_CAUSE": 1, "RATE_HZ_DIV4": 25}
    assert fw.imu.writes == [(adis.SENS_AVG, 0x0400)]  # two byte writes reach the model as one
    assert fw.module.mode == "application" and fw.module.rate_hz == 100.0 and fw.module.boots == 1


def test_triplets_byte_for_byte_against_cantools(fw):
    rng = random.Random(7)
    fw.take()
    compass_heading, compass_temp = 0, 0
    extremes = [-8192, -8191, -1, 0, 1, 8190, 8191]
    for run in range(200):
        gyro = [rng.choice(extremes) if run % 5 == 0 else rng.randint(-8192, 8191) for _ in range(3)]
        accel = [rng.randint(-8192, 8191) for _ in range(3)]
        nd, ea = run % 3 != 0, run % 7 == 0
        for addr, value in zip(adis.BURST_ORDER, gyro + accel):
            fw.imu.words[addr] = adis.encode_word(value, nd, ea)
        fw.adc = rng.randint(0, 1023)
        fresh = run % 4 == 0
        if fresh:
            compass_heading, compass_temp = rng.randint(0, 3599), rng.randint(-400, 800)
            fw.module.on_compass_bytes(format_sentence(Sentence(compass_heading, 12, -34, compass_temp)))
        fw.module.tick()
        expected = nm.encode_triplet(nm.RawTriplet(
            seq=run % 16, accel_counts=accel, gyro_counts=gyro, imu_new_data=nd, imu_alarm=ea,
            heading_tenths=compass_heading, temperature_tenths=compass_temp, pressure_adc=fw.adc,
            compass_fresh=fresh, compass_valid=run >= 0, gyro_range_code=0))
        assert fw.take() == expected, f"run {run}"
    assert fw.module.counters()["triplets"] == 200


def test_compass_valid_expires_after_half_a_second(fw):
    fw.module.on_compass_bytes(b"$C106.3P-15.6R46.0T20.4*0A\r\n")
    valid = []
    for _ in range(60):
        fw.take()
        fw.module.tick()
        valid.append(nm.decode(nm.NAV_AUX, fw.frames[-1][1])["COMPASS_VALID"])
    assert valid.index(0) == 50  # ages 1..50 at 100 Hz are within 0.5 s


def test_garbage_on_every_input_is_counted_not_fatal(fw):
    rng = random.Random(3)
    fw.module.on_compass_bytes(bytes(rng.randrange(256) for _ in range(5000)))
    fw.module.on_compass_bytes(b"$C10.0*00\r\n$C" + b"9" * 100 + b"\r\n")
    for _ in range(300):
        fid = rng.choice([0x10, 0x11, 0x12, 0x13, 0x7E2, 0x123])
        fw.module.on_can_frame(fid, bytes(rng.randrange(256) for _ in range(rng.randint(0, 8))))
        if fw.module.mode != "application":
            fw.module.boot()
    fw.module.on_can_frame(0x800, b"\x00")  # not an 11-bit id
    fw.module.on_can_frame(0x10, b"\x00" * 9)
    assert fw.module.compass_bad_sentences >= 2
    fw.module.boot()
    fw.take()
    fw.module.tick()
    assert [f[0] for f in fw.take()] == list(nm.TRIPLET_IDS)


def test_rate_setter_validates(fw):
    fw.module.rate_hz = 905
    assert fw.module.rate_hz == 905.0
    for bad in (0, 906, 12.5):
        with pytest.raises(ConfigError):
            fw.module.rate_hz = bad
    assert fw.module.rate_hz == 905.0


S, I, C, R = nm.MSG_CONFIG_SAMPLING, nm.MSG_CONFIG_IMU, nm.MSG_CONFIG_COMPASS, nm.MSG_RESET  # noqa: E741
# (command, signals, expected ACK result, expected ACK VALUE): README "Frames and commands"
COMMANDS = [
    (S, {"TOKEN": 1, "RATE_HZ": 905}, "accepted", 905),
    (S, {"TOKEN": 2, "RATE_HZ": 906}, "out_of_range", 905),  # the rate in force, never clamped
    (S, {"TOKEN": 3, "RATE_HZ": 0}, "out_of_range", 905),
    (S, {"TOKEN": 4, "RATE_HZ": 1}, "accepted", 1),
    (I, {"TOKEN": 5, "GYRO_RANGE": 2, "FILTER_TAPS_LOG2": 3, "BIAS_NULL": 1, "SMPL_PRD": 1}, "accepted", 75),
    (I, {"TOKEN": 6, "GYRO_RANGE": 3, "FILTER_TAPS_LOG2": 0, "BIAS_NULL": 0, "SMPL_PRD": 1},
     "out_of_range", 75),
    (I, {"TOKEN": 7, "GYRO_RANGE": 1, "FILTER_TAPS_LOG2": 5, "BIAS_NULL": 0, "SMPL_PRD": 1},
     "out_of_range", 75),
    (I, {"TOKEN": 8, "GYRO_RANGE": 1, "FILTER_TAPS_LOG2": 0, "BIAS_NULL": 0, "SMPL_PRD": 0},
     "out_of_range", 75),
    (C, {"TOKEN": 9, "ACTION": 1, "ARG": 0}, "accepted", 0),
    (C, {"TOKEN": 10, "ACTION": 2, "ARG": 0}, "accepted", 0),
    (C, {"TOKEN": 11, "ACTION": 3, "ARG": 40}, "accepted", 40),
    (C, {"TOKEN": 12, "ACTION": 3, "ARG": 41}, "out_of_range", 41),
    (C, {"TOKEN": 13, "ACTION": 4, "ARG": -1800}, "accepted", -1800),
    (C, {"TOKEN": 14, "ACTION": 4, "ARG": 1801}, "out_of_range", 1801),
    (C, {"TOKEN": 15, "ACTION": 7, "ARG": 0}, "unknown_action", 7),
    (R, {"TOKEN": 16, "MAGIC": 0x5A}, "bad_magic", 0x5A),
]


def test_commands_answer_with_the_dbc_ack(fw):
    """Each command: exactly one MSG_ACK, byte for byte; the compass text and IMU writes."""
    fw.take()
    fw.imu.writes.clear()
    for frame_id, signals, result, value in COMMANDS:
        fw.module.on_can_frame(frame_id, nm.encode(frame_id, signals))
        assert fw.take() == [nm.encode_ack(signals["TOKEN"], frame_id, result, value)], signals
    for short in (R, C, I, S):  # one byte: only the token
        fw.module.on_can_frame(short, b"\x21")
        assert fw.take() == [nm.encode_ack(0x21, short, "bad_length", 0)]
    assert fw.compass == [b"\x1bC\r", b"\x1bE\r", b"\x1bR40\r", b"\x1bD-1800\r"]
    # auto-null first, then SENS_AVG (range bits 10:8 = 1 for 75 deg/s, 2^3 taps), SMPL_PRD
    assert fw.imu.writes == [(adis.GLOB_CMD, 0x0001), (adis.SENS_AVG, 0x0103), (adis.SMPL_PRD, 1)]
    assert fw.module.rate_hz == 1.0
    assert fw.module.gyro_range_code == 2
    assert fw.module.commands_bad == 4


def test_reset_goes_through_the_bootloader_to_a_new_hello(fw):
    fw.module.rate_hz = 50
    fw.take()
    fw.module.on_can_frame(nm.MSG_RESET, nm.encode(nm.MSG_RESET, {"TOKEN": 9, "MAGIC": 0xA5}))
    frames = fw.take()
    assert nm.decode_ack(frames[0][1]).result == "accepted"
    assert frames[1][0] == 0x7E1 and frames[1][1][0] == 1  # BL_STATUS READY
    assert fw.module.mode == "bootloader"
    for _ in range(3 * 50 - 1):  # 3 s of 20 ms ticks; READY repeats every second
        fw.module.tick()
    assert fw.module.mode == "bootloader"
    fw.module.tick()
    assert fw.module.mode == "application"
    frames = fw.take()
    assert [f[0] for f in frames].count(0x7E1) == 2
    hello = nm.decode(nm.MSG_HELLO, frames[-1][1])
    assert hello["RESET_CAUSE"] == 8 and fw.module.rate_hz == 100.0  # watchdog; defaults again


def test_two_modules_are_independent():
    from rovnav_sim.firmware_module import FirmwareNavModule

    a, b = Rig(FirmwareNavModule), Rig(FirmwareNavModule)
    a.module.boot()
    b.module.boot()
    a.module.rate_hz = 10
    a.imu.words[adis.XGYRO_OUT] = adis.encode_word(123)
    a.module.tick(), b.module.tick(), a.module.tick()
    assert b.module.rate_hz == 100.0
    assert [nm.decode(nm.NAV_GYRO, d)["GYRO_XS"] for i, d in a.frames if i == nm.NAV_GYRO] == [123, 123]
    assert [nm.decode(nm.NAV_GYRO, d)["SEQ"] for i, d in b.frames if i == nm.NAV_GYRO] == [0]
    a.module.close(), b.module.close()


def test_callback_errors_do_not_escape(fw):
    def broken_read(addr):
        raise RuntimeError("model bug")

    fw.imu.read = broken_read
    fw.take()
    fw.module.tick()
    assert fw.module.callback_errors == 6
    assert len(fw.take()) == 3
