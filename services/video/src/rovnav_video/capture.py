"""Frame sources behind one tiny interface: open, read, close.

:class:`OpenCvSource` wraps ``cv2.VideoCapture`` for the three kinds of source the service
takes from one string: a V4L2 device index (``"0"``: the TerraTec Grabby), a network stream
URL (``http://127.0.0.1:7602/front.mjpg``, ``rtsp://...``; OpenCV's FFmpeg backend reads MJPEG
over HTTP), or a video file (played at its own frame rate and looped, so it behaves like a
camera). Failures raise :class:`rovnav.errors.LinkError`; the caller owns the retry policy.
"""

from __future__ import annotations

import os
import time
from typing import Any, Callable, Protocol

import cv2
import numpy as np

from rovnav.errors import LinkError

_URL_SCHEMES = ("http://", "https://", "rtsp://", "rtmp://", "udp://", "tcp://")


class FrameSource(Protocol):
    """What the service needs from a camera."""

    description: str

    def open(self) -> None:
        """Open the device; LinkError if it is not there."""

    def read(self) -> np.ndarray:
        """The next frame, (H, W, 3) uint8 BGR; blocks up to the source's frame interval or
        timeout; LinkError when the device stopped delivering."""

    def close(self) -> None:
        """Release the device (idempotent)."""


def parse_source(text: str) -> int | str:
    """``"0"`` -> device index 0; a URL or a path stays a string."""
    text = text.strip()
    if text.isdigit():
        return int(text)
    return text


def source_kind(spec: int | str) -> str:
    if isinstance(spec, int):
        return "device"
    if spec.lower().startswith(_URL_SCHEMES):
        return "stream"
    return "file"


class OpenCvSource:
    """``cv2.VideoCapture`` on a device index, stream URL or file.

    ``width``/``height`` (px, 0 = default) are asked of a V4L2 device only. ``timeout_s`` bounds
    opening and reading a stream, so a vanished server is noticed instead of blocking forever.
    """

    def __init__(self, source: str, *, width: int = 0, height: int = 0, timeout_s: float = 3.0,
                 capture_factory: Callable[..., Any] = cv2.VideoCapture,
                 clock: Callable[[], float] = time.monotonic, sleep: Callable[[float], None] = time.sleep):
        self.spec = parse_source(source)
        self.kind = source_kind(self.spec)
        self.description = str(source)
        self.width, self.height, self.timeout_s = width, height, timeout_s
        self._factory, self._clock, self._sleep = capture_factory, clock, sleep
        self._cap: Any = None
        self._frame_period_s = 0.0
        self._next_t = 0.0

    def open(self) -> None:
        self.close()
        timeout_ms = int(self.timeout_s * 1000)
        if self.kind == "file" and not os.path.exists(self.spec):
            raise LinkError(f"no such video file: {self.spec}")
        if self.kind == "stream":
            cap = self._factory(self.spec, cv2.CAP_FFMPEG,
                                [cv2.CAP_PROP_OPEN_TIMEOUT_MSEC, timeout_ms,
                                 cv2.CAP_PROP_READ_TIMEOUT_MSEC, timeout_ms])
        elif self.kind == "device":
            cap = self._factory(self.spec, cv2.CAP_V4L2)
        else:
            cap = self._factory(self.spec)
        if cap is None or not cap.isOpened():
            if cap is not None:
                cap.release()
            raise LinkError(f"cannot open {self.kind} {self.description}")
        if self.kind == "device":
            if self.width:
                cap.set(cv2.CAP_PROP_FRAME_WIDTH, self.width)
            if self.height:
                cap.set(cv2.CAP_PROP_FRAME_HEIGHT, self.height)
        if self.kind == "file":
            fps = cap.get(cv2.CAP_PROP_FPS) or 25.0
            self._frame_period_s = 1.0 / fps if 0.5 <= fps <= 240 else 0.04
            self._next_t = self._clock()
        self._cap = cap

    def read(self) -> np.ndarray:
        if self._cap is None:
            raise LinkError(f"{self.description} is not open")
        if self.kind == "file":
            # Play a file at its own rate so it stands in for a live camera.
            delay = self._next_t - self._clock()
            if delay > 0:
                self._sleep(delay)
            self._next_t = max(self._next_t + self._frame_period_s, self._clock() - self._frame_period_s)
        ok, frame = self._cap.read()
        if not ok and self.kind == "file":
            self._cap.set(cv2.CAP_PROP_POS_FRAMES, 0)  # loop
            ok, frame = self._cap.read()
        if not ok or frame is None:
            raise LinkError(f"no frame from {self.kind} {self.description}")
        if frame.ndim == 2:
            frame = cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)
        return frame

    def close(self) -> None:
        cap, self._cap = self._cap, None
        if cap is not None:
            cap.release()
