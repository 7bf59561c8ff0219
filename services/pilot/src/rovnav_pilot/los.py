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

Turns (what ArduPilot's waypoint navigation and Fossen's turn anticipation do, rather than the
thesis's stop-and-turn): a corner of up to ``LEAD_MAX_TURN_RAD`` is led, the switch to the next
leg coming ``turn_radius_m * tan(turn / 2)`` before the waypoint (where a circle of that radius
tangent to both legs leaves the first), at most half the leg; and the vehicle slows for a turn
rather than stopping: surge is full while |yaw error| < the gate, falls linearly to zero at twice
the gate, and is zero beyond (a turn on the spot, the surge gate closed: a lawnmower's 180 deg
turn is two 90 deg corners 5 m apart, each begun with surge near zero). With quadratic
propellers a turn under way is also quicker than one on the spot (the forward thruster's thrust
outweighs the weak reverse one). Measured on the simulator (pilot README) this takes 1-28 % off
every example mission against the stop-and-turn.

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
# Sharper corners are flown to the waypoint (radius or finish line) and turned mostly on the
# spot: leading a 150 deg turn by R tan(75 deg) = 3.7 R would leave the line for metres.
LEAD_MAX_TURN_RAD = math.radians(120.0)


def _check_tuning(lookahead_m: float, kappa: float, turn_radius_m: float) -> None:
    if not (isinstance(lookahead_m, (int, float)) and math.isfinite(lookahead_m) and lookahead_m > 0.0):
        raise ValueError(f"lookahead_m must be a finite number > 0, got {lookahead_m!r}")
    if not (isinstance(kappa, (int, float)) and math.isfinite(kappa) and kappa >= 0.0):
        raise ValueError(f"kappa must be a finite number >= 0, got {kappa!r}")
    if not (isinstance(turn_radius_m, (int, float)) and math.isfinite(turn_radius_m)
            and turn_radius_m >= 0.0):
        raise ValueError(f"turn_radius_m must be a finite number >= 0, got {turn_radius_m!r}")


def turn_angle_rad(a_xy_m: tuple[float, float], b_xy_m: tuple[float, float],
                   c_xy_m: tuple[float, float]) -> float:
    """|heading change| in [0, pi] at ``b`` from the leg a->b to the leg b->c (pi if either
    leg has no length: no direction to carry on in)."""
    ab = (b_xy_m[0] - a_xy_m[0], b_xy_m[1] - a_xy_m[1])
    bc = (c_xy_m[0] - b_xy_m[0], c_xy_m[1] - b_xy_m[1])
    if math.hypot(*ab) < 1e-9 or math.hypot(*bc) < 1e-9:
        return math.pi
    return abs(wrap_pi(math.atan2(bc[1], bc[0]) - math.atan2(ab[1], ab[0])))


def lead_distance_m(turn_rad: float, turn_radius_m: float, leg_length_m: float) -> float:
    """How far before the waypoint to switch to the next leg: where a circle of
    ``turn_radius_m`` tangent to both legs leaves this one, R tan(turn / 2), at most half the
    leg; none for a turn sharper than ``LEAD_MAX_TURN_RAD``."""
    if turn_rad > LEAD_MAX_TURN_RAD:
        return 0.0
    return min(turn_radius_m * math.tan(turn_rad / 2.0), leg_length_m / 2.0)


def surge_scale(yaw_error_rad: float, gate_rad: float) -> float:
    """Slow for a turn rather than stop: 1 while |error| <= gate, falling linearly to 0 at
    twice the gate (at most pi), 0 beyond."""
    zero = min(2.0 * gate_rad, math.pi)
    e = abs(yaw_error_rad)
    if e <= gate_rad:
        return 1.0
    if e >= zero:
        return 0.0
    return (zero - e) / (zero - gate_rad)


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

    ``lookahead_m`` is Delta; ``kappa`` the integral gain (0 gives plain LOS);
    ``turn_radius_m`` the radius corners are led by (0: switch at the waypoint).
    """

    def __init__(self, mission: Mission, lookahead_m: float = 3.0, kappa: float = 0.0,
                 start_xy_m: tuple[float, float] = (0.0, 0.0), turn_radius_m: float = 0.0):
        _check_tuning(lookahead_m, kappa, turn_radius_m)
        super().__init__(mission, start_xy_m)
        self.lookahead_m, self.kappa = float(lookahead_m), float(kappa)
        self.turn_radius_m = float(turn_radius_m)
        self.y_int_m = 0.0

    def tune(self, lookahead_m: float, kappa: float, turn_radius_m: float = 0.0) -> None:
        _check_tuning(lookahead_m, kappa, turn_radius_m)
        self.lookahead_m, self.kappa = float(lookahead_m), float(kappa)
        self.turn_radius_m = float(turn_radius_m)

    def regate(self, start_xy_m: tuple[float, float] | None = None) -> None:
        super().regate(start_xy_m)
        self.y_int_m = 0.0

    def advance(self, x_m: float, y_m: float) -> bool:
        """Move past every waypoint whose acceptance radius contains (x, y), or whose leg the
        vehicle has run past the end of, or whose corner it is to turn now (the lead
        distance); True if any."""
        switched = super().advance(x_m, y_m)
        wps = self.mission.waypoints
        while self.index < len(wps):
            wp = wps[self.index]
            leg = leg_position(self.leg_start_xy_m, (wp.x_m, wp.y_m), x_m, y_m)
            lead_m = 0.0
            if self.turn_radius_m > 0.0 and self.index + 1 < len(wps):
                nxt = wps[self.index + 1]
                turn = turn_angle_rad(self.leg_start_xy_m, (wp.x_m, wp.y_m), (nxt.x_m, nxt.y_m))
                lead_m = lead_distance_m(turn, self.turn_radius_m, leg.length_m)
            # a leg of no length (a repeated waypoint) ends where it starts: passed with it
            if leg.length_m > 0.0 and leg.remaining_m > lead_m:
                break
            self.leg_start_xy_m = (wp.x_m, wp.y_m)
            self.index += 1
            self.gated = True
            switched = True
        if switched:
            self.y_int_m = 0.0  # a new leg has its own offset
        return switched

    def gate(self, error_rad: float, gate_rad: float) -> bool:
        """The surge gate opens once surge would be more than zero (|error| < twice the gate):
        the line laws slow for a turn (:func:`surge_scale`) rather than wait for it."""
        if self.gated and surge_scale(error_rad, gate_rad) > 0.0:
            self.gated = False
        return not self.gated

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
            surge_scale=surge_scale(error, gate_rad),
        )
