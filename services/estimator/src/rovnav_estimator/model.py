"""The filter model of thesis 5.4 and the measurements of thesis 2.2 ("INS Alignment").

Per axis (roll, pitch, yaw) the model is direct integration with a Markov gyro bias::

    theta_dot = omega* + b + w1        b_dot = -b / T + w2        y = theta + v

State order x = [roll, b_roll, pitch, b_pitch, yaw, b_yaw]; input u = omega* (rad/s, the BODY
gyro rates rotated by R(roll, pitch, 0), eq. 2.7); measurement z = [roll, pitch, yaw] (rad).
Note the sign in the thesis model: ``b`` is what is *added* to the gyro, so it converges to minus
the sensor's bias.
"""

from __future__ import annotations

import math

import numpy as np
from rovnav.protocol.frames import rotation_zyx

# H selects roll, pitch and yaw (thesis 5.4).
H = np.array([
    [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
])

GRAVITY_M_S2 = 9.81


def measurement_matrix(use_tilt: bool, use_compass: bool) -> np.ndarray:
    """H with the rows of unavailable measurements zeroed, shape (3, 6).

    A zero row gives that measurement exactly zero gain, so the update leaves its states as
    predicted (filterpy needs a fixed-size z; the matching z entry must be 0).
    """
    h = H.copy()
    if not use_tilt:
        h[0, :] = 0.0
        h[1, :] = 0.0
    if not use_compass:
        h[2, :] = 0.0
    return h


H_NO_COMPASS = measurement_matrix(True, False)


def transition_matrix(dt_s: float, time_constants_s: tuple[float, float, float]) -> np.ndarray:
    """phi_k = e^{A dT}: block-diagonal [[1, T(1 - e^{-dT/T})], [0, e^{-dT/T}]], shape (6, 6)."""
    if not (dt_s >= 0.0 and math.isfinite(dt_s)):
        raise ValueError(f"dt_s must be finite and >= 0, got {dt_s!r}")
    phi = np.zeros((6, 6))
    for i, tau in enumerate(time_constants_s):
        decay = math.exp(-dt_s / tau)
        r = 2 * i
        phi[r, r] = 1.0
        phi[r, r + 1] = tau * (1.0 - decay)
        phi[r + 1, r + 1] = decay
    return phi


def input_matrix(dt_s: float) -> np.ndarray:
    """Delta_k = (int_0^dT e^{A tau} dtau) B: dT in rows 0, 2, 4 (one column per axis), (6, 3)."""
    if not (dt_s >= 0.0 and math.isfinite(dt_s)):
        raise ValueError(f"dt_s must be finite and >= 0, got {dt_s!r}")
    delta = np.zeros((6, 3))
    delta[0, 0] = delta[2, 1] = delta[4, 2] = dt_s
    return delta


def tilt_from_specific_force(accel_body_m_s2) -> tuple[float, float]:
    """(roll_rad, pitch_rad) from one accelerometer reading, eqs. 2.5 and 2.6.

    The equations are written for the gravity vector g_b; the accelerometer gives specific
    force f_b = a - g, which at rest is -g_b (level: [0, 0, -9.81] in BODY, z down).
    """
    a = accel_body_m_s2
    gx, gy, gz = -float(a[0]), -float(a[1]), -float(a[2])  # per sample: no generator
    roll = math.atan2(gy, gz)
    pitch = math.atan2(-gx, math.hypot(gy, gz))
    return roll, pitch


def rates_to_tangent(gyro_body_rad_s, roll_rad: float, pitch_rad: float) -> np.ndarray:
    """Eq. 2.7: omega* = R(roll, pitch, 0) @ omega_body, rad/s, shape (3,)."""
    return rotation_zyx(roll_rad, pitch_rad, 0.0) @ np.asarray(gyro_body_rad_s, dtype=float)


def tilt_compensated_heading(mag_body, roll_rad: float, pitch_rad: float) -> float:
    """Magnetic heading (rad, yaw convention: 0 north, clockwise positive) from a BODY
    magnetometer vector, levelled with the given roll and pitch (any field unit)."""
    m_level = rotation_zyx(roll_rad, pitch_rad, 0.0) @ np.asarray(mag_body, dtype=float)
    # Levelled, the horizontal field seen from a vehicle at yaw psi is B_h [cos psi, -sin psi].
    return math.atan2(-m_level[1], m_level[0])
