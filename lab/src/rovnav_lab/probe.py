"""``python -m rovnav_lab.probe ENDPOINT SECONDS``: latency probe for the benchmark, in its own
process so that the benchmark's feeder threads cannot delay its callbacks.

Prints one JSON line: per stream, the count, sequence gaps and latency percentiles (ms) of
 - ``navmodule``: gateway receipt of the CAN frame (``t``) -> this subscriber,
 - ``gateway_internal``: ``t`` -> the gateway's ``publish_t``,
 - ``state``: gateway receipt (``source_t``) -> ``estimator/state`` at this subscriber, and
   the first and last ``samples_taken`` (the estimator's count of samples integrated),
 - ``estimator_internal``: the estimator's receipt is not stamped, so ``source_t`` -> its
   ``publish_t`` (gateway, one Zenoh hop and the filter),
 - ``timer_jitter``: how late a 1 ms sleep wakes up in this process meanwhile: the machine's
   own scheduling noise, the floor under every latency above.
"""

from __future__ import annotations

import json
import sys
import threading
import time

import msgpack
import numpy as np

from rovnav.session import SessionOptions, open_session


def _stats(values_s: list[float]) -> dict:
    a = np.asarray(values_s) * 1e3
    if not a.size:
        return {"n": 0}
    p50, p99, mx = np.percentile(a, [50, 99, 100])
    return {"n": int(a.size), "p50_ms": float(p50), "p99_ms": float(p99), "max_ms": float(mx)}


def main(argv: list[str] | None = None) -> int:
    endpoint, seconds = (argv or sys.argv[1:])[:2]
    vehicle = "videoray"
    session = open_session(SessionOptions(mode="client", connect=[endpoint]), wait=True)
    lock = threading.Lock()
    lat: dict[str, list[float]] = {"navmodule": [], "gateway_internal": [], "state": [],
                                   "estimator_internal": []}
    seqs: dict[str, list[int]] = {"navmodule": [], "state": []}
    taken: list[int] = []  # the estimator's count of samples integrated, per state

    def on_nav(sample) -> None:
        now = time.time()
        m = msgpack.unpackb(sample.payload.to_bytes(), raw=False)
        with lock:
            lat["navmodule"].append(now - m["t"])
            if "publish_t" in m:
                lat["gateway_internal"].append(m["publish_t"] - m["t"])
            seqs["navmodule"].append(m["seq"])

    def on_state(sample) -> None:
        now = time.time()
        m = msgpack.unpackb(sample.payload.to_bytes(), raw=False)
        with lock:
            lat["state"].append(now - m["source_t"])
            if "publish_t" in m:
                lat["estimator_internal"].append(m["publish_t"] - m["source_t"])
            seqs["state"].append(m["seq"])
            taken.append(m.get("samples_taken", -1))

    subs = [session.declare_subscriber(f"rov/{vehicle}/gateway/navmodule", on_nav),
            session.declare_subscriber(f"rov/{vehicle}/estimator/state", on_state)]
    jitter: list[float] = []
    end = time.perf_counter() + float(seconds)
    print(json.dumps({"ready": True}), flush=True)
    while time.perf_counter() < end:
        before = time.perf_counter()
        time.sleep(0.001)
        jitter.append(time.perf_counter() - before - 0.001)
    for s in subs:
        s.undeclare()
    with lock:
        out = {k: _stats(v) for k, v in lat.items()}
        out["timer_jitter"] = _stats(jitter)
        for k, v in seqs.items():
            gaps = int(sum(max(0, b - a - 1) for a, b in zip(v, v[1:])))
            out[k]["seq_gaps"] = gaps
        out["state"]["samples_taken_first"] = taken[0] if taken else -1
        out["state"]["samples_taken_last"] = taken[-1] if taken else -1
    session.close()
    print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
