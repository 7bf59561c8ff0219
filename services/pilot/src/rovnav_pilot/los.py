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
position). A waypoint is reached when the vehicle is inside its acceptance radius *or* has crossed
the line through the waypoint square to the leg (along-track distance to go <= 0): Fossen's
along-track switching, and ArduPilot's "passed the finish line" (AP_Mission / L1). Turning back for a
waypoint missed by a few decimetres (the thesis's rule) flies a loop off the path whose cross-track
error the next leg pays for.

Course, not heading: given the navigation filter's surge speed and water current, psi_d above is
taken as the desired *course* and the heading is offset by the crab angle that makes the velocity
over ground point along it (:func:`crab_angle_rad`; Fossen's chi_d = psi_d + beta). Without an
estimate of the current (dead reckoning, or a filter that cannot observe it) the offset is zero and
the integral alone removes the side force; with DVL or USBL aiding the current is known at the
start of each leg, before the integral (reset per leg) has learnt it.
"""

from __future__ import annotations

import math

from rovnav_pilot.guidance import Guidance, GuidanceOutput, desired_yaw_rad, leg_position, wrap_pi
from rovnav_pilot.mission import Mission

# The integral state is bounded by its dynamics; this guards against a mission that keeps the
# vehicle pinned off the line (a current stronger than the vehicle), in metres.
Y_INT_LIMIT_M = 50.0
# Below this speed through the water there is no course to correct the heading for.
MIN_CRAB_SPEED_M_S = 0.1


def _check_tuning(lookahead_m: float, kappa: float) -> None:
    if not (isinstance(lookahead_m, (int, float)) and math.isfinite(lookahead_m) and lookahead_m > 0.0):
        raise ValueError(f"lookahead_m must be a finite number > 0, got {lookahead_m!r}")
    if not (isinstance(kappa, (int, float)) and math.isfinite(kappa) and kappa >= 0.0):
        raise ValueError(f"kappa must be a finite number >= 0, got {kappa!r}")


def crab_angle_rad(course_rad: float, u_m_s: float, v_m_s: float, current_n_m_s: float,
                   current_e_m_s: float, min_speed_m_s: float = MIN_CRAB_SPEED_M_S) -> float:
    """Heading minus course that makes the velocity over ground point along ``course_rad``.

    Velocity over ground = R(psi) (u, v) + current. With the speed through the water
    U = |(u, v)| and its sideslip beta = atan2(v, u), the heading psi = chi - beta - asin(c / U)
    cancels the current's component c across the course (c > 0 pushes to starboard of it).
    Zero below ``min_speed_m_s`` of surge (turning on the spot or going astern: no course to
    hold through the bow) and for a non-finite input; the current's share is limited to
    asin(0.9), so a current near the vehicle's speed gives a steep crab, not NaN.
    """
    speed = math.hypot(u_m_s, v_m_s)
    if not (u_m_s >= min_speed_m_s and math.isfinite(speed)):  # also catches NaN; not astern
        return 0.0
    across = -current_n_m_s * math.sin(course_rad) + current_e_m_s * math.cos(course_rad)
    if not math.isfinite(across):  # before the clamp: min/max would turn NaN into a bound
        return 0.0
    ratio = max(-0.9, min(0.9, across / speed))
    return -math.atan2(v_m_s, u_m_s) - math.asin(ratio)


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
        """Move past every waypoint whose acceptance radius contains (x, y), or whose leg the
        vehicle has run past the end of; True if any."""
        switched = super().advance(x_m, y_m)
        wps = self.mission.waypoints
        while self.index < len(wps):
            wp = wps[self.index]
            leg = leg_position(self.leg_start_xy_m, (wp.x_m, wp.y_m), x_m, y_m)
            # a leg of no length (a repeated waypoint) ends where it starts: passed with it
            if leg.length_m > 0.0 and leg.remaining_m > 0.0:
                break
            self.leg_start_xy_m = (wp.x_m, wp.y_m)
            self.index += 1
            self.gated = True
            switched = True
        if switched:
            self.y_int_m = 0.0  # a new leg has its own offset
        return switched

    def step(self, x_m: float, y_m: float, yaw_rad: float, gate_rad: float,
             dt_s: float = 0.0, velocity: tuple[float, float, float, float] | None = None
             ) -> GuidanceOutput | None:
        """Setpoints along the current leg after ``dt_s`` seconds (for the integral); None once
        the last waypoint has been reached. ``velocity`` = (surge, sway through the water,
        current north, current east) in m/s from the navigation filter, if any: the heading
        then holds the LOS *course* (:func:`crab_angle_rad`)."""
        switched = self.advance(x_m, y_m)
        if self.complete:
            return None
        wp = self.mission.waypoints[self.index]
        leg = leg_position(self.leg_start_xy_m, (wp.x_m, wp.y_m), x_m, y_m)
        if leg.length_m == 0.0:
            # no line to follow: go for the point
            psi_d = desired_yaw_rad(x_m, y_m, wp.x_m, wp.y_m)
        else:
            delta, y_e = self.lookahead_m, leg.cross_track_m
            if self.kappa > 0.0 and not self.gated and dt_s > 0.0:
                e = y_e + self.kappa * self.y_int_m
                self.y_int_m += delta * y_e / (delta * delta + e * e) * dt_s
                self.y_int_m = max(-Y_INT_LIMIT_M, min(Y_INT_LIMIT_M, self.y_int_m))
            psi_d = leg.path_angle_rad - math.atan((y_e + self.kappa * self.y_int_m) / delta)
            if velocity is not None and not self.gated:
                psi_d += crab_angle_rad(psi_d, *velocity)
        error = wrap_pi(psi_d - yaw_rad)
        return GuidanceOutput(
            yaw_setpoint_rad=yaw_rad + error, yaw_error_rad=error, depth_setpoint_m=wp.z_m,
            distance_m=math.hypot(wp.x_m - x_m, wp.y_m - y_m), surge_allowed=self.gate(error, gate_rad),
            switched=switched, cross_track_m=leg.cross_track_m, along_track_remaining_m=leg.remaining_m,
        )
