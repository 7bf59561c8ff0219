"""Fan-out of samples to browsers: per-topic downsampling and latest-wins outboxes (pure core).

The bridge hands every sample to :class:`Hub`; each browser has one :class:`Outbox`. An outbox
holds at most one pending message per (vehicle, topic), so a slow browser gets the newest value
when it catches up, never a growing backlog: memory is bounded by the number of topics. A topic
is delivered to a browser at most at its rate (state 20 Hz, status 5 Hz, ...): a sample arriving
sooner waits in the slot (and is replaced by newer ones) until the interval has passed, so the
last value always arrives. Video frames are gated instead of rate-limited: one frame in flight per
browser and camera until the browser acknowledges it (or ``video_ack_timeout_s`` passes), newer
frames replace the waiting one and the replaced ones are counted as dropped.

No I/O and no threads here besides a lock: the clock is injected, and ``notify`` is whatever
wakes the browser's sender (the shell passes ``loop.call_soon_threadsafe(event.set)``).
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable

# Minimum interval between deliveries of one topic to one browser, in seconds. Topics are the
# key after ``rov/<v>/``. What a browser needs: smooth plots and map (20 Hz), readable status.
STATE_INTERVAL_S = 1.0 / 20.0
STATUS_INTERVAL_S = 1.0 / 5.0
TOPIC_INTERVALS_S: dict[str, float] = {
    "estimator/state": STATE_INTERVAL_S,
    "sim/truth": STATE_INTERVAL_S,
    "pilot/status": STATUS_INTERVAL_S,
    "pilot/thrusters": STATUS_INTERVAL_S,
    "gateway/navmodule": STATUS_INTERVAL_S,
    "gateway/icb": STATUS_INTERVAL_S,
    "gateway/thrusters": STATUS_INTERVAL_S,
    "video/status": STATUS_INTERVAL_S,
    "gateway/navmodule_ack": 0.0,  # rare events: as they come
}
DEFAULT_INTERVAL_S = STATUS_INTERVAL_S


def is_video_topic(topic: str) -> bool:
    """``video/<camera>/jpeg`` topics carry frames."""
    parts = topic.split("/")
    return len(parts) == 3 and parts[0] == "video" and parts[2] == "jpeg"


def interval_for(topic: str) -> float:
    """Delivery interval of a (non-video) topic, seconds."""
    return TOPIC_INTERVALS_S.get(topic, DEFAULT_INTERVAL_S)


@dataclass
class Message:
    """One thing to send to a browser.

    ``kind``: ``sample`` (data is the decoded map), ``video`` (data is the map without the JPEG,
    ``jpeg`` the bytes), or ``event`` (data is a complete control message: alive, vehicles).
    ``rx_t`` is the console's wall-clock receipt time, s.
    """

    kind: str
    vehicle: str
    topic: str
    data: dict
    rx_t: float = 0.0
    jpeg: bytes = b""


@dataclass
class _Slot:
    interval_s: float
    pending: Message | None = None
    last_sent_s: float = -1e18
    in_flight_since_s: float | None = None  # video only: waiting for the browser's ack


@dataclass
class OutboxStats:
    delivered: int = 0
    coalesced: int = 0  # samples replaced by a newer one before delivery
    video_sent: int = 0
    video_dropped: int = 0  # frames replaced while a frame was in flight or waiting


class Outbox:
    """What is waiting for one browser. Thread-safe: ``offer`` from the bridge's threads,
    ``take``/``ack_video`` from the browser's sender."""

    def __init__(self, notify: Callable[[], None], clock: Callable[[], float],
                 vehicle: str | None = None, video_ack_timeout_s: float = 2.0):
        self._notify = notify
        self._clock = clock
        self._lock = threading.Lock()
        self._slots: dict[tuple[str, str], _Slot] = {}
        self._events: list[Message] = []
        self.vehicle = vehicle  # only this vehicle's samples are delivered (None: all)
        self.video_ack_timeout_s = video_ack_timeout_s
        self.stats = OutboxStats()

    def select(self, vehicle: str | None) -> None:
        """Deliver only ``vehicle``'s samples from now on; pending others are discarded."""
        with self._lock:
            self.vehicle = vehicle
            for key in [k for k in self._slots if vehicle is not None and k[0] != vehicle]:
                del self._slots[key]

    def offer(self, msg: Message) -> None:
        """Queue ``msg`` (replacing an undelivered one of the same topic) and wake the sender.

        The sender is woken only when a slot goes from empty to pending: while a message is
        held the sender already knows when it is due, so a 905 Hz topic costs ~20 wake-ups/s.
        """
        wake = True
        with self._lock:
            if msg.kind == "event":
                if len(self._events) < 1000:  # events are rare; the cap only guards a stuck sender
                    self._events.append(msg)
            else:
                if self.vehicle is not None and msg.vehicle != self.vehicle:
                    return
                key = (msg.vehicle, msg.topic)
                slot = self._slots.get(key)
                if slot is None:
                    interval = 0.0 if msg.kind == "video" else interval_for(msg.topic)
                    slot = self._slots[key] = _Slot(interval)
                if slot.pending is not None:
                    wake = False
                    if msg.kind == "video":
                        self.stats.video_dropped += 1
                    else:
                        self.stats.coalesced += 1
                slot.pending = msg
        if wake:
            self._notify()

    def ack_video(self, vehicle: str, topic: str) -> None:
        """The browser has shown the frame of ``topic``: the next one may go."""
        with self._lock:
            slot = self._slots.get((vehicle, topic))
            if slot is not None:
                slot.in_flight_since_s = None
                pending = slot.pending is not None
        if slot is not None and pending:
            self._notify()

    def take(self) -> tuple[list[Message], float | None]:
        """Messages due now, and how long until the next held one is due (None: nothing held)."""
        now = self._clock()
        out: list[Message] = []
        wait_s: float | None = None
        with self._lock:
            out.extend(self._events)
            self._events.clear()
            for slot in self._slots.values():
                msg = slot.pending
                if msg is None:
                    continue
                if msg.kind == "video":
                    if slot.in_flight_since_s is not None:
                        age = now - slot.in_flight_since_s
                        if age < self.video_ack_timeout_s:
                            due = self.video_ack_timeout_s - age
                            wait_s = due if wait_s is None else min(wait_s, due)
                            continue
                    slot.in_flight_since_s = now
                    self.stats.video_sent += 1
                else:
                    due = slot.last_sent_s + slot.interval_s - now
                    if due > 0:
                        wait_s = due if wait_s is None else min(wait_s, due)
                        continue
                    # Keep the schedule (last + interval) so scheduling jitter does not lower the
                    # average rate; restart it after a pause.
                    scheduled = slot.last_sent_s + slot.interval_s
                    slot.last_sent_s = scheduled if now - scheduled < slot.interval_s else now
                slot.pending = None
                out.append(msg)
            self.stats.delivered += len(out)
        return out, wait_s


class Hub:
    """All browsers' outboxes; the bridge calls :meth:`publish` and :meth:`broadcast`."""

    def __init__(self, clock: Callable[[], float] = time.monotonic, video_ack_timeout_s: float = 2.0):
        self._clock = clock
        self._lock = threading.Lock()
        self._outboxes: list[Outbox] = []
        self.video_ack_timeout_s = video_ack_timeout_s

    def add_client(self, notify: Callable[[], None], vehicle: str | None = None) -> Outbox:
        box = Outbox(notify, self._clock, vehicle, self.video_ack_timeout_s)
        with self._lock:
            self._outboxes = [*self._outboxes, box]
        return box

    def remove_client(self, box: Outbox) -> None:
        with self._lock:
            self._outboxes = [b for b in self._outboxes if b is not box]

    @property
    def clients(self) -> int:
        return len(self._outboxes)

    def publish(self, msg: Message) -> None:
        # The list is replaced, never mutated, so iterating a snapshot needs no lock.
        for box in self._outboxes:
            box.offer(msg)

    def broadcast(self, data: dict[str, Any]) -> None:
        """Send a control message (alive, vehicles) to every browser."""
        self.publish(Message("event", "", "", data))


@dataclass
class Registry:
    """Who is alive and which vehicles exist, from liveliness tokens and sample keys."""

    alive: dict[str, set[str]] = field(default_factory=dict)  # vehicle -> services
    seen: set[str] = field(default_factory=set)  # vehicles that published samples

    def set_alive(self, vehicle: str, service: str, alive: bool) -> bool:
        """Record a token change; True if anything changed."""
        services = self.alive.setdefault(vehicle, set())
        if alive == (service in services):
            return False
        (services.add if alive else services.discard)(service)
        return True

    def saw(self, vehicle: str) -> bool:
        """Record a vehicle seen in a sample key; True if new."""
        if vehicle in self.seen:
            return False
        self.seen.add(vehicle)
        return True

    def vehicles(self) -> list[str]:
        return sorted(self.seen | {v for v, s in self.alive.items() if s})

    def snapshot(self) -> dict[str, list[str]]:
        return {v: sorted(s) for v, s in sorted(self.alive.items())}
