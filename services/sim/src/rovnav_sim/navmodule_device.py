"""Python emulation of the navigation-module firmware (AT90CAN32), device side of the CAN bus.

Same small interface as the real firmware compiled for the host (``firmware_module.py``):
the world calls :meth:`tick` at ``rate_hz``, hands it CAN frames and compass UART bytes, and
receives frames through ``send_frame`` and compass commands through ``send_compass``.
Semantics follow ``navmodule.dbc``: out-of-range requests are refused with an ack saying why
and change nothing (never clamped); MSG_RESET needs MAGIC 0xA5.
"""

from __future__ import annotations

from typing import Callable

from rovnav.errors import ProtocolError
from rovnav.protocol import adis16354 as adis
from rovnav.protocol import navmodule as nm
from rovnav.protocol.os4000 import SentenceFramer

from rovnav_sim.sensors import GLOB_CMD_AUTONULL, SENS_AVG_RANGE_BITS, Adis16354Registers

FW_MAJOR, FW_MINOR = 1, 0
RESET_CAUSE_POWER_ON, RESET_CAUSE_WATCHDOG = 1, 8
DEFAULT_RATE_HZ = 100.0
DEFAULT_GYRO_RANGE_CODE = 0  # +-300 deg/s
DEFAULT_FILTER_TAPS_LOG2 = 0
DEFAULT_SMPL_PRD = 1  # 819.2 Hz internal
COMPASS_VALID_S = 0.5  # DBC: a good sentence within the last 0.5 s


class NavModuleDevice:
    def __init__(self, imu: Adis16354Registers, read_adc: Callable[[], int],
                 send_frame: Callable[[int, bytes], None],
                 send_compass: Callable[[bytes], None]):
        self._imu = imu
        self._read_adc = read_adc
        self._send_frame = send_frame
        self._send_compass = send_compass
        self._reset_state()
        self.boots = 0
        self.commands_bad = 0

    def _reset_state(self) -> None:
        self.rate_hz: float = DEFAULT_RATE_HZ
        self.seq = 0
        self.gyro_range_code = DEFAULT_GYRO_RANGE_CODE
        self.filter_taps_log2 = DEFAULT_FILTER_TAPS_LOG2
        self.smpl_prd = DEFAULT_SMPL_PRD
        self._framer = SentenceFramer()
        self._heading_tenths = 0
        self._temperature_tenths = 0
        self._compass_fresh = False
        self._ticks = 0
        self._last_good_tick: int | None = None

    # --- lifetime ------------------------------------------------------------------------
    def boot(self, reset_cause: int = RESET_CAUSE_POWER_ON) -> None:
        """Application start: configure the IMU, announce with MSG_HELLO."""
        self._configure_imu(bias_null=False)
        self.boots += 1
        self._send_frame(nm.MSG_HELLO, nm.encode(nm.MSG_HELLO, {
            "FW_MAJOR": FW_MAJOR, "FW_MINOR": FW_MINOR, "RESET_CAUSE": reset_cause,
            "RATE_HZ_DIV4": min(255, int(self.rate_hz) // 4)}))

    def _configure_imu(self, bias_null: bool) -> None:
        if bias_null:
            self._imu.write(adis.GLOB_CMD, GLOB_CMD_AUTONULL)
        self._imu.write(adis.SENS_AVG, (SENS_AVG_RANGE_BITS[self.gyro_range_code] << 8)
                        | self.filter_taps_log2)
        self._imu.write(adis.SMPL_PRD, self.smpl_prd)

    # --- master routine ------------------------------------------------------------------
    def tick(self) -> None:
        """One run of the master routine: burst-read the IMU, read the ADC, send a triplet."""
        self._ticks += 1
        counts, nd, ea = [], True, False
        for addr in adis.BURST_ORDER:
            value, new, alarm = adis.decode_word(self._imu.read(addr))
            counts.append(value)
            nd, ea = nd and new, ea or alarm
        valid = (self._last_good_tick is not None
                 and (self._ticks - self._last_good_tick) / self.rate_hz <= COMPASS_VALID_S)
        triplet = nm.RawTriplet(
            seq=self.seq, gyro_counts=counts[:3], accel_counts=counts[3:], imu_new_data=nd,
            imu_alarm=ea, heading_tenths=self._heading_tenths,
            temperature_tenths=self._temperature_tenths,
            pressure_adc=max(0, min(1023, int(self._read_adc()))),
            compass_fresh=self._compass_fresh, compass_valid=valid,
            gyro_range_code=self.gyro_range_code)
        self._compass_fresh = False
        for frame_id, data in nm.encode_triplet(triplet):
            self._send_frame(frame_id, data)
        self.seq = (self.seq + 1) % nm.SEQ_MODULO

    # --- UART1 from the compass ----------------------------------------------------------
    def on_compass_bytes(self, data: bytes) -> None:
        for sentence in self._framer.feed(data):
            self._heading_tenths = sentence.heading_tenths
            if sentence.temperature_tenths is not None:
                self._temperature_tenths = max(-1024, min(1023, sentence.temperature_tenths))
            self._compass_fresh = True
            self._last_good_tick = self._ticks

    @property
    def compass_bad_sentences(self) -> int:
        return self._framer.bad_sentences + self._framer.overlong

    # --- commands from the surface ---------------------------------------------------------
    def on_can_frame(self, frame_id: int, data: bytes) -> None:
        """Handle a command frame; every command id gets a MSG_ACK, other ids are ignored."""
        if frame_id not in nm.COMMAND_IDS:
            return
        try:
            sig = nm.decode(frame_id, data)
        except ProtocolError:
            self.commands_bad += 1
            self._ack(data[0] if data else 0, frame_id, "bad_length")
            return
        token = sig["TOKEN"]
        if frame_id == nm.MSG_RESET:
            self._reset(token, sig["MAGIC"])
        elif frame_id == nm.MSG_CONFIG_SAMPLING:
            rate = sig["RATE_HZ"]
            if nm.SAMPLING_RATE_MIN_HZ <= rate <= nm.SAMPLING_RATE_MAX_HZ:
                self.rate_hz = float(rate)
                self._ack(token, frame_id, "accepted", rate)
            else:
                self._ack(token, frame_id, "out_of_range", int(self.rate_hz))
        elif frame_id == nm.MSG_CONFIG_IMU:
            self._config_imu(token, sig)
        else:
            self._config_compass(token, sig["ACTION"], sig["ARG"])

    def _ack(self, token: int, command_id: int, result: str, value: int = 0) -> None:
        self._send_frame(*nm.encode_ack(token, command_id, result, value))

    def _reset(self, token: int, magic: int) -> None:
        if magic != nm.RESET_MAGIC:
            self._ack(token, nm.MSG_RESET, "bad_magic", magic)
            return
        self._ack(token, nm.MSG_RESET, "accepted", nm.RESET_MAGIC)
        # the watchdog reset: everything back to defaults, SEQ restarts, HELLO again
        self._reset_state()
        self.boot(RESET_CAUSE_WATCHDOG)

    def _config_imu(self, token: int, sig: dict) -> None:
        rng, taps, prd = sig["GYRO_RANGE"], sig["FILTER_TAPS_LOG2"], sig["SMPL_PRD"]
        current = adis.gyro_range_deg_s(self.gyro_range_code)
        if rng not in adis.GYRO_RANGES or taps > adis.FILTER_TAPS_LOG2_MAX or prd < 1:
            self._ack(token, nm.MSG_CONFIG_IMU, "out_of_range", current)
            return
        self.gyro_range_code, self.filter_taps_log2, self.smpl_prd = rng, taps, prd
        self._configure_imu(bias_null=bool(sig["BIAS_NULL"]))
        self._ack(token, nm.MSG_CONFIG_IMU, "accepted", adis.gyro_range_deg_s(rng))

    def _config_compass(self, token: int, action: int, arg: int) -> None:
        name = nm.COMPASS_ACTIONS.get(action)
        if name is None:
            self._ack(token, nm.MSG_CONFIG_COMPASS, "unknown_action", action)
            return
        if name == "set_rate" and not nm.COMPASS_RATE_HZ_RANGE[0] <= arg <= nm.COMPASS_RATE_HZ_RANGE[1]:
            self._ack(token, nm.MSG_CONFIG_COMPASS, "out_of_range", arg)
            return
        if name == "set_declination" and not \
                nm.DECLINATION_TENTHS_RANGE[0] <= arg <= nm.DECLINATION_TENTHS_RANGE[1]:
            self._ack(token, nm.MSG_CONFIG_COMPASS, "out_of_range", arg)
            return
        text = {"cal_start": b"\x1bC\r", "cal_stop": b"\x1bE\r",
                "set_rate": b"\x1bR%d\r" % arg, "set_declination": b"\x1bD%d\r" % arg}[name]
        self._send_compass(text)
        self._ack(token, nm.MSG_CONFIG_COMPASS, "accepted", arg)
