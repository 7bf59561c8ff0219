"""Is the vehicle at rest? Neutral thrust and a quiet IMU for a while.

With both horizontal thrusters at neutral (as written) the vehicle is not driven through the
water, and a gyro near zero with a specific force near g says it is not turning or
accelerating either. Held for ``hold_s``, the estimator takes it as at rest: the thesis dead
reckoning stops adding its time term to the sigma (there is no unmodelled surge drift without
surge), and the navigation filter is told its velocity through the water is zero. What the
IMU cannot see is a steady drift *with* the water; with ``position = "model"`` that stays in
the sigma through the current's uncertainty (``nav_current_sigma0_m_s``, 0 for a tank).
"""

from __future__ import annotations

import math

GRAVITY_M_S2 = 9.81
SMOOTHING_S = 0.5


class RestDetector:
    """``observe`` per sample; ``at_rest`` once the conditions held for ``hold_s`` (0: never)."""

    def __init__(self, hold_s: float, gyro_rad_s: float, accel_m_s2: float,
                 thrust_deadband: float = 1e-3):
        if not (math.isfinite(hold_s) and hold_s >= 0.0):
            raise ValueError(f"hold_s must be >= 0, got {hold_s!r}")
        self.hold_s, self.gyro_rad_s, self.accel_m_s2 = hold_s, gyro_rad_s, accel_m_s2
        self.thrust_deadband = thrust_deadband
        self.quiet_s = 0.0
        self.at_rest = False
        self._gyro = [0.0, 0.0, 0.0]
        self._excess = 0.0

    def observe(self, gyro_rad_s, accel_m_s2, port: float, starboard: float, dt_s: float) -> bool:
        # the IMU's readings low-passed over SMOOTHING_S: single noisy samples (a MEMS gyro's
        # 0.6 deg/s) must not break a rest, a real turn or push still does within a second
        a = min(1.0, dt_s / SMOOTHING_S) if dt_s > 0.0 else 0.0
        g = self._gyro  # (per sample, up to 3 620/s: the three axes written out)
        g0, g1, g2 = g
        g[0] = g0 = g0 + (float(gyro_rad_s[0]) - g0) * a
        g[1] = g1 = g1 + (float(gyro_rad_s[1]) - g1) * a
        g[2] = g2 = g2 + (float(gyro_rad_s[2]) - g2) * a
        fx, fy, fz = accel_m_s2
        self._excess = excess = self._excess + (
            abs(math.sqrt(fx * fx + fy * fy + fz * fz) - GRAVITY_M_S2) - self._excess) * a
        quiet = (abs(port) <= self.thrust_deadband and abs(starboard) <= self.thrust_deadband
                 and g0 * g0 + g1 * g1 + g2 * g2 <= self.gyro_rad_s ** 2
                 and excess <= self.accel_m_s2)
        self.quiet_s = self.quiet_s + dt_s if quiet else 0.0
        self.at_rest = self.hold_s > 0.0 and self.quiet_s >= self.hold_s
        return self.at_rest
