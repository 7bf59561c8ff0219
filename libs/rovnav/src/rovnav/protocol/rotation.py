"""The zyx rotation of thesis 2.1 in plain Python: R = Rz(psi) Ry(theta) Rx(phi) as rows.

The gateway scales every navigation-module sample with the IMU's mounting rotation; doing that
without numpy keeps numpy (tens of MB and a slow import) out of the gateway. :mod:`frames`
builds its numpy matrices from the same rows, so both agree to the last bit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

Rows = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]

# The thesis's mounting: y_s along y_b, x_s and z_s opposite x_b and z_b, a rotation of pi
# about y. Expressed as (roll, pitch, yaw) of S in BODY.
THESIS_MOUNTING_RPY_RAD = (0.0, math.pi, 0.0)


def rotation_zyx_rows(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Rows:
    """R such that v_to = R v_from, for the attitude (roll, pitch, yaw) of 'from' in 'to'."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    return ((cy * cp, -sy * cr + cy * sp * sr, sy * sr + cy * cr * sp),
            (sy * cp, cy * cr + sr * sp * sy, -cy * sr + sp * sy * cr),
            (-sp, cp * sr, cp * cr))


def mounting_rows(mounting_rpy_rad: tuple[float, float, float] = THESIS_MOUNTING_RPY_RAD) -> Rows:
    """R_body_from_sensor with the exact axis swaps exact (|r| < 1e-12 set to 0)."""
    rows = rotation_zyx_rows(*mounting_rpy_rad)
    a, b, c = (tuple(0.0 if abs(v) < 1e-12 else v for v in row) for row in rows)
    return (a, b, c)  # type: ignore[return-value]


def apply(r: Sequence[Sequence[float]], v: Sequence[float]) -> list[float]:
    """R v for a 3x3 R (rows) and a 3-vector."""
    (r0, r1, r2), (x, y, z) = r, v  # unrolled: two calls per navigation-module sample
    return [r0[0] * x + r0[1] * y + r0[2] * z, r1[0] * x + r1[1] * y + r1[2] * z,
            r2[0] * x + r2[1] * y + r2[2] * z]
