"""Line-of-sight path following along each leg of the mission, plain (LOS) or integral (ILOS).

The thesis's guidance (:mod:`rovnav_pilot.guidance`) points the bow at the next waypoint, so a
cross current or the tether's pull bends every leg into an arc. Here the vehicle follows the
*line* from the previous waypoint to the next one (Fossen, Handbook of Marine Craft
Hydrodynamics and Motion Control, ch. 12; MSS toolbox ``LOSchi.m``/``ILOSpsi.m``):

    pi_h  = atan2(y_k+1 - y_k, x_k+1 - x_k)                   path angle of the leg
    y_e   = -(x - x_k) sin(pi_h) + (y - y_k) cos(pi_h)        cross-track error (+ = starboard of it)
    s     =  (x - x_k) cos(pi_h) + (y - y_k) sin(pi_h)        along-track distance from the leg start
    psi_d = pi_h - atan((y_e + kappa y_int) / Delta)          LOS (kappa = 0) or ILOS heading

with the integral state of Borhaug, Pavlov and Pettersen (2008), which stays bounded by design:

    d y_int / dt = Delta y_e / (Delta^2 + (y_e + kappa y_int)^2)

Steering the *heading* rather than the course, a constant side force (current, tether) leaves
plain LOS with a steady cross-track offset; the integral term learns the crab angle that cancels
it. Frames as everywhere: T frame x north, y east (m); yaw clockwise from north (rad).

The first leg starts where the vehicle was when AUTO began (``restart``/``regate`` with the
position). A waypoint is reached, exactly as in the thesis's guidance, when the vehicle is inside
its acceptance radius; once the vehicle is past the end of a leg without having reached it, it
steers straight at the waypoint (as the thesis does) instead of following the line beyond it.
"""

from __future__ import annotations

import math

from rovnav_pilot.guidance import Guidance, GuidanceOutput, desired_yaw_rad, leg_position, wrap_pi
from rovnav_pilot.mission import Mission

# The integral state is bounded by its dynamics; this guards against a mission that keeps the
# vehicle pinned off the line (a current stronger than the vehicle), in metres.
Y_INT_LIMIT_M = 50.0


def _check_tuning(lookahead_m: float, kappa: float) -> None:
    if not (isinstance(lookahead_m, (int, float)) and math.isfinite(lookahead_m) and lookahead_m > 0.0):
        raise ValueError(f"lookahead_m must be a finite number > 0, got {lookahead_m!r}")
    if not (isinstance(kappa, (int, float)) and math.isfinite(kappa) and kappa >= 0.0):
        raise ValueError(f"kappa must be a finite number >= 0, got {kappa!r}")


class LosGuidance(Guidance):
    """LOS/ILOS: the waypoint bookkeeping of :class:`Guidance`, a different heading law.

    ``lookahead_m`` is Delta; ``kappa`` the integral gain (0 gives plain LOS).
    """

    def __init__(self, mission: Mission, lookahead_m: float = 3.0, kappa: float = 0.0,
                 start_xy_m: tuple[float, float] = (0.0, 0.0)):
        _check_tuning(lookahead_m, kappa)
        super().__init__(mission, start_xy_m)
        self.lookahead_m, self.kappa = float(lookahead_m), float(kappa)
        self.y_int_m = 0.0

    def tune(self, lookahead_m: float, kappa: float) -> None:
        _check_tuning(lookahead_m, kappa)
        self.lookahead_m, self.kappa = float(lookahead_m), float(kappa)

    def regate(self, start_xy_m: tuple[float, float] | None = None) -> None:
        super().regate(start_xy_m)
        self.y_int_m = 0.0

    def advance(self, x_m: float, y_m: float) -> bool:
        switched = super().advance(x_m, y_m)
        if switched:
            self.y_int_m = 0.0  # a new leg has its own offset
        return switched

    def step(self, x_m: float, y_m: float, yaw_rad: float, gate_rad: float,
             dt_s: float = 0.0) -> GuidanceOutput | None:
        """Setpoints along the current leg after ``dt_s`` seconds (for the integral); None once
        the last waypoint has been reached."""
        switched = self.advance(x_m, y_m)
        if self.complete:
            return None
        wp = self.mission.waypoints[self.index]
        leg = leg_position(self.leg_start_xy_m, (wp.x_m, wp.y_m), x_m, y_m)
        if leg.length_m == 0.0 or leg.remaining_m <= 0.0:
            # no line to follow, or past its end outside the acceptance circle: go for the point
            psi_d = desired_yaw_rad(x_m, y_m, wp.x_m, wp.y_m)
        else:
            delta, y_e = self.lookahead_m, leg.cross_track_m
            if self.kappa > 0.0 and not self.gated and dt_s > 0.0:
                e = y_e + self.kappa * self.y_int_m
                self.y_int_m += delta * y_e / (delta * delta + e * e) * dt_s
                self.y_int_m = max(-Y_INT_LIMIT_M, min(Y_INT_LIMIT_M, self.y_int_m))
            psi_d = leg.path_angle_rad - math.atan((y_e + self.kappa * self.y_int_m) / delta)
        error = wrap_pi(psi_d - yaw_rad)
        return GuidanceOutput(
            yaw_setpoint_rad=yaw_rad + error, yaw_error_rad=error, depth_setpoint_m=wp.z_m,
            distance_m=math.hypot(wp.x_m - x_m, wp.y_m - y_m), surge_allowed=self.gate(error, gate_rad),
            switched=switched, cross_track_m=leg.cross_track_m, along_track_remaining_m=leg.remaining_m,
        )
