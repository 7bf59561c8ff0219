"""Reading and writing rovnav recordings (MCAP).

Channels and messages are :mod:`rovnav_recorder.layout`'s (JSON that Foxglove reads);
``log_time`` = ``publish_time`` is the receive time in ns since the epoch. Writing is
crash-safe (:mod:`rovnav_recorder.crashsafe`): chunks are committed to disk every
``flush_period_s`` (default 0.5 s), each commit leaving a complete file, so a recorder killed
with SIGKILL loses at most that last period.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from rovnav.errors import MessageError

from rovnav_recorder import layout
from rovnav_recorder.crashsafe import CommittedFile

PROFILE = "rovnav"
FLUSH_PERIOD_S = 0.5  # a SIGKILL loses at most this (plus a late commit): under 1 s
CHUNK_SIZE = 1024 * 1024  # a chunk also ends at every commit

log = logging.getLogger("rovnav.recorder")


@dataclass(frozen=True)
class RecordedSample:
    key: str
    payload: bytes
    log_time_ns: int


def _compression() -> CompressionType:
    try:
        import zstandard  # noqa: F401
    except ImportError:
        return CompressionType.NONE
    return CompressionType.ZSTD


class RecordingWriter:
    """Thread-safe (Zenoh delivers samples on several threads). Commits every
    ``flush_period_s`` on its own thread (0: only on :meth:`flush` and :meth:`close`)."""

    def __init__(self, path: str | Path, flush_period_s: float = FLUSH_PERIOD_S,
                 fsync: bool = True):
        if not flush_period_s >= 0:
            raise ValueError(f"flush_period_s must be >= 0, got {flush_period_s!r}")
        self.path = Path(path)
        self._sink = CommittedFile(self.path, fsync=fsync)
        # CommittedFile has the write/tell/flush the Writer uses (not a whole IO)
        self._writer = Writer(self._sink, chunk_size=CHUNK_SIZE,  # type: ignore[arg-type]
                              compression=_compression())
        self._writer.start(profile=PROFILE, library="rovnav-recorder")
        self._sink.commit()  # a valid, empty MCAP from the start
        self._channels: dict[tuple[str, str | None], int] = {}
        self._schemas: dict[str, int] = {}
        self._seq: dict[int, int] = {}
        self._lock = threading.Lock()
        self._dirty = False
        self.messages = 0  # samples recorded (derived messages not counted)
        self.closed = False
        self._stop = threading.Event()
        self._flusher = None
        if flush_period_s > 0:
            self._flusher = threading.Thread(target=self._flush_loop, args=(flush_period_s,),
                                             name="recorder-flush", daemon=True)
            self._flusher.start()

    def _schema_id(self, name: str | None) -> int:
        if name is None:
            return 0
        schema_id = self._schemas.get(name)
        if schema_id is None:
            schema_id = self._schemas[name] = self._writer.register_schema(
                name=name, encoding="jsonschema", data=layout.schema_data(name))
        return schema_id

    def _channel(self, entry: layout.Entry) -> int:
        ident = (entry.topic, entry.schema)
        channel = self._channels.get(ident)
        if channel is None:
            channel = self._channels[ident] = self._writer.register_channel(
                topic=entry.topic, message_encoding=layout.JSON,
                schema_id=self._schema_id(entry.schema),
                metadata=dict(layout.DERIVED_META) if entry.derived else {})
        return channel

    def _write(self, entry: layout.Entry, log_time_ns: int) -> None:
        channel = self._channel(entry)
        seq = self._seq.get(channel, 0)
        self._seq[channel] = seq + 1
        self._writer.add_message(channel_id=channel, log_time=log_time_ns, data=entry.data,
                                 publish_time=log_time_ns, sequence=seq)
        self._dirty = True

    def add(self, key: str, payload: bytes, log_time_ns: int) -> None:
        entries = layout.entries(key, payload, log_time_ns)  # outside the lock: pure
        with self._lock:
            if self.closed:
                return
            for entry in entries:
                self._write(entry, log_time_ns)
            self.messages += 1

    def add_mission(self, vehicle: str, mission: dict, log_time_ns: int) -> bool:
        """The pilot's mission (its ``mission`` RPC reply) as a SceneUpdate; False if it has
        no waypoints to draw."""
        entry = layout.mission_entry(vehicle, mission, log_time_ns)
        if entry is None:
            return False
        with self._lock:
            if not self.closed:
                self._write(entry, log_time_ns)
        return True

    def flush(self) -> None:
        """Commit everything written so far (a complete file on disk)."""
        with self._lock:
            if self.closed or not self._dirty:
                return
            self._writer.flush()
            self._sink.commit()
            self._dirty = False

    def _flush_loop(self, period_s: float) -> None:
        while not self._stop.wait(period_s):
            try:
                self.flush()
            except OSError:
                log.exception("cannot commit %s", self.path)

    @property
    def commits(self) -> int:
        return self._sink.commits

    def close(self) -> None:
        self._stop.set()
        if self._flusher is not None and self._flusher is not threading.current_thread():
            self._flusher.join(timeout=5.0)
        with self._lock:
            if self.closed:
                return
            self.closed = True
            try:
                self._writer.finish()
                self._sink.commit(final=True)
            finally:
                self._sink.close()


def read_recording(path: str | Path) -> Iterator[RecordedSample]:
    """Samples of a recording (JSON or the older msgpack layout) in log-time order, as they
    were published; derived Foxglove channels are left out, unreadable messages counted in
    the log and skipped. MessageError for a file that is not MCAP."""
    bad = 0
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            for schema, channel, message in reader.iter_messages(log_time_order=True):
                if channel.metadata.get("rovnav.derived") == "true":
                    continue
                try:
                    payload = layout.payload_of(schema.name if schema else None,
                                                channel.message_encoding, message.data)
                except MessageError as err:
                    bad += 1
                    log.warning("%s: skipped a message on %s: %s", path, channel.topic, err)
                    continue
                yield RecordedSample(channel.topic, payload, message.log_time)
    except (McapError, ValueError, EOFError) as err:
        raise MessageError(f"{path}: not a readable MCAP recording: {err}") from err
    if bad:
        log.warning("%s: %d unreadable messages skipped", path, bad)
