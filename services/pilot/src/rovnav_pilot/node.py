"""The pilot's thin shell: Zenoh subscriptions, RPCs and the 20 Hz control loop around a Pilot.

The core is driven with a monotonic receipt clock (staleness must not depend on wall-clock jumps
or on the estimator's clock); published samples carry wall time in ``t`` as docs/api.md says.
"""

from __future__ import annotations

import threading
import time
from typing import Callable

from rovnav.messages import EstimatorState
from rovnav.service import ServiceShell
from rovnav_pilot.pilot import Pilot
from rovnav_pilot.rpcs import PilotRpcs

CONTROL_RATE_HZ = 20.0
STATUS_RATE_HZ = 5.0


class PilotNode:
    """Wires one Pilot to a ServiceShell: ``estimator/state`` in, ``pilot/thrusters`` (20 Hz)
    and ``pilot/status`` (5 Hz) out, the five pilot RPCs served."""

    def __init__(self, shell: ServiceShell, pilot: Pilot, *, rate_hz: float = CONTROL_RATE_HZ,
                 status_rate_hz: float = STATUS_RATE_HZ, clock: Callable[[], float] = time.monotonic,
                 wall: Callable[[], float] = time.time):
        self.shell, self.pilot = shell, pilot
        self.period_s = 1.0 / rate_hz
        self.status_every = max(1, round(rate_hz / status_rate_hz))
        self.clock, self.wall = clock, wall
        self.lock = threading.Lock()
        self.steps = 0
        self._thrusters = shell.publisher(shell.keys.pilot_thrusters)
        self._status = shell.publisher(shell.keys.pilot_status)
        shell.subscribe(shell.keys.estimator_state, EstimatorState, self._on_state)
        for name, handler in PilotRpcs(pilot, self.lock, clock).handlers().items():
            shell.rpc(name, handler)

    def _on_state(self, state: EstimatorState, _key: str) -> None:
        with self.lock:
            accepted = self.pilot.on_state(state, self.clock())
        if not accepted:
            self.shell.dropped[self.shell.keys.estimator_state] += 1

    def tick(self) -> None:
        """One control step: publish the demand, and the status every few steps."""
        with self.lock:
            demand, status = self.pilot.step(self.clock())
        demand.t = status.t = self.wall()
        self._thrusters.put(demand)
        if self.steps % self.status_every == 0:
            self._status.put(status)
        self.steps += 1

    def run(self) -> None:
        """Tick at the control rate until the shell's stop event; leave the thrusters neutral."""
        next_s = self.clock()
        while not self.shell.stop_event.is_set():
            self.tick()
            next_s += self.period_s
            delay = next_s - self.clock()
            if delay < -self.period_s:  # fell behind (paused process): do not burst to catch up
                next_s, delay = self.clock(), 0.0
            self.shell.stop_event.wait(max(0.0, delay))
        with self.lock:
            self.pilot.set_mode("idle", self.clock())
        self.tick()
