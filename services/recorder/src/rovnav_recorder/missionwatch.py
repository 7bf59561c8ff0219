"""The pilot's mission into the recording: when ``pilot/status`` names a new mission (name or
waypoint count changed), ask the pilot's ``mission`` RPC for it (an empty request reads) and
record it as a Foxglove SceneUpdate. The query runs on its own thread, never on Zenoh's; one at
a time per vehicle, and after a failure (no pilot, or an access control that lets this identity
query only read-only RPCs) not again for ``retry_s``."""

from __future__ import annotations

import logging
import threading
import time
from typing import Callable, Protocol

import zenoh

from rovnav.errors import LinkError, MessageError
from rovnav.messages import unpack
from rovnav.rpc import call

log = logging.getLogger("rovnav.recorder")
STATUS_SUFFIX = "pilot/status"


def mission_identity(payload: bytes) -> tuple[str, int] | None:
    """(mission_name, waypoints_total) of a pilot/status payload, None if it has none."""
    try:
        value = unpack(payload)
    except MessageError:
        return None
    if not isinstance(value, dict):
        return None
    name, total = value.get("mission_name"), value.get("waypoints_total")
    if not isinstance(name, str) or type(total) is not int:
        return None
    return name, total


class MissionSink(Protocol):
    def add_mission(self, vehicle: str, mission: dict, log_time_ns: int) -> bool: ...


class MissionWatch:
    def __init__(self, session: zenoh.Session, writer: MissionSink,
                 clock_ns: Callable[[], int], timeout_s: float = 3.0, retry_s: float = 30.0,
                 monotonic: Callable[[], float] = time.monotonic):
        self._session = session
        self._retry_s = retry_s
        self._monotonic = monotonic
        self._busy: set[str] = set()
        self._failed_at: dict[str, float] = {}
        self._writer = writer
        self._clock_ns = clock_ns
        self._timeout_s = timeout_s
        self._seen: dict[str, tuple[str, int]] = {}
        self._lock = threading.Lock()
        self.recorded = 0
        self.failed = 0

    def on_sample(self, key: str, payload: bytes) -> None:
        parts = key.split("/", 2)
        if len(parts) != 3 or parts[2] != STATUS_SUFFIX:
            return
        ident = mission_identity(payload)
        if ident is None or ident[1] == 0:
            return
        vehicle = parts[1]
        with self._lock:
            if self._seen.get(vehicle) == ident or vehicle in self._busy:
                return
            failed_at = self._failed_at.get(vehicle)
            if failed_at is not None and self._monotonic() - failed_at < self._retry_s:
                return
            self._seen[vehicle] = ident
            self._busy.add(vehicle)
        threading.Thread(target=self._fetch, args=(parts[1],), name="recorder-mission",
                         daemon=True).start()

    def _fetch(self, vehicle: str) -> None:
        try:
            reply = call(self._session, f"rov/{vehicle}/@rpc/pilot/mission",
                         timeout_s=self._timeout_s)
        except (LinkError, zenoh.ZError) as err:
            self.failed += 1
            log.warning("cannot read the mission of %s (next try in %.0f s): %s", vehicle,
                        self._retry_s, err)
            with self._lock:
                self._seen.pop(vehicle, None)
                self._failed_at[vehicle] = self._monotonic()
                self._busy.discard(vehicle)
            return
        with self._lock:
            self._failed_at.pop(vehicle, None)
            self._busy.discard(vehicle)
        if reply.get("ok", True) and self._writer.add_mission(vehicle, reply, self._clock_ns()):
            self.recorded += 1
