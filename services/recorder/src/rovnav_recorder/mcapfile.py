"""Reading and writing rovnav recordings: one MCAP channel per key, messages as received.

Each message keeps the publisher's payload bytes untouched (message encoding ``msgpack``);
``log_time`` is the receive time in ns since the epoch. A channel's schema names the rovnav
payload type where the key is a known one (JSON Schema of the msgpack map).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO, Iterator

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from rovnav.errors import MessageError
from rovnav.registry import schema_class

from rovnav_recorder.schemas import json_schema, schema_name

MESSAGE_ENCODING = "msgpack"
PROFILE = "rovnav"


@dataclass(frozen=True)
class RecordedSample:
    key: str
    payload: bytes
    log_time_ns: int


class RecordingWriter:
    """Thread-safe: Zenoh delivers samples on several threads."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self._file: BinaryIO = open(self.path, "wb")  # noqa: SIM115 - closed in close()
        self._writer = Writer(self._file, compression=CompressionType.ZSTD
                              if _has_zstd() else CompressionType.NONE)
        self._writer.start(profile=PROFILE, library="rovnav-recorder")
        self._channels: dict[str, int] = {}
        self._schemas: dict[type, int] = {}
        self._seq: dict[str, int] = {}
        self._lock = threading.Lock()
        self.messages = 0
        self.closed = False

    def _channel(self, key: str) -> int:
        channel = self._channels.get(key)
        if channel is None:
            cls = schema_class(key)
            schema_id = 0
            if cls is not None:
                schema_id = self._schemas.get(cls, 0)
                if not schema_id:
                    schema_id = self._writer.register_schema(
                        name=schema_name(cls), encoding="jsonschema", data=json_schema(cls))
                    self._schemas[cls] = schema_id
            channel = self._writer.register_channel(
                topic=key, message_encoding=MESSAGE_ENCODING, schema_id=schema_id)
            self._channels[key] = channel
        return channel

    def add(self, key: str, payload: bytes, log_time_ns: int) -> None:
        with self._lock:
            if self.closed:
                return
            channel = self._channel(key)
            seq = self._seq.get(key, 0)
            self._seq[key] = seq + 1
            self._writer.add_message(channel_id=channel, log_time=log_time_ns, data=payload,
                                     publish_time=log_time_ns, sequence=seq)
            self.messages += 1

    def close(self) -> None:
        with self._lock:
            if self.closed:
                return
            self.closed = True
            self._writer.finish()
            self._file.close()


def _has_zstd() -> bool:
    try:
        import zstandard  # noqa: F401
    except ImportError:
        return False
    return True


def read_recording(path: str | Path) -> Iterator[RecordedSample]:
    """Samples of a recording in log-time order; MessageError for a file that is not MCAP."""
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            for _schema, channel, message in reader.iter_messages(log_time_order=True):
                yield RecordedSample(channel.topic, bytes(message.data), message.log_time)
    except (McapError, ValueError, EOFError) as err:
        raise MessageError(f"{path}: not a readable MCAP recording: {err}") from err
