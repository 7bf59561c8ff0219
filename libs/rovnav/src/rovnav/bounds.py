"""Structural bounds on every payload a rovnav service accepts from the network.

Before a request or a sample reaches a schema, its bytes must be one bounded document:

- at most ``MAX_PAYLOAD_BYTES`` (64 KiB; video frames have their own, larger, limit);
- maps with string keys only, each key once (a duplicate ``{"mode": "idle", "mode": "auto"}``
  is refused, not silently resolved to its last value as ``json`` and ``msgpack`` would);
- nested at most ``MAX_DEPTH`` containers deep, at most ``MAX_ITEMS`` entries per container;
- JSON without ``NaN``/``Infinity`` (not JSON, but Python's parser takes them).

Each breach raises :class:`rovnav.errors.MessageError` naming it, so a caller turns it into a
clear refusal instead of an ``internal error`` (a ``RecursionError`` deep in a handler) or seconds
spent walking a million-element array.

:class:`ClockGate` refuses a sample whose own time ``t`` is far from the receiver's clock: a
core that requires increasing time would otherwise stop for good after one sample stamped in
the far future.
"""

from __future__ import annotations

import json
import time
from typing import Any, Callable

import msgpack

from rovnav.errors import MessageError

MAX_PAYLOAD_BYTES = 64 * 1024
MAX_DEPTH = 8  # a mission is 3 deep (request -> waypoints -> waypoint)
MAX_ITEMS = 4096  # entries in any one list or map (a mission has at most 1000 waypoints)


def _pairs_to_dict(pairs: list[tuple[Any, Any]]) -> dict:
    out: dict = {}
    for key, value in pairs:
        if not isinstance(key, str):
            raise MessageError(f"map keys must be strings, got {type(key).__name__} {key!r}")
        if key in out:
            raise MessageError(f"duplicate key {key!r}")
        out[key] = value
    return out


def _refuse_constant(name: str) -> Any:
    raise MessageError(f"{name} is not a JSON number")


def _check_size(raw: bytes | bytearray | memoryview, max_bytes: int) -> None:
    if len(raw) > max_bytes:
        raise MessageError(f"payload is {len(raw)} bytes, more than the limit of {max_bytes}")


def loads_json(raw: bytes | bytearray | memoryview, max_bytes: int = MAX_PAYLOAD_BYTES) -> Any:
    """Parse one bounded JSON document (UTF-8); MessageError for anything else."""
    _check_size(raw, max_bytes)
    try:
        value = json.loads(bytes(raw).decode("utf-8"), object_pairs_hook=_pairs_to_dict,
                           parse_constant=_refuse_constant)
    except RecursionError as err:
        raise MessageError(f"payload nested more than {MAX_DEPTH} deep") from err
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise MessageError(f"payload is not valid JSON: {err}") from err
    check_structure(value)
    return value


def unpack_bounded(raw: bytes | bytearray | memoryview, max_bytes: int = MAX_PAYLOAD_BYTES) -> Any:
    """Decode one bounded msgpack value; MessageError for anything else."""
    _check_size(raw, max_bytes)
    try:
        value = msgpack.unpackb(bytes(raw), raw=False, strict_map_key=False,
                                object_pairs_hook=_pairs_to_dict,
                                max_array_len=MAX_ITEMS, max_map_len=MAX_ITEMS)
    except MessageError:
        raise
    except RecursionError as err:
        raise MessageError(f"payload nested more than {MAX_DEPTH} deep") from err
    except (msgpack.ExtraData, msgpack.FormatError, msgpack.StackError, ValueError,
            TypeError) as err:
        raise MessageError(f"payload is not valid msgpack: {err}") from err
    check_structure(value)
    return value


def _map_header_count(raw: bytes) -> int | None:
    """The entry count in the header of a top-level msgpack map, None if it is not a map."""
    first = raw[0]
    if 0x80 <= first <= 0x8F:
        return first & 0x0F
    if first == 0xDE and len(raw) >= 3:
        return int.from_bytes(raw[1:3], "big")
    if first == 0xDF and len(raw) >= 5:
        return int.from_bytes(raw[1:5], "big")
    return None


def unpack_sample(raw: bytes | bytearray | memoryview, max_bytes: int = MAX_PAYLOAD_BYTES) -> Any:
    """Decode one sample: :func:`unpack_bounded`'s limits at the cost of the C decoder alone
    (samples arrive at up to 905/s). Keys must be strings at every level and the top-level map
    must not repeat one (its header's count against the decoded map); nesting is bounded by
    msgpack's own stack limit and the size."""
    _check_size(raw, max_bytes)
    data = bytes(raw)
    try:
        value = msgpack.unpackb(data, raw=False, strict_map_key=True,
                                max_array_len=MAX_ITEMS, max_map_len=MAX_ITEMS)
    except (msgpack.ExtraData, msgpack.FormatError, msgpack.StackError, ValueError,
            TypeError, RecursionError) as err:
        raise MessageError(f"payload is not valid msgpack: {err}") from err
    if isinstance(value, dict) and _map_header_count(data) != len(value):
        raise MessageError("payload repeats a key")
    return value


def check_structure(value: Any, max_depth: int = MAX_DEPTH, max_items: int = MAX_ITEMS) -> None:
    """MessageError unless ``value`` nests at most ``max_depth`` containers deep, has at most
    ``max_items`` entries per container and string map keys only (walked without recursion)."""
    stack: list[tuple[Any, int]] = [(value, 1)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, dict):
            children = item.values()
            for key in item:
                if not isinstance(key, str):
                    raise MessageError(f"map keys must be strings, got {type(key).__name__} {key!r}")
        elif isinstance(item, (list, tuple)):
            children = item  # type: ignore[assignment]
        else:
            continue
        if depth > max_depth:
            raise MessageError(f"payload nested more than {max_depth} deep")
        if len(item) > max_items:
            raise MessageError(f"a container holds {len(item)} entries, more than {max_items}")
        stack.extend((child, depth + 1) for child in children
                     if isinstance(child, (dict, list, tuple)))


class ClockGate:
    """Refuses samples whose ``t`` (wall s) is more than ``max_offset_s`` from ``clock()``."""

    def __init__(self, max_offset_s: float, clock: Callable[[], float] = time.time):
        if not max_offset_s > 0:
            raise ValueError(f"max_offset_s must be > 0, got {max_offset_s!r}")
        self.max_offset_s, self.clock = float(max_offset_s), clock

    def accepts(self, t: Any) -> bool:
        """True if ``t`` is a number within ``max_offset_s`` of the receiver's clock now."""
        if isinstance(t, bool) or not isinstance(t, (int, float)):
            return False
        return abs(float(t) - self.clock()) <= self.max_offset_s  # False for NaN
