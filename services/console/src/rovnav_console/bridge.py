"""The Zenoh side of the console: samples and liveliness in, a :class:`~fanout.Hub` out, RPCs.

:class:`Bridge` subscribes :data:`NON_VIDEO_SAMPLES` (every sample of every vehicle except video
frames) and ``rov/*/@alive/*`` (tokens, with history so services that started before the console
are seen), turns each sample into a :class:`~fanout.Message` with :func:`to_message` and hands it
to the hub. Malformed samples are counted per key in ``dropped`` and dropped. :meth:`Bridge.call`
proxies one RPC.

Video frames are subscribed on demand: browsers join through :meth:`Bridge.attach`, change
vehicle through :meth:`Bridge.select` and leave through :meth:`Bridge.detach`, and the bridge
holds ``rov/<v>/video/*/jpeg`` only while at least one browser shows ``<v>``. The video service
captures only while its frame publisher has a matching subscriber, so an unwatched console costs
the vehicle no capture or encoding.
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
from rovnav.keys import ALL_VEHICLES_ALIVE, VehicleKeys, check_chunk, parse_alive
from rovnav.messages import OperatorHeartbeat, encode, unpack

from rovnav_console.control_link import ControlLink
from rovnav_console.fanout import Hub, Message, Outbox, Registry, is_video_topic
from rovnav_console.routerlink import RouterLink
from rovnav_console.watchers import ALL_VEHICLES, WatchCounts, video_key

log = logging.getLogger("rovnav.console.bridge")

# Every sample of docs/api.md that is not a video frame has a two-chunk topic after
# ``rov/<v>/`` (``gateway/navmodule``, ``video/status``, ...). ``*`` matches exactly one chunk, so
# this matches all of them and never the three-chunk ``video/<camera>/jpeg``.
NON_VIDEO_SAMPLES = "rov/*/*/*"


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
                 wall_clock: Callable[[], float] = time.time, rpc_timeout_s: float = 3.0,
                 console_id: str | None = None, router_poll_s: float = 0.5):
        self.session = session
        self.vehicle = check_chunk(vehicle, "vehicle")
        self.hub = hub if hub is not None else Hub()
        self.registry = Registry()
        self.dropped: Counter[str] = Counter()
        self.received = 0
        self.heartbeats_sent = 0  # operator/heartbeat samples put for logged-in pages
        self.rpc_timeout_s = rpc_timeout_s
        self._wall_clock = wall_clock
        self._lock = threading.Lock()
        self._declared: list[Any] = []
        self._last_drop_log = 0.0
        # Video subscriptions. _watch_lock serialises declare/undeclare and is never taken in a
        # Zenoh callback (an undeclare may wait for a running callback).
        self._watch_lock = threading.Lock()
        self._watchers = WatchCounts()
        self._video_subs: dict[str, Any] = {}  # vehicle or '*' -> subscriber
        self._video_all = False  # a '*' subscriber exists: the per-vehicle ones stay quiet
        # who holds control among the consoles of this vehicle (control.py)
        self.control = ControlLink(session, self.vehicle, self.hub.broadcast, console_id)
        self.router = RouterLink()
        self._router_poll_s = router_poll_s
        self._closed = threading.Event()

    # --- lifetime ------------------------------------------------------------------------
    def start(self) -> Bridge:
        self._declared.append(self.session.declare_subscriber(NON_VIDEO_SAMPLES, self._on_sample))
        self._declared.append(self.session.liveliness().declare_subscriber(
            ALL_VEHICLES_ALIVE, self._on_token, history=True))
        self.control.start()
        self.poll_router()
        threading.Thread(target=self._watch_router, name="console-router-watch", daemon=True).start()
        return self

    def poll_router(self) -> None:
        """Check the session's routers and peers; tell the browsers when that changed."""
        try:
            info = self.session.info
            routers, peers = len(list(info.routers_zid())), len(list(info.peers_zid()))
        except zenoh.ZError:  # a closing session
            return
        with self._lock:
            changed = self.router.update(routers, peers, self._wall_clock())
        if changed:
            log.warning("Zenoh router %s", "reached" if self.router.connected else "LOST")
            self.hub.broadcast(self.alive_message())

    def _watch_router(self) -> None:
        while not self._closed.wait(self._router_poll_s):
            self.poll_router()

    def unreachable_hint(self, service: str) -> str:
        """Why ``service`` may not have answered: its absence, or the router's."""
        with self._lock:
            return self.router.unreachable_hint(service)

    def close(self) -> None:
        self._closed.set()
        self.control.close()
        with self._watch_lock:
            items = [*self._video_subs.values(), *reversed(self._declared)]
            self._video_subs.clear()
            self._video_all = False
            self._declared.clear()
        for item in items:
            _undeclare(item)

    # --- browsers and their video subscriptions ------------------------------------------
    def attach(self, notify: Callable[[], None], vehicle: str | None = None) -> Outbox:
        """A browser joins showing ``vehicle`` (default: the console's own)."""
        vehicle = self.vehicle if vehicle is None else vehicle
        box = self.hub.add_client(notify, vehicle=vehicle)
        self._watch(vehicle)
        return box

    def select(self, box: Outbox, vehicle: str | None) -> None:
        """The browser of ``box`` now shows ``vehicle`` (None: every vehicle)."""
        old = box.vehicle
        box.select(vehicle)
        if old != vehicle:
            self._watch(vehicle)  # first, so a shared subscription is not dropped and redeclared
            self._unwatch(old)

    def detach(self, box: Outbox) -> None:
        """The browser of ``box`` has left."""
        self.hub.remove_client(box)
        self._unwatch(box.vehicle)

    def video_subscriptions(self) -> dict[str, int]:
        """``{vehicle or '*': browsers}`` whose video is subscribed now."""
        with self._watch_lock:
            return self._watchers.watched()

    def _watch(self, vehicle: str | None) -> None:
        if not _watchable(vehicle):
            return  # a browser's garbage vehicle shows nothing and subscribes nothing
        with self._watch_lock:
            if not self._watchers.add(vehicle):
                return
            name = vehicle or ALL_VEHICLES
            if name == ALL_VEHICLES:
                callback = self._on_sample
            else:
                callback = self._on_vehicle_video
            try:
                self._video_subs[name] = self.session.declare_subscriber(video_key(vehicle), callback)
            except zenoh.ZError as err:  # a closing session: the browser just gets no video
                self._watchers.remove(vehicle)  # so the next browser tries again
                log.warning("cannot subscribe %s: %s", video_key(vehicle), err)
                return
            if name == ALL_VEHICLES:
                self._video_all = True
        log.info("video of %s subscribed (a browser is watching)", name)

    def _unwatch(self, vehicle: str | None) -> None:
        if not _watchable(vehicle):
            return
        with self._watch_lock:
            if not self._watchers.remove(vehicle):
                return
            name = vehicle or ALL_VEHICLES
            sub = self._video_subs.pop(name, None)
            if name == ALL_VEHICLES:
                self._video_all = False
            if sub is not None:
                _undeclare(sub)
        log.info("video of %s undeclared (nobody watches)", name)

    def _on_vehicle_video(self, sample: zenoh.Sample) -> None:
        if self._video_all:
            return  # the every-vehicle subscriber already delivers this frame
        self._on_sample(sample)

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
                    "vehicles": self.registry.vehicles(), "vehicle": self.vehicle,
                    "router": self.router.snapshot()}

    def operator_heartbeat(self, vehicle: str | None = None, operator: str = "console") -> None:
        """Put one ``operator/heartbeat`` for ``vehicle`` (an operator's page is open and
        logged in); RequestError for a bad vehicle id."""
        try:
            key = VehicleKeys(vehicle or self.vehicle).operator_heartbeat
        except ValueError as err:
            raise RequestError(str(err)) from err
        self.heartbeats_sent += 1
        self.session.put(key, encode(OperatorHeartbeat(t=time.time(), seq=self.heartbeats_sent,
                                                       operator=operator)))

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


def _undeclare(item: Any) -> None:
    try:
        item.undeclare()
    except zenoh.ZError as err:  # closing must finish
        log.debug("undeclare failed: %s", err)


def _watchable(vehicle: str | None) -> bool:
    if vehicle is None:
        return True
    try:
        check_chunk(vehicle, "vehicle")
    except ValueError:
        return False
    return True
