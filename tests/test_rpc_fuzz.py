"""Malformed requests against the real service cores: never an internal error, never a change.

Each RPC of the registry gets a few hundred seeded malformed payloads (random bytes, duplicate and
non-string keys, deep nesting, oversized payloads, wrong types, values out of range, unknown
fields, non-map requests), run through :func:`rovnav.rpc.handle` with the schema the serving
shell uses (:func:`rovnav.requests.schema_for`). Every reply must be ``ok: false`` with a
validation error, and the core's observable state must be what it was. Also the reproductions of
the individual failures: a duplicate ``mode`` key switching the pilot to AUTO, ``x_m = 1e308``
teleporting the simulator, ``calibrate`` running on a garbage payload.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import random
import threading
import typing
from typing import Any, Callable

import pytest
from rovnav import registry, requests, rpc
from rovnav.errors import RequestError
from rovnav.messages import pack

PER_RPC = 300
BAD_BY_KIND = {
    requests.Num: ["1", None, [1], {"a": 1}, True, math.nan, math.inf, -math.inf, 1e308, -1e308],
    requests.Flag: [1, 0, "true", None, [], 2.5],
    requests.Text: [1, None, [], {"a": 1}, 2.5, "x" * 200],
    requests.Items: [1, "x", None, {"a": 1}],
    requests.Record: [1, "x", None, [1]],
}


def schema_of(service: str, name: str) -> requests.Record:
    if (service, name) == ("estimator", "params"):
        from rovnav_estimator.params import EstimatorParams
        return requests.schema_for(service, name, EstimatorParams)
    if (service, name) == ("pilot", "gains"):
        from rovnav_pilot.control import Gains
        return requests.schema_for(service, name, Gains)
    schema = requests.schema_for(service, name)
    assert schema is not None
    return schema


# one valid request per RPC: the malformed ones are derived from it
VALID: dict[tuple[str, str], dict] = {
    ("pilot", "mission"): {"name": "m", "waypoints": [{"x_m": 1.0, "y_m": 2.0, "z_m": 1.0,
                                                       "radius_m": 0.5}]},
    ("pilot", "pattern"): {"type": "square", "z_m": 1.0, "radius_m": 0.5, "side_m": 4.0},
    ("pilot", "mode"): {"mode": "auto"},
    ("pilot", "gains"): {"yaw_kp": 0.5},
    ("pilot", "manual"): {"surge": 0.5, "yaw": 0.0, "heave": 0.0},
    ("pilot", "motor_test"): {"thruster": "port", "thrust": 0.2, "seconds": 1.0},
    ("estimator", "params"): {"q_diag": 0.02},
    ("estimator", "calibrate"): {"duration_s": 0.1},
    ("estimator", "run"): {"running": False},
    ("estimator", "position"): {"x_m": 3.0, "y_m": 4.0},
    ("gateway", "navmodule"): {"command": "config_sampling", "rate_hz": 100},
    ("gateway", "status"): {},
    ("sim", "environment"): {"current_north_m_s": 0.3},
    ("sim", "reset"): {"x_m": 5.0},
    ("sim", "fault"): {"can_garbage_lines": 3},
    ("video", "settings"): {"quality": 50},
    ("tracker", "calibration"): {},
    ("mavlink", "status"): {},
    ("recorder", "recording"): {"recording": False},
}


def nested(depth: int) -> bytes:
    return b'{"a":' * depth + b"1" + b"}" * depth


def dup_json(valid: dict, field: str) -> bytes:
    """``valid`` with ``field`` given twice (both times valid when ``valid`` has it)."""
    pair = json.dumps({field: valid.get(field, 1)})[1:-1]
    rest = json.dumps({k: v for k, v in valid.items() if k != field})[1:-1]
    return ("{" + pair + ", " + (rest + ", " if rest else "") + pair + "}").encode()


def dup_msgpack(field: str, value: Any) -> bytes:
    return b"\x82" + pack(field) + pack(value) + pack(field) + pack(value)


def malformed(schema: requests.Record, valid: dict, rng: random.Random) -> bytes:
    """One payload that the schema (or the bounds) must refuse."""
    fields = list(schema.fields) or ["x"]
    kind = rng.randrange(10)
    if kind == 0:  # random bytes that are neither a msgpack map nor JSON
        return bytes([rng.choice([0xc1, 0x91, 0x01, 0xa3, 0x5b])]) + rng.randbytes(rng.randrange(12))
    if kind == 1:
        return dup_json(valid, rng.choice(fields))
    if kind == 2:
        return dup_msgpack(rng.choice(fields), rng.choice([1, "auto", 0.5, True]))
    if kind == 3:  # non-string keys, at the top or one level down
        return pack({rng.randrange(100): 1} if rng.random() < 0.5 else {**valid, "x": {1: 2}})
    if kind == 4:
        return nested(rng.choice([9, 50, 2000, 20000]))
    if kind == 5:  # oversized: a long string or a million-element array
        return pack({fields[0]: "x" * 70_000}) if rng.random() < 0.5 else \
            pack({fields[0]: [0] * rng.choice([20_000, 1_000_000])})
    if kind == 6:  # non-map request
        return pack(rng.choice([[1, 2], 3, "mode", None, 2.5]))
    if kind == 7:  # unknown field next to valid ones
        return pack({**valid, rng.choice(["bogus", "x_m2", "", "MODE", "__class__"]): 1})
    if not schema.fields:
        return pack({"anything": rng.random()})
    name = rng.choice(fields)
    spec = schema.fields[name]
    bad_values = BAD_BY_KIND.get(type(spec), [None, "x", {"a": 1}])
    bad = rng.choice(bad_values)
    if isinstance(spec, requests.Items):  # a list, but with a broken item
        bad = rng.choice(bad_values + [[{"x_m": "far"}], [None]])
    request = {**valid, name: bad}
    return json.dumps(request).encode() if kind == 8 and not isinstance(bad, float) else pack(request)


# --- the cores, each with a snapshot of what a request could change --------------------------

def estimator_core():
    from rovnav_estimator.core import Estimator
    from rovnav_estimator.params import EstimatorParams
    from rovnav_estimator.service import EstimatorService
    service = EstimatorService(Estimator(EstimatorParams()), publish=lambda s: None)
    handlers = {"params": service.handle_params, "run": service.handle_run,
                "position": service.handle_position,
                "calibrate": lambda r: service.handle_calibrate(r, wait=lambda s: None)}

    def snapshot():
        e = service.estimator
        return (e.params_dict(), e.position.x_m, e.position.y_m, e.calibrated,
                service.feed.running, service.feed.window)
    return handlers, snapshot, lambda: None


def pilot_core():
    from rovnav import config
    from rovnav_pilot.pilot import Pilot
    from rovnav_pilot.rpcs import PilotRpcs
    pilot = Pilot()
    handlers = PilotRpcs(pilot, threading.Lock(), lambda: 100.0).handlers()

    def snapshot():
        m = pilot.mission
        return (pilot.mode, config.as_dict(pilot.gains), m.as_dict() if m else None,
                copy.deepcopy(getattr(pilot, "motor_test", None)))
    return handlers, snapshot, lambda: None


def sim_core():
    from rovnav_sim.config import SimConfig
    from rovnav_sim.live import LiveSim
    sim = LiveSim(SimConfig(tether_enabled=False), "127.0.0.1", 0, 0)
    handlers = {"environment": sim.handle_environment, "reset": sim.handle_reset,
                "fault": sim.handle_fault}

    def snapshot():
        return (sim.world.truth(), sim.world.environment(), sim.can.injected_lines)
    return handlers, snapshot, sim.stop


def gateway_core():
    from rovnav_gateway.can_link import AckWaiter
    from rovnav_gateway.gateway_rpc import GatewayRpc
    sent: list = []
    g = GatewayRpc(AckWaiter(), lambda i, d: sent.append((i, d)), lambda: {"can": {}, "icb": {}},
                   ack_timeout_s=0.01)
    return {"navmodule": g.navmodule, "status": g.status}, lambda: list(sent), lambda: None


def recording_core(service: str):
    calls: list = []
    names = [r.name for r in registry.rpcs_of(service)]
    return ({n: (lambda r, n=n: calls.append((n, r)) or {}) for n in names},
            lambda: list(calls), lambda: None)


CORES: dict[str, Callable[[], tuple]] = {
    "estimator": estimator_core, "pilot": pilot_core, "sim": sim_core, "gateway": gateway_core,
    "video": lambda: recording_core("video"), "tracker": lambda: recording_core("tracker"),
    "mavlink": lambda: recording_core("mavlink"), "recorder": lambda: recording_core("recorder"),
}


@pytest.mark.parametrize("service", sorted({r.service for r in registry.RPCS}))
def test_malformed_requests_are_refused_and_change_nothing(service):
    handlers, snapshot, close = CORES[service]()
    try:
        for r in registry.rpcs_of(service):
            schema = schema_of(service, r.name)
            rng = random.Random(f"{service}/{r.name}")
            before = snapshot()
            for i in range(PER_RPC):
                raw = malformed(schema, VALID.get((service, r.name), {}), rng)
                reply, _ = rpc.handle(handlers[r.name], raw, schema)
                assert reply["ok"] is False, (r.name, i, raw[:80], reply)
                assert not reply["error"].startswith("internal error"), (r.name, raw[:80], reply)
                assert snapshot() == before, (r.name, i, raw[:80])
    finally:
        close()


# --- the individual failures, reproduced ---------------------------------------------------

def ready_pilot():
    """A pilot that would go to AUTO at once: a mission and a fresh estimator state."""
    from rovnav.messages import EstimatorState
    from rovnav_pilot.pilot import Pilot
    from rovnav_pilot.rpcs import PilotRpcs
    pilot = Pilot()
    rpcs = PilotRpcs(pilot, threading.Lock(), lambda: 100.0)
    rpcs.mission(VALID[("pilot", "mission")])
    assert pilot.on_state(EstimatorState(t=100.0, seq=0, roll_rad=0.0, pitch_rad=0.0, yaw_rad=0.0,
                                         x_m=0.0, y_m=0.0, z_m=1.0, calibrated=True), 100.0)
    return pilot, rpcs


def test_a_duplicate_key_does_not_switch_the_pilot_to_auto():
    schema = schema_of("pilot", "mode")
    pilot, rpcs = ready_pilot()
    assert rpc.handle(rpcs.mode, pack({"mode": "auto"}), schema)[0]["ok"]  # it would go
    for raw in (b'{"mode":"idle","mode":"auto"}', dup_msgpack("mode", "auto"),
                b"\x82" + pack("mode") + pack("idle") + pack("mode") + pack("auto")):
        pilot, rpcs = ready_pilot()
        reply, _ = rpc.handle(rpcs.mode, raw, schema)
        assert reply["ok"] is False and "duplicate key 'mode'" in reply["error"]
        assert pilot.mode == "idle"


def test_sim_reset_and_estimator_position_refuse_1e308():
    handlers, snapshot, close = sim_core()
    try:
        before = snapshot()
        reply, _ = rpc.handle(handlers["reset"], pack({"x_m": 1e308}), schema_of("sim", "reset"))
        assert reply["ok"] is False and reply["error"].startswith("x_m ") and snapshot() == before
    finally:
        close()
    handlers, snapshot, _ = estimator_core()
    before = snapshot()
    reply, _ = rpc.handle(handlers["position"], pack({"x_m": 1e308, "y_m": 0.0}),
                          schema_of("estimator", "position"))
    assert reply["ok"] is False and "x_m" in reply["error"] and snapshot() == before


def test_calibrate_refuses_a_garbage_payload_instead_of_running_with_defaults():
    handlers, snapshot, _ = estimator_core()
    before = snapshot()
    reply, _ = rpc.handle(handlers["calibrate"], pack({"garbage": [1, 2, 3]}),
                          schema_of("estimator", "calibrate"))
    assert reply["ok"] is False and "unknown field garbage" in reply["error"]
    assert snapshot() == before


def test_reads_stay_reads():
    handlers, snapshot, _ = pilot_core()
    before = snapshot()
    for raw in (None, pack({}), b"{}"):
        reply, _ = rpc.handle(handlers["gains"], raw, schema_of("pilot", "gains"))
        assert reply["ok"] and reply["gains"]["yaw_kp"] == before[1]["yaw_kp"]
        reply, _ = rpc.handle(handlers["mode"], raw, schema_of("pilot", "mode"))
        assert reply == {"ok": True, "mode": "idle"}
    assert snapshot() == before


def test_valid_requests_still_pass_the_schemas():
    for (service, name), request in VALID.items():
        if request:
            requests.validate(schema_of(service, name), request)


def config_classes():
    from rovnav_estimator.params import EstimatorParams
    from rovnav_pilot.control import Gains
    return [EstimatorParams, Gains]


@pytest.mark.parametrize("cls", config_classes(), ids=lambda c: c.__name__)
def test_every_numeric_config_parameter_has_a_range(cls):
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if hints[f.name] in (bool, str):
            continue
        assert f.metadata.get("min") is not None and f.metadata.get("max") is not None, f.name


def test_config_schema_takes_ranges_from_the_declared_parameters():
    from rovnav_estimator.params import EstimatorParams
    schema = requests.config_record(EstimatorParams)
    with pytest.raises(RequestError, match=r"q_diag must be in \[0, 1\]"):
        requests.validate(schema, {"q_diag": 1e308})
    with pytest.raises(RequestError, match=r"q_diag\[2\]"):
        requests.validate(schema, {"q_diag": [0.01, 0.01, 1e308, 0.01, 0.01, 0.01]})
    with pytest.raises(RequestError, match="attitude must be one of thesis, eskf"):
        requests.validate(schema, {"attitude": "kalman"})
    requests.validate(schema, {"q_diag": 0.02, "attitude": "eskf", "tracker_fixes": True})
