"""ThrustLink: startup, demand, staleness on the receipt clock, refused demands, shutdown."""

from __future__ import annotations

import math

import pytest

from rovnav.messages import ThrusterDemand
from rovnav.protocol import rovcom

from rovnav_gateway.thrust_link import ThrustLink


def demand(port=0.5, starboard=-0.25, vertical=0.1, lights=0.5, t=0.0) -> ThrusterDemand:
    return ThrusterDemand(t=t, seq=0, port=port, starboard=starboard, vertical=vertical, lights=lights,
                          armed=True)


def test_startup_is_neutral_until_the_first_demand():
    link = ThrustLink()
    d = link.decide(10.0)
    assert d.command == rovcom.NEUTRAL and d.reason == "startup" and d.demand_age_s == math.inf


def test_demand_then_stale_after_half_a_second_of_receipt_time():
    link = ThrustLink()
    # the sender's t is far in the future: it must not matter
    assert link.on_demand(demand(t=1e9), now_s=100.0)
    d = link.decide(100.2)
    force = link.thrust_map.to_force(d.command)
    assert d.reason == "demand" and force.port == 0.5 and force.lights == 0.5
    assert d.demand_age_s == pytest.approx(0.2)
    assert link.decide(100.5).reason == "demand"
    d = link.decide(100.51)
    assert d.reason == "stale" and d.command == rovcom.NEUTRAL
    link.on_demand(demand(port=-1.0), now_s=101.0)
    assert link.thrust_map.to_force(link.decide(101.1).command).port == -1.0


@pytest.mark.parametrize("bad", [
    dict(port=math.nan), dict(starboard=math.inf), dict(vertical=-math.inf), dict(port=1.01),
    dict(vertical=-1.5), dict(lights=-0.1), dict(lights=1.2), dict(port=True)])
def test_bad_demands_are_refused_and_keep_the_last_good_one(bad):
    link = ThrustLink()
    link.on_demand(demand(), now_s=0.0)
    assert not link.on_demand(demand(**bad), now_s=0.1)
    assert link.demands_refused == 1 and link.demands_accepted == 1
    d = link.decide(0.2)
    assert d.reason == "demand" and link.thrust_map.to_force(d.command).port == 0.5
    assert d.demand_age_s == pytest.approx(0.2)  # the refused one did not refresh the age
    assert link.decide(0.6).reason == "stale"


def test_refused_first_demand_stays_startup():
    link = ThrustLink()
    assert not link.on_demand(demand(port=math.nan), now_s=0.0)
    assert link.decide(0.1).reason == "startup"


def test_shutdown_wins():
    link = ThrustLink()
    link.on_demand(demand(), now_s=0.0)
    link.shutdown()
    d = link.decide(0.1)
    assert d.reason == "shutdown" and d.command == rovcom.NEUTRAL


def test_bad_stale_time_refused():
    with pytest.raises(ValueError):
        ThrustLink(stale_after_s=0.0)


@pytest.mark.parametrize("armed", [False, None, 1, "yes"])
def test_a_demand_that_is_not_armed_is_written_as_neutral_whatever_it_asks(armed):
    link = ThrustLink()
    forged = ThrusterDemand(t=0.0, seq=0, port=1.0, starboard=1.0, vertical=-1.0, lights=0.5)
    if armed is not None:
        forged.armed = armed
    assert link.on_demand(forged, now_s=10.0)  # fresh, so not "stale": "disarmed"
    d = link.decide(10.1)
    assert d.reason == "disarmed" and d.demand_age_s == pytest.approx(0.1)
    assert (d.command.port, d.command.starboard, d.command.vertical) == (0.0, 0.0, 0.0)
    assert d.command.lights == pytest.approx(0.5, abs=0.01)  # lights are not thrust
    assert link.on_demand(demand(port=1.0), now_s=10.2)  # the pilot, armed
    assert link.decide(10.3).reason == "demand" and link.decide(10.3).command.port != 0.0
    assert link.on_demand(forged, now_s=10.4)  # disarm again: neutral at once
    assert link.decide(10.4).command.port == 0.0
