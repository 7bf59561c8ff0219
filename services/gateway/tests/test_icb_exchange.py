"""IcbExchange: thrust policy + one-in-flight exchange + neutral first after every open."""

from __future__ import annotations

import pytest

from rovnav.messages import ThrusterDemand
from rovnav.protocol import rovcom
from rovnav.vehicle import load_vehicle

from rovnav_gateway.icb_exchange import NEUTRAL_BYTES, IcbExchange
from rovnav_gateway.thrust_link import ThrustLink
from rovnav_gateway.thrust_map import ThrustMap

REPLY = rovcom.encode_reply(rovcom.Reply(orientation_raw=0, depth_raw=1000))


def demand(port: float) -> ThrusterDemand:
    return ThrusterDemand(t=0.0, seq=0, port=port, starboard=0.0, vertical=0.0, lights=0.0, armed=True)


def wire(port: float) -> bytes:
    """The bytes for a port force demand, through the vehicle file (the port bit is reversed)."""
    return ThrustMap(load_vehicle()).encode(port, 0.0, 0.0)


def test_neutral_first_after_each_open_then_the_latest_demand():
    link = ThrustLink()
    ex = IcbExchange(link)
    link.on_demand(demand(0.5), 0.0)
    first = ex.step(0.0, b"")
    assert first.write == NEUTRAL_BYTES and first.decision.reason == "startup"
    assert ex.step(0.01, b"").write is None  # one in flight
    link.on_demand(demand(0.3), 0.012)
    link.on_demand(demand(-0.7), 0.014)
    second = ex.step(0.016, REPLY)
    assert second.write == wire(-0.7) and second.decision.reason == "demand"
    assert ex.last_written == (second.decision, wire(-0.7))
    # the port is reopened: neutral again before any demand
    ex.opened()
    again = ex.step(0.1, b"")
    assert again.write == NEUTRAL_BYTES and again.decision.reason == "startup"
    assert ex.step(0.116, REPLY).write == wire(-0.7)


def test_stale_demand_goes_out_as_neutral():
    link = ThrustLink(stale_after_s=0.5)
    ex = IcbExchange(link)
    link.on_demand(demand(0.5), 0.0)
    ex.step(0.0, b"")
    assert ex.step(0.016, REPLY).write == wire(0.5)
    out = ex.step(0.6, REPLY)
    assert out.write == NEUTRAL_BYTES and out.decision.reason == "stale"


def test_timeout_asks_for_a_clean_port_and_dates_the_acknowledged_demand():
    link = ThrustLink()
    ex = IcbExchange(link)
    ex.step(0.0, b"")
    ex.step(0.016, REPLY)  # neutral acknowledged; now a demand 0.2 s old is written
    link.on_demand(demand(0.4), 0.0)
    out = ex.step(0.2, REPLY)
    assert out.write == wire(0.4) and not out.discard_pending
    link.on_demand(demand(0.6), 0.21)
    resend = ex.step(0.26, b"")  # no reply within 50 ms
    assert resend.write == wire(0.6) and resend.discard_pending
    ex.step(0.27, REPLY)
    assert ex.core.command_age_s == pytest.approx(0.27 - 0.21)


def test_shutdown_is_neutral_and_reported_so():
    link = ThrustLink()
    ex = IcbExchange(link)
    link.on_demand(demand(1.0), 0.0)
    ex.step(0.0, b"")
    assert ex.shutdown_command(0.01) == NEUTRAL_BYTES
    assert ex.last_written[0].reason == "shutdown"
    ex.shutdown_reply(0.03, REPLY)
    assert ex.core.exchanges == 1
