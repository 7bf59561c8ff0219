"""Whole loop, as the live system wires it: the pilot's forward demand (force terms) through the
gateway's policy and vehicle mapping, as bytes into the simulated ICB, whose own propeller
physics must carry the vehicle straight ahead. A force-to-bit mapping that disagrees with the
vehicle turns it on the spot instead."""

from __future__ import annotations

import dataclasses
import math

from rovnav.protocol import rovcom
from rovnav.vehicle import load_vehicle
from rovnav_gateway.thrust_link import ThrustLink
from rovnav_gateway.thrust_map import ThrustMap
from rovnav_pilot.arming import Arming
from rovnav_pilot.pilot import Pilot
from rovnav_sim.config import SimConfig
from rovnav_sim.world import World


def fly_manual(surge: float, yaw: float, seconds: float, thrust_map: ThrustMap | None = None) -> dict:
    world = World(SimConfig(tether_enabled=False, seed=3))
    # MANUAL needs no estimator; armed with no pre-arm checks (ArduSub's ARMING_CHECK = 0)
    pilot, link = Pilot(arming=Arming(0.0, checks=())), ThrustLink(thrust_map=thrust_map)
    pilot.arm(0.0, "test")
    pilot.set_mode("manual", 0.0)
    next_pilot = next_exchange = 0.0
    while world.t < seconds:
        t = world.t
        if t >= next_pilot:  # the pilot's 20 Hz loop, with the joystick held
            pilot.manual_input(surge, yaw, 0.0, t)
            demand, _ = pilot.step(t)
            link.on_demand(demand, t)
            next_pilot += 0.05
        if t >= next_exchange:  # one RS-232 exchange every 15.6 ms
            world.icb_exchange(rovcom.encode_command(link.decide(t).command))
            next_exchange += rovcom.EXCHANGE_S
        world.step(0.005)
    return world.truth()


def test_a_forward_demand_goes_forward():
    truth = fly_manual(surge=0.5, yaw=0.0, seconds=8.0)
    assert truth["x_m"] > 3.0 and truth["u_m_s"] > 0.4
    assert abs(truth["yaw_rad"]) < math.radians(1.0) and abs(truth["y_m"]) < 0.1


def test_a_clockwise_demand_turns_clockwise():
    truth = fly_manual(surge=0.0, yaw=0.4, seconds=3.0)
    assert truth["yaw_rad"] > math.radians(30) and truth["r_rad_s"] > 0


def test_a_vehicle_file_that_takes_appendix_a_labels_at_their_word_spins_the_vehicle():
    # D4 = 1 "port forward" read as a force direction: the mapping rovnav once had. The
    # simulator's propellers do not share it, so the mismatch is visible, as on the vehicle.
    v = load_vehicle()
    wrong_port = dataclasses.replace(v.thrusters["port"], reversed=False)
    wrong = ThrustMap(dataclasses.replace(v, thrusters={**v.thrusters, "port": wrong_port}))
    truth = fly_manual(surge=0.5, yaw=0.0, seconds=4.0, thrust_map=wrong)
    assert abs(truth["yaw_rad"]) > math.radians(45)  # turned on the spot
    assert math.hypot(truth["x_m"], truth["y_m"]) < 1.0
