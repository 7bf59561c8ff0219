"""Test helpers: a real pilot core behind the bridge's ``call``; MAVLink messages off a wire."""

from __future__ import annotations

import os
import threading

os.environ.setdefault("MAVLINK20", "1")

from pymavlink.dialects.v20 import ardupilotmega as mav

from rovnav import rpc
from rovnav.errors import LinkError
from rovnav.messages import pack
from rovnav_pilot.pilot import Pilot
from rovnav_pilot.rpcs import PilotRpcs

GCS_SYSTEM, GCS_COMPONENT = 255, 190


class PilotBackend:
    """The pilot's own RPC handlers called through rovnav.rpc's request/reply path, as the
    bridge's shell reaches them over Zenoh; a name the pilot does not serve is a LinkError,
    which is what a query nobody answers gives."""

    def __init__(self, extra: dict | None = None):
        self.now_s = 0.0
        self.pilot = Pilot()
        self.handlers = {**PilotRpcs(self.pilot, threading.Lock(), lambda: self.now_s).handlers(),
                         **(extra or {})}
        self.calls: list[tuple[str, dict | None]] = []

    def __call__(self, name: str, request: dict | None) -> dict:
        self.calls.append((name, request))
        if name not in self.handlers:
            raise LinkError(f"no reply from rov/videoray/@rpc/pilot/{name} within 2.0 s")
        reply, _ = rpc.handle(self.handlers[name], pack(request) if request is not None else None)
        return reply


_gcs = mav.MAVLink(None, srcSystem=GCS_SYSTEM, srcComponent=GCS_COMPONENT)


def wire(msg):
    """``msg`` packed by a GCS and parsed back: it has the GCS's header, as a received one."""
    parser = mav.MAVLink(None)
    parsed = parser.parse_buffer(msg.pack(_gcs))
    assert parsed and len(parsed) == 1
    return parsed[0]


def of_type(messages, kind):
    return [m for m in messages if m.get_type() == kind]
