"""Wires the cores and links of the gateway into a :class:`ServiceShell` (no argument parsing).

``Gateway(shell, ...)`` declares the publishers, the demand subscription and the RPCs, then
``start()`` opens the CAN bus and the serial port in their own threads; ``stop()`` writes a
last neutral to the ICB and closes everything but the shell itself.
"""

from __future__ import annotations

import threading
import time
from typing import Callable

import can

from rovnav.errors import LinkError
from rovnav.messages import NavModuleAck, ThrusterDemand
from rovnav.service import ServiceShell
from rovnav.vehicle import Vehicle

from rovnav_gateway import urlhandler
from rovnav_gateway.can_link import AckWaiter, CanLink
from rovnav_gateway.gateway_rpc import ACK_TIMEOUT_S, GatewayRpc
from rovnav_gateway.icb_link import IcbLink
from rovnav_gateway.navmodule_core import NavModuleDecoder
from rovnav_gateway.slcan_bus import open_bus
from rovnav_gateway.thrust_link import STALE_AFTER_S, ThrustLink
from rovnav_gateway.thrust_map import ThrustMap

SERVICE = "gateway"


class Gateway:
    """The running gateway. ``bus_kwargs`` None disables CAN, ``serial_url`` None the ICB."""

    def __init__(self, shell: ServiceShell, bus_kwargs: dict | None, serial_url: str | None, *,
                 stale_after_s: float = STALE_AFTER_S, ack_timeout_s: float = ACK_TIMEOUT_S,
                 can_retry_s: float = 1.0, serial_retry_s: float = 1.0,
                 bus_factory: Callable[..., can.BusABC] = open_bus, vehicle: Vehicle | None = None):
        """``vehicle`` (``rovnav.vehicle``) maps force demands to the wire; default: the
        default vehicle file."""
        self.shell = shell
        keys = shell.keys
        urlhandler.install()  # socket:// devices (SLCAN and ICB over TCP) read in bursts
        self.decoder = NavModuleDecoder()
        self.waiter = AckWaiter()
        self.thrust = ThrustLink(stale_after_s, None if vehicle is None else ThrustMap(vehicle))
        self._thrust_lock = threading.Lock()
        # Zenoh's default DROP, not BLOCK: a BLOCK message that a router forwards to a slow
        # subscriber (a console over a lossy link) stalls the router for every other link,
        # the operator's heartbeats and the pilot's demands included
        self._pub_sample = shell.publisher(keys.navmodule, stamp_publish_time=True)
        self._pub_ack = shell.publisher(keys.navmodule_ack)
        self._pub_icb = shell.publisher(keys.icb)
        self._pub_written = shell.publisher(keys.gateway_thrusters)
        self.can = None if bus_kwargs is None else CanLink(
            bus_kwargs, self.decoder, self._pub_sample.put, self._on_ack, retry_s=can_retry_s,
            bus_factory=bus_factory, log=shell.log.getChild("can"))
        self.icb = None if serial_url is None else IcbLink(
            serial_url, self.thrust, self._thrust_lock, self._pub_icb.put, self._pub_written.put,
            retry_s=serial_retry_s, log=shell.log.getChild("icb"))
        self.rpc = GatewayRpc(self.waiter, self._send, self.counters, ack_timeout_s)
        shell.subscribe(keys.pilot_thrusters, ThrusterDemand, self._on_demand)
        shell.rpc("status", self.rpc.status)
        shell.rpc("navmodule", self.rpc.navmodule)  # waits for the MSG_ACK in the shell's pool

    def start(self) -> Gateway:
        if self.can is not None:
            self.can.start()
        if self.icb is not None:
            self.icb.start()
        return self

    def stop(self) -> None:
        if self.icb is not None:
            self.icb.stop()
        if self.can is not None:
            self.can.stop()

    def turning(self, within_s: float) -> bool:
        """The ICB link thread (the one that writes the thrusters) is not hung."""
        return self.icb is None or self.icb.turning(within_s)

    def counters(self) -> dict:
        can_c = self.can.counters() if self.can is not None else {"enabled": False, **self.decoder.counters()}
        icb_c = self.icb.counters() if self.icb is not None else {"enabled": False}
        return {"can": can_c, "icb": icb_c, "dropped_samples": dict(self.shell.dropped)}

    def _on_demand(self, demand: ThrusterDemand, _key: str) -> None:
        now = time.monotonic()
        with self._thrust_lock:
            accepted = self.thrust.on_demand(demand, now)
        if not accepted and self.thrust.demands_refused % 100 == 1:  # first, then every 100th
            self.shell.log.warning("refused thruster demand %s (%d refused so far)",
                                   (demand.port, demand.starboard, demand.vertical, demand.lights),
                                   self.thrust.demands_refused)

    def _on_ack(self, ack: NavModuleAck) -> None:
        self._pub_ack.put(ack)
        self.waiter.deliver(ack)

    def _send(self, frame_id: int, data: bytes) -> None:
        if self.can is None:
            raise LinkError("CAN is disabled (--no-can)")
        self.can.send(frame_id, data)

