"""LOS and integral LOS guidance: geometry, convergence, current rejection, waypoint rules."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from rovnav_pilot.guidance import Guidance, leg_position
from rovnav_pilot.los import (LosGuidance, crab_angle_rad, lead_distance_m, surge_scale,
                              turn_angle_rad)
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


def test_waypoint_is_passed_inside_its_radius_or_past_the_finish_line():
    mission = Mission("two", (Waypoint(10.0, 0.0, 1.0, 1.0), Waypoint(10.0, 10.0, 1.0, 1.0)))
    g = LosGuidance(mission, lookahead_m=3.0)
    out = g.step(8.5, 2.0, 0.0, GATE)  # 1.5 m short of the first leg's end, 2 m to starboard
    assert g.index == 0 and not out.switched
    assert out.yaw_setpoint_rad == pytest.approx(-math.atan(2.0 / 3.0))
    # across the line through the waypoint square to the leg, 2 m outside its circle: passed
    # (Fossen's along-track switching, ArduPilot's finish line), no loop back for it
    out = g.step(10.1, 2.0, 0.0, GATE)
    assert out.switched and g.index == 1
    # the second leg starts at the first waypoint: (10.1, 2.0) is 0.1 m to port of it
    assert out.cross_track_m == pytest.approx(-0.1)
    assert out.along_track_remaining_m == pytest.approx(8.0)
    # the thesis's law keeps turning back for a waypoint it has not been inside
    thesis = Guidance(mission)
    out = thesis.step(10.1, 2.0, 0.0, GATE)
    assert thesis.index == 0 and math.cos(out.yaw_setpoint_rad) < 0.0


def test_the_finish_line_passes_several_waypoints_at_once_and_completes():
    mission = Mission("three", (Waypoint(10.0, 0.0, 1.0, 0.5), Waypoint(10.0, 0.0, 1.0, 0.5),
                                Waypoint(20.0, 0.0, 1.0, 0.5)))
    g = LosGuidance(mission, lookahead_m=3.0)
    out = g.step(12.0, 1.0, 0.0, GATE)  # past the first (and the zero-length second) leg
    assert out.switched and g.index == 2
    assert g.step(20.5, 3.0, 0.0, GATE) is None and g.complete


def test_crab_angle_makes_the_ground_velocity_follow_the_course():
    course = math.radians(30.0)
    u, v, cn, ce = 0.5, 0.05, -0.1, 0.15
    psi = course + crab_angle_rad(course, u, v, cn, ce)
    ground_n = u * math.cos(psi) - v * math.sin(psi) + cn
    ground_e = u * math.sin(psi) + v * math.cos(psi) + ce
    assert math.atan2(ground_e, ground_n) == pytest.approx(course, abs=1e-9)
    # a current from port (pushing east across a northbound course) needs the bow to port
    assert crab_angle_rad(0.0, 0.5, 0.0, 0.0, 0.1) == pytest.approx(-math.asin(0.2))
    assert crab_angle_rad(0.0, 0.5, 0.0, 0.2, 0.0) == 0.0  # along the course: no crab


@pytest.mark.parametrize("u, v, cn, ce", [(0.05, 0.0, 0.0, 0.1), (math.nan, 0.0, 0.0, 0.1),
                                          (0.5, 0.0, math.nan, 0.0), (0.2, 0.0, 0.0, 5.0),
                                          (-0.3, 0.0, 0.0, 0.1), (0.5, math.inf, 0.0, 0.1)])
def test_crab_angle_is_bounded_and_zero_without_a_course(u, v, cn, ce):
    crab = crab_angle_rad(0.0, u, v, cn, ce)
    assert math.isfinite(crab) and abs(crab) <= math.asin(0.9) + 1e-12
    if not (u >= 0.1 and math.isfinite(v) and math.isfinite(cn)):
        assert crab == 0.0


def test_los_with_a_known_current_holds_the_line_from_the_start_of_the_leg():
    """With the current given (as the navigation filter estimates it when aided), plain LOS has
    no steady offset and needs no integral: its heading holds the course."""
    current = 0.1

    def fly_known(seconds: float) -> list[float]:
        g = LosGuidance(north_leg(), lookahead_m=3.0)
        x, y, yaw, dt, errors = 0.0, 2.0, 0.0, 0.05, []
        for _ in range(int(seconds / dt)):
            out = g.step(x, y, yaw, GATE, dt, (0.5, 0.0, 0.0, current))
            errors.append(out.cross_track_m)
            yaw += (out.yaw_setpoint_rad - yaw) * dt / 1.0
            u = 0.5 if out.surge_allowed else 0.0
            x += u * math.cos(yaw) * dt
            y += (u * math.sin(yaw) + current) * dt
        return errors

    known = fly_known(120.0)
    unknown = fly(LosGuidance(north_leg(), lookahead_m=3.0), current, 120.0)
    assert max(abs(e) for e in known[-200:]) < 0.02
    assert sum(unknown[-200:]) / 200 > 0.5  # the same law without it: the offset of the test above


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


def test_line_laws_hold_the_yaw_integral_while_turning_on_the_spot(armed_pilot, make_mission,
                                                                  make_state):
    """A turn on the spot is not a steady yaw bias: the line laws do not wind the yaw integral up
    during it (it would hold the heading off the next leg for tens of seconds); the thesis's law
    integrates as the thesis wrote it."""
    integrals = {}
    for law in ("thesis", "ilos"):
        p = armed_pilot()
        p.set_gains({"guidance": law})
        p.set_mission(make_mission((-20.0, 0.0)))  # due south; the vehicle faces north
        p.on_state(make_state(), 0.0)
        p.set_mode("auto", 0.0)
        for i in range(1, 41):  # 2 s of turning, the surge gate closed
            p.on_state(make_state(yaw_rad=0.01 * i), 0.05 * i)
            _, status = p.step(0.05 * i)
            assert status.surge == 0.0
        integrals[law] = status.yaw_integral
    assert integrals["thesis"] > 0.05
    assert integrals["ilos"] == 0.0
    # once the surge gate is open the integral works again (a tether's pull is a steady bias)
    p.on_state(make_state(yaw_rad=math.radians(100.0)), 2.1)
    p.step(2.1)
    p.on_state(make_state(yaw_rad=math.radians(100.0)), 2.2)
    assert p.step(2.2)[1].yaw_integral > 0.0


def test_line_laws_slow_for_a_turn_rather_than_stop(armed_pilot, make_mission, make_state):
    """80 deg off the leg: the thesis's law waits for 45 deg with surge zero; a line law already
    moves, at (90 - 80) / 45 of the surge gain, and at full surge once within 45 deg."""
    surges = {}
    for law in ("thesis", "los"):
        p = armed_pilot()
        p.set_gains({"guidance": law})
        p.set_mission(make_mission((0.0, 20.0)))  # due east, the vehicle facing 10 deg east of north
        p.on_state(make_state(yaw_rad=math.radians(10.0)), 0.0)
        p.set_mode("auto", 0.0)
        surges[law] = p.step(0.05)[1].surge
        p.on_state(make_state(yaw_rad=math.radians(60.0)), 0.1)
        assert p.step(0.1)[1].surge == pytest.approx(p.gains.surge)
    assert surges["thesis"] == 0.0
    assert surges["los"] == pytest.approx(0.4 * 10.0 / 45.0)


def test_surge_scale_and_lead_distance():
    gate = math.radians(45.0)
    assert surge_scale(math.radians(30.0), gate) == 1.0
    assert surge_scale(math.radians(-67.5), gate) == pytest.approx(0.5)
    assert surge_scale(math.radians(95.0), gate) == 0.0
    # a wide gate: surge reaches zero at 180 deg, never beyond
    assert surge_scale(math.radians(170.0), math.radians(120.0)) == pytest.approx(10.0 / 60.0)
    assert turn_angle_rad((0.0, 0.0), (10.0, 0.0), (10.0, 5.0)) == pytest.approx(math.pi / 2)
    assert turn_angle_rad((0.0, 0.0), (10.0, 0.0), (0.0, 0.0)) == pytest.approx(math.pi)
    assert turn_angle_rad((0.0, 0.0), (0.0, 0.0), (1.0, 0.0)) == math.pi  # no leg: no direction
    assert lead_distance_m(math.pi / 2, 1.0, 35.0) == pytest.approx(1.0)
    assert lead_distance_m(math.radians(60.0), 2.0, 35.0) == pytest.approx(2.0 * math.tan(math.radians(30.0)))
    assert lead_distance_m(math.pi / 2, 1.0, 1.0) == pytest.approx(0.5)  # at most half the leg
    assert lead_distance_m(math.radians(150.0), 1.0, 35.0) == 0.0  # too sharp: flown to the end


def test_a_corner_is_led_by_the_turn_radius():
    """A 90 deg corner with a 1.5 m turn radius: the switch to the next leg comes 1.5 m before the
    waypoint, on the line (outside its 1 m acceptance radius); a 180 deg turn is not led."""
    corner = Mission("corner", (Waypoint(20.0, 0.0, 1.0, 1.0), Waypoint(20.0, 5.0, 1.0, 1.0)))
    g = LosGuidance(corner, lookahead_m=3.0, turn_radius_m=1.5)
    assert g.step(18.4, 0.0, 0.0, GATE, 0.05).switched is False
    out = g.step(18.6, 0.0, 0.0, GATE, 0.05)
    assert out.switched and g.index == 1
    back = Mission("back", (Waypoint(20.0, 0.0, 1.0, 1.0), Waypoint(0.0, 0.0, 1.0, 1.0)))
    g = LosGuidance(back, lookahead_m=3.0, turn_radius_m=1.5)
    assert g.step(18.6, 0.0, 0.0, GATE, 0.05).switched is False
    assert g.step(19.1, 0.0, 0.0, GATE, 0.05).switched  # its acceptance radius, as before
    with pytest.raises(ValueError):
        LosGuidance(corner, turn_radius_m=-1.0)


def test_pilot_gives_the_line_laws_the_filters_current(armed_pilot, make_mission, make_state):
    """On the line of a northbound leg in a 0.1 m/s current towards the east, which the filter
    has estimated: the bow points into it by asin(0.1 / 0.5); the thesis's law aims at the
    waypoint and ignores it."""
    setpoints = {}
    for law in ("los", "thesis"):
        p = armed_pilot()
        p.set_gains({"guidance": law})
        p.set_mission(make_mission((20.0, 0.0)))
        p.on_state(make_state(), 0.0)
        p.set_mode("auto", 0.0)
        state = replace(make_state(x_m=5.0), u_water_m_s=0.5, current_east_m_s=0.1)
        p.on_state(state, 0.05)
        p.step(0.05)  # the surge gate opens (facing the leg)
        p.on_state(replace(state, t=0.1), 0.1)
        setpoints[law] = p.step(0.1)[1].yaw_setpoint_rad
    assert setpoints["los"] == pytest.approx(-math.asin(0.2))
    assert setpoints["thesis"] == pytest.approx(0.0)


def test_line_laws_keep_the_speed_floor_with_the_filters_speed(armed_pilot, make_mission, make_state):
    """On the leg at 0.2 m/s through the water (the tether's drag): a line law with the
    navigation filter's speed asks 0.4 + 2 x (0.3 - 0.2) of surge; without a filter speed (dead
    reckoning publishes none) and with the thesis's law, the surge gain as it is."""
    surges = {}
    for law, sigma in (("ilos", 0.05), ("ilos", 0.0), ("thesis", 0.05)):
        p = armed_pilot()
        p.set_gains({"guidance": law})
        p.set_mission(make_mission((20.0, 0.0)))
        p.on_state(make_state(), 0.0)
        p.set_mode("auto", 0.0)
        p.on_state(replace(make_state(x_m=5.0), u_water_m_s=0.2, u_water_sigma_m_s=sigma), 0.05)
        surges[(law, sigma)] = p.step(0.05)[1].surge
    assert surges[("ilos", 0.05)] == pytest.approx(0.6)
    assert surges[("ilos", 0.0)] == pytest.approx(0.4)
    assert surges[("thesis", 0.05)] == pytest.approx(0.4)
