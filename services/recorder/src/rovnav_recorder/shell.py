"""The Zenoh side of recording and replay (thin: the file format is in :mod:`mcapfile`)."""

from __future__ import annotations

import itertools
import logging
import threading
import time
from pathlib import Path
from typing import Any, Callable

import zenoh

from rovnav.keys import REPLAY_TOKEN, VehicleKeys

from rovnav_recorder.mcapfile import RecordingWriter, read_recording
from rovnav_recorder.missionwatch import MissionWatch
from rovnav_recorder.timing import ReplayClock

log = logging.getLogger("rovnav.recorder")


class Recorder:
    """Subscribes to ``key`` on ``session`` and writes every sample to ``path`` until closed.

    Samples under an ``@`` chunk (RPCs, liveliness) are skipped: ``**`` does not match them,
    but a user-given key expression might.
    """

    def __init__(self, session: zenoh.Session, path: str | Path, key: str = "rov/**",
                 clock_ns: Callable[[], int] = time.time_ns):
        self.writer = RecordingWriter(path)
        self.skipped = 0
        self.errors = 0
        self._clock_ns = clock_ns
        self.missions = MissionWatch(session, self.writer, clock_ns)
        self._sub = session.declare_subscriber(key, self._on_sample)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        received_ns = self._clock_ns()
        key = str(sample.key_expr)
        if "/@" in key:
            self.skipped += 1
            return
        try:
            payload = sample.payload.to_bytes()
            self.writer.add(key, payload, received_ns)
            self.missions.on_sample(key, payload)
        except Exception:  # noqa: BLE001 - a failing write must not kill Zenoh's thread
            self.errors += 1
            log.exception("cannot record a sample on %s", key)

    @property
    def messages(self) -> int:
        return self.writer.messages

    def close(self) -> None:
        try:
            self._sub.undeclare()
        finally:
            self.writer.close()


def replay(session: zenoh.Session, path: str | Path, speed: float = 1.0, loop: bool = False,
           stop: threading.Event | None = None,
           clock: Callable[[], float] = time.monotonic) -> int:
    """Publish the recording's payloads on their keys with the original spacing / ``speed``.

    Returns the number of samples published. ``stop`` ends it early. While it publishes a
    vehicle's samples it holds ``rov/<v>/@alive/replay``, so consoles show them as a recording.
    """
    stop = stop or threading.Event()
    publishers: dict[str, zenoh.Publisher] = {}
    tokens: dict[str, Any] = {}
    published = 0
    try:
        while not stop.is_set():
            samples = read_recording(path)
            first = next(samples, None)
            if first is None:
                return published
            timing = ReplayClock(first.log_time_ns, speed)
            start = clock()
            for sample in itertools.chain([first], samples):
                wait_s = start + timing.due_s(sample.log_time_ns) - clock()
                if wait_s > 0 and stop.wait(wait_s):
                    return published
                pub = publishers.get(sample.key)
                if pub is None:
                    pub = publishers[sample.key] = session.declare_publisher(sample.key)
                    _mark_replayed(session, sample.key, tokens)
                pub.put(sample.payload)
                published += 1
            if not loop:
                break
    finally:
        for pub in publishers.values():
            pub.undeclare()
        for token in tokens.values():
            token.undeclare()
    return published


def _mark_replayed(session: zenoh.Session, key: str, tokens: dict[str, Any]) -> None:
    """Declare the replay token of ``key``'s vehicle once (keys not under ``rov/<v>/`` skip)."""
    parts = key.split("/", 2)
    if len(parts) < 3 or parts[0] != "rov" or parts[1] in tokens:
        return
    try:
        alive = VehicleKeys(parts[1]).alive(REPLAY_TOKEN)
    except ValueError:
        return
    tokens[parts[1]] = session.liveliness().declare_token(alive)

