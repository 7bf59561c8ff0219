"""The simulated Water Linked DVL A50's TCP JSON API, pure: measurements in, protocol lines out.

``velocity_line`` turns a :class:`DvlMeasurement` into a ``"type": "velocity"`` report with the
four transducers' beam velocities and distances; ``dead_reckoning_line`` gives the 5 Hz
``"type": "position_local"`` report, integrated from the valid velocities in the frame the DVL
had when dead reckoning was (re)started; ``command`` answers a client's command line the way the
device does (``"type": "response"``). Times are Unix seconds, given by the caller.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

from rovnav.errors import MessageError
from rovnav.protocol import waterlinked as wl

from rovnav_sim.aiding import DvlMeasurement

# A50 geometry (docs.waterlinked.com, DVL A50 details: four transducers; the beam tilt and
# azimuths here are assumptions of this model, used only to fill the per-beam fields).
BEAM_TILT_RAD = math.radians(22.5)
BEAM_AZIMUTHS_RAD = tuple(math.radians(a) for a in (45.0, 135.0, 225.0, 315.0))
DEAD_RECKONING_PERIOD_S = 0.2  # "The expected update rate is 5 Hz"


@dataclass
class DvlDeviceConfig:
    speed_of_sound: float = 1475.0
    mounting_rotation_offset: float = 0.0
    acoustic_enabled: bool = True
    dark_mode_enabled: bool = False
    range_mode: str = "auto"
    periodic_cycling_enabled: bool = True


@dataclass
class DeadReckoning:
    """Position in the DVL frame at the start of the run, from valid velocities and yaw."""

    x_m: float = 0.0
    y_m: float = 0.0
    z_m: float = 0.0
    std_m: float = 0.0
    yaw0_rad: float | None = None
    last_t: float | None = None
    pending_reset: bool = False


@dataclass
class DvlDevice:
    config: DvlDeviceConfig = field(default_factory=DvlDeviceConfig)
    dr: DeadReckoning = field(default_factory=DeadReckoning)
    _last_report_t: float | None = None
    _next_dr_t: float = 0.0

    def velocity_line(self, m: DvlMeasurement, validity_unix_s: float,
                      transmission_unix_s: float) -> bytes:
        since_ms = 0.0 if self._last_report_t is None else \
            (transmission_unix_s - self._last_report_t) * 1e3
        self._last_report_t = transmission_unix_s
        report = wl.DvlVelocityReport(
            vx_m_s=m.vx_m_s, vy_m_s=m.vy_m_s, vz_m_s=m.vz_m_s, fom_m_s=m.fom_m_s,
            altitude_m=m.altitude_m, velocity_valid=m.valid, status=0,
            time_of_validity_s=validity_unix_s, time_of_transmission_s=transmission_unix_s,
            time_since_last_ms=since_ms, transducers=self._transducers(m))
        return wl.dvl_line(wl.dvl_velocity_json(report))

    def _transducers(self, m: DvlMeasurement) -> list[dict]:
        out = []
        st, ct = math.sin(BEAM_TILT_RAD), math.cos(BEAM_TILT_RAD)
        for i, az in enumerate(BEAM_AZIMUTHS_RAD):
            bx, by, bz = st * math.cos(az), st * math.sin(az), ct
            ok = m.valid
            out.append({"id": i,
                        "velocity": (bx * m.vx_m_s + by * m.vy_m_s + bz * m.vz_m_s) if ok else 0.0,
                        "distance": m.altitude_m / ct if ok else -1.0,
                        "rssi": -40.0 if ok else -95.0, "nsd": -90.0, "beam_valid": ok})
        return out

    def integrate(self, m: DvlMeasurement, yaw_rad: float, t_s: float) -> None:
        """Advance dead reckoning with a report (rotated by the DVL's own yaw estimate)."""
        dr = self.dr
        if dr.pending_reset or dr.yaw0_rad is None:
            self.dr = dr = DeadReckoning(yaw0_rad=yaw_rad, last_t=t_s)
            return
        dt = max(0.0, t_s - (dr.last_t if dr.last_t is not None else t_s))
        dr.last_t = t_s
        if not m.valid or dt > 2.0:
            return
        c, s = math.cos(yaw_rad - dr.yaw0_rad), math.sin(yaw_rad - dr.yaw0_rad)
        dr.x_m += (c * m.vx_m_s - s * m.vy_m_s) * dt
        dr.y_m += (s * m.vx_m_s + c * m.vy_m_s) * dt
        dr.z_m += m.vz_m_s * dt
        dr.std_m = math.sqrt(dr.std_m ** 2 + (m.fom_m_s * dt) ** 2)

    def dead_reckoning_line(self, t_unix_s: float, roll_rad: float, pitch_rad: float,
                            yaw_rad: float) -> bytes | None:
        """The 5 Hz position report when due, else None."""
        if t_unix_s < self._next_dr_t:
            return None
        self._next_dr_t += DEAD_RECKONING_PERIOD_S
        if self._next_dr_t <= t_unix_s:  # first report, or after a stall: no burst
            self._next_dr_t = t_unix_s + DEAD_RECKONING_PERIOD_S
        dr = self.dr
        rel_yaw = 0.0 if dr.yaw0_rad is None else yaw_rad - dr.yaw0_rad
        return wl.dvl_line(wl.dvl_position_json(wl.DvlPositionReport(
            ts_s=t_unix_s, x_m=dr.x_m, y_m=dr.y_m, z_m=dr.z_m, std_m=dr.std_m,
            roll_deg=math.degrees(roll_rad), pitch_deg=math.degrees(pitch_rad),
            yaw_deg=math.degrees(rel_yaw) % 360.0, status=0)))

    def command(self, line: bytes) -> bytes:
        """The device's answer to one command line (always one response line)."""
        name = ""
        try:
            obj = wl.loads_object(line)
            name = obj.get("command", "")
            if not isinstance(name, str) or not name:
                raise MessageError("no 'command'")
            result = self._run(name, obj)
        except MessageError as err:
            return self._response(name if isinstance(name, str) else "", False, str(err), None)
        return self._response(name, True, "", result)

    def _run(self, name: str, obj: dict) -> dict | None:
        if name == "reset_dead_reckoning":
            self.dr.pending_reset = True
            return None
        if name in ("calibrate_gyro", "trigger_ping"):
            return None
        if name == "get_config":
            return dict(vars(self.config))
        if name == "set_config":
            params = obj.get("parameters")
            if not isinstance(params, dict) or not params:
                raise MessageError("set_config needs 'parameters'")
            known = vars(self.config)
            for key, value in params.items():
                if key not in known or (type(value) is not type(known[key]) and not (
                        isinstance(known[key], float) and isinstance(value, int))):
                    raise MessageError(f"bad parameter {key!r}")
            for key, value in params.items():
                setattr(self.config, key, value)
            return None
        raise MessageError(f"unknown command {name!r}")

    @staticmethod
    def _response(name: str, ok: bool, error: str, result: dict | None) -> bytes:
        return (json.dumps({"response_to": name, "success": ok, "error_message": error,
                            "result": result, "format": wl.DVL_FORMAT, "type": "response"},
                           separators=(",", ":")) + "\n").encode()
