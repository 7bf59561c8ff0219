"""LOS and integral LOS guidance: geometry, convergence, current rejection, waypoint rules."""

from __future__ import annotations

import math

import pytest

from rovnav_pilot.guidance import Guidance, leg_position
from rovnav_pilot.los import LosGuidance
from rovnav_pilot.mission import Mission, Waypoint

GATE = math.radians(45.0)


def north_leg(length_m: float = 200.0, radius_m: float = 1.0) -> Mission:
    return Mission("north", (Waypoint(length_m, 0.0, 1.0, radius_m),))


def test_leg_position_signs_follow_fossen():
    # a leg heading east from the origin: starboard of it is south (x negative)
    leg = leg_position((0.0, 0.0), (0.0, 10.0), -2.0, 3.0)
    assert leg.path_angle_rad == pytest.approx(math.pi / 2)
    assert leg.cross_track_m == pytest.approx(2.0)
    assert leg.remaining_m == pytest.approx(7.0)
    # a leg heading north: east of it is starboard (positive)
    leg = leg_position((0.0, 0.0), (10.0, 0.0), 12.0, -1.5)
    assert leg.cross_track_m == pytest.approx(-1.5) and leg.remaining_m == pytest.approx(-2.0)


def test_los_points_back_to_the_line_within_the_lookahead():
    g = LosGuidance(north_leg(), lookahead_m=3.0)
    out = g.step(0.0, 3.0, 0.0, GATE)  # 3 m starboard (east) of a northbound leg
    # psi_d = 0 - atan(3 / 3): 45 deg to port
    assert out.yaw_setpoint_rad == pytest.approx(-math.pi / 4)
    assert out.cross_track_m == pytest.approx(3.0)
    assert out.along_track_remaining_m == pytest.approx(200.0)


def fly(guidance, current_east_m_s: float, seconds: float, speed_m_s: float = 0.5,
        start=(0.0, 2.0)) -> list[float]:
    """A kinematic vehicle (heading follows its setpoint with a 1 s lag) in a cross current;
    returns the cross-track error at every step."""
    x, y = start
    yaw, dt = 0.0, 0.05
    errors = []
    for _ in range(int(seconds / dt)):
        out = guidance.step(x, y, yaw, GATE, dt)
        if out is None:
            break
        errors.append(out.cross_track_m)
        yaw += (out.yaw_setpoint_rad - yaw) * dt / 1.0
        u = speed_m_s if out.surge_allowed else 0.0
        x += u * math.cos(yaw) * dt
        y += (u * math.sin(yaw) + current_east_m_s) * dt
    return errors


def test_plain_los_converges_in_still_water():
    errors = fly(LosGuidance(north_leg(), lookahead_m=3.0), 0.0, 120.0)
    assert abs(errors[0]) == pytest.approx(2.0)
    assert max(abs(e) for e in errors[-200:]) < 0.02


def test_integral_los_removes_the_offset_a_cross_current_leaves():
    current = 0.1  # m/s pushing east, 20 % of the speed
    plain = fly(LosGuidance(north_leg(), lookahead_m=3.0, kappa=0.0), current, 300.0)
    integral = fly(LosGuidance(north_leg(), lookahead_m=3.0, kappa=0.5), current, 300.0)
    # LOS steering the heading settles where atan(y_e / Delta) is the crab angle asin(0.2)
    expected = 3.0 * math.tan(math.asin(current / 0.5))
    assert sum(plain[-200:]) / 200 == pytest.approx(expected, rel=0.1)
    assert max(abs(e) for e in integral[-200:]) < 0.05
    thesis = fly(Guidance(north_leg()), current, 300.0)
    assert max(abs(e) for e in thesis[-200:]) > max(abs(e) for e in integral[-200:])


def test_waypoint_is_reached_only_inside_its_radius_and_a_missed_one_is_turned_back_for():
    mission = Mission("two", (Waypoint(10.0, 0.0, 1.0, 1.0), Waypoint(10.0, 10.0, 1.0, 1.0)))
    g = LosGuidance(mission, lookahead_m=3.0)
    out = g.step(11.0, 5.0, 0.0, GATE)  # past the first leg's end, 5 m to starboard of it
    assert g.index == 0
    # it aims at the waypoint, not along the line beyond it: back (south) and to port (west)
    assert math.degrees(out.yaw_setpoint_rad) == pytest.approx(
        math.degrees(math.atan2(-5.0, -1.0)), abs=1e-6)
    out = g.step(10.2, 0.5, 0.0, GATE)
    assert out.switched and g.index == 1
    # the second leg starts at the first waypoint: (10.2, 0.5) is 0.2 m to port of it
    assert out.cross_track_m == pytest.approx(-0.2)


def test_integral_is_reset_on_a_new_leg_and_frozen_while_turning_on_the_spot():
    mission = Mission("two", (Waypoint(50.0, 0.0, 1.0, 1.0), Waypoint(50.0, 50.0, 1.0, 1.0)))
    g = LosGuidance(mission, lookahead_m=3.0, kappa=0.5)
    g.step(0.0, 1.0, math.pi, GATE, 0.1)  # facing away: the surge gate is closed
    assert g.gated and g.y_int_m == 0.0
    g.step(0.0, 1.0, 0.0, GATE, 0.1)
    g.step(1.0, 1.0, 0.0, GATE, 0.1)
    assert g.y_int_m > 0.0
    g.step(50.0, 0.5, 0.0, GATE, 0.1)
    assert g.index == 1 and g.y_int_m == 0.0


@pytest.mark.parametrize("lookahead, kappa", [(0.0, 0.0), (-1.0, 0.0), (math.nan, 0.0), (3.0, -0.1),
                                              (3.0, math.inf)])
def test_bad_tuning_is_refused(lookahead, kappa):
    with pytest.raises(ValueError):
        LosGuidance(north_leg(), lookahead_m=lookahead, kappa=kappa)


def test_pilot_flies_the_chosen_law_and_reports_cross_track(armed_pilot, make_mission, make_state):

    p = armed_pilot()
    p.set_gains({"guidance": "los", "los_lookahead_m": 2.0})
    p.set_mission(make_mission((20.0, 0.0), (20.0, 20.0)))
    p.on_state(make_state(x_m=0.0, y_m=0.0), 0.0)
    p.set_mode("auto", 0.0)  # the first leg starts here
    p.on_state(make_state(x_m=5.0, y_m=1.0), 0.01)
    _, status = p.step(0.05)
    assert status.cross_track_error_m == pytest.approx(1.0)
    # LOS aims 2 m ahead on the line: atan(1/2) to port of north; the thesis would aim at the point
    assert status.yaw_setpoint_rad == pytest.approx(-math.atan(1.0 / 2.0))
    assert status.guidance == "los"
    p.on_state(make_state(x_m=19.8, y_m=0.1), 0.1)
    p.step(0.15)
    assert status.waypoint_index == 0 and p.step(0.2)[1].waypoint_index == 1
    # changing the law mid-mission keeps the progress and the leg
    p.set_gains({"guidance": "thesis"})
    p.on_state(make_state(x_m=20.0, y_m=5.0, yaw_rad=math.pi / 2), 0.25)
    _, status = p.step(0.3)
    assert status.waypoint_index == 1 and status.cross_track_error_m == pytest.approx(0.0)
    assert status.yaw_setpoint_rad == pytest.approx(math.pi / 2)
