"""Force -> bytes through the vehicle file, checked against the thesis's words, not our codec.

Appendix A: byte 3 (index 2) is the port current, byte 4 (index 3) the starboard current, byte 8
(index 7) carries the directions, D4 port and D5 starboard. Thesis 5.5: "a positive control
input will make the thrusters turn in the same direction. If two identical control inputs are
fed to the port and starboard actuators the vehicle will change its yaw"; surge is
"u_starboard = Kpx, u_port = -Kpx", a positive input being a direction bit of 1. So forward
force must go out as D5 = 1, D4 = 0 with equal currents, and a pure turn as equal bits.
"""

from __future__ import annotations

import dataclasses

import pytest

from rovnav.messages import ThrusterDemand
from rovnav.protocol import rovcom
from rovnav.vehicle import load_vehicle

from rovnav_gateway.thrust_link import ThrustLink
from rovnav_gateway.thrust_map import ThrustMap

D4, D5, D6 = 1 << 4, 1 << 5, 1 << 6  # Appendix A, byte 8


def bytes_for(port: float, starboard: float, vertical: float = 0.0) -> bytes:
    """What the gateway's policy puts on the wire for a force demand (as ``IcbLink`` does)."""
    link = ThrustLink()
    link.on_demand(ThrusterDemand(t=0.0, seq=0, port=port, starboard=starboard,
                                  vertical=vertical, armed=True), now_s=0.0)
    return rovcom.encode_command(link.decide(0.1).command)


def test_forward_demand_is_the_thesis_surge_term_on_the_wire():
    raw = bytes_for(0.5, 0.5)
    assert raw[:2] == b"\x23\x31"
    assert raw[2] == raw[3] == 110  # equal currents, half of 220
    assert raw[7] & D5, "starboard: forward force is a positive input (D5 = 1)"
    assert not raw[7] & D4, "port: forward force is a negative input (D4 = 0)"
    assert raw.hex(" ") == "23 31 6e 6e 00 00 00 20"


def test_backward_demand_flips_both_bits():
    raw = bytes_for(-0.5, -0.5)
    assert raw[2] == raw[3] == 110 and raw[7] & D4 and not raw[7] & D5


def test_a_pure_turn_is_two_identical_inputs():
    # turn clockwise (port forward, starboard backward): both inputs negative, as in eq. 5.8/5.9
    raw = bytes_for(0.4, -0.4)
    assert raw[2] == raw[3] == 88 and not raw[7] & (D4 | D5)
    raw = bytes_for(-0.4, 0.4)
    assert raw[2] == raw[3] == 88 and raw[7] & D4 and raw[7] & D5


def test_vertical_down_is_d6_as_labelled():
    raw = bytes_for(0.0, 0.0, vertical=0.25)
    assert raw[4] == 55 and raw[7] == D6
    assert bytes_for(0.0, 0.0, vertical=-0.25)[7] == 0


def test_force_round_trips_through_the_wire():
    m = ThrustMap(load_vehicle())
    for demand in [(0.5, 0.5, 0.1, 0.2), (-1.0, 1.0, -1.0, 1.0), (0.0, 0.0, 0.0, 0.0)]:
        back = m.force_from_bytes(m.encode(*demand))
        assert (back.port, back.starboard, back.vertical, back.lights) == pytest.approx(demand, abs=0.005)


def test_max_magnitude_and_slots_come_from_the_vehicle_file():
    v = load_vehicle()
    # a vehicle with its port thruster limited and plugged into the vertical's slot
    port = dataclasses.replace(v.thrusters["port"], slot=4, direction_bit=6, max_magnitude=110)
    vert = dataclasses.replace(v.thrusters["vertical"], slot=2, direction_bit=4)
    m = ThrustMap(dataclasses.replace(v, thrusters={**v.thrusters, "port": port, "vertical": vert}))
    raw = m.encode(1.0, 0.0, 0.5)
    assert raw[4] == 110 and not raw[7] & D6  # port, full forward, reversed: bit 0
    assert raw[2] == 110 and raw[7] & D4  # the vertical, half down, in the port's old slot
    assert m.force_from_bytes(raw).port == pytest.approx(1.0)
