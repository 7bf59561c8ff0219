"""Samples from Zenoh onto Foxglove WebSocket channels: the same JSON channels, schemas and
derived well-known messages as a recording (:mod:`rovnav_recorder.layout`), served live by one
of :mod:`rovnav_foxglove.servers`, so Foxglove or Lichtblick connect with "Foxglove WebSocket"
to ``ws://HOST:8765``."""

from __future__ import annotations

import logging
import threading
import time
from typing import Any, Callable

import zenoh

from rovnav_recorder import layout
from rovnav_recorder.missionwatch import MissionWatch

log = logging.getLogger("rovnav.foxglove")


class Bridge:
    """Subscribes ``key`` and logs every sample to ``server``'s channels (one per topic and
    schema, opened on first use). Thread-safe: Zenoh calls from several threads."""

    def __init__(self, session: zenoh.Session, server: Any, key: str = "rov/**",
                 clock_ns: Callable[[], int] = time.time_ns):
        self._server = server
        self._clock_ns = clock_ns
        self._channels: dict[tuple[str, str | None], Any] = {}
        self._lock = threading.Lock()
        self.samples = 0
        self.errors = 0
        self.missions = MissionWatch(session, self, clock_ns)
        self._sub = session.declare_subscriber(key, self._on_sample)

    def _channel(self, entry: layout.Entry) -> Any:
        ident = (entry.topic, entry.schema)
        with self._lock:
            channel = self._channels.get(ident)
            if channel is None:
                schema = None if entry.schema is None else layout.schema_data(entry.schema)
                channel = self._channels[ident] = self._server.open_channel(
                    entry.topic, entry.schema, schema,
                    dict(layout.DERIVED_META) if entry.derived else {})
        return channel

    def _log(self, entry: layout.Entry, log_time_ns: int) -> None:
        self._server.log(self._channel(entry), entry.data, log_time_ns)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        now_ns = self._clock_ns()
        key = str(sample.key_expr)
        if "/@" in key:
            return
        try:
            payload = sample.payload.to_bytes()
            for entry in layout.entries(key, payload, now_ns):
                self._log(entry, now_ns)
            self.samples += 1
            self.missions.on_sample(key, payload)
        except Exception:  # noqa: BLE001 - a failing sample must not kill Zenoh's thread
            self.errors += 1
            log.exception("cannot forward a sample on %s", key)

    def add_mission(self, vehicle: str, mission: dict, log_time_ns: int) -> bool:
        """The pilot's mission as a SceneUpdate (called by :class:`MissionWatch`)."""
        entry = layout.mission_entry(vehicle, mission, log_time_ns)
        if entry is None:
            return False
        self._log(entry, log_time_ns)
        return True

    @property
    def topics(self) -> list[str]:
        with self._lock:
            return sorted({t for t, _ in self._channels})

    def close(self) -> None:
        self._sub.undeclare()
