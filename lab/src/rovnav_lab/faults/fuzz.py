"""Rows: RPC fuzzing. At least 300 malformed payloads per RPC of the registry (bytes that are
no encoding, maps of the wrong shape, declared fields with absurd values, duplicate JSON keys,
deep nesting, non-string keys, huge arrays and strings), seeded so a run can be repeated.

Goal: every reply is ``ok: false`` with an error, or ``ok: true`` (a valid request); never
"internal error", never silence (a timeout), and the service is still the same process after.
"""

from __future__ import annotations

import json
import math
import random
import time

import msgpack

from rovnav.registry import RPCS, Rpc
from rovnav.testing import wait_for
from rovnav_lab.faults.rig import Up, Watch
from rovnav_lab.faults.table import Row

TIMEOUT_S = 5.0
RECOVER_S = 40.0
BAD_VALUES: tuple = (math.nan, math.inf, -math.inf, 1e308, -1e308, 2 ** 63 - 1, -(2 ** 63),
                     -1, 0, "", "x" * 10_000, "\x00\xff", [], {}, None, True, [1.0] * 1000,
                     {"nested": {"deeper": [None]}}, b"\x00\x01", 0.5, -0.5, 1e-300)


def _nested(depth: int) -> object:
    value: object = 0
    for _ in range(depth):
        value = [value]
    return value


def payloads(rpc: Rpc, n: int, seed: int) -> list[bytes]:
    """``n`` malformed (or at best accidentally valid) payloads for ``rpc``."""
    rng = random.Random(f"{seed}:{rpc.service}/{rpc.name}")
    fields = list(rpc.request) or ["value", "q_diag", "x_m"]
    fixed: list[bytes] = [
        b"\xc1", b"\x00", b"\xff" * 64, b"{", b'{"a":', b"{}}", "{\"é\": 1}".encode("latin-1"),
        b"[1, 2, 3]", msgpack.packb([1, 2, 3]), msgpack.packb(7), msgpack.packb("mode"),
        msgpack.packb(None), msgpack.packb(1.5), msgpack.packb(True),
        msgpack.packb({1: 2, 3: 4}), msgpack.packb({b"bytes-key": 1}),
        msgpack.packb({None: 1}), msgpack.packb({1.5: "float key"}),
        b"{" + b'"a":[' * 1000 + b"]" * 1000 + b"}",
        msgpack.packb({"a": _nested(400)}),
        msgpack.packb({"a": list(range(100_000))}),
        msgpack.packb({"a": "y" * 200_000}),
        json.dumps({f: 0 for f in fields}).encode()[:-1] + b', "' + fields[0].encode() + b'": "dup"}',
        b'{"mode": "idle", "mode": "auto"}',
        b'{"x_m": NaN}', b'{"x_m": Infinity}', b'{"x_m": 1e999}',
    ]
    out = list(fixed)
    while len(out) < n:
        kind = rng.randrange(6)
        if kind == 0:  # noise that does not start like JSON
            raw = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 200)))
            out.append(raw if raw[:1] != b"{" else b"\xc1" + raw)
        elif kind == 1:  # broken JSON
            text = json.dumps({rng.choice(fields): rng.random()})
            cut = rng.randrange(1, len(text))
            out.append(text[:cut].encode())
        elif kind == 2:  # a declared field with an absurd value
            out.append(_pack({rng.choice(fields): rng.choice(BAD_VALUES)}))
        elif kind == 3:  # several fields, several absurd values, plus an unknown one
            req = {f: rng.choice(BAD_VALUES) for f in rng.sample(fields, k=min(len(fields), 3))}
            req[f"unknown_{rng.randrange(1000)}"] = rng.choice(BAD_VALUES)
            out.append(_pack(req))
        elif kind == 4:  # JSON with NaN/Infinity or duplicate keys
            f = rng.choice(fields)
            out.append(f'{{"{f}": {rng.choice(["NaN", "Infinity", "-Infinity", "1e400"])}, '
                       f'"{f}": {rng.random()}}}'.encode())
        else:  # the right field names with wrong types
            out.append(_pack({f: rng.choice(["text", [1, 2], {"k": 1}, None, True])
                              for f in fields}))
    return out[:max(n, len(fixed))]


def _pack(value: object) -> bytes:
    try:
        return msgpack.packb(value, use_bin_type=True)
    except (OverflowError, ValueError, TypeError):
        return msgpack.packb({"value": str(value)[:100]})


def judge(reply: dict | None) -> str:
    """"ok" for a fine reply, else what is wrong with it."""
    if reply is None:
        return "no reply"
    if not isinstance(reply, dict) or "ok" not in reply:
        return "no ok field"
    if reply["ok"] is True:
        return "ok"
    error = str(reply.get("error", ""))
    if reply["ok"] is not False or not error:
        return "refusal without error"
    if error.startswith("internal error"):
        return "internal error"
    return "ok"


def rpc_row(up: Up, watch: Watch, rpc: Rpc, n: int, seed: int) -> Row | None:
    """The row of ``rpc``; None when its service is not part of this system (not fuzzed)."""
    fault = f"fuzz @rpc/{rpc.service}/{rpc.name}"
    goal = f">= {n} payloads: refused with error or ok; none internal, none unanswered; alive"
    module = f"rovnav_{rpc.service}"
    pid = up.service_pids().get(module)
    if pid is None:
        return None
    counts: dict[str, int] = {}
    examples: dict[str, str] = {}
    accepted = 0
    t0 = time.monotonic()
    batch = payloads(rpc, n, seed)
    previous = b""
    for raw in batch:
        reply = watch.rpc(rpc.service, rpc.name, raw=raw, timeout_s=TIMEOUT_S)
        verdict = judge(reply)
        accepted += bool(reply and reply.get("ok") is True)
        if verdict != "ok":
            counts[verdict] = counts.get(verdict, 0) + 1
            examples.setdefault(verdict, f"{raw[:40]!r} -> {str(reply)[:80]}"
                                + (f" (after {previous[:60]!r})" if reply is None else ""))
        previous = raw
    alive = up.service_pids().get(module) == pid
    bad = sum(counts.values())
    measured = (f"{len(batch)} sent in {time.monotonic() - t0:.0f} s, {accepted} ok, "
                f"{len(batch) - accepted - bad} refused; "
                + (", ".join(f"{v} {k}" for k, v in counts.items()) if counts else "0 bad")
                + ("" if alive else "; SERVICE DIED/RESTARTED"))
    if counts:
        measured += "; e.g. " + next(iter(examples.values()))
    return Row(fault, goal, measured, bad == 0 and alive)


def rows(up: Up, watch: Watch, n: int = 300, seed: int = 1) -> list[Row]:
    out = []
    for rpc in RPCS:
        # a service an earlier RPC's fuzz killed is back before the next RPC is judged
        wait_for(lambda: watch.age_s("estimator/state") < 0.5 and watch.age_s("sim/truth") < 0.5,
                 RECOVER_S, period_s=0.2)
        row = rpc_row(up, watch, rpc, n, seed)
        if row is not None:
            out.append(row)
        # undo what accepted fuzz may have switched off, so the next RPC meets a live system
        watch.rpc("estimator", "run", {"running": True}, timeout_s=2.0)
        watch.rpc("pilot", "mode", {"mode": "idle"}, timeout_s=2.0)
    return out
