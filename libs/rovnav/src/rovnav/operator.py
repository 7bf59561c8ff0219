"""An operator's presence and commands to arm: what every commanding client shares.

An operator who commands the vehicle puts ``rov/<v>/operator/heartbeat`` once a second; the
pilot disarms when they stop for its operator timeout (ArduSub's FS_GCS). :class:`Heartbeat`
does it on a thread of its own for as long as it runs::

    with Heartbeat(session, keys, "cli"):
        arm(session, keys, "cli")
        ...                      # command the vehicle

The console runs one while someone is logged in, the MAVLink bridge while its ground station's
heartbeats arrive, ``rovnav thrusters test`` while its test runs.
"""

from __future__ import annotations

import threading
import time
from typing import Any

import zenoh

from rovnav import rpc
from rovnav.errors import LinkError
from rovnav.keys import VehicleKeys
from rovnav.messages import OperatorHeartbeat, encode

PERIOD_S = 1.0


class Heartbeat:
    """Puts an :class:`~rovnav.messages.OperatorHeartbeat` every ``period_s`` until stopped."""

    def __init__(self, session: zenoh.Session, keys: VehicleKeys, operator: str,
                 period_s: float = PERIOD_S):
        self.session, self.key = session, keys.operator_heartbeat
        self.operator, self.period_s = operator, period_s
        self.beats = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> Heartbeat:
        if self._thread is None:
            self._stop.clear()
            self._thread = threading.Thread(target=self._run, name="operator-heartbeat", daemon=True)
            self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None

    @property
    def running(self) -> bool:
        return self._thread is not None

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                self.session.put(self.key, encode(OperatorHeartbeat(t=time.time(), seq=self.beats,
                                                                    operator=self.operator)))
                self.beats += 1
            except zenoh.ZError:  # the session is closing: nothing left to vouch for
                return
            self._stop.wait(self.period_s)

    def __enter__(self) -> Heartbeat:
        return self.start()

    def __exit__(self, *_exc: Any) -> None:
        self.stop()


def arm(session: zenoh.Session, keys: VehicleKeys, operator: str, wait_s: float = 0.0,
        timeout_s: float = 3.0) -> dict:
    """Ask the pilot to arm; with ``wait_s`` keep asking that long while a pre-arm check fails
    (the pilot reads the gateway's status once a second). The last reply; LinkError when the
    pilot does not answer."""
    deadline = time.monotonic() + wait_s
    while True:
        reply = rpc.call(session, keys.rpc("pilot", "arm"), {"operator": operator}, timeout_s)
        if reply.get("ok") or not reply.get("check") or time.monotonic() >= deadline:
            return reply
        time.sleep(0.25)


def disarm(session: zenoh.Session, keys: VehicleKeys, timeout_s: float = 3.0) -> dict:
    """Ask the pilot to disarm; the reply, or ``{"ok": False, "error"}`` if nobody answers."""
    try:
        return rpc.call(session, keys.rpc("pilot", "disarm"), {}, timeout_s)
    except LinkError as err:
        return {"ok": False, "error": str(err)}
