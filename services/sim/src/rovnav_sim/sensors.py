"""Sensor models of the navigation module (pure, seeded): ADIS16354 registers, OS4000-T compass,
19C100PA4K pressure chain. Numbers from models.md / thesis 5.1."""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from rovnav.protocol import adis16354 as adis
from rovnav.protocol import os4000, pressure
from rovnav.protocol import rotation

ACCEL_NOISE_M_S2_RMS = 4.7e-3 * adis.STANDARD_GRAVITY_M_S2  # 4.7 mg rms (thesis 5.1)
GYRO_IN_RUN_BIAS_RAD_S = math.radians(0.015)  # 1 sigma (thesis 5.1)
BIAS_CORRELATION_TIME_S = 300.0  # Gauss-Markov: slow wander around the turn-on bias

# ADIS16354 register contents (datasheet): SENS_AVG bits 10:8 range (4 = 300, 2 = 150, 1 = 75
# deg/s), bits 2:0 filter taps as log2; SMPL_PRD bit 7 time base (0.61035 ms or 18.921 ms),
# bits 6:0 Ns, period = base (Ns + 1); GLOB_CMD bit 0 auto-null, bit 7 software reset.
SENS_AVG_RANGE_BITS = {0: 0x4, 1: 0x2, 2: 0x1}  # range code -> bits 10:8
SENS_AVG_DEFAULT = 0x0402  # +-300 deg/s, 4 taps (datasheet default)
SMPL_PRD_DEFAULT = 0x0001  # 819.2 Hz
GLOB_CMD_AUTONULL, GLOB_CMD_RESET = 0x01, 0x80
_OUTPUTS = frozenset(adis.BURST_ORDER)
_GYRO_OUTPUTS, _ACCEL_OUTPUTS = adis.BURST_ORDER[:3], adis.BURST_ORDER[3:]


@dataclass
class SensorNoise:
    """Switches and magnitudes of the sensor errors."""

    imu_noise: bool = True
    imu_bias: bool = True
    gyro_turn_on_bias_rad_s: float = math.radians(0.2)  # 1 sigma per axis, until bias-nulled
    compass_noise: bool = True
    compass_noise_deg_rms: float = 1.5  # OS4000-T spec for |roll|, |pitch| < 60 deg
    pressure_noise: bool = True
    pressure_noise_pa_rms: float = 150.0  # about 0.2 LSB; the ADC count does the rest
    pressure_speed_error_m: float = 0.14  # thesis: up to +0.14 m while moving fast
    pressure_speed_ref_m_s: float = 1.29


class Adis16354Registers:
    """The IMU as the firmware sees it over SPI: ``read(addr)`` 16-bit words, ``write``.

    Noise figures (models.md) are for one tap; the datasheet default SENS_AVG averages 4.
    The world feeds the truth with :meth:`update`; an internal sample is made every
    ``SMPL_PRD`` period, and a register's ND bit says whether a new internal sample exists since
    that register was last read. Averaging 2^N taps lowers the white noise by sqrt(2^N).
    """

    def __init__(self, rng: random.Random, noise: SensorNoise | None = None):
        self._rng = rng
        self.noise = noise or SensorNoise()
        # R_sensor_from_body as rows (plain floats: no numpy per sample)
        self._r_sensor_from_body = tuple(zip(*rotation.mounting_rows()))
        self._config_key: tuple[int, int] | None = None
        self._config_figures: tuple = ()
        self.t = 0.0
        self._gyro_body = (0.0, 0.0, 0.0)
        self._accel_body = (0.0, 0.0, -adis.STANDARD_GRAVITY_M_S2)
        b0 = self.noise.gyro_turn_on_bias_rad_s if self.noise.imu_bias else 0.0
        self.turn_on_bias_rad_s = [rng.gauss(0.0, b0) for _ in range(3)]  # S frame
        self._walk_rad_s = [0.0, 0.0, 0.0]
        self._walk_dt_s = math.nan  # the step _walk_a_q is for
        self._walk_a_q = (1.0, 0.0)
        self.null_offset_rad_s = [0.0, 0.0, 0.0]
        self._reset_registers()

    def _reset_registers(self) -> None:
        self.sens_avg = SENS_AVG_DEFAULT
        self.smpl_prd = SMPL_PRD_DEFAULT
        self._sample_index = -1
        self._sample: dict[int, int] = {}
        self._last_read_index: dict[int, int] = {}

    # --- configuration in force --------------------------------------------------------
    @property
    def gyro_range_code(self) -> int:
        bits = (self.sens_avg >> 8) & 0x7
        for code, b in SENS_AVG_RANGE_BITS.items():
            if b == bits:
                return code
        return 0

    @property
    def filter_taps_log2(self) -> int:
        return min(self.sens_avg & 0x7, adis.FILTER_TAPS_LOG2_MAX)

    @property
    def sample_period_s(self) -> float:
        base = 18.921e-3 if self.smpl_prd & 0x80 else 0.61035e-3
        return base * ((self.smpl_prd & 0x7F) + 1)

    def gyro_bias_rad_s(self) -> list[float]:
        """The bias the gyro words carry now (S frame, rad/s)."""
        return [b + w - n for b, w, n in zip(self.turn_on_bias_rad_s, self._walk_rad_s,
                                             self.null_offset_rad_s)]

    # --- truth in ----------------------------------------------------------------------
    def update(self, t_s: float, gyro_body_rad_s, specific_force_body_m_s2) -> None:
        """Advance the bias wander to ``t_s`` and hold the true rate and specific force."""
        dt = t_s - self.t
        if dt > 0 and self.noise.imu_bias:
            if dt != self._walk_dt_s:  # the module's period, nearly always: worked out once
                a = math.exp(-dt / BIAS_CORRELATION_TIME_S)
                self._walk_dt_s, self._walk_a_q = dt, (
                    a, GYRO_IN_RUN_BIAS_RAD_S * math.sqrt(max(0.0, 1.0 - a * a)))
            a, q = self._walk_a_q
            gauss = self._rng.gauss
            self._walk_rad_s = [a * w + gauss(0.0, q) for w in self._walk_rad_s]
        self.t = t_s
        self._gyro_body = tuple(gyro_body_rad_s)
        self._accel_body = tuple(specific_force_body_m_s2)

    def _config(self) -> tuple:
        """Figures of the configuration in force, worked out once per SENS_AVG/SMPL_PRD (the
        firmware reads the registers hundreds of times a second)."""
        key = (self.sens_avg, self.smpl_prd)
        if key != self._config_key:
            code = self.gyro_range_code
            range_deg_s = adis.gyro_range_deg_s(code)
            avg = 1.0 / math.sqrt(2 ** self.filter_taps_log2)
            self._config_key = key
            self._config_figures = (
                self.sample_period_s, code,
                math.radians(adis.GYRO_NOISE_DEG_S_RMS[range_deg_s]) * avg,  # gyro sigma
                ACCEL_NOISE_M_S2_RMS * avg,  # accel sigma
                math.radians(range_deg_s),  # gyro limit (rad/s)
                round(range_deg_s / adis.GYRO_RANGES[code][1]),  # gyro limit (counts)
                adis.ACCEL_RANGE_G * adis.STANDARD_GRAVITY_M_S2)  # accel limit (m/s^2)
        return self._config_figures

    def _make_sample(self) -> None:
        R = self._r_sensor_from_body
        gyro_s = rotation.apply(R, self._gyro_body)
        accel_s = rotation.apply(R, self._accel_body)
        _, code, g_sigma, a_sigma, gyro_limit, gyro_limit_counts, accel_limit = self._config()
        bias = self.gyro_bias_rad_s()
        noisy = self.noise.imu_noise
        gauss = self._rng.gauss
        gyro_counts, accel_counts, encode_word = adis.gyro_counts, adis.accel_counts, adis.encode_word
        sample: dict[int, int] = {}
        for addr, rate_s, b in zip(_GYRO_OUTPUTS, gyro_s, bias):
            rate = rate_s + b + (gauss(0.0, g_sigma) if noisy else 0.0)
            # the output saturates at the selected range, and the alarm says so
            counts = gyro_counts(rate, code)
            counts = -gyro_limit_counts if counts < -gyro_limit_counts else \
                gyro_limit_counts if counts > gyro_limit_counts else counts
            sample[addr] = encode_word(counts, True, abs(rate) > gyro_limit)
        for addr, f_s in zip(_ACCEL_OUTPUTS, accel_s):
            f = f_s + (gauss(0.0, a_sigma) if noisy else 0.0)
            sample[addr] = encode_word(accel_counts(f), True, abs(f) > accel_limit)
        self._sample = sample

    # --- SPI -----------------------------------------------------------------------------
    def read(self, addr: int) -> int:
        """16-bit word of an output register (ND/EA included); config registers read back;
        anything else reads 0."""
        if addr in _OUTPUTS:
            key = (self.sens_avg, self.smpl_prd)
            period_s = (self._config_figures if key == self._config_key else self._config())[0]
            index = int(self.t / period_s)
            if index != self._sample_index:
                self._sample_index = index
                self._make_sample()
            word = self._sample[addr]
            last = self._last_read_index
            if last.get(addr) == index:
                word &= ~adis.ND_BIT
            last[addr] = index
            return word
        if addr == adis.SENS_AVG:
            return self.sens_avg
        if addr == adis.SMPL_PRD:
            return self.smpl_prd
        return 0

    def write(self, addr: int, value: int) -> None:
        """Write a 16-bit register: SENS_AVG, SMPL_PRD, GLOB_CMD; other writes are ignored."""
        value &= 0xFFFF
        if addr == adis.SENS_AVG:
            self.sens_avg = value & 0x0707
            self._sample_index = -1
        elif addr == adis.SMPL_PRD:
            self.smpl_prd = value & 0xFF if value & 0x7F else (value & 0x80) | 1
            self._sample_index = -1
        elif addr == adis.GLOB_CMD:
            if value & GLOB_CMD_RESET:
                self._reset_registers()
            if value & GLOB_CMD_AUTONULL:
                # auto-null averages the gyros at rest and stores the offset; the wander since
                # then remains (in-run bias)
                self.null_offset_rad_s = [b + w for b, w in zip(self.turn_on_bias_rad_s, self._walk_rad_s)]
                self._sample_index = -1


class Os4000Compass:
    """OS4000-T: ``$C<heading>T<temp>*hh`` sentences at ``rate_hz`` (default 10 Hz).

    Text commands from the module: ``ESC C CR`` start calibration, ``ESC E CR`` end it,
    ``ESC R<hz> CR`` set rate 1..40, ``ESC D<tenths> CR`` declination.
    """

    def __init__(self, rng: random.Random, noise: SensorNoise | None = None, rate_hz: float = 10.0,
                 temperature_c: float = 20.0):
        self._rng = rng
        self.noise = noise or SensorNoise()
        self.rate_hz = rate_hz
        self.temperature_c = temperature_c
        self.declination_tenths = 0
        self.calibrating = False
        self.commands_seen = 0
        self.commands_bad = 0
        self._next_t = 0.0
        self._cmd = bytearray()

    def poll(self, t_s: float, yaw_rad: float) -> bytes:
        """Sentence bytes due by ``t_s`` (empty if none) for the true heading ``yaw_rad``."""
        if t_s < self._next_t:
            return b""
        self._next_t = max(self._next_t + 1.0 / self.rate_hz, t_s)
        heading_deg = math.degrees(yaw_rad) + self.declination_tenths / 10.0
        if self.noise.compass_noise:
            heading_deg += self._rng.gauss(0.0, self.noise.compass_noise_deg_rms)
        tenths = round(heading_deg * 10.0) % 3600
        temp = round(self.temperature_c * 10.0)
        return os4000.format_sentence(os4000.Sentence(tenths, temperature_tenths=temp))

    def receive(self, data: bytes) -> None:
        """Bytes from the module's UART TX."""
        for b in data:
            if b == 0x1B:
                self._cmd = bytearray(b"\x1b")
            elif b == 0x0D and self._cmd:
                self._apply(bytes(self._cmd[1:]))
                self._cmd = bytearray()
            elif self._cmd and len(self._cmd) < 16:
                self._cmd.append(b)

    def _apply(self, cmd: bytes) -> None:
        self.commands_seen += 1
        letter, arg = cmd[:1], cmd[1:]
        try:
            if letter == b"C":
                self.calibrating = True
            elif letter == b"E":
                self.calibrating = False
            elif letter == b"R" and 1 <= int(arg) <= 40:
                self.rate_hz = float(int(arg))
            elif letter == b"D" and -1800 <= int(arg) <= 1800:
                self.declination_tenths = int(arg)
            else:
                self.commands_bad += 1
        except ValueError:
            self.commands_bad += 1


class PressureSensor:
    """Absolute pressure (Pa) = atmosphere + gamma depth + speed-induced error, to ADC counts."""

    def __init__(self, rng: random.Random, noise: SensorNoise | None = None,
                 surface_pa: float = pressure.STANDARD_ATMOSPHERE_PA,
                 gamma_n_m3: float = pressure.SEAWATER_GAMMA_N_M3):
        self._rng = rng
        self.noise = noise or SensorNoise()
        self.surface_pa = surface_pa
        self.gamma_n_m3 = gamma_n_m3

    def pressure_pa(self, depth_m: float, speed_m_s: float) -> float:
        n = self.noise
        # dynamic pressure on the port grows with speed^2: +0.14 m at top speed (thesis)
        err_m = n.pressure_speed_error_m * (speed_m_s / n.pressure_speed_ref_m_s) ** 2
        p = self.surface_pa + self.gamma_n_m3 * (max(0.0, depth_m) + err_m)
        if n.pressure_noise:
            p += self._rng.gauss(0.0, n.pressure_noise_pa_rms)
        return p

    def read_adc(self, depth_m: float, speed_m_s: float) -> int:
        return pressure.pa_to_adc(self.pressure_pa(depth_m, speed_m_s))
