"""The lockstep world: plant + sensors + navigation module + ICB, advanced by ``step``.

The navigation module is the real firmware compiled for the host
(:class:`rovnav_sim.firmware_module.FirmwareNavModule`, software in the loop).

Pure and deterministic for a seed: no wall clock, no I/O. The headless mission runner calls
``step``/``can_receive`` directly and ``icb_receive`` through the RS-232 line model
(``icb_line.py``); the live shell (``main.py``) does the same from its real-time loop and moves
the bytes over TCP.
"""

from __future__ import annotations

import math
import random
from typing import Any

from rovnav.errors import RequestError
from rovnav.protocol import pressure, rotation, rovcom
from rovnav.protocol.frames import wrap_pi

from rovnav_sim.aiding import (DvlConfig, DvlMeasurement, DvlModel, UsblConfig, UsblMeasurement,
                               UsblModel)
from rovnav_sim.config import SimConfig
from rovnav_sim.firmware_module import FirmwareNavModule
from rovnav_sim.icb_device import IcbDevice
from rovnav_sim.plant import Environment, Plant, PlantParams, PlantState
from rovnav_sim.sensors import Adis16354Registers, Os4000Compass, PressureSensor, SensorNoise
from rovnav_sim.tether import TetherParams

_EPS_S = 1e-9
ENVIRONMENT_LIMITS = {"current_north_m_s": (-2.0, 2.0), "current_east_m_s": (-2.0, 2.0),
                      "tether_length_m": (0.0, 76.2)}


def _finite(name: str, value: Any, lo: float | None = None, hi: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise RequestError(f"{name} must be a finite number, got {value!r}")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise RequestError(f"{name} must be in [{lo}, {hi}], got {value!r}")
    return float(value)


class World:
    def __init__(self, config: SimConfig, seed: int | None = None):
        self.config = config
        seed = config.seed if seed is None else seed
        rng = random.Random(seed)
        noise = SensorNoise(imu_noise=config.imu_noise, imu_bias=config.imu_bias,
                            gyro_turn_on_bias_rad_s=math.radians(config.gyro_turn_on_bias_deg_s),
                            compass_noise=config.compass_noise,
                            pressure_noise=config.pressure_noise)
        if not config.pressure_noise:
            noise.pressure_speed_error_m = 0.0
        # separate streams so that, e.g., changing the compass rate leaves the IMU noise alone
        self.imu = Adis16354Registers(random.Random(rng.getrandbits(64)), noise)
        self.compass = Os4000Compass(random.Random(rng.getrandbits(64)), noise,
                                     rate_hz=config.compass_rate_hz)
        self.pressure = PressureSensor(random.Random(rng.getrandbits(64)), noise)
        self.dvl, self.usbl = self._aiding_models(config, rng)
        self._aiding_out: list[DvlMeasurement | UsblMeasurement] = []
        tether = TetherParams(diameter_m=config.tether_diameter_m,
                              normal_drag_coefficient=config.tether_normal_drag_coefficient)
        self.plant = Plant(PlantParams(buoyancy_n=config.buoyancy_n, tether=tether),
                           PlantState(x_m=config.start_x_m, y_m=config.start_y_m,
                                      z_m=config.start_z_m, yaw_rad=config.start_yaw_rad),
                           Environment(current_north_m_s=config.current_north_m_s,
                                       current_east_m_s=config.current_east_m_s,
                                       tether_length_m=config.tether_length_m,
                                       tether_enabled=config.tether_enabled,
                                       deploy_x_m=config.deploy_x_m, deploy_y_m=config.deploy_y_m))
        self._r_body_from_sensor = rotation.mounting_rows()  # rows: no numpy per truth()
        self.t = 0.0
        self._out: list[tuple[float, int, bytes]] = []
        # software in the loop: the module is the C firmware, built for the host
        self.navmodule = FirmwareNavModule(self.imu, self._read_adc, self._emit, self.compass.receive)
        self.icb = IcbDevice(self._icb_sense, control_window_s=config.icb_control_window_s)
        self.navmodule.boot()
        if config.navmodule_rate_hz != self.navmodule.rate_hz:
            self.navmodule.rate_hz = config.navmodule_rate_hz  # the module's stored setting
        self._next_tick_t = 1.0 / self.navmodule.rate_hz

    @staticmethod
    def _aiding_models(config: SimConfig, rng: random.Random) -> tuple[DvlModel | None,
                                                                         UsblModel | None]:
        # drawn after the other streams, so enabling aiding leaves their noise as it was
        dvl_rng, usbl_rng = random.Random(rng.getrandbits(64)), random.Random(rng.getrandbits(64))
        dvl = DvlModel(DvlConfig(seabed_depth_m=config.seabed_depth_m,
                                 invalid_fraction=config.dvl_invalid_fraction,
                                 noise=config.dvl_noise), dvl_rng) if config.dvl_enabled else None
        usbl = UsblModel(UsblConfig(rate_hz=config.usbl_rate_hz,
                                    topside_x_m=config.usbl_topside_x_m,
                                    topside_y_m=config.usbl_topside_y_m,
                                    outlier_fraction=config.usbl_outlier_fraction,
                                    dropout_fraction=config.usbl_dropout_fraction,
                                    noise=config.usbl_noise), usbl_rng) \
            if config.usbl_enabled else None
        return dvl, usbl

    # --- device callbacks ----------------------------------------------------------------
    def _emit(self, frame_id: int, data: bytes) -> None:
        self._out.append((self.t, frame_id, bytes(data)))

    def _speed_m_s(self) -> float:
        s = self.plant.s
        return math.sqrt(s.u_m_s ** 2 + s.v_m_s ** 2 + s.w_m_s ** 2)

    def _read_adc(self) -> int:
        return self.pressure.read_adc(self.plant.s.z_m, self._speed_m_s())

    def _icb_sense(self) -> tuple[float, float]:
        # VideoRay's own compass and depth gauge: whole degrees, no noise modelled
        return math.degrees(self.plant.s.yaw_rad) % 360.0, self.plant.s.z_m

    # --- lockstep API --------------------------------------------------------------------
    def step(self, dt_s: float) -> list[tuple[float, int, bytes]]:
        """Advance ``dt_s``; returns the CAN frames ``(t, id, data)`` the module sent."""
        if not math.isfinite(dt_s) or dt_s < 0:
            raise ValueError(f"dt_s must be finite and >= 0, got {dt_s!r}")
        end = self.t + dt_s
        plant_steps, cmd, h = self.plant.steps, self.icb.command, self.config.plant_dt_s
        port, starboard, vertical = cmd.port, cmd.starboard, cmd.vertical
        t = self.t
        while t < end - _EPS_S:
            # the substeps up to the next master-routine run (or the end), each ending exactly
            # on it; the plant runs them in one call
            next_tick_t = self._next_tick_t
            subs = []
            while t < end - _EPS_S:
                to_tick = next_tick_t - t
                sub = min(h, end - t, to_tick if to_tick > _EPS_S else _EPS_S)
                subs.append(sub)
                t += sub
                if t >= next_tick_t - _EPS_S:
                    break
            plant_steps(subs, port, starboard, vertical)
            self.t = t
            if t >= next_tick_t - _EPS_S:
                self._tick()
        self.icb.update_mode(self.t)
        out, self._out = self._out, []
        return out

    def _tick(self) -> None:
        s = self.plant.s
        sentence = self.compass.poll(self.t, s.yaw_rad)
        if sentence:
            self.navmodule.on_compass_bytes(sentence)
        rates = self.plant.body_rates_rad_s()
        self.imu.update(self.t, rates, self.plant.specific_force_body_m_s2(body_rates_rad_s=rates))
        self.navmodule.tick()
        if self.dvl is not None or self.usbl is not None:
            self._sample_aiding()
        self._next_tick_t += 1.0 / self.navmodule.rate_hz
        if self._next_tick_t < self.t:  # the rate was raised: do not try to catch up
            self._next_tick_t = self.t + 1.0 / self.navmodule.rate_hz

    def _sample_aiding(self) -> None:
        s, e = self.plant.s, self.plant.env
        truth = {"x_m": s.x_m, "y_m": s.y_m, "z_m": s.z_m, "roll_rad": s.roll_rad,
                 "pitch_rad": s.pitch_rad, "yaw_rad": s.yaw_rad, "u_m_s": s.u_m_s,
                 "v_m_s": s.v_m_s, "w_m_s": s.w_m_s, "current_north_m_s": e.current_north_m_s,
                 "current_east_m_s": e.current_east_m_s}
        for model in (self.dvl, self.usbl):
            if model is not None:
                m = model.poll(self.t, truth)
                if m is not None:
                    self._aiding_out.append(m)

    def poll_aiding(self) -> list[DvlMeasurement | UsblMeasurement]:
        """DVL and USBL measurements reported since the last call, in report order (empty
        unless ``dvl_enabled``/``usbl_enabled``). Sampled on the module's ticks from the true
        state; deterministic for a seed."""
        out, self._aiding_out = self._aiding_out, []
        return out

    def can_receive(self, frame_id: int, data: bytes) -> None:
        """A frame from the surface reaches the module (its answer comes out of ``step``)."""
        rate = self.navmodule.rate_hz
        self.navmodule.on_can_frame(frame_id, bytes(data))
        if self.navmodule.rate_hz != rate:  # the module reprograms its timer at once
            self._next_tick_t = self.t + 1.0 / self.navmodule.rate_hz

    def take_frames(self) -> list[tuple[float, int, bytes]]:
        """Frames sent since the last ``step`` (e.g. an ack to ``can_receive``)."""
        out, self._out = self._out, []
        return out

    def icb_receive(self, data: bytes) -> bytes:
        """Stream form of the RS-232: bytes in, reply bytes out (possibly none)."""
        return self.icb.receive(self.t, bytes(data))

    def icb_exchange(self, command: bytes) -> bytes | None:
        """8 command bytes in, the 7-byte reply out (None in panel mode or for garbage)."""
        reply = self.icb_receive(command)
        return reply[-rovcom.REPLY_LEN:] if reply else None

    def icb_power_on(self) -> None:
        """Power-cycle the ICB: neutral thrust, 5 s window for computer control again."""
        self.icb.power_on(self.t)

    def truth(self) -> dict:
        """Fields of :class:`rovnav.messages.SimTruth` (``seq`` is the publisher's)."""
        s, e, cmd = self.plant.s, self.plant.env, self.icb.command
        tn, te, _ = self.plant.tether_force_t_n
        return {
            "t": self.t, "seq": 0, "roll_rad": s.roll_rad, "pitch_rad": s.pitch_rad,
            "yaw_rad": s.yaw_rad, "x_m": s.x_m, "y_m": s.y_m, "z_m": s.z_m,
            # what the propellers do with the bytes received (normalized force, +forward/+down)
            "thrusters": {"port": cmd.port, "starboard": cmd.starboard, "vertical": cmd.vertical},
            "thrust_n": self.plant.thrust_n(cmd.port, cmd.starboard, cmd.vertical),
            "icb_currents": list(cmd.currents), "icb_direction_bits": list(cmd.direction_bits),
            "u_m_s": s.u_m_s, "v_m_s": s.v_m_s, "w_m_s": s.w_m_s, "r_rad_s": s.r_rad_s,
            "current_north_m_s": e.current_north_m_s, "current_east_m_s": e.current_east_m_s,
            "tether_length_m": self.plant.tether_deployed_m, "tether_force_n": [tn, te],
            "yaw_wrapped_rad": wrap_pi(s.yaw_rad), "icb_mode": self.icb.mode,
            "gyro_bias_body_rad_s": rotation.apply(self._r_body_from_sensor, self.imu.gyro_bias_rad_s()),
            "pressure_pa": self.pressure.surface_pa + pressure.SEAWATER_GAMMA_N_M3 * s.z_m,
        }

    def environment(self) -> dict:
        e = self.plant.env
        return {"current_north_m_s": e.current_north_m_s, "current_east_m_s": e.current_east_m_s,
                "tether_length_m": e.tether_length_m, "tether_enabled": e.tether_enabled}

    def set_environment(self, **kw: Any) -> dict:
        """Change current/tether; all checked first, RequestError refuses and changes nothing."""
        unknown = sorted(set(kw) - set(ENVIRONMENT_LIMITS) - {"tether_enabled"})
        if unknown:
            raise RequestError(f"unknown environment field(s) {', '.join(unknown)}; known: "
                               f"{', '.join([*ENVIRONMENT_LIMITS, 'tether_enabled'])}")
        checked: dict[str, Any] = {}
        for name, value in kw.items():
            if name == "tether_enabled":
                if not isinstance(value, bool):
                    raise RequestError(f"tether_enabled must be true or false, got {value!r}")
                checked[name] = value
            else:
                checked[name] = _finite(name, value, *ENVIRONMENT_LIMITS[name])
        for name, value in checked.items():
            setattr(self.plant.env, name, value)
        return self.environment()

    def reset_pose(self, x_m: float = 0.0, y_m: float = 0.0, z_m: float = 0.0,
                   yaw_rad: float = 0.0) -> None:
        """Put the vehicle at rest at a pose (T frame); RequestError for bad values."""
        x, y = _finite("x_m", x_m), _finite("y_m", y_m)
        z = _finite("z_m", z_m, 0.0, pressure.MAX_DEPTH_M)
        yaw = _finite("yaw_rad", yaw_rad)
        self.plant.reset(PlantState(x_m=x, y_m=y, z_m=z, yaw_rad=yaw))
