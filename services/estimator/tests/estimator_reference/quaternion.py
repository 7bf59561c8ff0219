"""Unit quaternions in plain floats (the hot path: a numpy call costs more than this arithmetic).

Convention: Hamilton product, ``q = (w, x, y, z)``, ``q`` is the attitude of BODY in the T frame
(x north, y east, z down): ``v_T = R(q) v_BODY``, the same rotation as
:func:`rovnav.protocol.frames.rotation_zyx` (R = Rz(yaw) Ry(pitch) Rx(roll)).
"""

from __future__ import annotations

import math

Quat = tuple[float, float, float, float]
Mat3 = tuple[float, float, float, float, float, float, float, float, float]  # row-major


def multiply(a: Quat, b: Quat) -> Quat:
    """a ⊗ b (apply b first, then a, for frame-to-frame rotations)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def normalized(q: Quat) -> Quat:
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if not n > 0.0 or not math.isfinite(n):
        raise ValueError(f"cannot normalise quaternion {q!r}")
    s = (1.0 if q[0] >= 0.0 else -1.0) / n  # keep w >= 0: one representative per rotation
    return (q[0] * s, q[1] * s, q[2] * s, q[3] * s)


def from_rotation_vector(rx: float, ry: float, rz: float) -> Quat:
    """exp(theta / 2): the rotation by |theta| rad about theta / |theta|."""
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if angle < 1e-9:
        # second-order series; exact to rounding at these angles
        return normalized((1.0 - angle * angle / 8.0, 0.5 * rx, 0.5 * ry, 0.5 * rz))
    s = math.sin(0.5 * angle) / angle
    return (math.cos(0.5 * angle), rx * s, ry * s, rz * s)


def from_euler_zyx(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Quat:
    cr, sr = math.cos(roll_rad / 2), math.sin(roll_rad / 2)
    cp, sp = math.cos(pitch_rad / 2), math.sin(pitch_rad / 2)
    cy, sy = math.cos(yaw_rad / 2), math.sin(yaw_rad / 2)
    return normalized((cy * cp * cr + sy * sp * sr, cy * cp * sr - sy * sp * cr,
                       cy * sp * cr + sy * cp * sr, sy * cp * cr - cy * sp * sr))


def rotation_matrix(q: Quat) -> Mat3:
    """R(q), row-major 9-tuple: v_T = R v_BODY."""
    w, x, y, z = q
    return (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y))


def euler_zyx(r: Mat3) -> tuple[float, float, float]:
    """(roll, pitch, yaw) rad of a rotation matrix; yaw in (-pi, pi]."""
    roll = math.atan2(r[7], r[8])
    pitch = -math.asin(max(-1.0, min(1.0, r[6])))
    yaw = math.atan2(r[3], r[0])
    return roll, pitch, yaw
