"""Arming: pre-arm checks each refuse with their name; disarm on command, on an unhealthy
estimator, on the operator heartbeat's loss and at every start; a disarmed pilot is neutral."""

import math

import pytest

from rovnav.errors import RequestError
from rovnav_pilot.arming import Arming, ArmingRefused, GatewayReading
from rovnav_pilot.motor_test import request_from
from rovnav_pilot.pilot import Pilot


def neutral(demand):
    return (demand.port, demand.starboard, demand.vertical) == (0.0, 0.0, 0.0)


def healthy_gateway(arming, now_s, link_ok=True, triplets=(1000, 1900), dropped=(0, 0)):
    arming.on_gateway(GatewayReading(now_s - 1.0, link_ok, triplets[0], dropped[0]))
    arming.on_gateway(GatewayReading(now_s, link_ok, triplets[1], dropped[1]))


def ready_pilot(make_state, now_s=10.0, **arming_kw):
    p = Pilot(arming=Arming(**arming_kw))
    healthy_gateway(p.arming, now_s)
    p.on_state(make_state(), now_s)
    return p


def refused_check(p, now_s):
    with pytest.raises(ArmingRefused) as info:
        p.arm(now_s, "op")
    assert not p.arming.armed
    return info.value.check, str(info.value)


def test_starts_disarmed_and_arms_when_every_check_passes(make_state):
    p = ready_pilot(make_state)
    demand, status = p.step(10.0)
    assert not demand.armed and not status.armed and status.arming_reason == "disarmed at start"
    p.arm(10.05, "console")
    demand, status = p.step(10.1)
    assert demand.armed and status.armed and status.arming_reason == "armed by console"


def test_each_pre_arm_check_refuses_with_its_name(make_state):
    p = Pilot()
    assert refused_check(p, 1.0)[0] == "estimator_state"  # no state ever
    p.on_state(make_state(), 1.0)
    assert refused_check(p, 1.6)[0] == "estimator_state"  # 0.6 s old

    p = Pilot()
    p.on_state(make_state(x_m=math.nan), 1.0)  # refused by the pilot: unhealthy estimator
    p.on_state(make_state(), 1.5)
    check, text = refused_check(p, 1.5)
    assert check == "estimator_finite" and "non-finite" in text

    p = Pilot()
    state = make_state()
    state.aligned = False
    p.on_state(state, 1.0)
    assert refused_check(p, 1.0)[0] == "estimator_aligned"

    p = ready_pilot(make_state, require_calibration=True)
    check, text = refused_check(p, 10.0)
    assert check == "estimator_aligned" and "calibrate" in text

    p = Pilot()
    p.on_state(make_state(), 10.0)
    check, text = refused_check(p, 10.0)
    assert check == "icb_link" and "gateway" in text  # no gateway status at all
    healthy_gateway(p.arming, 10.0, link_ok=False)
    assert refused_check(p, 10.0)[0] == "icb_link"

    p = Pilot()
    p.on_state(make_state(), 10.0)
    healthy_gateway(p.arming, 10.0, triplets=(1000, 1000))  # no triplets arrive
    assert refused_check(p, 10.0)[0] == "can_drop_rate"
    p = Pilot()
    p.on_state(make_state(), 10.0)
    healthy_gateway(p.arming, 10.0, triplets=(1000, 1900), dropped=(0, 100))  # 10 % lost
    check, text = refused_check(p, 10.0)
    assert check == "can_drop_rate" and "10.0 %" in text


def test_old_gateway_readings_do_not_count(make_state):
    p = ready_pilot(make_state, now_s=10.0)
    p.on_state(make_state(), 14.0)
    assert refused_check(p, 14.0)[0] == "icb_link"  # the last status is 4 s old


def test_gateway_restart_does_not_read_as_a_negative_rate(make_state):
    a = Arming()
    a.on_gateway(GatewayReading(1.0, True, 5000, 40))
    a.on_gateway(GatewayReading(2.0, True, 100, 0))  # counters began again
    assert a.first_failure(make_state(), 0.0, 0.5, 2.0)[0] == "can_drop_rate"  # one reading
    a.on_gateway(GatewayReading(3.0, True, 1000, 1))
    assert a.first_failure(make_state(), 0.0, 0.5, 3.0) == ("", "")


def test_the_refusal_reply_names_the_check(make_state):
    p = Pilot()
    with pytest.raises(RequestError) as info:
        p.arm(0.0)
    assert info.value.fields == {"check": "estimator_state", "armed": False}
    assert str(info.value).startswith("pre-arm check estimator_state failed")


def test_disarmed_pilot_is_neutral_in_every_mode(make_state, make_mission):
    p = ready_pilot(make_state)
    p.set_mission(make_mission((20.0, 0.0)))
    p.set_mode("auto", 10.0)
    demand, status = p.step(10.05)
    assert neutral(demand) and not demand.armed and status.reason.startswith("disarmed at start")
    p.set_mode("manual", 10.1)
    p.manual_input(1.0, 0.0, 0.0, 10.1)
    assert neutral(p.step(10.15)[0])
    p.arm(10.2)
    demand = p.step(10.25)[0]
    assert demand.armed and demand.port > 0.5
    p.disarm("operator command", 10.3)
    p.manual_input(1.0, 0.0, 0.0, 10.3)
    demand, status = p.step(10.35)
    assert neutral(demand) and not demand.armed
    assert status.arming_reason == "disarmed: operator command"


def test_operator_heartbeat_loss_disarms_and_zero_turns_it_off(make_state):
    p = ready_pilot(make_state, operator_timeout_s=3.0)
    p.arm(10.0, "console")
    for t in (11.0, 12.0, 13.0):
        p.arming.on_heartbeat("console", t)
        p.on_state(make_state(), t)
        assert p.step(t)[0].armed
    assert p.step(15.9)[1].armed  # 2.9 s after the last heartbeat
    demand, status = p.step(16.1)
    assert not demand.armed and "operator heartbeat lost" in status.arming_reason

    p = ready_pilot(make_state, operator_timeout_s=0.0)
    p.arm(10.0)
    assert p.step(100.0)[0].armed  # FS_GCS off: no heartbeat needed


def test_arm_itself_counts_as_the_first_heartbeat(make_state):
    p = ready_pilot(make_state, now_s=100.0, operator_timeout_s=2.0)
    p.arming.on_heartbeat("old", 10.0)  # long ago
    p.arm(100.0)
    assert p.step(101.5)[0].armed
    assert not p.step(102.5)[0].armed


def test_unhealthy_estimator_disarms(make_state):
    p = ready_pilot(make_state)
    p.arm(10.0)
    p.on_state(make_state(yaw_rad=math.inf), 10.05)
    assert not p.arming.armed and "non-finite" in p.arming.reason
    p = ready_pilot(make_state)
    p.arm(10.0)
    reset = make_state()
    reset.aligned = False  # the estimator re-aligns after a reset
    p.on_state(reset, 10.05)
    assert not p.arming.armed and "not aligned" in p.arming.reason


def test_motor_test_needs_armed_and_ends_on_disarm(make_state):
    p = ready_pilot(make_state)
    request = request_from({"thruster": "port", "thrust": 0.3, "seconds": 2})
    with pytest.raises(RequestError, match="armed") as info:
        p.start_motor_test(request, 10.0)
    assert info.value.fields["result"] == "disarmed"
    p.arm(10.0)
    p.start_motor_test(request, 10.0)
    assert p.step(10.05)[0].port != 0.0
    p.disarm("operator command", 10.1)
    assert p.mode == "idle" and p.motor_test.outcome == "aborted: disarmed"


def test_ticker_stop_disarms(make_state):
    from rovnav_pilot.ticker import PilotTicker
    p = ready_pilot(make_state)
    p.arm(10.0)
    out = PilotTicker(p).stop(10.1)
    assert not out.demand.armed and not p.arming.armed


def test_bad_settings_are_refused():
    for bad in (-1.0, math.nan, 1e9):
        with pytest.raises(ValueError, match="operator_timeout_s"):
            Arming(bad)
    with pytest.raises(ValueError, match="unknown pre-arm"):
        Arming(checks=("estimator_state", "luck"))
