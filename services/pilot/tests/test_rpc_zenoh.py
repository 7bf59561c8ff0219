"""The pilot's shell on a real Zenoh router: RPC round trips with the exact reply shapes,
state in, thrusters and status out, and the stale-state stop on the wire."""

from __future__ import annotations

import json
import queue
import threading
import time

import pytest

from rovnav import rpc
from rovnav.keys import VehicleKeys
from rovnav.messages import EstimatorState, PilotStatus, ThrusterDemand, decode, encode
from rovnav.service import ServiceShell
from rovnav.session import SessionOptions
from rovnav_pilot.node import PilotNode
from rovnav_pilot.pilot import Pilot

KEYS = VehicleKeys()
WP = {"x_m": 5.0, "y_m": 0.0, "z_m": 1.0, "radius_m": 0.5}


@pytest.fixture
def pilot_node(armed_pilot, zenoh_router, session_factory):
    """A PilotNode running its 20 Hz loop on a thread, on its own client session."""
    shell = ServiceShell("pilot", SessionOptions(connect=[zenoh_router]), session=session_factory())
    node = PilotNode(shell, armed_pilot())
    thread = threading.Thread(target=node.run, daemon=True)
    thread.start()
    yield node
    shell.stop_event.set()
    thread.join(timeout=5)
    shell.close()


@pytest.fixture
def client(session_factory, pilot_node):
    session = session_factory()
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:  # wait until the queryables are reachable
        try:
            rpc.call(session, KEYS.rpc("pilot", "mode"), timeout_s=0.2)
            return session
        except Exception:  # noqa: BLE001 - retried until the deadline
            time.sleep(0.05)
    pytest.fail("pilot RPCs never became reachable")


def call(session, name, request=None):
    return rpc.call(session, KEYS.rpc("pilot", name), request, timeout_s=3.0)


def test_mission_round_trip_and_query(client):
    assert call(client, "mission") == {"ok": True, "name": "", "waypoints": []}
    reply = call(client, "mission", {"name": "one", "waypoints": [WP, {**WP, "y_m": 3.0}]})
    assert reply == {"ok": True, "name": "one", "waypoints_total": 2}
    reply = call(client, "mission")
    assert reply == {"ok": True, "name": "one", "waypoints": [WP, {**WP, "y_m": 3.0}]}


def test_refused_mission_replies_error_and_keeps_current(client):
    call(client, "mission", {"name": "keep", "waypoints": [WP]})
    reply = call(client, "mission", {"name": "bad", "waypoints": [WP, {**WP, "z_m": 99.0}]})
    assert reply["ok"] is False and set(reply) == {"ok", "error"}
    assert "waypoints[1].z_m" in reply["error"]
    assert call(client, "mission")["name"] == "keep"


def test_pattern_preview_and_upload(client):
    req = {"type": "square", "start": {"x_m": 0.0, "y_m": 0.0}, "z_m": 0.5, "radius_m": 0.4,
           "heading_deg": 0.0, "side_m": 2.5}
    reply = call(client, "pattern", req)
    assert reply["ok"] is True and reply["name"] == "square" and len(reply["waypoints"]) == 4
    assert reply["waypoints"][1] == {"x_m": 2.5, "y_m": 2.5, "z_m": 0.5, "radius_m": 0.4}
    assert call(client, "mission")["waypoints"] == []  # preview only
    reply = call(client, "pattern", {**req, "upload": True})
    assert reply["ok"] and reply["uploaded"] is True
    assert call(client, "mission")["name"] == "square"
    bad = call(client, "pattern", {**req, "side_m": -1, "upload": True})
    assert bad["ok"] is False and "side_m" in bad["error"]


def test_mode_rpc_refusals_and_reads(client):
    assert call(client, "mode") == {"ok": True, "mode": "idle"}
    reply = call(client, "mode", {"mode": "auto"})
    assert reply["ok"] is False and "mission" in reply["error"]
    call(client, "mission", {"name": "m", "waypoints": [WP]})
    reply = call(client, "mode", {"mode": "auto"})
    assert reply["ok"] is False and "fresh" in reply["error"]
    assert call(client, "mode", {"mode": "flying"})["ok"] is False
    assert call(client, "mode", {"mode": "manual"}) == {"ok": True, "mode": "manual"}
    assert call(client, "mode") == {"ok": True, "mode": "manual"}


def test_gains_rpc_all_or_nothing(client):
    reply = call(client, "gains")
    assert reply["ok"] and reply["gains"]["yaw_kp"] == 0.30
    assert set(reply["gains"]) == {"yaw_kp", "yaw_ki", "depth_kp", "depth_ki", "surge",
                                   "yaw_gate_deg", "integral_limit", "guidance", "los_lookahead_m",
                                   "ilos_kappa", "los_turn_radius_m", "los_min_speed_m_s",
                                   "los_surge_max"}
    reply = call(client, "gains", {"yaw_kp": 0.5, "depth_kp": 2.0})
    assert reply["ok"] and reply["gains"]["yaw_kp"] == 0.5 and reply["gains"]["depth_kp"] == 2.0
    reply = call(client, "gains", {"guidance": "ilos"})
    assert reply["ok"] and reply["gains"]["guidance"] == "ilos"
    reply = call(client, "gains", {"guidance": "zigzag", "yaw_kp": 0.7})
    assert reply["ok"] is False and "guidance" in reply["error"]
    assert call(client, "gains")["gains"]["yaw_kp"] == 0.5
    reply = call(client, "gains", {"yaw_kp": float("nan"), "depth_kp": 3.0})
    assert reply["ok"] is False and "yaw_kp" in reply["error"]
    reply = call(client, "gains", {"surge": 5.0})
    assert reply["ok"] is False and "surge" in reply["error"]
    assert call(client, "gains")["gains"]["depth_kp"] == 2.0


def test_json_request_gets_json_reply(client):
    replies = list(client.get(KEYS.rpc("pilot", "mode"), payload=json.dumps({"mode": "hold"}).encode(),
                              timeout=3.0))
    assert json.loads(replies[0].ok.payload.to_bytes()) == {"ok": True, "mode": "hold"}


def test_garbage_request_gets_an_error_reply(client):
    replies = list(client.get(KEYS.rpc("pilot", "gains"), payload=b"\xc1\xc1garbage", timeout=3.0))
    reply = decode_map(replies[0].ok.payload.to_bytes())
    assert reply["ok"] is False and reply["error"]


def decode_map(raw):
    from rovnav.messages import unpack
    return unpack(raw)


def subscribe(session, key, cls):
    q: queue.Queue = queue.Queue()
    sub = session.declare_subscriber(key, lambda s: q.put(decode(cls, s.payload.to_bytes())))
    return sub, q


def next_matching(q, predicate, timeout_s=3.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            msg = q.get(timeout=max(0.0, deadline - time.monotonic()))
        except queue.Empty:
            break
        if predicate(msg):
            return msg
    pytest.fail("no matching sample in time")


def test_manual_over_the_wire_then_joystick_timeout(client):
    sub, q = subscribe(client, KEYS.pilot_thrusters, ThrusterDemand)
    call(client, "mode", {"mode": "manual"})
    assert call(client, "manual", {"surge": 0.5, "yaw": 0.1, "heave": 0.2, "lights": 0.3}) == {"ok": True}
    d = next_matching(q, lambda d: d.port > 0)
    assert d.port == pytest.approx(0.6) and d.starboard == pytest.approx(0.4)
    assert d.vertical == pytest.approx(0.2) and d.mode == "manual"
    next_matching(q, lambda d: d.port == 0.0 and d.lights == pytest.approx(0.3))  # after 0.5 s
    bad = call(client, "manual", {"surge": 2.0, "yaw": 0.0, "heave": 0.0})
    assert bad["ok"] is False and "surge" in bad["error"]
    assert call(client, "manual", {"surge": 0.1})["ok"] is False
    sub.undeclare()


def test_auto_with_live_states_then_stale_stop(client, pilot_node):
    thrusters, tq = subscribe(client, KEYS.pilot_thrusters, ThrusterDemand)
    status_sub, sq = subscribe(client, KEYS.pilot_status, PilotStatus)
    pub = client.declare_publisher(KEYS.estimator_state)
    state = EstimatorState(t=0.0, seq=0, roll_rad=0, pitch_rad=0, yaw_rad=0, x_m=0, y_m=0, z_m=0.2)
    call(client, "mission", {"name": "live", "waypoints": [WP]})
    stop = threading.Event()

    last_put_wall = [0.0]

    def feed():
        while not stop.is_set():
            pub.put(encode(state))
            last_put_wall[0] = time.time()
            stop.wait(0.02)

    feeder = threading.Thread(target=feed, daemon=True)
    feeder.start()
    try:
        next_matching(sq, lambda s: not s.state_stale)
        assert call(client, "mode", {"mode": "auto"}) == {"ok": True, "mode": "auto"}
        d = next_matching(tq, lambda d: d.mode == "auto" and d.vertical > 0)
        assert d.port == pytest.approx(0.4) and d.starboard == pytest.approx(0.4)
        s = next_matching(sq, lambda s: s.mode == "auto")
        assert s.mission_name == "live" and s.waypoints_total == 1 and s.depth_setpoint_m == 1.0
        pub.put(b"\x93garbage")  # malformed sample: counted, not fatal
    finally:
        stop.set()
        feeder.join()
    d = next_matching(tq, lambda d: d.port == 0.0 and d.vertical == 0.0)
    # neutral because the state went stale: not before 0.5 s without one (how soon after is the
    # pilot's clock-driven logic, tested in test_pilot; wall time on a shared machine is not)
    assert d.t - last_put_wall[0] >= 0.5 - 0.05
    s = next_matching(sq, lambda s: s.state_stale)
    assert s.mode == "auto" and "stale" in s.reason
    assert pilot_node.shell.dropped[KEYS.estimator_state] >= 1
    thrusters.undeclare()
    status_sub.undeclare()


def test_status_and_thruster_rates(client):
    tsub, tq = subscribe(client, KEYS.pilot_thrusters, ThrusterDemand)
    ssub, sq = subscribe(client, KEYS.pilot_status, PilotStatus)
    time.sleep(1.0)
    tsub.undeclare()
    ssub.undeclare()
    assert 15 <= tq.qsize() <= 25
    assert 3 <= sq.qsize() <= 7


def test_arm_over_the_wire_checks_the_gateway_and_disarms_on_heartbeat_loss(
        zenoh_router, session_factory):
    """A pilot with its real pre-arm checks: refused naming ``icb_link`` while no gateway
    answers; armed once a gateway status (link ok, triplets arriving) is polled; disarmed when
    the operator heartbeat stops for the configured timeout; ``disarm`` always answers."""
    from rovnav.messages import OperatorHeartbeat
    from rovnav_pilot.arming import Arming

    shell = ServiceShell("pilot", SessionOptions(connect=[zenoh_router]), session=session_factory())
    pilot = Pilot(arming=Arming(1.0))
    node = PilotNode(shell, pilot)
    thread = threading.Thread(target=node.run, daemon=True)
    thread.start()
    other = session_factory()
    try:
        stop = threading.Event()
        state_pub = other.declare_publisher(KEYS.estimator_state)
        beat_pub = other.declare_publisher(KEYS.operator_heartbeat)

        def feed():
            while not stop.is_set():
                state_pub.put(encode(EstimatorState(t=time.time(), seq=0, roll_rad=0.0, pitch_rad=0.0,
                                                    yaw_rad=0.0, x_m=0.0, y_m=0.0, z_m=0.0,
                                                    aligned=True)))
                stop.wait(0.05)

        feeder = threading.Thread(target=feed, daemon=True)
        feeder.start()
        assert _wait(lambda: call(other, "mode")["ok"], 5)
        reply = call(other, "arm", {})
        assert reply["ok"] is False and reply["check"] == "icb_link" and "icb_link" in reply["error"]
        assert reply["armed"] is False

        triplets = iter(range(0, 10**6, 500))
        gateway = other.declare_queryable(KEYS.rpc("gateway", "status"), lambda q: q.reply(
            q.key_expr, rpc.encode_reply({"ok": True, "can": {"completed": next(triplets),
                                                              "triplets_dropped": 0},
                                          "icb": {"link_ok": True}}, False)))
        assert _wait(lambda: call(other, "arm", {"operator": "tester"})["ok"], 5)
        status = _wait(lambda: _latest_status(other, lambda s: s.armed), 3)
        assert status.arming_reason == "armed by tester"
        for _ in range(15):  # 1.5 s of heartbeats keeps it armed past the 1 s timeout
            beat_pub.put(encode(OperatorHeartbeat(t=time.time(), seq=0, operator="tester")))
            time.sleep(0.1)
        assert _latest_status(other, lambda s: s.armed)
        assert call(other, "disarm")["armed"] is False
        assert call(other, "arm", {})["ok"]  # then no heartbeat at all
        status = _wait(lambda: _latest_status(other, lambda s: not s.armed), 4)
        assert "operator heartbeat lost" in status.arming_reason
        assert call(other, "disarm") == {"ok": True, "armed": False,
                                         "reason": status.arming_reason}
        stop.set()
        gateway.undeclare()
    finally:
        shell.stop_event.set()
        thread.join(timeout=5)
        shell.close()
        other.close()


def _wait(predicate, timeout_s):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    return predicate()


def _latest_status(session, condition):
    """The next pilot/status (within 1 s) if it meets ``condition``, else None."""
    got: queue.Queue = queue.Queue()
    sub = session.declare_subscriber(KEYS.pilot_status,
                                     lambda s: got.put(decode(PilotStatus, s.payload.to_bytes())))
    try:
        status = got.get(timeout=1.0)
    except queue.Empty:
        return None
    finally:
        sub.undeclare()
    return status if condition(status) else None
