"""The bridge's shell: Zenoh subscriptions and pilot RPCs around :class:`Bridge`, and the loop
that moves MAVLink between the links and the core."""

from __future__ import annotations

import logging
import threading
import time
from typing import Callable

from rovnav import rpc
from rovnav.messages import EstimatorState, OperatorHeartbeat, PilotStatus
from rovnav.service import ServiceShell

from rovnav_mavlink.bridge import Bridge
from rovnav_mavlink.config import MavlinkConfig
from rovnav_mavlink.link import Link

log = logging.getLogger("rovnav.mavlink")

POLL_S = 0.01  # link poll period: MANUAL_CONTROL comes at up to 50/s
RECONNECT_S = 2.0


class MavlinkService:
    def __init__(self, shell: ServiceShell, cfg: MavlinkConfig, links: list[Link],
                 clock: Callable[[], float] = time.monotonic):
        self.shell, self.cfg, self.links, self.clock = shell, cfg, links, clock
        self._lock = threading.Lock()  # the core: Zenoh callback threads and the link loop
        self.bridge = Bridge(cfg, self._call_pilot, clock())
        shell.subscribe(shell.keys.estimator_state, EstimatorState, self._on_state)
        shell.subscribe(shell.keys.pilot_status, PilotStatus, self._on_status)
        shell.rpc("status", self.handle_status)
        self._operator = shell.publisher(shell.keys.operator_heartbeat)
        self._reconnect_t = 0.0

    def _call_pilot(self, name: str, request: dict | None) -> dict:
        return rpc.call(self.shell.session, self.shell.keys.rpc("pilot", name), request,
                        timeout_s=self.cfg.rpc_timeout_s)

    def _on_state(self, state: EstimatorState, _key: str) -> None:
        with self._lock:
            self.bridge.on_state(state, self.clock())

    def _on_status(self, status: PilotStatus, _key: str) -> None:
        with self._lock:
            self.bridge.on_status(status, self.clock())

    def handle_status(self, _request: dict | None) -> dict:
        """``status`` RPC: links and counters."""
        with self._lock:
            b = self.bridge
            return {"links": [{"url": link.url, "open": link.conn is not None,
                               "bad_data": link.bad_data, "send_errors": link.send_errors}
                              for link in self.links],
                    "uploads_accepted": b.mission.uploads_accepted,
                    "uploads_refused": b.mission.uploads_refused,
                    "manual_forwarded": b.commands.manual_forwarded,
                    "manual_ignored": b.commands.manual_ignored,
                    "failsafes": b.failsafes, "owned_mode": b.owned_mode or "",
                    "ignored": b.ignored, "dropped_samples": dict(self.shell.dropped),
                    "statustext_dropped": b.statustext_dropped}

    def step(self) -> None:
        now = self.clock()
        if now >= self._reconnect_t:
            self._reconnect_t = now + RECONNECT_S
            for link in self.links:
                link.open()
        for link in self.links:
            for msg in link.receive():
                with self._lock:
                    try:
                        replies = self.bridge.on_message(msg, link.url, self.clock())
                    except Exception:  # noqa: BLE001 - one bad message must not stop the bridge
                        log.exception("handling %s failed", msg.get_type())
                        replies = []
                for reply in replies:
                    link.send(reply)
        with self._lock:
            sends = self.bridge.tick(self.clock())
            operator = self.bridge.operator_heartbeat(self.clock())
        if operator is not None:
            self._operator.put(OperatorHeartbeat(t=time.time(), seq=0, operator=operator))
        for url, msg in sends:
            for link in self.links:
                if url is None or link.url == url:
                    link.send(msg)

    def run(self) -> None:
        self.shell.announce()
        while not self.shell.stop_event.is_set():
            self.step()
            self.shell.stop_event.wait(POLL_S)
        for link in self.links:
            link.close()
