"""Calibration at rest (thesis 2.2 "INS Alignment", coarse step): average N samples.

Surface pressure = mean ``pressure_pa``; initial gyro bias = mean gyro (BODY); roll/pitch from
the mean specific force (eqs. 2.5, 2.6); yaw from the compass (circular mean of the valid
headings). Refuses, with a :class:`RequestError` that says why, when there are no usable
samples or the vehicle is moving (spread of gyro or accelerometer too large).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from rovnav.errors import RequestError
from rovnav.messages import NavModuleSample

from rovnav_estimator.model import tilt_from_specific_force
from rovnav_estimator.params import EstimatorParams


@dataclass
class Alignment:
    """Result of a coarse alignment. yaw_rad is None when no valid compass heading came."""

    roll_rad: float
    pitch_rad: float
    yaw_rad: float | None
    gyro_bias_body_rad_s: list[float]
    surface_pa: float | None
    samples: int
    at_rest: bool


def sample_is_finite(s: NavModuleSample) -> bool:
    """IMU fields all finite and 3-vectors (the rest is checked where it is used)."""
    return (len(s.accel_body_m_s2) == 3 and len(s.gyro_body_rad_s) == 3
            and all(math.isfinite(v) for v in s.accel_body_m_s2)
            and all(math.isfinite(v) for v in s.gyro_body_rad_s))


def heading_usable(s: NavModuleSample) -> bool:
    return bool(s.compass_valid) and math.isfinite(s.heading_deg) and 0.0 <= s.heading_deg < 360.0


def mean_heading_rad(samples: list[NavModuleSample]) -> float | None:
    """Circular mean of the usable compass headings (rad in (-pi, pi]), None if none."""
    h = [math.radians(s.heading_deg) for s in samples if heading_usable(s)]
    if not h:
        return None
    return math.atan2(sum(math.sin(a) for a in h), sum(math.cos(a) for a in h))


def align(samples: list[NavModuleSample], params: EstimatorParams,
          require_rest: bool = True) -> Alignment:
    """Coarse alignment from ``samples``; with ``require_rest`` refuses a moving vehicle."""
    good = [s for s in samples if sample_is_finite(s)]
    if not good:
        raise RequestError(f"no usable navmodule samples to calibrate on (got {len(samples)})")
    accel = np.array([s.accel_body_m_s2 for s in good])
    gyro = np.array([s.gyro_body_rad_s for s in good])
    gyro_std = gyro.std(axis=0)
    accel_std = accel.std(axis=0)
    gyro_mean = gyro.mean(axis=0)
    accel_norm = float(np.linalg.norm(accel.mean(axis=0)))
    problems = []
    if float(gyro_std.max()) > params.calib_max_gyro_std_rad_s:
        problems.append(f"gyro spread {gyro_std.max():.4f} rad/s > {params.calib_max_gyro_std_rad_s}")
    if float(accel_std.max()) > params.calib_max_accel_std_m_s2:
        problems.append(f"accel spread {accel_std.max():.3f} m/s^2 > {params.calib_max_accel_std_m_s2}")
    if float(np.abs(gyro_mean).max()) > params.calib_max_gyro_mean_rad_s:
        problems.append(f"mean rate {np.abs(gyro_mean).max():.4f} rad/s > {params.calib_max_gyro_mean_rad_s}")
    if not 7.0 < accel_norm < 12.5:
        problems.append(f"mean specific force {accel_norm:.2f} m/s^2 is not gravity")
    at_rest = not problems
    if require_rest and problems:
        raise RequestError("vehicle is not at rest: " + "; ".join(problems))
    pressures = [s.pressure_pa for s in good if math.isfinite(s.pressure_pa) and s.pressure_pa > 0]
    roll, pitch = tilt_from_specific_force(accel.mean(axis=0))
    return Alignment(
        roll_rad=roll,
        pitch_rad=pitch,
        yaw_rad=mean_heading_rad(good),
        gyro_bias_body_rad_s=[float(v) for v in gyro_mean] if at_rest else [0.0, 0.0, 0.0],
        surface_pa=float(np.mean(pressures)) if pressures else None,
        samples=len(good),
        at_rest=at_rest,
    )
