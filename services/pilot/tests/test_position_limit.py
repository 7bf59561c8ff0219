"""AUTO with a mission position limit: beyond max_position_sigma_m the pilot stops surging and
holds (or surfaces), says why, and resumes once the sigma is back under 80 % of the limit."""

import dataclasses

import pytest

from rovnav.messages import EstimatorState
from rovnav_pilot.arming import Arming
from rovnav_pilot.mission import Mission, Waypoint
from rovnav_pilot.pilot import Pilot

DT = 0.05


def state(sigma_m: float, z_m: float = 2.0, yaw_rad: float = 0.0) -> EstimatorState:
    return EstimatorState(t=0.0, seq=0, roll_rad=0.0, pitch_rad=0.0, yaw_rad=yaw_rad, x_m=0.0,
                          y_m=0.0, z_m=z_m, position_sigma_m=sigma_m)


def flying(action: str = "hold") -> Pilot:
    mission = Mission("far", (Waypoint(20.0, 0.0, 2.0, 1.0),), max_position_sigma_m=5.0,
                      position_lost_action=action)
    p = Pilot(arming=Arming(0.0, checks=()))  # armed, no pre-arm checks: test_arming's
    p.arm(0.0)
    p.set_mission(mission)
    p.on_state(state(1.0), 0.0)
    p.set_mode("auto", 0.0)
    return p


def surge(demand) -> float:
    return 0.5 * (demand.port + demand.starboard)


def test_trusted_position_flies_the_mission():
    p = flying()
    demand, status = p.step(0.0)
    assert surge(demand) > 0.1 and "waypoint 0" in status.reason
    assert status.position_lost is False and status.position_sigma_m == 1.0


def test_sigma_beyond_the_limit_holds_and_says_why_then_resumes_with_hysteresis():
    p = flying("hold")
    p.step(0.0)
    p.on_state(state(5.5, z_m=2.0, yaw_rad=0.3), DT)
    demand, status = p.step(DT)
    assert surge(demand) == pytest.approx(0.0, abs=1e-9)
    assert status.mode == "auto" and not status.mission_complete
    assert "position sigma 5.5 m exceeds the mission's 5 m" in status.reason
    assert "holding depth and heading" in status.reason and status.position_lost
    assert status.depth_setpoint_m == 2.0 and status.yaw_setpoint_rad == pytest.approx(0.3)
    # Back under the limit but above 80 % of it: still holding (no toggling at the limit).
    p.on_state(state(4.5, yaw_rad=0.3), 2 * DT)
    demand, status = p.step(2 * DT)
    assert surge(demand) == pytest.approx(0.0, abs=1e-9) and status.position_lost
    # A fix brings the sigma down: the mission resumes.
    p.on_state(state(1.5, yaw_rad=0.3), 3 * DT)
    demand, status = p.step(3 * DT)
    assert not status.position_lost and "waypoint 0" in status.reason


def test_surface_action_goes_up_without_surge():
    p = flying("surface")
    p.step(0.0)
    p.on_state(state(9.0, z_m=2.0), DT)
    demand, status = p.step(DT)
    assert "surfacing" in status.reason and status.depth_setpoint_m == 0.0
    assert demand.vertical < 0.0  # upward force
    assert surge(demand) == pytest.approx(0.0, abs=1e-9)


def test_nan_sigma_is_not_trusted():
    p = flying()
    p.step(0.0)
    p.on_state(state(float("nan")), DT)
    demand, status = p.step(DT)
    assert status.position_lost and surge(demand) == pytest.approx(0.0, abs=1e-9)


def test_no_limit_flies_whatever_the_sigma():
    p = flying()
    p.set_mission(dataclasses.replace(p.mission, max_position_sigma_m=None))
    p.on_state(state(500.0), DT)
    p.set_mode("auto", DT)
    demand, status = p.step(DT)
    assert surge(demand) > 0.1 and not status.position_lost
