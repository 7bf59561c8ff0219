"""Waypoint guidance of thesis 5.5: piecewise-straight path, acceptance radius, 45 deg surge gate.

Positions in the T frame (x north, y east, z down, m); yaw in rad, 0 = north, clockwise positive.
The estimator's yaw is unwrapped (continuous), so the heading error is wrapped here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rovnav_pilot.mission import Mission


def wrap_pi(angle_rad: float) -> float:
    """``angle_rad`` wrapped to (-pi, pi]."""
    wrapped = math.fmod(angle_rad + math.pi, 2.0 * math.pi)
    if wrapped <= 0.0:
        wrapped += 2.0 * math.pi
    return wrapped - math.pi


def desired_yaw_rad(x_m: float, y_m: float, x_wp_m: float, y_wp_m: float) -> float:
    """Eq. 5.4: psi_d = atan2(y_wp - y, x_wp - x)."""
    return math.atan2(y_wp_m - y_m, x_wp_m - x_m)


@dataclass
class GuidanceOutput:
    """Setpoints for one step. ``yaw_setpoint_rad`` is unwrapped next to the current yaw
    (yaw + error), so it can be plotted against the estimator's continuous yaw."""

    yaw_setpoint_rad: float
    yaw_error_rad: float
    depth_setpoint_m: float
    distance_m: float
    surge_allowed: bool
    switched: bool


class Guidance:
    """Which waypoint is being approached and whether surge is gated.

    ``index`` is 0-based; it equals ``len(mission.waypoints)`` once the mission is complete.
    """

    def __init__(self, mission: Mission):
        self.mission = mission
        self.index = 0
        self.gated = True  # at the start, as after a switch: turn on the spot first

    @property
    def complete(self) -> bool:
        return self.index >= len(self.mission.waypoints)

    def restart(self) -> None:
        self.index = 0
        self.gated = True

    def regate(self) -> None:
        self.gated = True

    def step(self, x_m: float, y_m: float, yaw_rad: float, gate_rad: float) -> GuidanceOutput | None:
        """Advance past every waypoint whose acceptance radius contains (x, y), then give the
        setpoints towards the current one; None once the last waypoint has been reached."""
        switched = False
        wps = self.mission.waypoints
        while self.index < len(wps):
            wp = wps[self.index]
            if math.hypot(wp.x_m - x_m, wp.y_m - y_m) > wp.radius_m:
                break
            self.index += 1
            self.gated = True
            switched = True
        if self.complete:
            return None
        wp = wps[self.index]
        # Eq. 5.5 with the error wrapped: yaw is continuous, psi_d is in (-pi, pi].
        error = wrap_pi(desired_yaw_rad(x_m, y_m, wp.x_m, wp.y_m) - yaw_rad)
        if self.gated and abs(error) < gate_rad:
            self.gated = False
        return GuidanceOutput(
            yaw_setpoint_rad=yaw_rad + error, yaw_error_rad=error, depth_setpoint_m=wp.z_m,
            distance_m=math.hypot(wp.x_m - x_m, wp.y_m - y_m), surge_allowed=not self.gated,
            switched=switched,
        )
