"""rovnav samples as MAVLink telemetry: attitude, position (local and geodetic), depth, sigma.

Pure functions of an EstimatorState (T frame: x north, y east, z down) and the configured origin.
MAVLink's LOCAL_NED is the same frame with the same origin, so x/y/z pass through unchanged.
"""

from __future__ import annotations

import math
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mav

from rovnav.messages import EstimatorState, PilotStatus

from rovnav_mavlink.geodetic import Origin

# SYS_STATUS sensor bits: the navigation module's gyro, accelerometer, compass, pressure sensor
_SENSORS = (mav.MAV_SYS_STATUS_SENSOR_3D_GYRO | mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL
            | mav.MAV_SYS_STATUS_SENSOR_3D_MAG | mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE)
_CONTROL = (mav.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL | mav.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
            | mav.MAV_SYS_STATUS_SENSOR_YAW_POSITION)
SIGMA_NAME = b"POS_SIGMA"  # NAMED_VALUE_FLOAT names are at most 10 characters


def _wrap_pi(angle_rad: float) -> float:
    return math.atan2(math.sin(angle_rad), math.cos(angle_rad))


def ms(t_s: float) -> int:
    """time_boot_ms: uint32 milliseconds."""
    return int(t_s * 1000.0) & 0xFFFFFFFF


def state_messages(state: EstimatorState, origin: Origin, boot_s: float) -> list[Any]:
    """ATTITUDE, LOCAL_POSITION_NED, GLOBAL_POSITION_INT, VFR_HUD, NAMED_VALUE_FLOAT (sigma)."""
    t_ms = ms(boot_s)
    yaw = _wrap_pi(state.yaw_rad)
    heading_deg = math.degrees(yaw) % 360.0
    depth_m = state.z_m
    lat, lon = origin.to_geodetic(state.x_m, state.y_m, depth_m)
    speed = state.speed_m_s
    vn, ve = speed * math.cos(yaw), speed * math.sin(yaw)
    return [
        mav.MAVLink_attitude_message(t_ms, state.roll_rad, state.pitch_rad, yaw, 0.0, 0.0, 0.0),
        mav.MAVLink_local_position_ned_message(t_ms, state.x_m, state.y_m, state.z_m, vn, ve, 0.0),
        mav.MAVLink_global_position_int_message(
            t_ms, int(round(lat * 1e7)), int(round(lon * 1e7)),
            int(round((origin.alt_m - depth_m) * 1000.0)), int(round(-depth_m * 1000.0)),
            int(round(vn * 100.0)), int(round(ve * 100.0)), 0, int(round(heading_deg * 100.0)) % 36000),
        # ArduSub reports depth as VFR_HUD.alt (negative below the surface); QGC shows it so
        mav.MAVLink_vfr_hud_message(abs(speed), abs(speed), int(round(heading_deg)) % 360, 0,
                                    -depth_m, 0.0),
        mav.MAVLink_named_value_float_message(t_ms, SIGMA_NAME, state.position_sigma_m),
    ]


def sys_status(state_fresh: bool, pilot_fresh: bool, status: PilotStatus | None) -> Any:
    """SYS_STATUS: sensors healthy while states arrive; control loops healthy while the pilot
    reports a fresh state."""
    health = _SENSORS if state_fresh else 0
    enabled = _SENSORS
    if status is not None and status.mode in ("auto", "hold"):
        enabled |= _CONTROL
        if pilot_fresh and not status.state_stale:
            health |= _CONTROL
    return mav.MAVLink_sys_status_message(_SENSORS | _CONTROL, enabled, health, 0, 0, -1, -1,
                                          0, 0, 0, 0, 0, 0)


def origin_messages(origin: Origin, now_us: int) -> list[Any]:
    """GPS_GLOBAL_ORIGIN and HOME_POSITION (both the configured origin, at the surface)."""
    lat, lon, alt_mm = (int(round(origin.lat_deg * 1e7)), int(round(origin.lon_deg * 1e7)),
                        int(round(origin.alt_m * 1000.0)))
    return [mav.MAVLink_gps_global_origin_message(lat, lon, alt_mm, now_us),
            mav.MAVLink_home_position_message(lat, lon, alt_mm, 0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0],
                                              0.0, 0.0, 0.0, now_us)]


def mission_current(status: PilotStatus) -> Any:
    """MISSION_CURRENT: the item being flown (waypoint_index + 1, item 0 is home)."""
    total = status.waypoints_total
    if total == 0:
        return mav.MAVLink_mission_current_message(0, 0, mav.MISSION_STATE_NO_MISSION, 0)
    if status.mission_complete:
        state = mav.MISSION_STATE_COMPLETE
    elif status.mode == "auto":
        state = mav.MISSION_STATE_ACTIVE
    else:
        state = mav.MISSION_STATE_PAUSED if status.waypoint_index > 0 else mav.MISSION_STATE_NOT_STARTED
    seq = min(status.waypoint_index, total - 1) + 1
    return mav.MAVLink_mission_current_message(seq, total + 1, state,
                                               1 if status.mode == "auto" else 0)
