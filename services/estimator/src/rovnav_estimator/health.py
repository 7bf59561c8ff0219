"""The estimator watching itself: is a state one the vehicle may act on?

A Kalman filter fed a parameter at the edge of its range, or a sensor gone wild, can run its
covariance to infinity and its state to NaN; from then on every later state is NaN too (NaN
never leaves a filter). :func:`unhealthy_reason` tells such a state from a sound one, and the
core (:meth:`rovnav_estimator.core.Estimator.update`) then drops the filter and re-aligns from
the next samples, as at start-up, instead of needing a process restart.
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


def _all_finite(values: Iterable[float]) -> bool:
    return all(math.isfinite(v) for v in values)


def unhealthy_reason(state: EstimatorState) -> str:
    """Why ``state`` must not be used (``""`` if it may): ``non_finite`` or ``diverged``."""
    scalars = (state.roll_rad, state.pitch_rad, state.yaw_rad, state.x_m, state.y_m, state.z_m,
               state.position_sigma_m)
    if not (_all_finite(scalars) and _all_finite(state.covariance_diag)
            and _all_finite(state.gyro_bias_rad_s) and _all_finite(state.position_cov_m2)):
        return "non_finite"
    if max(abs(v) for v in state.covariance_diag) > MAX_VARIANCE \
            or max(abs(v) for v in state.gyro_bias_rad_s) > MAX_GYRO_BIAS_RAD_S \
            or max(abs(state.x_m), abs(state.y_m)) > MAX_POSITION_M:
        return "diverged"
    return ""
