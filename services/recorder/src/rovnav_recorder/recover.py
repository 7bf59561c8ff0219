"""``rovnav record --recover FILE``: rewrite a cut-off recording as a complete MCAP.

Reads the records from the start up to the first one that is incomplete or corrupt (a torn
last write, a file copied while it was written), then writes them again with a summary
(chunk indexes, statistics), so indexed readers open it. Schemas, channels (with their
metadata) and messages are kept as they were.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import Writer

from rovnav.errors import MessageError

from rovnav_recorder.mcapfile import CHUNK_SIZE, PROFILE, _compression

RECORD_SIZE_LIMIT = 256 * 2**20  # a garbage length past a torn write must not allocate GiB


@dataclass(frozen=True)
class Recovered:
    messages: int
    channels: int
    complete: bool  # the input ended cleanly (it needed no recovery)
    problem: str  # what stopped the reading ("" when complete)


def recover(path: str | Path, out: str | Path | None = None) -> Recovered:
    """Rewrite ``path`` (in place unless ``out`` is given); MessageError if it is not MCAP."""
    path = Path(path)
    target = Path(out) if out is not None else path
    tmp = target.with_name(target.name + ".recovering")
    schemas: dict[int, int] = {}
    channels: dict[int, int] = {}
    messages = 0
    problem = ""
    with open(path, "rb") as f, open(tmp, "wb") as g:
        writer = Writer(g, chunk_size=CHUNK_SIZE, compression=_compression())
        writer.start(profile=PROFILE, library="rovnav-recorder (recovered)")
        reader = StreamReader(f, record_size_limit=RECORD_SIZE_LIMIT)
        try:
            for record in reader.records:
                if isinstance(record, Schema) and record.id not in schemas:
                    schemas[record.id] = writer.register_schema(record.name, record.encoding,
                                                                record.data)
                elif isinstance(record, Channel) and record.id not in channels:
                    channels[record.id] = writer.register_channel(
                        record.topic, record.message_encoding,
                        schemas.get(record.schema_id, 0), dict(record.metadata))
                elif isinstance(record, Message) and record.channel_id in channels:
                    writer.add_message(channels[record.channel_id], record.log_time,
                                       record.data, record.publish_time, record.sequence)
                    messages += 1
        except (McapError, EOFError, ValueError, OSError) as err:
            problem = f"{type(err).__name__}: {err}" if str(err) else type(err).__name__
        except Exception as err:  # noqa: BLE001 - the stream reader raises assorted errors on garbage
            problem = f"{type(err).__name__}: {err}"
        writer.finish()
    if messages == 0 and not channels and problem:
        tmp.unlink()
        raise MessageError(f"{path}: nothing recoverable ({problem})")
    os.replace(tmp, target)
    return Recovered(messages, len(channels), complete=not problem, problem=problem)
