import math

import pytest

from rovnav_pilot.guidance import Guidance, desired_yaw_rad, wrap_pi

GATE = math.radians(45.0)


@pytest.mark.parametrize("angle, expected", [
    (0.0, 0.0), (math.pi, math.pi), (-math.pi, math.pi), (3 * math.pi, math.pi),
    (2 * math.pi + 0.1, 0.1), (-2 * math.pi - 0.1, -0.1), (1.5 * math.pi, -0.5 * math.pi),
])
def test_wrap_pi_lands_in_half_open_interval(angle, expected):
    assert wrap_pi(angle) == pytest.approx(expected)


def test_desired_yaw_follows_eq_5_4_in_ned():
    assert desired_yaw_rad(0, 0, 1, 0) == pytest.approx(0.0)  # north
    assert desired_yaw_rad(0, 0, 0, 1) == pytest.approx(math.pi / 2)  # east
    assert desired_yaw_rad(0, 0, -1, 0) == pytest.approx(math.pi)  # south
    assert desired_yaw_rad(0, 0, 0, -1) == pytest.approx(-math.pi / 2)  # west
    assert desired_yaw_rad(1, 1, 2, 2) == pytest.approx(math.pi / 4)


def test_error_is_wrapped_against_unwrapped_yaw(make_mission):
    g = Guidance(make_mission((10.0, 0.0)))
    # Five full turns clockwise plus 10 deg: the waypoint due north is 10 deg to port.
    out = g.step(0.0, 0.0, 10 * math.pi + math.radians(10), GATE)
    assert out.yaw_error_rad == pytest.approx(math.radians(-10))
    assert out.yaw_setpoint_rad == pytest.approx(10 * math.pi)


def test_switches_inside_radius_and_completes(make_mission):
    g = Guidance(make_mission((10.0, 0.0), (10.0, 10.0), radius_m=1.0))
    out = g.step(8.5, 0.0, 0.0, GATE)
    assert g.index == 0 and not out.switched and out.distance_m == pytest.approx(1.5)
    out = g.step(9.1, 0.3, 0.0, GATE)  # 0.95 m from waypoint 0: inside 1 m
    assert g.index == 1 and out.switched
    assert out.yaw_error_rad == pytest.approx(math.atan2(9.7, 0.9))
    assert g.step(10.0, 9.5, math.pi / 2, GATE) is None
    assert g.complete and g.index == 2


def test_several_waypoints_inside_radius_are_passed_in_one_step(make_mission):
    g = Guidance(make_mission((1.0, 0.0), (1.2, 0.0), (10.0, 0.0), radius_m=0.5))
    g.step(1.1, 0.0, 0.0, GATE)
    assert g.index == 2


def test_gate_closed_at_start_and_after_switch_until_error_below_45_deg(make_mission):
    g = Guidance(make_mission((10.0, 0.0), (10.0, 10.0), radius_m=1.0))
    assert not g.step(0, 0, math.radians(50), GATE).surge_allowed
    assert not g.step(0, 0, math.radians(46), GATE).surge_allowed
    assert g.step(0, 0, math.radians(44), GATE).surge_allowed
    # Once open it stays open on the same leg even if the error grows again.
    assert g.step(0, 0, math.radians(60), GATE).surge_allowed
    # Switching to the next waypoint (due east, 90 deg error) closes it again.
    out = g.step(9.5, 0.0, 0.0, GATE)
    assert out.switched and not out.surge_allowed
    assert g.step(9.5, 0.0, math.radians(30), GATE).surge_allowed is False  # 57 deg off
    assert g.step(9.5, 0.0, math.radians(80), GATE).surge_allowed is True


def test_depth_setpoint_is_the_waypoint_depth(make_mission):
    g = Guidance(make_mission((10.0, 0.0), z_m=3.25))
    assert g.step(0, 0, 0, GATE).depth_setpoint_m == 3.25
