"""Benchmark: state updates delivered to N concurrent browsers and the latency the console adds.

``measure(endpoint, browsers=5, seconds=5.0)`` starts the console as its own process (as deployed,
HTTP on a free loopback port) on the Zenoh router at ``endpoint``, publishes ``estimator/state`` at
``publish_hz`` with ``t`` = wall-clock publish time, connects ``browsers`` WebSocket clients and
measures, per client, the rate of state updates received and ``receipt time - t`` (publish to
receipt through Zenoh, the bridge, the outbox and the WebSocket). Run it alone with
``python -m rovnav_lab.console_bench`` (starts its own router unless ``--connect`` is given).
"""

from __future__ import annotations

import argparse
import json
import socket
import statistics
import subprocess
import sys
import threading
import time

from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect as ws_connect

from rovnav.errors import LinkError
from rovnav.keys import VehicleKeys
from rovnav.messages import pack
from rovnav.session import SessionOptions, open_session
from rovnav.testing import free_port

from rovnav_console.auth import generate_password

VEHICLE = "bench"


def _percentile(values: list[float], q: float) -> float:
    if not values:
        return float("nan")
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def _client(url: str, stop: threading.Event, latencies: list[float], counts: list[int], i: int) -> None:
    with ws_connect(url, max_size=None, open_timeout=5) as ws:
        while not stop.is_set():
            try:
                frame = ws.recv(timeout=0.2)
            except TimeoutError:
                continue
            except ConnectionClosed:
                return
            now = time.time()
            if isinstance(frame, bytes):
                continue
            msg = json.loads(frame)
            if msg.get("type") == "sample" and msg.get("topic") == "estimator/state":
                counts[i] += 1
                latencies.append(now - msg["data"]["t"])


def _start_console(endpoint: str, port: int) -> subprocess.Popen:
    """The real console as its own process (as in a deployment), serving on ``port``."""
    cmd = [sys.executable, "-m", "rovnav_console", "--connect", endpoint, "--vehicle", VEHICLE,
           "--http-port", str(port), "--operator-password", generate_password(), "--log-level", "WARNING"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return proc
        except OSError:
            if proc.poll() is not None:
                raise LinkError(f"console exited: {proc.stdout.read() if proc.stdout else ''}") from None
            time.sleep(0.05)
    proc.kill()
    raise LinkError(f"console did not start serving on port {port}")


def measure(endpoint: str, browsers: int = 5, seconds: float = 5.0, publish_hz: float = 500.0) -> dict:
    """Run the benchmark; returns rates (Hz) and latencies (ms). See the module docstring."""
    keys = VehicleKeys(VEHICLE)
    port = free_port()
    console = _start_console(endpoint, port)
    pub_session = open_session(SessionOptions(mode="client", connect=[endpoint], vehicle=VEHICLE))
    stop = threading.Event()
    per_client: list[list[float]] = [[] for _ in range(browsers)]
    counts = [0] * browsers
    published = 0
    try:
        url = f"ws://127.0.0.1:{port}/ws"
        threads = [threading.Thread(target=_client, args=(url, stop, per_client[i], counts, i), daemon=True)
                   for i in range(browsers)]
        for t in threads:
            t.start()
        pub = pub_session.declare_publisher(keys.estimator_state)
        period = 1.0 / publish_hz
        warmup_end = time.monotonic() + 1.0
        end = warmup_end + seconds
        next_t = time.monotonic()
        measuring = False
        seq = 0
        while (now := time.monotonic()) < end:
            if not measuring and now >= warmup_end:
                for lst in per_client:
                    lst.clear()
                counts[:] = [0] * browsers
                published = 0
                measuring = True
            pub.put(pack({"t": time.time(), "seq": seq, "roll_rad": 0.0, "pitch_rad": 0.0, "yaw_rad": 0.0,
                          "x_m": 0.0, "y_m": 0.0, "z_m": 0.0, "position_sigma_m": 0.0}))
            seq += 1
            published += 1
            next_t += period
            time.sleep(max(0.0, next_t - time.monotonic()))
        time.sleep(0.2)  # let the last updates arrive
        stop.set()
        for t in threads:
            t.join(timeout=2)
        pub.undeclare()
    finally:
        stop.set()
        pub_session.close()
        console.terminate()
        try:
            console.wait(timeout=10)
        except subprocess.TimeoutExpired:
            console.kill()
            console.wait()
    rates = [c / seconds for c in counts]
    lat_ms = [1000.0 * v for lst in per_client for v in lst]
    return {
        "browsers": browsers, "seconds": seconds, "publish_hz": round(published / seconds, 1),
        "updates_hz_mean": round(statistics.fmean(rates), 2) if rates else 0.0,
        "updates_hz_min": round(min(rates), 2) if rates else 0.0,
        "latency_p50_ms": round(_percentile(lat_ms, 0.50), 2),
        "latency_p95_ms": round(_percentile(lat_ms, 0.95), 2),
        "latency_p99_ms": round(_percentile(lat_ms, 0.99), 2),
        "latency_max_ms": round(max(lat_ms), 2) if lat_ms else float("nan"),
        "samples": len(lat_ms),
        "console_exit_code": console.returncode,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rovnav_lab.console_bench", description=__doc__)
    parser.add_argument("--connect", help="router endpoint (default: start a private router)")
    parser.add_argument("--browsers", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--publish-hz", type=float, default=500.0)
    args = parser.parse_args(argv)
    router = None
    endpoint = args.connect
    if endpoint is None:
        endpoint = f"tcp/127.0.0.1:{free_port()}"
        router = open_session(SessionOptions(mode="router", connect=[], listen=[endpoint]))
    try:
        print(json.dumps(measure(endpoint, args.browsers, args.seconds, args.publish_hz), indent=2))
    finally:
        if router is not None:
            router.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
