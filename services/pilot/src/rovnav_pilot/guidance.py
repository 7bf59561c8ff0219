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


@dataclass(frozen=True)
class LegPosition:
    """Where (x, y) is relative to the leg from ``start`` to ``end`` (T frame, m).

    ``path_angle_rad`` is the leg's direction (pi_h), ``cross_track_m`` the signed distance from
    the leg's line (+ = starboard of it, looking along the leg), ``remaining_m`` the along-track
    distance still to go to the leg's end (negative once past it), ``length_m`` the leg's length.
    """

    path_angle_rad: float
    cross_track_m: float
    remaining_m: float
    length_m: float


def leg_position(start_xy_m: tuple[float, float], end_xy_m: tuple[float, float],
                 x_m: float, y_m: float) -> LegPosition:
    """Fossen's path-fixed coordinates: y_e = -(x - x_k) sin pi_h + (y - y_k) cos pi_h."""
    (x0, y0), (x1, y1) = start_xy_m, end_xy_m
    length_m = math.hypot(x1 - x0, y1 - y0)
    if length_m < 1e-9:  # a leg of no length has no direction: measure from its point
        return LegPosition(math.atan2(y1 - y_m, x1 - x_m), 0.0, math.hypot(x1 - x_m, y1 - y_m), 0.0)
    pi_h = math.atan2(y1 - y0, x1 - x0)
    dx, dy = x_m - x0, y_m - y0
    cross = -dx * math.sin(pi_h) + dy * math.cos(pi_h)
    along = dx * math.cos(pi_h) + dy * math.sin(pi_h)
    return LegPosition(pi_h, cross, length_m - along, length_m)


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
    cross_track_m: float = 0.0  # from the current leg's line, + = starboard of it
    along_track_remaining_m: float = 0.0  # to the leg's end, along it
    surge_scale: float = 1.0  # fraction of the surge gain to use while surge is allowed


class Guidance:
    """Which waypoint is being approached and whether surge is gated.

    ``index`` is 0-based; it equals ``len(mission.waypoints)`` once the mission is complete.
    """

    def __init__(self, mission: Mission, start_xy_m: tuple[float, float] = (0.0, 0.0)):
        self.mission = mission
        self.index = 0
        self.gated = True  # at the start, as after a switch: turn on the spot first
        # where the current leg began: only reported (cross-track), the thesis steers by atan2
        self.leg_start_xy_m = start_xy_m

    @property
    def complete(self) -> bool:
        return self.index >= len(self.mission.waypoints)

    def restart(self, start_xy_m: tuple[float, float] | None = None) -> None:
        self.index = 0
        self.regate(start_xy_m)

    def regate(self, start_xy_m: tuple[float, float] | None = None) -> None:
        """Close the surge gate; the first leg starts at ``start_xy_m`` if given (AUTO entry)."""
        self.gated = True
        if start_xy_m is not None and self.index == 0:
            self.leg_start_xy_m = start_xy_m

    def advance(self, x_m: float, y_m: float) -> bool:
        """Move past every waypoint whose acceptance radius contains (x, y); True if any."""
        switched = False
        wps = self.mission.waypoints
        while self.index < len(wps):
            wp = wps[self.index]
            if math.hypot(wp.x_m - x_m, wp.y_m - y_m) > wp.radius_m:
                break
            self.leg_start_xy_m = (wp.x_m, wp.y_m)
            self.index += 1
            self.gated = True
            switched = True
        return switched

    def gate(self, error_rad: float, gate_rad: float) -> bool:
        """Open the surge gate once |yaw error| < gate; True if surge is allowed."""
        if self.gated and abs(error_rad) < gate_rad:
            self.gated = False
        return not self.gated

    def step(self, x_m: float, y_m: float, yaw_rad: float, gate_rad: float,
             dt_s: float = 0.0) -> GuidanceOutput | None:
        """Advance past every waypoint whose acceptance radius contains (x, y), then give the
        setpoints towards the current one; None once the last waypoint has been reached.
        (``dt_s`` is unused: the thesis's law has no state of its own.)"""
        switched = self.advance(x_m, y_m)
        if self.complete:
            return None
        wp = self.mission.waypoints[self.index]
        # Eq. 5.5 with the error wrapped: yaw is continuous, psi_d is in (-pi, pi].
        error = wrap_pi(desired_yaw_rad(x_m, y_m, wp.x_m, wp.y_m) - yaw_rad)
        leg = leg_position(self.leg_start_xy_m, (wp.x_m, wp.y_m), x_m, y_m)
        return GuidanceOutput(
            yaw_setpoint_rad=yaw_rad + error, yaw_error_rad=error, depth_setpoint_m=wp.z_m,
            distance_m=math.hypot(wp.x_m - x_m, wp.y_m - y_m), surge_allowed=self.gate(error, gate_rad),
            switched=switched, cross_track_m=leg.cross_track_m, along_track_remaining_m=leg.remaining_m,
        )
