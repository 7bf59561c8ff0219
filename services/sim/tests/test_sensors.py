"""Sensors: noise magnitudes, quantization, ND/EA, register writes, compass sentences, pressure."""

import math
import random
import statistics

import pytest

from rovnav.protocol import adis16354 as adis
from rovnav.protocol import os4000, pressure

from rovnav_sim.sensors import (ACCEL_NOISE_M_S2_RMS, Adis16354Registers, Os4000Compass,
                                PressureSensor, SensorNoise)

G = adis.STANDARD_GRAVITY_M_S2


def samples(imu: Adis16354Registers, n: int, addr: int, gyro=(0, 0, 0), accel=(0, 0, -G)):
    out = []
    for i in range(n):
        imu.update(i * 0.01, gyro, accel)
        out.append(adis.decode_word(imu.read(addr))[0])
    return out


def test_at_rest_level_the_accelerometer_reads_minus_g_in_body():
    imu = Adis16354Registers(random.Random(1), SensorNoise(imu_noise=False, imu_bias=False))
    imu.update(0.01, (0, 0, 0), (0, 0, -G))
    # S frame: z opposite BODY, so +g counts in S
    z_s = adis.decode_word(imu.read(adis.ZACCL_OUT))[0]
    assert z_s * adis.ACCEL_M_S2_PER_LSB == pytest.approx(G, abs=adis.ACCEL_M_S2_PER_LSB)


def test_gyro_noise_follows_the_range_and_the_filter():
    for code, rng_deg_s in ((0, 300), (1, 150), (2, 75)):
        imu = Adis16354Registers(random.Random(2), SensorNoise(imu_bias=False))
        imu.write(adis.SENS_AVG, ({0: 4, 1: 2, 2: 1}[code] << 8))
        counts = samples(imu, 3000, adis.ZGYRO_OUT)
        sigma_deg_s = statistics.pstdev(counts) * adis.GYRO_RANGES[code][1]
        assert sigma_deg_s == pytest.approx(adis.GYRO_NOISE_DEG_S_RMS[rng_deg_s], rel=0.1)
    imu = Adis16354Registers(random.Random(2), SensorNoise(imu_bias=False))
    imu.write(adis.SENS_AVG, (4 << 8) | 4)  # 16 taps
    sigma = statistics.pstdev(samples(imu, 3000, adis.ZGYRO_OUT)) * 0.07326
    assert sigma == pytest.approx(0.60 / 4, rel=0.15)


def test_accel_noise_and_14_bit_quantization():
    imu = Adis16354Registers(random.Random(3), SensorNoise(imu_bias=False))
    imu.write(adis.SENS_AVG, 4 << 8)  # one tap: the quoted noise
    counts = samples(imu, 3000, adis.XACCL_OUT)
    assert all(isinstance(c, int) and -8192 <= c <= 8191 for c in counts)
    sigma = statistics.pstdev(counts) * adis.ACCEL_M_S2_PER_LSB
    assert sigma == pytest.approx(ACCEL_NOISE_M_S2_RMS, rel=0.1)


def test_new_data_bit_clears_on_a_second_read_of_the_same_sample():
    imu = Adis16354Registers(random.Random(4))
    imu.update(0.1, (0, 0, 0), (0, 0, -G))
    assert imu.read(adis.XGYRO_OUT) & adis.ND_BIT
    assert not imu.read(adis.XGYRO_OUT) & adis.ND_BIT
    imu.update(0.11, (0, 0, 0), (0, 0, -G))
    assert imu.read(adis.XGYRO_OUT) & adis.ND_BIT


def test_saturation_raises_the_alarm_bit():
    imu = Adis16354Registers(random.Random(5), SensorNoise(imu_noise=False, imu_bias=False))
    imu.update(0.1, (0, 0, math.radians(400)), (0, 0, -G))
    word = imu.read(adis.ZGYRO_OUT)
    assert word & adis.EA_BIT
    assert adis.decode_word(word)[0] == -round(300 / 0.07326)  # clipped at the range (S z = -BODY z)


def test_bias_null_removes_the_turn_on_bias():
    imu = Adis16354Registers(random.Random(6), SensorNoise(imu_noise=False,
                                                           gyro_turn_on_bias_rad_s=math.radians(1)))
    before = max(abs(b) for b in imu.gyro_bias_rad_s())
    imu.write(adis.GLOB_CMD, 0x01)
    after = max(abs(b) for b in imu.gyro_bias_rad_s())
    assert before > math.radians(0.1) and after < 1e-12
    # in-run wander stays small: 0.015 deg/s 1 sigma
    imu.update(600.0, (0, 0, 0), (0, 0, -G))
    assert max(abs(b) for b in imu.gyro_bias_rad_s()) < math.radians(0.1)


def test_register_writes_set_range_taps_and_rate():
    imu = Adis16354Registers(random.Random(7))
    imu.write(adis.SENS_AVG, (1 << 8) | 3)
    assert imu.gyro_range_code == 2 and imu.filter_taps_log2 == 3
    assert imu.read(adis.SENS_AVG) == (1 << 8) | 3
    imu.write(adis.SMPL_PRD, 9)
    assert 1 / imu.sample_period_s == pytest.approx(819.2 / 5, rel=1e-3)
    imu.write(adis.GLOB_CMD, 0x80)  # software reset
    assert imu.gyro_range_code == 0 and 1 / imu.sample_period_s == pytest.approx(819.2, rel=1e-3)


def test_compass_sentences_are_valid_at_10_hz_with_1_5_deg_noise():
    compass = Os4000Compass(random.Random(8))
    framer = os4000.SentenceFramer()
    got = []
    t = 0.0
    while t < 100.0:
        got += framer.feed(compass.poll(t, math.radians(100.0)))
        t += 0.01
    assert framer.bad_sentences == 0
    assert len(got) == pytest.approx(1000, abs=2)
    errors = [s.heading_tenths / 10 - 100.0 for s in got]
    assert statistics.pstdev(errors) == pytest.approx(1.5, rel=0.1)
    assert all(s.temperature_tenths == 200 for s in got)
    assert all(s.pitch_tenths is None for s in got)  # C and T fields only


def test_compass_obeys_set_rate_and_wraps_heading():
    compass = Os4000Compass(random.Random(9), SensorNoise(compass_noise=False))
    compass.receive(b"\x1bR20\r")
    n = sum(1 for i in range(1000) if compass.poll(i * 0.001, 0.0))
    assert n == 20
    s = os4000.parse_sentence(compass.poll(5.0, math.radians(-0.04)))
    assert s.heading_tenths == 3600 - 0 or s.heading_tenths == 0
    assert os4000.parse_sentence(compass.poll(6.0, math.radians(359.96))).heading_tenths in (0, 3599)
    compass.receive(b"\x1bRxx\r\x1bC\r")
    assert compass.commands_bad == 1 and compass.calibrating


def test_pressure_depth_and_speed_error():
    quiet = PressureSensor(random.Random(10), SensorNoise(pressure_noise=False))
    adc = quiet.read_adc(10.0, 0.0)
    assert pressure.depth_m(adc) == pytest.approx(10.0, abs=0.07)  # one count is 6.87 cm
    fast = quiet.pressure_pa(10.0, 1.29) - quiet.pressure_pa(10.0, 0.0)
    assert fast / pressure.SEAWATER_GAMMA_N_M3 == pytest.approx(0.14, abs=1e-6)
    assert quiet.read_adc(0.0, 0.0) == round(pressure.STANDARD_ATMOSPHERE_PA / pressure.PA_PER_COUNT)
    assert quiet.read_adc(100.0, 0.0) == 999  # the amplifier saturates
