"""Structural bounds on requests (rovnav.bounds) and the declared request schemas (rovnav.requests)."""

from __future__ import annotations

import json

import msgpack
import pytest
from rovnav import registry, requests, rpc
from rovnav.bounds import MAX_PAYLOAD_BYTES, ClockGate, check_structure, loads_json, unpack_bounded
from rovnav.errors import MessageError, RequestError
from rovnav.messages import pack, unpack


def echo(request):
    return {"seen": request}


def nested(depth: int) -> bytes:
    return b'{"a":' * depth + b"1" + b"}" * depth


def test_duplicate_keys_are_refused_in_json_and_msgpack():
    with pytest.raises(MessageError, match="duplicate key 'mode'"):
        loads_json(b'{"mode":"idle","mode":"auto"}')
    # msgpack map of two entries with the same key, written by hand
    raw = b"\x82" + pack("mode") + pack("idle") + pack("mode") + pack("auto")
    assert msgpack.unpackb(raw) == {"mode": "auto"}  # what a plain decoder makes of it
    with pytest.raises(MessageError, match="duplicate key 'mode'"):
        unpack_bounded(raw)
    reply, is_json = rpc.handle(echo, b'{"mode":"idle","mode":"auto"}')
    assert is_json and reply["ok"] is False and "duplicate key 'mode'" in reply["error"]


def test_non_string_keys_and_deep_nesting_are_validation_errors_not_internal():
    for raw in (pack({1: "x"}), pack({"a": {2: 3}}), nested(5000), pack([[[[[[[[[[1]]]]]]]]]])):
        reply, _ = rpc.handle(echo, raw)
        assert reply["ok"] is False
        assert "internal error" not in reply["error"] and "request refused" in reply["error"]
    with pytest.raises(MessageError, match="nested more than"):
        check_structure({"a": [[[[[[[[1]]]]]]]]})
    check_structure({"waypoints": [{"x_m": 1.0}]})  # a mission's depth is fine


def test_nan_and_infinity_are_not_json():
    reply, _ = rpc.handle(echo, b'{"x_m": NaN}')
    assert reply["ok"] is False and "NaN" in reply["error"]
    reply, _ = rpc.handle(echo, b'{"x_m": Infinity}')
    assert reply["ok"] is False


def test_a_million_element_array_is_refused_by_size_before_it_is_walked():
    big = pack({"waypoints": [0] * 1_000_000})
    assert len(big) > MAX_PAYLOAD_BYTES
    reply, _ = rpc.handle(echo, big)
    assert reply["ok"] is False and "limit of 65536" in reply["error"]
    big_json = json.dumps({"waypoints": [0] * 1_000_000}).encode()
    reply, _ = rpc.handle(echo, big_json)
    assert reply["ok"] is False and "limit of 65536" in reply["error"]


def test_every_declared_rpc_has_a_request_schema_naming_the_registry_fields():
    for r in registry.RPCS:
        key = (r.service, r.name)
        if key in requests.CONFIG_RPCS:
            continue
        schema = requests.REQUESTS.get(key)
        assert schema is not None, f"{r.service}/{r.name} has no request schema"
        names: set[str] = set()
        stack = [schema]
        while stack:  # the registry lists nested fields (a waypoint's x_m) flat
            rec = stack.pop()
            for name, spec in rec.fields.items():
                names.add(name)
                if isinstance(spec, requests.Items) and isinstance(spec.item, requests.Record):
                    stack.append(spec.item)
                if isinstance(spec, requests.Record):
                    stack.append(spec)
        assert set(r.request) <= names | {"start"}, (key, set(r.request) - names)
    assert set(requests.REQUESTS) <= {(r.service, r.name) for r in registry.RPCS}


def test_schema_names_the_field_and_the_range():
    schema = requests.REQUESTS[("estimator", "position")]
    with pytest.raises(RequestError, match=r"x_m must be in \[-10000, 10000\] m, got 1e\+308") as err:
        requests.validate(schema, {"x_m": 1e308, "y_m": 0.0})
    assert str(err.value).startswith("x_m ")
    with pytest.raises(RequestError, match="unknown field bogus"):
        requests.validate(requests.REQUESTS[("estimator", "calibrate")], {"bogus": 1})
    with pytest.raises(RequestError, match=r"waypoints\[1\]\.radius_m"):
        requests.validate(requests.REQUESTS[("pilot", "mission")],
                          {"waypoints": [{"x_m": 0, "y_m": 0, "z_m": 1, "radius_m": 1},
                                         {"x_m": 0, "y_m": 0, "z_m": 1, "radius_m": -1}]})
    wp = {"x_m": 0, "y_m": 0, "z_m": 1, "radius_m": 1}
    with pytest.raises(RequestError, match="must have 1 to 1000 items"):
        requests.validate(requests.REQUESTS[("pilot", "mission")], {"waypoints": [wp] * 1001})
    with pytest.raises(RequestError, match="must be an integer"):
        requests.validate(requests.REQUESTS[("sim", "fault")], {"can_garbage_lines": True})


def test_handle_checks_the_schema_but_lets_reads_through():
    schema = requests.REQUESTS[("estimator", "position")]
    calls = []

    def handler(request):
        calls.append(request)
        return {}

    reply, _ = rpc.handle(handler, pack({"x_m": 1e308, "y_m": 0.0}), schema)
    assert reply == {"ok": False, "error": reply["error"]} and calls == []
    assert reply["error"].startswith("x_m must be in")
    assert rpc.handle(handler, None, schema)[0]["ok"] and rpc.handle(handler, pack({}), schema)[0]["ok"]
    assert calls == [None, None]  # {} is a read, as no payload


def test_clock_gate_refuses_far_and_non_numeric_times():
    now = [1000.0]
    gate = ClockGate(2.0, lambda: now[0])
    assert gate.accepts(1001.5) and gate.accepts(998.5)
    assert not gate.accepts(1e308) and not gate.accepts(float("nan")) and not gate.accepts(0.0)
    assert not gate.accepts(True) and not gate.accepts("1000")


def test_samples_decode_unchanged():
    raw = pack({"t": 1.0, "nested": {"a": [1, 2]}})
    assert unpack_bounded(raw) == unpack(raw)


def test_samples_with_repeated_or_non_string_keys_or_oversized_are_refused():
    from rovnav.bounds import unpack_sample
    good = pack({"t": 1.0, "seq": 0, "x": {"a": [1, 2]}})
    assert unpack_sample(good) == unpack(good)
    for bad, why in ((b"\x82" + pack("t") + pack(1.0) + pack("t") + pack(1e308), "repeats a key"),
                     (pack({"t": 1.0, 3: 1}), "map key"), (pack({"x": {3: 1}}), "map key"),
                     (pack({"t": "x" * 70_000}), "limit of 65536")):
        with pytest.raises(MessageError, match=why):
            unpack_sample(bad)


def test_the_shell_drops_and_counts_samples_that_repeat_a_key(session_factory, zenoh_router):
    import time

    from rovnav.messages import EstimatorState, encode
    from rovnav.service import ServiceShell
    from rovnav.session import SessionOptions

    other = session_factory()
    got: list = []
    with ServiceShell("pilot", SessionOptions(mode="client", connect=[zenoh_router])) as shell:
        key = shell.keys.estimator_state
        shell.subscribe(key, EstimatorState, lambda m, k: got.append(m))
        time.sleep(0.3)
        state = EstimatorState(t=1.0, seq=0, roll_rad=0.0, pitch_rad=0.0, yaw_rad=0.0, x_m=1.0,
                               y_m=2.0, z_m=3.0)
        raw = encode(state)
        # the same map with x_m given twice: the second one would win in a plain decoder
        assert raw[0] == 0xDE  # a map16: its 2-byte count goes up by one for the extra entry
        count = int.from_bytes(raw[1:3], "big") + 1
        forged = b"\xde" + count.to_bytes(2, "big") + raw[3:] + pack("x_m") + pack(1e308)
        assert msgpack.unpackb(forged)["x_m"] == 1e308  # what a plain decoder makes of it
        other.put(key, forged)
        other.put(key, raw)
        deadline = time.time() + 3
        while not got and time.time() < deadline:
            time.sleep(0.05)
        time.sleep(0.2)
        assert [m.x_m for m in got] == [1.0] and shell.dropped[key] == 1
