"""A client written from docs/api.md alone: plain zenoh-python and msgpack, no rovnav code.

Used by the whole-system tests to prove that the documented API is enough to join a system.
"""

from __future__ import annotations

import json
import threading
import time

import msgpack
import zenoh


class ApiClient:
    def __init__(self, endpoint: str, vehicle: str = "videoray", tls: dict | None = None):
        """``tls``: zenoh's ``transport/link/tls`` section (CA, certificate, key, mTLS) for a
        ``tls/`` endpoint."""
        conf = zenoh.Config()
        if tls is not None:
            conf.insert_json5("transport/link/tls", json.dumps(tls))
        conf.insert_json5("mode", '"client"')
        conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
        conf.insert_json5("scouting/multicast/enabled", "false")
        self.session = zenoh.open(conf)
        self.prefix = f"rov/{vehicle}"
        self.latest: dict[str, dict] = {}
        self.received_at: dict[str, float] = {}
        self.history: dict[str, list] = {}
        self._lock = threading.Lock()
        self._subs = []
        self._beating: threading.Event | None = None

    def watch(self, *suffixes: str, keep: int = 0) -> None:
        """Keep the latest sample of each ``rov/<v>/<suffix>`` (and ``keep`` past ones)."""
        for suffix in suffixes:
            key = f"{self.prefix}/{suffix}"

            def on_sample(sample, suffix=suffix):
                value = msgpack.unpackb(sample.payload.to_bytes(), raw=False)
                with self._lock:
                    self.latest[suffix] = value
                    self.received_at[suffix] = time.monotonic()
                    if keep:
                        hist = self.history.setdefault(suffix, [])
                        hist.append((time.monotonic(), value))
                        del hist[:-keep]

            self._subs.append(self.session.declare_subscriber(key, on_sample))

    def get(self, suffix: str) -> dict | None:
        with self._lock:
            return self.latest.get(suffix)

    def age_s(self, suffix: str) -> float:
        with self._lock:
            t = self.received_at.get(suffix)
        return float("inf") if t is None else time.monotonic() - t

    def rpc(self, service: str, name: str, request: dict | None = None, timeout_s: float = 5.0) -> dict:
        kwargs = {"timeout": timeout_s}
        if request is not None:
            kwargs["payload"] = msgpack.packb(request, use_bin_type=True)
        for reply in self.session.get(f"{self.prefix}/@rpc/{service}/{name}", **kwargs):
            if reply.ok is not None:
                return msgpack.unpackb(reply.ok.payload.to_bytes(), raw=False)
        raise TimeoutError(f"no reply from {service}/{name}")

    def heartbeat(self, operator: str = "apiclient", period_s: float = 1.0) -> None:
        """Put ``operator/heartbeat`` every ``period_s`` from now on (an operator at the
        controls: the pilot disarms when they stop)."""
        if self._beating is not None:
            return
        self._beating = stop = threading.Event()
        pub = self.session.declare_publisher(f"{self.prefix}/operator/heartbeat")

        def beat():
            seq = 0
            while not stop.is_set():
                pub.put(msgpack.packb({"t": time.time(), "seq": seq, "operator": operator}))
                seq += 1
                stop.wait(period_s)
            pub.undeclare()

        threading.Thread(target=beat, name="operator-heartbeat", daemon=True).start()

    def stop_heartbeat(self) -> None:
        if self._beating is not None:
            self._beating.set()
            self._beating = None

    def arm(self, timeout_s: float = 30.0, operator: str = "apiclient") -> dict:
        """Heartbeats on, then ``pilot/arm`` until the pre-arm checks pass (the pilot reads
        the gateway's status once a second); the last reply (``ok`` false if they never did)."""
        self.heartbeat(operator)
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                reply = self.rpc("pilot", "arm", {"operator": operator}, timeout_s=2.0)
            except TimeoutError as err:
                reply = {"ok": False, "error": str(err)}
            if reply.get("ok") or time.monotonic() > deadline:
                return reply
            time.sleep(0.2)

    def alive(self) -> set[str]:
        return {str(r.ok.key_expr).rsplit("/", 1)[-1]
                for r in self.session.liveliness().get(f"{self.prefix}/@alive/*", timeout=2.0) if r.ok}

    def close(self) -> None:
        self.stop_heartbeat()
        for s in self._subs:
            s.undeclare()
        self.session.close()
