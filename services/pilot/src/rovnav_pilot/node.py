"""The pilot's thin shell: Zenoh subscriptions, RPCs and the control loop around a Pilot.

The cadence, the status decimation and the neutral-on-stop are :class:`PilotTicker`'s (shared
with the lab's lockstep runs); this shell only reads the clocks, holds the lock and publishes.
For the pre-arm checks it also takes the operators' heartbeats and polls the gateway's ``status``
RPC once a second (ICB link, CAN counters) in a thread of its own.
The core is driven with a monotonic receipt clock (staleness must not depend on wall-clock jumps
or on the estimator's clock); published samples carry wall time in ``t`` as docs/api.md says.
"""

from __future__ import annotations

import threading
import time
from typing import Callable

from rovnav import rpc
from rovnav.errors import LinkError
from rovnav.messages import EstimatorState, OperatorHeartbeat
from rovnav.service import ServiceShell
from rovnav_pilot.control import Gains
from rovnav_pilot.arming import GatewayReading
from rovnav_pilot.pilot import Pilot
from rovnav_pilot.rpcs import PilotRpcs
from rovnav_pilot.ticker import CONTROL_RATE_HZ, STATUS_RATE_HZ, PilotTicker, Tick

__all__ = ["CONTROL_RATE_HZ", "STATUS_RATE_HZ", "PilotNode"]

GATEWAY_POLL_S = 1.0


class PilotNode:
    """Wires one Pilot to a ServiceShell: ``estimator/state`` in, ``pilot/thrusters`` (20 Hz)
    and ``pilot/status`` (5 Hz) out, the pilot RPCs served."""

    def __init__(self, shell: ServiceShell, pilot: Pilot, *, rate_hz: float = CONTROL_RATE_HZ,
                 status_rate_hz: float = STATUS_RATE_HZ, clock: Callable[[], float] = time.monotonic,
                 wall: Callable[[], float] = time.time):
        self.shell, self.pilot = shell, pilot
        self.ticker = PilotTicker(pilot, rate_hz, status_rate_hz)
        self.clock, self.wall = clock, wall
        self.lock = threading.Lock()
        self._thrusters = shell.publisher(shell.keys.pilot_thrusters)
        self._status = shell.publisher(shell.keys.pilot_status)
        shell.subscribe(shell.keys.estimator_state, EstimatorState, self._on_state)
        shell.subscribe(shell.keys.operator_heartbeat, OperatorHeartbeat, self._on_heartbeat)
        self._poller = threading.Thread(target=self._poll_gateway, name="pilot-gateway-poll",
                                        daemon=True)
        for name, handler in PilotRpcs(pilot, self.lock, clock).handlers().items():
            shell.rpc(name, handler, config=Gains if name == "gains" else None)

    @property
    def steps(self) -> int:
        return self.ticker.steps

    def _on_state(self, state: EstimatorState, _key: str) -> None:
        with self.lock:
            accepted = self.pilot.on_state(state, self.clock())
        if not accepted:
            self.shell.dropped[self.shell.keys.estimator_state] += 1

    def _on_heartbeat(self, beat: OperatorHeartbeat, _key: str) -> None:
        with self.lock:
            self.pilot.arming.on_heartbeat(str(beat.operator)[:100], self.clock())

    def _poll_gateway(self) -> None:
        key = self.shell.keys.rpc("gateway", "status")
        while not self.shell.stop_event.is_set():
            try:
                reply = rpc.call(self.shell.session, key, timeout_s=GATEWAY_POLL_S)
            except LinkError:
                reply = None  # no gateway: its last reading ages out of the pre-arm checks
            if reply is not None and reply.get("ok"):
                with self.lock:
                    self.pilot.arming.on_gateway(GatewayReading.from_status(reply, self.clock()))
            self.shell.stop_event.wait(GATEWAY_POLL_S)

    def tick(self) -> None:
        """One control step: publish the demand, and the status when the ticker says so."""
        with self.lock:
            out = self.ticker.tick(self.clock())
        self._publish(out)

    def _publish(self, out: Tick) -> None:
        out.demand.t = out.status.t = self.wall()
        self._thrusters.put(out.demand)
        if out.publish_status:
            self._status.put(out.status)

    def run(self) -> None:
        """Tick on the ticker's grid until the shell's stop event; leave the thrusters neutral."""
        with self.lock:
            self.ticker.start(self.clock())
        self._poller.start()
        while not self.shell.stop_event.is_set():
            self.tick()
            with self.lock:
                delay_s = self.ticker.delay_s(self.clock())
            self.shell.stop_event.wait(max(0.0, delay_s))
        with self.lock:
            out = self.ticker.stop(self.clock())
        self._publish(out)
