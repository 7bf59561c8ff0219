"""The estimator watching itself: is a state one the vehicle may act on?

A Kalman filter fed a parameter at the edge of its range, or a sensor gone wild, can run its
covariance to infinity and its state to NaN; from then on every later state is NaN too (NaN
never leaves a filter). :func:`unhealthy_reason` tells such a state from a sound one, and the
core (:meth:`rovnav_estimator.core.Estimator.update`) then drops the filter and re-aligns from
the next samples, as at start-up, instead of needing a process restart. A filter step that
raises on such numbers (a rotation by an infinite angle) is handled the same way
(``filter_error``). :func:`sample_in_range` keeps samples the module cannot produce out of the
filter in the first place.
"""

from __future__ import annotations

import math
from typing import Iterable

from rovnav.messages import EstimatorState

# Bounds far outside anything a working filter reaches: an attitude variance of 1e4 rad^2 means
# nothing is known; a gyro bias of 10 rad/s is 570 deg/s, above the ADIS16354's 300 deg/s range.
MAX_VARIANCE = 1e4
MAX_GYRO_BIAS_RAD_S = 10.0
MAX_POSITION_M = 1e6  # a dead reckoning this far out has diverged (the tether is 76 m)
MAX_YAW_RAD = 1e6  # the yaw is continuous (unwrapped), but 160 000 turns is not a heading


def _all_finite(values: Iterable[float]) -> bool:
    return all(math.isfinite(v) for v in values)


def sample_in_range(gyro_body_rad_s: Iterable[float], accel_body_m_s2: Iterable[float],
                    gyro_range_rad_s: float, accel_range_m_s2: float) -> bool:
    """The IMU values are ones the IMU can produce (finite ones are checked before); the
    ranges are the estimator's ``imu_gyro_range_rad_s`` and ``imu_accel_range_m_s2``."""
    return all(abs(v) <= gyro_range_rad_s for v in gyro_body_rad_s) \
        and all(abs(v) <= accel_range_m_s2 for v in accel_body_m_s2)


def unhealthy_reason(state: EstimatorState) -> str:
    """Why ``state`` must not be used (``""`` if it may): ``non_finite`` or ``diverged``."""
    cov, bias, pos_cov = state.covariance_diag, state.gyro_bias_rad_s, state.position_cov_m2
    # Built for every published state (up to 3 620/s), so the common case is one sum: a sum
    # of finite numbers is finite unless it overflows, and any NaN or inf makes it non-finite.
    # Only a non-finite sum needs the element-wise look (an overflow alone is not a NaN).
    total = (state.roll_rad + state.pitch_rad + state.yaw_rad + state.yaw_unfiltered_rad
             + state.x_m + state.y_m + state.z_m + state.position_sigma_m
             + sum(cov) + sum(bias) + sum(pos_cov))
    if not math.isfinite(total):
        scalars = (state.roll_rad, state.pitch_rad, state.yaw_rad, state.yaw_unfiltered_rad,
                   state.x_m, state.y_m, state.z_m, state.position_sigma_m)
        if not (_all_finite(scalars) and _all_finite(cov) and _all_finite(bias)
                and _all_finite(pos_cov)):
            return "non_finite"
    if max(map(abs, cov)) > MAX_VARIANCE \
            or max(map(abs, bias)) > MAX_GYRO_BIAS_RAD_S \
            or max(abs(state.x_m), abs(state.y_m)) > MAX_POSITION_M \
            or max(abs(state.yaw_rad), abs(state.yaw_unfiltered_rad)) > MAX_YAW_RAD:
        return "diverged"
    return ""
