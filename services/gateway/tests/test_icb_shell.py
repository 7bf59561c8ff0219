"""The RS-232 side against a small fake ICB on a loopback TCP socket (pyserial socket://)."""

from __future__ import annotations

import time

import msgpack
import pytest

from rovnav import rpc
from rovnav.keys import VehicleKeys
from rovnav.messages import IcbStatus, ThrustersWritten, decode
from rovnav.protocol import rovcom
from rovnav.service import ServiceShell
from rovnav.session import SessionOptions

from rovnav_gateway.gateway import SERVICE, Gateway
from rovnav_gateway.testing import FakeIcb, wait_for

KEYS = VehicleKeys()


@pytest.fixture
def icb():
    fake = FakeIcb()
    yield fake
    fake.close()


@pytest.fixture
def rig(zenoh_router, session_factory, icb):
    shell = ServiceShell(SERVICE, SessionOptions(connect=[zenoh_router]))
    gw = Gateway(shell, None, icb.url, serial_retry_s=0.05)
    client = session_factory()
    written: list[ThrustersWritten] = []
    status: list[IcbStatus] = []

    def collector(out, cls):
        return lambda s: out.append(decode(cls, s.payload.to_bytes()))

    subs = [client.declare_subscriber(KEYS.gateway_thrusters, collector(written, ThrustersWritten)),
            client.declare_subscriber(KEYS.icb, collector(status, IcbStatus))]
    pub = client.declare_publisher(KEYS.pilot_thrusters)
    time.sleep(0.3)
    gw.start()
    state = {"gw": gw, "shell": shell, "client": client, "pub": pub, "written": written,
             "status": status, "subs": subs, "stopped": False}
    yield state
    if not state["stopped"]:
        gw.stop()
    shell.close()


def put_demand(pub, **kw):
    d = dict(t=0.0, seq=0, port=0.0, starboard=0.0, vertical=0.0, lights=0.0, mode="auto", armed=True)
    d.update(kw)
    if d["armed"] is None:
        del d["armed"]  # a sample from before arming existed: not armed
    pub.put(msgpack.packb(d))


def test_neutral_first_then_demand_then_stale_neutral_then_shutdown(rig, icb):
    gw, pub = rig["gw"], rig["pub"]
    assert wait_for(lambda: len(icb.commands) > 5)
    assert icb.commands[0][1] == rovcom.NEUTRAL
    t_end = time.monotonic() + 0.6
    while time.monotonic() < t_end:  # the pilot at 20/s
        put_demand(pub, port=0.5, starboard=-0.5, vertical=1.0, lights=0.25)
        last_put_s = time.monotonic()
        time.sleep(0.05)
    # on the wire in direction-bit terms: the Pro 3's port thruster is reversed
    wanted = rovcom.decode_command(rovcom.encode_command(
        rovcom.Command(port=-0.5, starboard=-0.5, vertical=1.0, lights=0.25)))
    assert any(c == wanted for _, c in icb.commands)
    assert wait_for(lambda: icb.commands[-1][1] == rovcom.NEUTRAL, timeout_s=10.0)
    last_wanted_s = max(t for t, c in icb.commands if c == wanted)
    first_neutral_s = next(t for t, c in icb.commands if t > last_wanted_s and c == rovcom.NEUTRAL)
    # neutral 0.5 s after the last demand arrived: no sooner than 0.5 s after it was sent (how
    # soon after is ThrustLink's clock-driven logic, tested in test_thrust_link)
    assert first_neutral_s - last_put_s > 0.45
    assert wait_for(lambda: rig["written"][-1].reason == "stale")
    reasons = [w.reason for w in rig["written"]]
    assert reasons[0] == "startup" and "demand" in reasons
    w = next(w for w in rig["written"] if w.reason == "demand")
    assert (w.port, w.starboard, w.vertical, w.lights) == pytest.approx((0.5, -0.5, 1.0, 0.25), abs=0.005)
    assert len(w.raw) == 8 and 0.0 <= w.demand_age_s < 0.5  # written as "demand": not stale
    s = rig["status"][-1]
    assert s.link_ok and s.heading_deg == pytest.approx(90) and s.depth_raw == 1000
    assert s.exchange_rate_hz > 0  # exchanges per second: a figure of `make bench`
    # stop: last command on the wire is neutral, reported as shutdown
    put_demand(pub, port=1.0)
    assert wait_for(lambda: icb.commands[-1][1].port == -1.0)  # forward force: port bit 0
    gw.stop()
    rig["stopped"] = True
    assert icb.commands[-1][1] == rovcom.NEUTRAL
    assert wait_for(lambda: rig["written"][-1].reason == "shutdown")


def test_bad_demands_are_refused(rig, icb):
    gw, pub = rig["gw"], rig["pub"]
    put_demand(pub, port=0.3)
    # forward force on the reversed port thruster is a negative direction-bit input
    assert wait_for(lambda: icb.commands and icb.commands[-1][1].port == pytest.approx(-0.3, abs=0.005))
    put_demand(pub, port=float("nan"))
    put_demand(pub, port=2.0)
    pub.put(b"\xc1garbage")
    put_demand(pub, port=0.3)
    assert wait_for(lambda: gw.thrust.demands_refused == 2)
    assert all(c.port in (0.0, pytest.approx(-0.3, abs=0.005)) for _, c in icb.commands)
    c = rpc.call(rig["client"], KEYS.rpc(SERVICE, "status"))["icb"]
    assert c["demands_refused"] == 2 and c["connected"] and c["exchanges"] > 0
    assert sum(rig["shell"].dropped.values()) == 1


def test_garbage_is_survived(rig, icb):
    gw = rig["gw"]
    assert wait_for(lambda: gw.icb.core.exchanges > 3)
    before = gw.icb.core.exchanges
    icb.garbage = b"\x00\xff\x40\x31\x99garbage"
    assert wait_for(lambda: gw.icb.core.framer.bytes_discarded > 0)
    assert wait_for(lambda: gw.icb.core.exchanges > before + 10)
    assert gw.icb.core.link_ok(time.monotonic())
    assert wait_for(lambda: rig["status"][-1].bytes_discarded >= 12)


def test_reconnects_when_the_port_goes_away(rig, icb):
    gw = rig["gw"]
    assert wait_for(lambda: icb.connections == 1 and gw.icb.core.exchanges > 3)
    icb.hang_up.set()
    assert wait_for(lambda: icb.connections == 2)
    n = len(icb.commands)
    assert wait_for(lambda: len(icb.commands) > n + 5)
    assert gw.icb.opens == 2 and gw.icb.failures >= 1


def test_disarmed_vehicle_writes_neutral_even_when_a_thrusters_sample_asks_for_thrust(rig, icb):
    """A ``pilot/thrusters`` sample at full thrust without ``armed`` (a disarmed pilot, or
    anyone else on the network) never reaches the wire; an armed one does."""
    pub = rig["pub"]
    assert wait_for(lambda: len(icb.commands) > 5)
    for armed in (False, None):
        t_end = time.monotonic() + 0.4
        while time.monotonic() < t_end:
            put_demand(pub, port=1.0, starboard=1.0, vertical=1.0, armed=armed)
            time.sleep(0.05)
    assert wait_for(lambda: any(w.reason == "disarmed" for w in rig["written"]))
    assert all(c.port == 0.0 and c.starboard == 0.0 and c.vertical == 0.0 for _, c in icb.commands)
    put_demand(pub, port=1.0, armed=True)
    assert wait_for(lambda: icb.commands[-1][1].port == -1.0)  # armed: on the wire
