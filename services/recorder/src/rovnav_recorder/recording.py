"""Start and stop recording while the service runs: the ``recording`` RPC (docs/api.md).

``{"recording": true}`` starts a file (the service's FILE the first time, then FILE's name with
the start time, so a restart never overwrites what was recorded), ``{"recording": false}`` stops
and finishes it, an empty request reads. Every reply says whether it records, which file (the
current one, or the last one after a stop) and its size on disk in bytes.

The recorder itself is made by ``open_recorder(path)`` (the shell passes one bound to its Zenoh
session), so this logic runs in tests without Zenoh.
"""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path
from typing import Callable, Protocol

from rovnav.errors import RequestError


class Closable(Protocol):
    def close(self) -> None: ...


def numbered_path(first: Path, started_s: float) -> Path:
    """FILE.mcap -> FILE-YYYYmmdd-HHMMSS.mcap (UTC), with -2, -3, ... if that exists."""
    stamp = time.strftime("%Y%m%d-%H%M%S", time.gmtime(started_s))
    candidate = first.with_name(f"{first.stem}-{stamp}{first.suffix}")
    n = 2
    while candidate.exists():
        candidate = first.with_name(f"{first.stem}-{stamp}-{n}{first.suffix}")
        n += 1
    return candidate


class RecordingSwitch:
    def __init__(self, first_path: str | Path, open_recorder: Callable[[Path], Closable],
                 clock: Callable[[], float] = time.time):
        self.first_path = Path(first_path)
        self._open = open_recorder
        self._clock = clock
        self._lock = threading.Lock()
        self.recorder: Closable | None = None
        self.path: Path | None = None
        self.files = 0

    @property
    def recording(self) -> bool:
        return self.recorder is not None

    def start(self) -> None:
        """Start a file unless one is being written. OSError if it cannot be opened."""
        with self._lock:
            if self.recorder is not None:
                return
            path = self.first_path if self.files == 0 else numbered_path(self.first_path, self._clock())
            self.recorder = self._open(path)  # raises before anything changes
            self.path = path
            self.files += 1

    def stop(self) -> None:
        with self._lock:
            recorder, self.recorder = self.recorder, None
        if recorder is not None:
            recorder.close()

    def status(self) -> dict:
        path = self.path
        size = 0
        if path is not None:
            try:
                size = os.path.getsize(path)
            except OSError:
                size = 0
        return {"recording": self.recording, "file": str(path) if path else "", "size_bytes": size}

    def handle(self, request: dict | None) -> dict:
        """The ``recording`` RPC."""
        if request:
            unknown = sorted(set(request) - {"recording"})
            if unknown:
                raise RequestError(f"unknown field(s) {', '.join(unknown)}; send {{\"recording\": bool}}")
            want = request.get("recording")
            if not isinstance(want, bool):
                raise RequestError(f"recording must be true or false, got {want!r}")
            if want:
                try:
                    self.start()
                except OSError as err:
                    raise RequestError(f"cannot write {err.filename or self.first_path}: "
                                       f"{err.strerror or err}") from err
            else:
                self.stop()
        return self.status()
