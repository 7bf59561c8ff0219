"""Simulator settings, checked once at start-up (``rovnav.config``)."""

from __future__ import annotations

from dataclasses import dataclass

from rovnav.config import param
from rovnav.errors import ConfigError


@dataclass
class SimConfig:
    seed: int = param(0, min=0, help="seed of every random process (noise, biases)")
    start_x_m: float = param(0.0, unit="m", help="start north, T frame")
    start_y_m: float = param(0.0, unit="m", help="start east, T frame")
    start_z_m: float = param(0.0, unit="m", min=0.0, max=58.5, help="start depth")
    start_yaw_rad: float = param(0.0, unit="rad", help="start heading (0 = north, clockwise)")
    current_north_m_s: float = param(0.0, unit="m/s", min=-2.0, max=2.0, help="water current")
    current_east_m_s: float = param(0.0, unit="m/s", min=-2.0, max=2.0, help="water current")
    tether_enabled: bool = param(True, help="apply the tether drag")
    tether_length_m: float = param(0.0, unit="m", min=0.0, max=76.2,
                                   help="paid out; the deployed length is at least the distance")
    tether_diameter_m: float = param(0.0075, unit="m", min=0.001, max=0.05)
    tether_normal_drag_coefficient: float = param(1.2, min=0.0, max=3.0)
    deploy_x_m: float = param(0.0, unit="m", help="where the tether enters the water, north")
    deploy_y_m: float = param(0.0, unit="m", help="where the tether enters the water, east")
    buoyancy_n: float = param(0.15, unit="N", min=-5.0, max=5.0, help="net upward force")
    imu_noise: bool = param(True, help="ADIS16354 white noise")
    imu_bias: bool = param(True, help="gyro turn-on bias and in-run wander")
    gyro_turn_on_bias_deg_s: float = param(0.2, unit="deg/s", min=0.0, max=5.0,
                                           help="1-sigma turn-on bias per axis")
    compass_noise: bool = param(True, help="OS4000-T 1.5 deg rms noise")
    compass_rate_hz: float = param(10.0, unit="Hz", min=1.0, max=40.0)
    pressure_noise: bool = param(True, help="pressure noise and speed-induced error")
    navmodule_muted: bool = param(False, help="the navigation module off the CAN bus (sends and "
                                  "hears nothing), so a replayed CAN log drives the gateway")
    navmodule_rate_hz: float = param(100.0, unit="Hz", min=1.0, max=905.0,
                                     help="master routine rate at boot")
    plant_dt_s: float = param(0.001, unit="s", min=1e-4, max=0.01, help="integration step")
    icb_control_window_s: float = param(5.0, unit="s", min=0.0, max=60.0,
                                        help="ICB waits this long after power-on for the PC")
    seabed_depth_m: float = param(20.0, unit="m", min=0.5, max=1000.0,
                                  help="flat seabed depth (T-frame z): the DVL's bottom")
    dvl_enabled: bool = param(False, help="simulate a Water Linked DVL A50 (bottom track)")
    dvl_invalid_fraction: float = param(0.02, min=0.0, max=1.0,
                                        help="share of pings without bottom lock at random")
    dvl_noise: bool = param(True, help="DVL noise, scale error and random lock losses")
    usbl_enabled: bool = param(False, help="simulate a Water Linked Underwater GPS (USBL)")
    usbl_rate_hz: float = param(1.0, unit="Hz", min=0.1, max=10.0, help="acoustic fix rate")
    usbl_outlier_fraction: float = param(0.02, min=0.0, max=1.0,
                                         help="share of fixes 10-20 m off (multipath)")
    usbl_dropout_fraction: float = param(0.05, min=0.0, max=1.0, help="share of fixes lost")
    usbl_noise: bool = param(True, help="USBL noise, latency jitter, outliers and dropouts")
    usbl_topside_x_m: float = param(0.0, unit="m", help="USBL topside transceiver, north")
    usbl_topside_y_m: float = param(0.0, unit="m", help="USBL topside transceiver, east")
    usbl_topside_heading_deg: float = param(0.0, unit="deg", min=-360.0, max=360.0,
                                            help="topside forward mark (acoustic x), from north")
    speed: float = param(1.0, min=0.1, max=50.0, help="live shell: simulated s per wall s")

    def check(self) -> None:
        if self.plant_dt_s * self.navmodule_rate_hz > 1.0:
            raise ConfigError("plant_dt_s must be shorter than one navmodule period")
