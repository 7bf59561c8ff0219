"""Fixtures shared by the simulator's tests."""

import threading

import pytest

from rovnav_sim.config import SimConfig
from rovnav_sim.live import LiveSim


@pytest.fixture
def live():
    """A :class:`LiveSim` (tether off) on free loopback ports, ticked every ~2 ms in a thread."""
    sim = LiveSim(SimConfig(tether_enabled=False), "127.0.0.1", 0, 0)
    stop = threading.Event()
    sim.start()

    def loop():
        while not stop.is_set():
            sim.tick()
            stop.wait(0.002)

    th = threading.Thread(target=loop, daemon=True)
    th.start()
    yield sim
    stop.set()
    th.join(2.0)
    sim.stop()
