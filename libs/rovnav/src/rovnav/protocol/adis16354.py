"""ADIS16354 output words (thesis 5.1-5.2, figure 5.14).

Each output register is 16 bits: bit 15 ND (new data), bit 14 EA (error/alarm) and a 14-bit
two's-complement value in bits 13..0. Scale factors are the datasheet's, quoted in thesis 5.1.
"""

from __future__ import annotations

import math

from rovnav.errors import ProtocolError

ND_BIT = 0x8000
EA_BIT = 0x4000
VALUE_MASK = 0x3FFF
COUNT_MIN, COUNT_MAX = -8192, 8191

ACCEL_MG_PER_LSB = 0.4625
STANDARD_GRAVITY_M_S2 = 9.80665
ACCEL_M_S2_PER_LSB = ACCEL_MG_PER_LSB * 1e-3 * STANDARD_GRAVITY_M_S2
ACCEL_RANGE_G = 1.7

# gyro range code (as carried in CAN and MSG_CONFIG_IMU) -> (range deg/s, scale deg/s per LSB)
GYRO_RANGES = {0: (300, 0.07326), 1: (150, 0.03663), 2: (75, 0.01832)}
GYRO_NOISE_DEG_S_RMS = {300: 0.60, 150: 0.35, 75: 0.17}

# Register addresses (datasheet; also in the PX4 driver).
XGYRO_OUT, YGYRO_OUT, ZGYRO_OUT = 0x04, 0x06, 0x08
XACCL_OUT, YACCL_OUT, ZACCL_OUT = 0x0A, 0x0C, 0x0E
SMPL_PRD, SENS_AVG, GLOB_CMD = 0x36, 0x38, 0x3E
BURST_ORDER = (XGYRO_OUT, YGYRO_OUT, ZGYRO_OUT, XACCL_OUT, YACCL_OUT, ZACCL_OUT)
MAX_INTERNAL_RATE_HZ = 819.2
# worked out once: the simulator quantizes six words per IMU sample
_GYRO_SCALE_RAD_S = {code: math.radians(scale) for code, (_, scale) in GYRO_RANGES.items()}
_ACCEL_LIMIT_COUNTS = round(ACCEL_RANGE_G * 1000 / ACCEL_MG_PER_LSB)
FILTER_TAPS_LOG2_MAX = 4


def decode_word(word: int) -> tuple[int, bool, bool]:
    """``(value_counts, new_data, alarm)`` of one 16-bit output word."""
    if not 0 <= word <= 0xFFFF:
        raise ProtocolError(f"ADIS word must be 16 bits, got {word!r}")
    value = word & VALUE_MASK
    if value & 0x2000:  # sign-extend bit 13 into the upper bits
        value -= 0x4000
    return value, bool(word & ND_BIT), bool(word & EA_BIT)


def encode_word(value_counts: int, new_data: bool = True, alarm: bool = False) -> int:
    """The 16-bit word the IMU would shift out for ``value_counts`` (saturating)."""
    # (clamps as conditionals, not max/min: the simulator codes six words per IMU sample)
    value = int(value_counts)
    value = COUNT_MIN if value < COUNT_MIN else COUNT_MAX if value > COUNT_MAX else value
    return (value & VALUE_MASK) | (ND_BIT if new_data else 0) | (EA_BIT if alarm else 0)


def gyro_scale_rad_s(range_code: int) -> float:
    """rad/s per LSB for a gyro range code; ProtocolError for an unknown code."""
    try:
        return _GYRO_SCALE_RAD_S[range_code]
    except KeyError as err:
        raise ProtocolError(f"unknown gyro range code {range_code}") from err


def gyro_range_deg_s(range_code: int) -> int:
    try:
        return GYRO_RANGES[range_code][0]
    except KeyError as err:
        raise ProtocolError(f"unknown gyro range code {range_code}") from err


def accel_counts(accel_m_s2: float) -> int:
    """Quantize a specific force to counts (saturating at the 1.7 g range)."""
    limit = _ACCEL_LIMIT_COUNTS
    counts = round(accel_m_s2 / ACCEL_M_S2_PER_LSB)
    return -limit if counts < -limit else limit if counts > limit else counts


def gyro_counts(rate_rad_s: float, range_code: int) -> int:
    try:
        scale = _GYRO_SCALE_RAD_S[range_code]
    except KeyError as err:
        raise ProtocolError(f"unknown gyro range code {range_code}") from err
    counts = round(rate_rad_s / scale)
    return COUNT_MIN if counts < COUNT_MIN else COUNT_MAX if counts > COUNT_MAX else counts
