import math

import pytest

from rovnav.errors import RequestError

DT = 0.05


def neutral(demand):
    return demand.port == 0.0 and demand.starboard == 0.0 and demand.vertical == 0.0


def test_starts_idle_and_neutral_with_stale_state(armed_pilot):
    demand, status = armed_pilot().step(0.0)
    assert neutral(demand) and demand.mode == "idle"
    assert status.mode == "idle" and status.state_stale and math.isinf(status.state_age_s)
    assert status.waypoints_total == 0 and status.mission_name == ""


def test_auto_refused_without_mission_or_with_stale_state(armed_pilot, make_mission, make_state):
    p = armed_pilot()
    p.on_state(make_state(), 0.0)
    with pytest.raises(RequestError, match="mission"):
        p.set_mode("auto", 0.1)
    p.set_mission(make_mission((5.0, 0.0)))
    with pytest.raises(RequestError, match="fresh"):
        p.set_mode("auto", 0.6)  # last state 0.6 s old
    assert p.mode == "idle"
    p.on_state(make_state(), 0.6)
    p.set_mode("auto", 0.65)
    assert p.mode == "auto"


def test_unknown_mode_refused_and_nothing_changes(armed_pilot):
    p = armed_pilot()
    for bad in ("AUTO", "", None, 3):
        with pytest.raises(RequestError):
            p.set_mode(bad, 0.0)
    assert p.mode == "idle"


def test_stale_state_goes_neutral_within_one_step_and_auto_resumes(armed_pilot, make_mission, make_state):
    p = armed_pilot()
    p.set_mission(make_mission((10.0, 0.0), z_m=2.0))
    p.on_state(make_state(z_m=0.0), 0.0)
    p.set_mode("auto", 0.0)
    demand, status = p.step(0.0)
    assert demand.vertical > 0 and not status.state_stale
    demand, status = p.step(0.5)  # exactly 0.5 s: not yet older than the limit
    assert not neutral(demand)
    demand, status = p.step(0.55)  # the first step after 0.5 s
    assert neutral(demand) and status.state_stale and status.mode == "auto"
    assert "stale" in status.reason
    p.on_state(make_state(z_m=0.0), 0.6)
    demand, status = p.step(0.6)
    assert not status.state_stale and demand.vertical > 0 and demand.mode == "auto"


def test_staleness_uses_receipt_time_not_sender_time(armed_pilot, make_mission, make_state):
    p = armed_pilot()
    p.set_mission(make_mission((10.0, 0.0)))
    frozen = make_state(t=123.0)  # a sender whose clock is stuck
    p.on_state(frozen, 0.0)
    p.set_mode("auto", 0.0)
    _, status = p.step(1.0)
    assert status.state_stale and status.state_age_s == pytest.approx(1.0)


def test_nan_state_is_counted_and_does_not_refresh(armed_pilot, make_mission, make_state):
    p = armed_pilot()
    p.on_state(make_state(), 0.0)
    assert not p.on_state(make_state(x_m=float("nan")), 0.4)
    assert not p.on_state("garbage", 0.4)
    assert p.states_rejected == 2
    assert p.state_age_s(0.6) == pytest.approx(0.6)


def test_manual_mixes_and_times_out(armed_pilot):
    p = armed_pilot()
    p.set_mode("manual", 0.0)
    p.manual_input(0.5, 0.2, -0.3, 0.0, lights=0.7)
    demand, status = p.step(0.1)
    assert demand.port == pytest.approx(0.7) and demand.starboard == pytest.approx(0.3)
    assert demand.vertical == pytest.approx(-0.3) and demand.lights == pytest.approx(0.7)
    assert demand.mode == "manual"
    demand, status = p.step(0.55)
    assert neutral(demand) and "joystick" in status.reason
    assert demand.lights == pytest.approx(0.7)  # lights are not thrust: they stay on


def test_manual_saturates_and_works_without_estimator(armed_pilot):
    p = armed_pilot()
    p.set_mode("manual", 0.0)
    p.manual_input(1.0, 1.0, 1.0, 0.0)
    demand, status = p.step(0.0)
    assert (demand.port, demand.starboard, demand.vertical) == (1.0, 0.0, 1.0)
    assert status.state_stale  # reported, but the operator still flies


def test_manual_input_refused_out_of_range_or_nan(armed_pilot):
    p = armed_pilot()
    p.manual_input(0.1, 0.0, 0.0, 0.0)
    for bad in ((1.5, 0, 0), (0, float("nan"), 0), (0, 0, "up"), (0, 0, True)):
        with pytest.raises(RequestError):
            p.manual_input(*bad, now_s=0.1)
    with pytest.raises(RequestError):
        p.manual_input(0, 0, 0, 0.1, lights=1.5)
    p.set_mode("manual", 0.2)
    p.manual_input(0.1, 0.0, 0.0, 0.2)
    assert p.step(0.2)[0].port == pytest.approx(0.1)


def test_old_joystick_input_does_not_move_vehicle_on_entering_manual(armed_pilot):
    p = armed_pilot()
    p.manual_input(1.0, 0.0, 0.0, 0.0)
    p.set_mode("manual", 0.1)
    assert neutral(p.step(0.1)[0])


def test_hold_keeps_depth_and_heading_with_zero_surge(armed_pilot, make_state):
    p = armed_pilot()
    p.on_state(make_state(z_m=2.0, yaw_rad=1.0), 0.0)
    p.set_mode("hold", 0.0)
    demand, status = p.step(0.0)
    assert status.depth_setpoint_m == 2.0 and status.yaw_setpoint_rad == pytest.approx(1.0)
    assert neutral(demand)
    p.on_state(make_state(z_m=1.5, yaw_rad=0.9), DT)  # floated up and turned to port
    demand, status = p.step(DT)
    assert demand.vertical > 0 and demand.port > demand.starboard
    assert demand.port == pytest.approx(-demand.starboard)  # pure turn, no surge


def test_auto_flies_to_completion_then_holds(armed_pilot, make_mission, make_state):
    p = armed_pilot()
    p.set_mission(make_mission((2.0, 0.0), (2.0, 2.0), z_m=1.0, radius_m=0.4))
    p.on_state(make_state(z_m=1.0, yaw_rad=0.0), 0.0)
    p.set_mode("auto", 0.0)
    _, status = p.step(0.0)
    assert status.waypoint_index == 0 and "waypoint 0" in status.reason
    p.on_state(make_state(x_m=1.8, z_m=1.0), DT)
    _, status = p.step(DT)
    assert status.waypoint_index == 1 and "turning" in status.reason
    demand, _ = p.step(DT)
    assert demand.port > 0 > demand.starboard  # turning on the spot towards the east
    p.on_state(make_state(x_m=2.0, y_m=1.9, z_m=1.2, yaw_rad=math.pi / 2), 2 * DT)
    demand, status = p.step(2 * DT)
    assert status.mission_complete and status.mode == "hold" and demand.mode == "hold"
    assert status.waypoint_index == status.waypoints_total == 2
    assert status.depth_setpoint_m == 1.0 and demand.vertical < 0  # 0.2 m too deep
    # No surge; only the yaw integral carried over from the turn (a tether bias is kept).
    assert demand.port + demand.starboard == pytest.approx(0.0)
    assert abs(demand.port) < 0.01
    # AUTO again restarts the completed mission from its first waypoint.
    p.set_mode("auto", 2 * DT)
    _, status = p.step(2 * DT)
    assert status.waypoint_index == 0 and not status.mission_complete


def test_new_mission_in_auto_restarts_at_first_waypoint(armed_pilot, make_mission, make_state):
    p = armed_pilot()
    p.set_mission(make_mission((1.0, 0.0), (5.0, 0.0)))
    p.on_state(make_state(x_m=0.9), 0.0)
    p.set_mode("auto", 0.0)
    assert p.step(0.0)[1].waypoint_index == 1
    p.set_mission(make_mission((0.0, 5.0), name="other"))
    _, status = p.step(DT)
    assert status.mission_name == "other" and status.waypoint_index == 0 and status.mode == "auto"


def test_idle_is_neutral_whatever_came_before(armed_pilot, make_mission, make_state):
    p = armed_pilot()
    p.set_mission(make_mission((10.0, 0.0), z_m=5.0))
    p.on_state(make_state(), 0.0)
    p.set_mode("auto", 0.0)
    assert not neutral(p.step(0.0)[0])
    p.set_mode("idle", DT)
    assert neutral(p.step(DT)[0])


def test_closed_loop_flies_the_thesis_square(armed_pilot, make_state):
    """A kinematic vehicle (surge 0.5 m/s per unit, yaw rate 1 rad/s per unit differential)
    flies the chapter-7 square and comes home: guidance, gate and signs together."""
    from pathlib import Path
    from rovnav_pilot.mission import load_mission_file

    repo = Path(__file__).resolve().parents[3]
    p = armed_pilot()
    p.set_mission(load_mission_file(repo / "examples/missions/thesis-square.toml"))
    x = y = z = yaw = 0.0
    t = 0.0
    p.on_state(make_state(), t)
    p.set_mode("auto", t)
    while t < 120.0 and p.mode == "auto":
        demand, status = p.step(t)
        surge = (demand.port + demand.starboard) / 2
        yaw += (demand.port - demand.starboard) / 2 * 1.0 * DT * 2
        x += 0.5 * surge * math.cos(yaw) * DT
        y += 0.5 * surge * math.sin(yaw) * DT
        z += 0.5 * demand.vertical * DT
        t += DT
        p.on_state(make_state(x, y, z, yaw), t)
    _, status = p.step(t)
    assert status.mission_complete and status.mode == "hold"
    assert math.hypot(x, y) < 0.4 and abs(z - 0.5) < 0.1
    assert t < 60.0  # 10 m of track at 0.2 m/s plus four turns
