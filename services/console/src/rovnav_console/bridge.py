"""The Zenoh side of the console: samples and liveliness in, a :class:`~fanout.Hub` out, RPCs.

:class:`Bridge` subscribes ``rov/**`` (samples of every vehicle) and ``rov/*/@alive/*`` (tokens,
with history so services that started before the console are seen), turns each sample into a
:class:`~fanout.Message` with :func:`to_message` and hands it to the hub. Malformed samples are
counted per key in ``dropped`` and dropped. :meth:`Bridge.call` proxies one RPC.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import Counter
from typing import Any, Callable

import zenoh

from rovnav import rpc
from rovnav.errors import MessageError, RequestError
from rovnav.keys import ALL_SAMPLES, ALL_VEHICLES_ALIVE, VehicleKeys, check_chunk, parse_alive
from rovnav.messages import unpack

from rovnav_console.fanout import Hub, Message, Registry, is_video_topic

log = logging.getLogger("rovnav.console.bridge")


def split_key(key: str) -> tuple[str, str]:
    """``rov/<vehicle>/<topic...>`` -> ``(vehicle, topic)``; MessageError if not a sample key."""
    parts = str(key).split("/", 2)
    if len(parts) != 3 or parts[0] != "rov" or not parts[1] or not parts[2]:
        raise MessageError(f"not a rovnav sample key: {key!r}")
    return parts[1], parts[2]


def to_message(key: str, raw: bytes, rx_t: float) -> Message:
    """Decode one sample for the browsers; MessageError if it is not a msgpack map (or a video
    sample without JPEG bytes)."""
    vehicle, topic = split_key(key)
    data = unpack(raw)
    if not isinstance(data, dict):
        raise MessageError(f"sample on {key} is not a map")
    if is_video_topic(topic):
        jpeg = data.pop("jpeg", None)
        if not isinstance(jpeg, (bytes, bytearray)) or not jpeg:
            raise MessageError(f"video sample on {key} has no jpeg bytes")
        data.setdefault("camera", topic.split("/")[1])
        return Message("video", vehicle, topic, data, rx_t, bytes(jpeg))
    return Message("sample", vehicle, topic, data, rx_t)


class Bridge:
    """Zenoh -> hub, plus RPC calls. ``session`` is owned by the caller (the ServiceShell)."""

    def __init__(self, session: zenoh.Session, vehicle: str, hub: Hub | None = None,
                 wall_clock: Callable[[], float] = time.time, rpc_timeout_s: float = 3.0):
        self.session = session
        self.vehicle = check_chunk(vehicle, "vehicle")
        self.hub = hub if hub is not None else Hub()
        self.registry = Registry()
        self.dropped: Counter[str] = Counter()
        self.received = 0
        self.rpc_timeout_s = rpc_timeout_s
        self._wall_clock = wall_clock
        self._lock = threading.Lock()
        self._declared: list[Any] = []
        self._last_drop_log = 0.0

    # --- lifetime ------------------------------------------------------------------------
    def start(self) -> "Bridge":
        self._declared.append(self.session.declare_subscriber(ALL_SAMPLES, self._on_sample))
        self._declared.append(self.session.liveliness().declare_subscriber(
            ALL_VEHICLES_ALIVE, self._on_token, history=True))
        return self

    def close(self) -> None:
        for item in reversed(self._declared):
            try:
                item.undeclare()
            except zenoh.ZError as err:  # closing must finish
                log.debug("undeclare failed: %s", err)
        self._declared.clear()

    # --- inputs (Zenoh callback threads) -------------------------------------------------
    def _on_sample(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        try:
            self.handle_sample(key, sample.payload.to_bytes())
        except Exception as err:  # noqa: BLE001 - never kill Zenoh's callback thread
            self._count_drop(key, err)

    def handle_sample(self, key: str, raw: bytes) -> None:
        """One sample from Zenoh (public so tests can feed it directly)."""
        try:
            msg = to_message(key, raw, self._wall_clock())
        except MessageError as err:
            self._count_drop(key, err)
            return
        self.received += 1
        with self._lock:
            new_vehicle = self.registry.saw(msg.vehicle)
        if new_vehicle:
            self.hub.broadcast(self.alive_message())
        self.hub.publish(msg)

    def _on_token(self, sample: zenoh.Sample) -> None:
        try:
            vehicle, service = parse_alive(str(sample.key_expr))
        except ValueError as err:
            self._count_drop(str(sample.key_expr), err)
            return
        self.handle_token(vehicle, service, sample.kind == zenoh.SampleKind.PUT)

    def handle_token(self, vehicle: str, service: str, alive: bool) -> None:
        with self._lock:
            changed = self.registry.set_alive(vehicle, service, alive)
        if changed:
            self.hub.broadcast(self.alive_message())

    def _count_drop(self, key: str, err: Exception) -> None:
        self.dropped[key] += 1
        now = time.monotonic()
        if now - self._last_drop_log > 5.0:
            self._last_drop_log = now
            log.warning("dropped malformed sample on %s (%d so far): %s", key, self.dropped[key], err)

    # --- outputs -------------------------------------------------------------------------
    def alive_message(self, kind: str = "alive") -> dict:
        with self._lock:
            return {"type": kind, "alive": self.registry.snapshot(),
                    "vehicles": self.registry.vehicles(), "vehicle": self.vehicle}

    def call(self, service: str, name: str, request: dict | None,
             vehicle: str | None = None, timeout_s: float | None = None) -> dict:
        """One RPC to ``rov/<vehicle>/@rpc/<service>/<name>``; returns the reply map.

        RequestError for a bad service/name/vehicle; LinkError if nobody answers within
        ``timeout_s`` (default ``rpc_timeout_s``).
        """
        try:
            key = VehicleKeys(vehicle or self.vehicle).rpc(service, name)
        except ValueError as err:
            raise RequestError(str(err)) from err
        return rpc.call(self.session, key, request, timeout_s=timeout_s or self.rpc_timeout_s)
