"""The CAN side through python-can's virtual bus and a real Zenoh router."""

from __future__ import annotations

import itertools
import time
import uuid

import can
import pytest

from rovnav import rpc
from rovnav.errors import LinkError
from rovnav.keys import VehicleKeys
from rovnav.messages import NavModuleAck, NavModuleSample, decode
from rovnav.protocol import navmodule as nm
from rovnav.service import ServiceShell
from rovnav.session import SessionOptions

from rovnav_gateway.gateway import SERVICE, Gateway
from rovnav_gateway.testing import FakeNavModule, wait_for

KEYS = VehicleKeys()


def triplet(seq: int, pressure_adc: int = 200):
    return nm.encode_triplet(nm.RawTriplet(
        seq=seq % 16, accel_counts=[0, 0, 2162], gyro_counts=[10, 0, 0], imu_new_data=True,
        imu_alarm=False, heading_tenths=900, temperature_tenths=200, pressure_adc=pressure_adc,
        compass_fresh=False, compass_valid=True, gyro_range_code=0))


@pytest.fixture
def rig(zenoh_router, session_factory):
    channel = f"gw-{uuid.uuid4().hex}"
    shell = ServiceShell(SERVICE, SessionOptions(connect=[zenoh_router]))
    gw = Gateway(shell, {"interface": "virtual", "channel": channel}, None, ack_timeout_s=0.5).start()
    # the module's frames carry the timestamps we give them, as a hardware adapter's would
    module_bus = can.Bus(interface="virtual", channel=channel, preserve_timestamps=True)
    client = session_factory()
    assert wait_for(lambda: gw.can.connected)
    yield gw, module_bus, client
    gw.stop()
    shell.close()
    module_bus.shutdown()


def collect(session, key, cls):
    got: list = []
    sub = session.declare_subscriber(key, lambda s: got.append(decode(cls, s.payload.to_bytes())))
    time.sleep(0.3)  # let the subscription reach the router
    return got, sub


def send_frames(bus, frames, t=None):
    for fid, data in frames:
        stamp = time.time() if t is None else t
        bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=False, timestamp=stamp))


def test_triplets_become_samples_with_drop_counters(rig):
    gw, bus, client = rig
    got, _sub = collect(client, KEYS.navmodule, NavModuleSample)
    t0 = time.time()
    for seq in range(40):
        if seq == 10:
            continue  # a lost triplet
        frames = triplet(seq)
        if seq == 20:
            frames = frames[:2]  # a lost frame: two orphans
        send_frames(bus, frames, t0 + seq / 200)
    bus.send(can.Message(arbitration_id=nm.NAV_AUX, data=b"\x00\x01", is_extended_id=False,
                         timestamp=t0 + 40 / 200))  # too short
    send_frames(bus, triplet(40), t0 + 40 / 200)
    assert wait_for(lambda: len(got) == 39)
    last = got[-1]
    assert [s.seq for s in got] == list(range(39))  # publisher seq
    assert last.module_seq == 40 % 16 and last.t == pytest.approx(t0 + 40 / 200)
    assert last.accel_body_m_s2[2] == pytest.approx(-9.806, abs=1e-3)
    # pressure in counts and pascals; depth is the estimator's, the gateway publishes none
    assert last.pressure_adc == 200 and last.pressure_pa == pytest.approx(200 * 690.0739, rel=1e-6)
    assert "depth_m" not in last.extra
    assert last.triplets_dropped == 2 and last.frames_orphaned == 2 and last.frames_corrupt == 1
    status = rpc.call(client, KEYS.rpc(SERVICE, "status"))
    assert status["ok"] and status["can"]["completed"] == 39 and status["can"]["connected"]
    assert status["icb"] == {"enabled": False}


def test_gateway_has_no_surface_rpc(rig):
    """Surface pressure belongs to the estimator (its calibrate); the gateway serves no
    ``surface`` and its counters carry no surface pressure."""
    gw, bus, client = rig
    assert rpc.call(client, KEYS.rpc(SERVICE, "status"))["ok"]
    with pytest.raises(LinkError):
        rpc.call(client, KEYS.rpc(SERVICE, "surface"), {"surface_pa": 101000.0}, timeout_s=0.5)
    assert "surface_pa" not in rpc.call(client, KEYS.rpc(SERVICE, "status"))["can"]


def test_navmodule_rpc_waits_for_the_matching_ack(rig):
    gw, bus, client = rig
    module = FakeNavModule(bus)
    acks, _sub = collect(client, KEYS.navmodule_ack, NavModuleAck)
    try:
        # a stale ack with another token must not answer the request
        fid, data = nm.encode_ack(200, nm.MSG_CONFIG_SAMPLING, "accepted", 1)
        bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=False))
        ok = rpc.call(client, KEYS.rpc(SERVICE, "navmodule"), {"command": "config_sampling", "rate_hz": 100})
        assert ok == {"ok": True, "command": "config_sampling", "result": "accepted", "value": 100,
                      "token": ok["token"]}
        refused = rpc.call(client, KEYS.rpc(SERVICE, "navmodule"),
                           {"command": "config_sampling", "rate_hz": 900})
        assert not refused["ok"] and refused["error"]
        assert refused["result"] == "out_of_range"
        reset = rpc.call(client, KEYS.rpc(SERVICE, "navmodule"), {"command": "reset"})
        assert reset["ok"] and reset["result"] == "accepted"
        n_sent = len(module.commands)
        for bad in ({"command": "launch"}, {"command": "config_imu", "gyro_range_deg_s": 1},
                    {"command": "config_sampling", "rate_hz": "fast"}, {}):
            r = rpc.call(client, KEYS.rpc(SERVICE, "navmodule"), bad)
            assert not r["ok"] and r["error"]
        time.sleep(0.1)
        assert len(module.commands) == n_sent == 3  # nothing sent for bad requests
        assert wait_for(lambda: len(acks) >= 4)
        assert {a.command for a in acks} == {"config_sampling", "reset"}
    finally:
        module.close()


def test_navmodule_rpc_times_out_without_an_ack(rig):
    gw, bus, client = rig
    module = FakeNavModule(bus, silent=True)
    try:
        t0 = time.monotonic()
        r = rpc.call(client, KEYS.rpc(SERVICE, "navmodule"), {"command": "reset"})
        assert not r["ok"] and "no MSG_ACK" in r["error"]
        assert time.monotonic() - t0 > 0.45  # the RPC waited out the ACK timeout
        assert len(module.commands) == 1
    finally:
        module.close()


class FlakyBus:
    """A virtual bus whose recv fails once, to stand for an unplugged adapter."""

    def __init__(self, channel, fail_after):
        self.inner = can.Bus(interface="virtual", channel=channel)
        self.channel_info = "flaky"
        self.fail_after = fail_after

    def recv(self, timeout=None):
        msg = self.inner.recv(timeout)
        if msg is not None:
            self.fail_after -= 1
            if self.fail_after == 0:
                raise can.CanOperationError("adapter unplugged")
        return msg

    def send(self, msg, timeout=None):
        self.inner.send(msg, timeout)

    def shutdown(self):
        self.inner.shutdown()


def test_bus_failures_are_retried_forever(zenoh_router):
    channel = f"gw-{uuid.uuid4().hex}"
    attempts = itertools.count()

    def factory(**kw):
        n = next(attempts)
        if n < 2:
            raise can.CanInitializationError("no such adapter")
        return FlakyBus(kw["channel"], fail_after=3 if n == 2 else -1)

    shell = ServiceShell(SERVICE, SessionOptions(connect=[zenoh_router]))
    gw = Gateway(shell, {"interface": "virtual", "channel": channel}, None, can_retry_s=0.02,
                 bus_factory=factory).start()
    bus = can.Bus(interface="virtual", channel=channel)
    try:
        assert wait_for(lambda: gw.can.connected)
        send_frames(bus, triplet(0))  # the third frame "unplugs" the adapter
        assert wait_for(lambda: gw.can.opens == 2)
        assert wait_for(lambda: gw.can.connected)
        send_frames(bus, triplet(1))
        assert wait_for(lambda: gw.decoder.assembler.completed == 1)
        c = gw.counters()["can"]
        assert c["failures"] == 3 and "unplugged" in c["last_error"]
    finally:
        gw.stop()
        shell.close()
        bus.shutdown()


def test_keeps_up_with_905_triplets_per_s(rig):
    gw, bus, client = rig
    got, _sub = collect(client, KEYS.navmodule, NavModuleSample)
    n = 905
    t0 = time.time()
    for seq in range(n):
        send_frames(bus, triplet(seq), t0 + seq / 905)
        if seq % 10 == 9:  # paced like the module, in small bursts
            time.sleep(max(0.0, t0 + seq / 905 - time.time()))
    assert wait_for(lambda: gw.decoder.assembler.completed == n, timeout_s=10)
    assert gw.decoder.assembler.triplets_dropped == 0
    # Zenoh may drop samples under CPU starvation (congestion control), never the decoder
    assert wait_for(lambda: len(got) >= 0.9 * n, timeout_s=5)


def test_python_can_env_config_is_used_when_no_flags(zenoh_router, monkeypatch):
    from rovnav_gateway.can_link import bus_overrides

    channel = f"gw-{uuid.uuid4().hex}"
    monkeypatch.setenv("CAN_INTERFACE", "virtual")
    monkeypatch.setenv("CAN_CHANNEL", channel)
    assert bus_overrides(None, None, None) == {}
    assert bus_overrides("slcan", "socket://127.0.0.1:7600", 250000) == {
        "interface": "slcan", "channel": "socket://127.0.0.1:7600", "bitrate": 250000}
    shell = ServiceShell(SERVICE, SessionOptions(connect=[zenoh_router]))
    gw = Gateway(shell, {}, None).start()
    bus = can.Bus(interface="virtual", channel=channel)
    try:
        assert wait_for(lambda: gw.can.connected)
        send_frames(bus, triplet(0))
        assert wait_for(lambda: gw.decoder.assembler.completed == 1)
    finally:
        gw.stop()
        shell.close()
        bus.shutdown()


class GarblingBus(FlakyBus):
    """A driver that raises ValueError on some lines, as python-can's slcan parser does."""

    def __init__(self, channel, garble_every):
        super().__init__(channel, fail_after=-1)
        self.garble_every, self.calls = garble_every, 0

    def recv(self, timeout=None):
        self.calls += 1
        if self.calls % self.garble_every == 0:
            raise ValueError("invalid literal for int() with base 16: 'zz'")
        return self.inner.recv(timeout)


def test_garbled_lines_are_counted_without_reopening_the_bus(zenoh_router):
    channel = f"gw-{uuid.uuid4().hex}"
    shell = ServiceShell(SERVICE, SessionOptions(connect=[zenoh_router]))
    gw = Gateway(shell, {"interface": "virtual", "channel": channel}, None, can_retry_s=0.02,
                 bus_factory=lambda **kw: GarblingBus(kw["channel"], garble_every=2)).start()
    bus = can.Bus(interface="virtual", channel=channel)
    try:
        assert wait_for(lambda: gw.can.connected)
        for seq in range(5):
            send_frames(bus, triplet(seq))
        assert wait_for(lambda: gw.decoder.assembler.completed == 5)
        c = gw.counters()["can"]
        assert c["opens"] == 1 and c["frames_garbled"] >= 5
        assert c["frames_corrupt"] >= c["frames_garbled"]
    finally:
        gw.stop()
        shell.close()
        bus.shutdown()
