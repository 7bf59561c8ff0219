"""Horizontal position by surge dead reckoning (thesis 5.4), with an honest uncertainty.

The thesis multiplies the surge command by the sample time and a scale and propagates that along
the estimated yaw: x += s cos(yaw) dt, y += s sin(yaw) dt (T frame: x north, y east).

It reports no uncertainty. Ours, since the last fix (calibration or an external position)::

    sigma^2 = sigma_fix^2 + (k_dist * d)^2 + (k_time * t)^2

with d the distance dead-reckoned (m) and t the time (s) since the fix, not counting time at
rest (neutral thrust, quiet IMU: :mod:`rovnav_estimator.rest`). Why this shape rather
than a random walk (sigma^2 growing linearly): the dominant errors are *persistent*, not white.
A wrong speed scale (the thesis saw mis-scaled edge lengths) and a heading offset (compass
deviation, tether pull) both give an error proportional to the distance travelled; an unmodelled
current or tether drift is a roughly constant velocity, so its error grows in proportion to
time. A random walk would grow like sqrt(t) and soon claim more certainty than the method has.
The two terms are independent, hence added in quadrature. Defaults (k_dist 0.2, k_time
0.05 m/s) are conservative guesses for a tethered mini-ROV; tune them with lab runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass
class PositionTracker:
    """Dead-reckoned position (m, T frame) and its 1-sigma horizontal uncertainty."""

    x_m: float = 0.0
    y_m: float = 0.0
    distance_since_fix_m: float = 0.0
    time_since_fix_s: float = 0.0
    sigma_fix_m: float = 0.0
    moving_time_s: float = 0.0  # time since the fix not at rest: the k_time term's t

    def step(self, speed_m_s: float, yaw_rad: float, dt_s: float, at_rest: bool = False) -> None:
        """Advance by ``dt_s`` at ``speed_m_s`` (signed, forward positive) along ``yaw_rad``.
        ``at_rest`` (neutral thrust, quiet IMU): no drift accrues in the time term."""
        self.x_m += speed_m_s * math.cos(yaw_rad) * dt_s
        self.y_m += speed_m_s * math.sin(yaw_rad) * dt_s
        self.distance_since_fix_m += abs(speed_m_s) * dt_s
        self.time_since_fix_s += dt_s
        if not at_rest:
            self.moving_time_s += dt_s

    def fix(self, x_m: float, y_m: float, sigma_m: float = 0.0) -> None:
        """An external position (or the calibration origin): restart the uncertainty."""
        self.x_m, self.y_m = float(x_m), float(y_m)
        self.distance_since_fix_m = 0.0
        self.time_since_fix_s = 0.0
        self.moving_time_s = 0.0
        self.sigma_fix_m = float(sigma_m)

    def sigma_m(self, k_dist: float, k_time_m_s: float) -> float:
        """1-sigma horizontal position uncertainty (m) under the model above."""
        return math.sqrt(self.sigma_fix_m ** 2 + (k_dist * self.distance_since_fix_m) ** 2
                         + (k_time_m_s * self.moving_time_s) ** 2)
