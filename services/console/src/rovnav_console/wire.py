"""What goes over the browser WebSocket, and JSON that browsers can parse.

Text frames are JSON objects with a ``type``:

- ``sample``: ``{"type", "vehicle", "topic", "rx_t", "data"}``, ``topic`` is the key after
  ``rov/<vehicle>/`` (``estimator/state``), ``data`` the decoded payload, ``rx_t`` the console's
  wall-clock receipt time (s).
- ``alive``: ``{"type", "alive": {vehicle: [service, ...]}, "vehicles": [...], "router": {...}}``
  on every change (``router``: :meth:`routerlink.RouterLink.snapshot`).
- ``hello``: the same plus ``vehicle`` (the default vehicle) on connect.

Binary frames are video: a 4-byte big-endian header length, a UTF-8 JSON header
(``vehicle``, ``topic``, ``camera``, ``width``, ``height``, ``t``, ``seq``, ``rx_t``), then the
JPEG bytes. The browser answers each frame with ``{"type": "ack", "vehicle", "topic"}``.
"""

from __future__ import annotations

import json
import math
import struct
from typing import Any

from rovnav_console.fanout import Message


def jsonable(value: Any, depth: int = 0) -> Any:
    """``value`` with NaN/inf as None and bytes as hex: JSON that ``JSON.parse`` accepts."""
    if depth > 20:
        return None
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, (bool, int, str)) or value is None:
        return value
    if isinstance(value, (bytes, bytearray, memoryview)):
        return bytes(value).hex()
    if isinstance(value, dict):
        return {str(k): jsonable(v, depth + 1) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v, depth + 1) for v in value]
    return str(value)


def dumps(value: Any) -> str:
    return json.dumps(jsonable(value), separators=(",", ":"), allow_nan=False)


def encode_text(msg: Message) -> str:
    """A ``sample`` or ``event`` message as a JSON text frame."""
    if msg.kind == "event":
        return dumps(msg.data)
    return dumps({"type": "sample", "vehicle": msg.vehicle, "topic": msg.topic,
                  "rx_t": msg.rx_t, "data": msg.data})


def encode_video(msg: Message) -> bytes:
    """A ``video`` message as a binary frame (header length, JSON header, JPEG)."""
    header = dict(msg.data)
    header.update(vehicle=msg.vehicle, topic=msg.topic, rx_t=msg.rx_t)
    head = dumps(header).encode("utf-8")
    return struct.pack(">I", len(head)) + head + msg.jpeg


def decode_video(frame: bytes) -> tuple[dict, bytes]:
    """Inverse of :func:`encode_video` (for tests and the benchmark)."""
    (n,) = struct.unpack(">I", frame[:4])
    return json.loads(frame[4:4 + n].decode("utf-8")), frame[4 + n:]
