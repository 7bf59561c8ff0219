"""Crash-safe MCAP output: a file that is a complete, readable MCAP after every commit.

The mcap ``Writer`` writes into a :class:`CommittedFile`, which keeps the bytes in memory until
:meth:`CommittedFile.commit`. A commit writes them at the end of the data already on disk in one
positioned write, followed by a provisional end: a DataEnd, a Footer that points at no summary
and the closing magic (50 bytes). Readers that find no summary read the data section from the
start (the ``mcap`` package's ``make_reader(...).iter_messages`` does, and so does Foxglove), so
a recorder killed with SIGKILL leaves every message committed so far readable. The next commit
writes over the provisional end. Closing writes the real summary (chunk indexes, statistics).

A kill in the middle of the positioned write can leave a torn tail: ``rovnav record --recover``
(:mod:`rovnav_recorder.recover`) rewrites such a file from its last complete record.
"""

from __future__ import annotations

import os
from pathlib import Path

from mcap.data_stream import RecordBuilder
from mcap.writer import MCAP0_MAGIC
from mcap.records import DataEnd, Footer


def provisional_end() -> bytes:
    """DataEnd + a Footer with no summary + the magic: the end of a file with no summary."""
    builder = RecordBuilder()
    DataEnd(0).write(builder)
    Footer(summary_start=0, summary_offset_start=0, summary_crc=0).write(builder)
    return bytes(builder.end()) + MCAP0_MAGIC


class CommittedFile:
    """A write-only stream for the mcap ``Writer``: ``write``/``tell``/``flush`` buffer,
    :meth:`commit` puts the buffer on disk followed by :func:`provisional_end`."""

    def __init__(self, path: str | Path, fsync: bool = True):
        self.path = Path(path)
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self._fsync = fsync
        self._committed = 0  # bytes of real data on disk (the provisional end follows them)
        self._buffer = bytearray()
        self._end = provisional_end()
        self.commits = 0

    def write(self, data: bytes | bytearray | memoryview) -> int:
        self._buffer += data
        return len(data)

    def tell(self) -> int:
        return self._committed + len(self._buffer)

    def flush(self) -> None:
        """Nothing: the Writer flushes after every record; only :meth:`commit` writes."""

    @property
    def pending(self) -> int:
        return len(self._buffer)

    def commit(self, final: bool = False) -> None:
        """Write the buffer (and, unless ``final``, the provisional end) in one write."""
        data = bytes(self._buffer) if final else bytes(self._buffer) + self._end
        view = memoryview(data)
        offset = self._committed
        while view:
            n = os.pwrite(self._fd, view, offset)
            view, offset = view[n:], offset + n
        self._committed += len(self._buffer)
        self._buffer.clear()
        if final:
            os.ftruncate(self._fd, self._committed)
        if self._fsync:
            os.fsync(self._fd)
        self.commits += 1

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1
