"""Motor test: refused unless idle with a fresh state, bounded, one thruster alone, back to idle;
a mode change or a stale state aborts it."""

import math
import threading

import pytest

from rovnav.errors import RequestError
from rovnav_pilot.motor_test import MAX_SECONDS, THRUST_LIMIT, request_from
from rovnav_pilot.rpcs import PilotRpcs


def test_runs_one_thruster_alone_then_returns_to_idle(armed_pilot, make_state):
    p = armed_pilot()
    p.on_state(make_state(), 0.0)
    p.start_motor_test(request_from({"thruster": "starboard", "thrust": -0.3, "seconds": 1.0}), 0.0)
    t = 0.0
    while t < 0.95:
        p.on_state(make_state(), t)
        demand, status = p.step(t)
        assert (demand.port, demand.starboard, demand.vertical) == (0.0, -0.3, 0.0)
        assert demand.mode == status.mode == "motor_test" and "starboard" in status.reason
        assert status.motor_test["running"]
        t += 0.05
    p.on_state(make_state(), 1.0)
    demand, status = p.step(1.0)
    assert (demand.port, demand.starboard, demand.vertical) == (0.0, 0.0, 0.0)
    assert p.mode == status.mode == "idle"
    assert status.motor_test["outcome"] == "done"
    assert status.motor_test["ran_s"] == pytest.approx(1.0)


@pytest.mark.parametrize("thruster, index", [("port", 0), ("starboard", 1), ("vertical", 2)])
def test_each_thruster_alone(armed_pilot, make_state, thruster, index):
    p = armed_pilot()
    p.on_state(make_state(), 0.0)
    p.start_motor_test(request_from({"thruster": thruster, "thrust": 0.2, "seconds": 2}), 0.0)
    demand, _ = p.step(0.1)
    thrust = [demand.port, demand.starboard, demand.vertical]
    assert thrust[index] == 0.2 and sum(map(abs, thrust)) == pytest.approx(0.2)


@pytest.mark.parametrize("request_map, word", [
    (None, "thruster"), ({"thruster": "lights", "thrust": 0.1, "seconds": 1}, "thruster"),
    ({"thruster": "port", "thrust": 0.51, "seconds": 1}, "[-0.5, 0.5]"),
    ({"thruster": "port", "thrust": -0.6, "seconds": 1}, "[-0.5, 0.5]"),
    ({"thruster": "port", "thrust": math.nan, "seconds": 1}, "finite"),
    ({"thruster": "port", "thrust": True, "seconds": 1}, "finite"),
    ({"thruster": "port", "thrust": 0.1, "seconds": 0}, "(0, 5]"),
    ({"thruster": "port", "thrust": 0.1, "seconds": 5.01}, "(0, 5]"),
    ({"thruster": "port", "thrust": 0.1}, "seconds"),
    ({"thruster": "port", "thrust": 0.1, "seconds": 1, "force": 1}, "unknown"),
])
def test_bad_requests_are_refused(request_map, word):
    with pytest.raises(RequestError) as err:
        request_from(request_map)
    assert word in str(err.value)


def test_bounds_are_inclusive():
    assert request_from({"thruster": "port", "thrust": -THRUST_LIMIT, "seconds": MAX_SECONDS}).seconds == 5.0


def test_refused_unless_idle_and_with_a_fresh_state(armed_pilot, make_state, make_mission):
    req = request_from({"thruster": "port", "thrust": 0.2, "seconds": 1})
    p = armed_pilot()
    with pytest.raises(RequestError, match="fresh estimator state"):
        p.start_motor_test(req, 0.0)
    p.on_state(make_state(), 0.0)
    p.set_mode("manual", 0.0)
    with pytest.raises(RequestError, match="idle, it is in manual") as err:
        p.start_motor_test(req, 0.1)
    assert err.value.fields == {"result": "not_idle"} and p.mode == "manual"
    p.set_mode("idle", 0.1)
    p.start_motor_test(req, 0.1)
    with pytest.raises(RequestError, match="it is in motor_test"):
        p.start_motor_test(req, 0.2)  # one at a time
    with pytest.raises(RequestError, match="motor_test RPC"):
        armed_pilot().set_mode("motor_test", 0.0)


def test_a_mode_change_aborts_it(armed_pilot, make_state):
    p = armed_pilot()
    p.on_state(make_state(), 0.0)
    p.start_motor_test(request_from({"thruster": "vertical", "thrust": 0.4, "seconds": 5}), 0.0)
    assert p.step(0.5)[0].vertical == 0.4
    p.set_mode("idle", 0.6)
    demand, status = p.step(0.65)
    assert demand.vertical == 0.0 and status.mode == "idle"
    assert status.motor_test["outcome"] == "aborted: mode changed to idle"


def test_a_stale_state_aborts_it(armed_pilot, make_state):
    p = armed_pilot()
    p.on_state(make_state(), 0.0)
    p.start_motor_test(request_from({"thruster": "port", "thrust": 0.4, "seconds": 5}), 0.0)
    assert p.step(0.4)[0].port == 0.4
    demand, status = p.step(0.55)  # no state for 0.55 s
    assert demand.port == 0.0 and p.mode == "idle"
    assert status.motor_test["outcome"] == "aborted: state stale"


def test_rpc_replies_and_refusals(armed_pilot, make_state):
    p = armed_pilot()
    clock = [0.0]
    rpcs = PilotRpcs(p, threading.Lock(), lambda: clock[0])
    assert rpcs.motor_test(None) == {"mode": "idle", "motor_test": None}
    p.on_state(make_state(), 0.0)
    reply = rpcs.handlers()["motor_test"]({"thruster": "port", "thrust": 0.2, "seconds": 2})
    assert reply["mode"] == "motor_test" and reply["motor_test"]["thruster"] == "port"
    assert reply["motor_test"]["remaining_s"] == 2.0 and reply["motor_test"]["id"] == 1
    with pytest.raises(RequestError, match="idle"):
        rpcs.motor_test({"thruster": "port", "thrust": 0.2, "seconds": 2})
    clock[0] = 0.5
    assert rpcs.motor_test(None)["motor_test"]["remaining_s"] == pytest.approx(1.5)
    clock[0] = 2.0
    p.on_state(make_state(), 2.0)
    p.step(2.0)  # done: idle again
    reply = rpcs.motor_test({"thruster": "vertical", "thrust": 0.1, "seconds": 1})
    assert reply["motor_test"]["id"] == 2
