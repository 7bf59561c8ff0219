"""Fault injection on the whole chain: sim, sensor gateway and estimator as processes. Garbage
on the CAN bus and on the ICB's RS-232 is counted by the gateway, nothing dies, and the
estimator's state keeps flowing at the module's rate."""

from __future__ import annotations

import threading
import time

import pytest

from rovnav import rpc
from rovnav.keys import VehicleKeys
from rovnav.messages import unpack
from rovnav_lab.procs import ServiceProcess
from rovnav.testing import wait_for
from system import start_sim_and_gateway

pytestmark = pytest.mark.slow

KEYS = VehicleKeys()


class Watch:
    """Latest sample and arrival times per key."""

    def __init__(self, session, keys: list[str]):
        self.lock = threading.Lock()
        self.last: dict[str, dict] = {}
        self.times: dict[str, list[float]] = {k: [] for k in keys}
        self.subs = [session.declare_subscriber(k, self._on(k)) for k in keys]

    def _on(self, key):
        def cb(sample):
            value = unpack(sample.payload.to_bytes())
            with self.lock:
                self.last[key] = value
                self.times[key].append(time.monotonic())
        return cb

    def get(self, key: str, field: str, default=None):
        with self.lock:
            return self.last.get(key, {}).get(field, default)

    def rate_hz(self, key: str, window_s: float) -> float:
        now = time.monotonic()
        with self.lock:
            n = sum(1 for t in self.times[key] if t > now - window_s)
        return n / window_s


@pytest.fixture
def chain(zenoh_router, tmp_path):
    _, (sim, gateway) = start_sim_and_gateway(zenoh_router, tmp_path, wait_icb=True)
    procs = {"sim": sim, "gateway": gateway}
    try:
        procs["estimator"] = ServiceProcess("rovnav_estimator", ["--connect", zenoh_router],
                                            str(tmp_path / "estimator.log")).start()
        yield procs, tmp_path
    finally:
        for p in reversed(list(procs.values())):
            p.stop()


def logs(tmp_path) -> str:
    return "\n".join(f"--- {p.name}\n{p.read_text()[-3000:]}" for p in sorted(tmp_path.glob("*.log")))


def test_garbage_on_both_links_is_counted_and_survived(chain, session_factory):
    procs, tmp_path = chain
    client = session_factory()
    nav, icb, state = KEYS.navmodule, KEYS.icb, KEYS.estimator_state
    watch = Watch(client, [nav, icb, state])
    assert wait_for(lambda: watch.rate_hz(state, 1.0) > 0, 30), logs(tmp_path)
    assert wait_for(lambda: watch.get(icb, "bad_replies") is not None, 10), logs(tmp_path)
    corrupt0 = watch.get(nav, "frames_corrupt")
    bad0, discarded0 = watch.get(icb, "bad_replies"), watch.get(icb, "bytes_discarded")
    fault = KEYS.rpc("sim", "fault")

    refused = rpc.call(client, fault, {"can_bad_frames": -1})
    assert refused["ok"] is False and "can_bad_frames" in refused["error"]
    refused = rpc.call(client, fault, {"can_garbage_lines": 10001})
    assert refused["ok"] is False

    # malformed module frames first: they reach the gateway's decoder
    reply = rpc.call(client, fault, {"can_bad_frames": 60})
    assert reply["ok"] and reply["injected"]["can_bad_frames"] == 60, reply
    assert reply["receivers"]["can_adapters"] >= 1
    assert wait_for(lambda: watch.get(nav, "frames_corrupt") > corrupt0, 5), logs(tmp_path)

    # then line noise on the SLCAN stream and the RS-232 reply stream
    reply = rpc.call(client, fault, {"can_garbage_lines": 50, "icb_garbage_bytes": 300})
    assert reply["ok"] and reply["injected"] == {
        "can_garbage_lines": 50, "can_bad_frames": 0, "icb_garbage_bytes": 300}, reply
    assert reply["receivers"]["icb"] is True
    assert wait_for(lambda: watch.get(icb, "bad_replies") > bad0
                      and watch.get(icb, "bytes_discarded") > discarded0, 5), logs(tmp_path)

    time.sleep(1.0)  # let a reconnecting link come back
    for name, proc in procs.items():
        assert proc.alive(), f"{name} died\n{logs(tmp_path)}"

    def recovered() -> bool:
        # samples flow again and the estimator keeps up with every one of them (a rate in Hz
        # would measure the machine: its load slows the simulator and the chain alike)
        nav_hz = watch.rate_hz(nav, 2.0)
        return nav_hz > 0 and watch.rate_hz(state, 2.0) >= 0.9 * nav_hz

    assert wait_for(recovered, 30), \
        f"state at {watch.rate_hz(state, 2.0):.0f} Hz, navmodule at {watch.rate_hz(nav, 2.0):.0f} Hz" \
        f"\n{logs(tmp_path)}"
    for name, proc in procs.items():
        assert proc.alive(), f"{name} died\n{logs(tmp_path)}"


def test_every_garbage_can_line_is_counted_by_the_gateway(chain, session_factory):
    procs, tmp_path = chain
    client = session_factory()
    watch = Watch(client, [KEYS.estimator_state])
    assert wait_for(lambda: watch.rate_hz(KEYS.estimator_state, 1.0) > 0, 30), logs(tmp_path)
    status = KEYS.rpc("gateway", "status")
    before = rpc.call(client, status)["can"]
    reply = rpc.call(client, KEYS.rpc("sim", "fault"), {"can_garbage_lines": 2000})
    assert reply["ok"] and reply["receivers"]["can_adapters"] >= 1, reply

    def counted() -> int:
        return rpc.call(client, status)["can"]["frames_garbled"] - before["frames_garbled"]

    assert wait_for(lambda: counted() >= 2000, 10), f"{counted()} of 2000 counted\n{logs(tmp_path)}"
    after = rpc.call(client, status)["can"]
    assert counted() == 2000 and after["opens"] == before["opens"], (before, after)
    assert wait_for(lambda: watch.rate_hz(KEYS.estimator_state, 1.0) > 0, 10), logs(tmp_path)
    for name, proc in procs.items():
        assert proc.alive(), f"{name} died\n{logs(tmp_path)}"
