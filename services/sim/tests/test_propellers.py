"""The simulated vehicle does what the thesis says the real one does with raw bytes.

Bytes are written by hand from Appendix A (index 2 port current, 3 starboard, 4 vertical; index
7 bits D4 port, D5 starboard, D6 vertical), in the thesis's control-input terms (5.5): a
positive input is a direction bit of 1. "u_starboard = Kpx, u_port = -Kpx" must fly straight
ahead; "two identical control inputs ... the vehicle will change its yaw".
"""

from __future__ import annotations

import math

import pytest

from rovnav.errors import ProtocolError

from rovnav_sim import propellers
from rovnav_sim.config import SimConfig
from rovnav_sim.world import World

D4, D5, D6 = 0x10, 0x20, 0x40


def command(port: int, starboard: int, vertical: int = 0, bits: int = 0) -> bytes:
    return bytes([0x23, 0x31, port, starboard, vertical, 0, 0, bits])


def fly(raw: bytes, seconds: float = 6.0) -> dict:
    w = World(SimConfig(tether_enabled=False, seed=1))
    assert w.icb_exchange(raw) is not None  # within the 5 s window: computer control
    w.step(seconds)
    return w.truth()


def test_the_thesis_surge_term_flies_straight_ahead():
    kpx = 110  # half of 220
    truth = fly(command(kpx, kpx, bits=D5))  # u_starboard = +Kpx (D5 = 1), u_port = -Kpx (D4 = 0)
    assert truth["x_m"] > 2.0 and truth["u_m_s"] > 0.4  # about 0.6 m/s at half thrust
    assert abs(truth["yaw_rad"]) < math.radians(0.5) and abs(truth["y_m"]) < 0.05
    assert truth["thrusters"]["port"] == pytest.approx(0.5) == truth["thrusters"]["starboard"]
    assert truth["thrust_n"]["port"] == pytest.approx(truth["thrust_n"]["starboard"])
    assert truth["thrust_n"]["port"] > 1.0
    assert truth["icb_currents"] == [kpx, kpx, 0] and truth["icb_direction_bits"] == [False, True, False]


def test_identical_inputs_change_the_yaw():
    positive = fly(command(88, 88, bits=D4 | D5), seconds=3.0)  # both +K
    negative = fly(command(88, 88, bits=0), seconds=3.0)  # both -K
    # +K: port backward, starboard forward, so counter-clockwise seen from above (yaw down)
    assert positive["yaw_rad"] < -math.radians(30) and positive["r_rad_s"] < 0
    assert negative["yaw_rad"] > math.radians(30) and negative["r_rad_s"] > 0
    for truth in (positive, negative):  # turning on the spot: little way made
        assert math.hypot(truth["x_m"], truth["y_m"]) < 0.5


def test_vertical_d6_pushes_down():
    truth = fly(command(0, 0, 110, bits=D6), seconds=3.0)
    assert truth["z_m"] > 0.2 and truth["thrusters"]["vertical"] == pytest.approx(0.5)
    assert fly(command(0, 0, 110, bits=0), seconds=3.0)["z_m"] == 0.0  # up, at the surface


def test_the_device_reads_the_bytes_itself():
    p = propellers.from_command_bytes(command(220, 0, 0, D4))
    assert p.port == -1.0 and p.direction_bits == (True, False, False)
    for bad in (command(221, 0), command(0, 0)[:7], b"\x23\x30" + command(0, 0)[2:],
                bytes([0x23, 0x31, 0, 0, 0, 201, 0, 0])):
        with pytest.raises(ProtocolError):
            propellers.from_command_bytes(bad)
