"""The JSON form of a msgpack payload, as recordings and the Foxglove bridge carry it.

JSON has no bytes and no ``inf``/``NaN``, msgpack has both. The JSON form keeps every value
that JSON can carry as it is and:

- bytes become base64 strings (RFC 4648, with padding);
- a non-finite float becomes ``null``;
- each such place is named in one extra top-level member ``_restore``:
  ``{"bytes": ["/jpeg"], "nonfinite": {"/state_age_s": "inf"}}`` (JSON Pointers, RFC 6901),
  so :func:`from_json` gives back the msgpack value exactly. ``_restore`` is left out when
  nothing needs restoring.

Only maps with string keys at the top can take this form; anything else (another msgpack
type at the top, integer keys, extension types, a payload that is not msgpack) has none, and
:func:`to_json` returns None for it (the recording keeps such payloads as base64, see
:mod:`rovnav_recorder.mcapfile`).
"""

from __future__ import annotations

import base64
import json
import math
from typing import Any

from rovnav.errors import MessageError
from rovnav.messages import unpack

RESTORE = "_restore"
MAX_DEPTH = 64  # deeper values are refused rather than recursed into
_NONFINITE = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}


class NotJson(ValueError):
    """The value has no JSON form (non-string keys, extension types, too deep)."""


def _pointer_part(key: str) -> str:
    return key.replace("~", "~0").replace("/", "~1")


def _convert(value: Any, path: str, restore: dict, depth: int) -> Any:
    if depth > MAX_DEPTH:
        raise NotJson(f"nested deeper than {MAX_DEPTH} at {path or '/'}")
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        if math.isfinite(value):
            return value
        restore.setdefault("nonfinite", {})[path] = (
            "nan" if math.isnan(value) else "inf" if value > 0 else "-inf")
        return None
    if isinstance(value, (bytes, bytearray)):
        restore.setdefault("bytes", []).append(path)
        return base64.b64encode(bytes(value)).decode("ascii")
    if isinstance(value, (list, tuple)):
        if all(type(v) is int or (type(v) is float and math.isfinite(v)) for v in value):
            return list(value)  # the common case (vectors, covariances): nothing to convert
        return [_convert(v, f"{path}/{i}", restore, depth + 1) for i, v in enumerate(value)]
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise NotJson(f"map key {k!r} at {path or '/'} is not a string")
            out[k] = _convert(v, f"{path}/{_pointer_part(k)}", restore, depth + 1)
        return out
    raise NotJson(f"{type(value).__name__} at {path or '/'} has no JSON form")


def json_value(value: Any) -> dict:
    """The JSON form (a dict) of a decoded msgpack map; NotJson if it has none."""
    if not isinstance(value, dict):
        raise NotJson(f"a {type(value).__name__} at the top, not a map")
    if RESTORE in value:
        raise NotJson(f"the payload has a {RESTORE!r} field of its own")
    restore: dict = {}
    out = _convert(value, "", restore, 0)
    if restore:
        out[RESTORE] = restore
    return out


def to_json(payload: bytes) -> bytes | None:
    """UTF-8 JSON of a msgpack payload, or None when it has no JSON form."""
    try:
        value = json_value(unpack(payload))
    except (MessageError, NotJson):
        return None
    return json.dumps(value, separators=(",", ":"), allow_nan=False).encode("utf-8")


def _parts(pointer: str) -> list[str]:
    if not pointer:
        return []
    if not pointer.startswith("/"):
        raise MessageError(f"{RESTORE}: {pointer!r} is not a JSON Pointer")
    return [p.replace("~1", "/").replace("~0", "~") for p in pointer[1:].split("/")]


def _replace(doc: dict, pointer: str, make: Any) -> None:
    parts = _parts(pointer)
    if not parts:
        raise MessageError(f"{RESTORE}: the top-level value cannot be restored")
    parent: Any = doc
    try:
        for part in parts[:-1]:
            parent = parent[int(part)] if isinstance(parent, list) else parent[part]
        last: Any = int(parts[-1]) if isinstance(parent, list) else parts[-1]
        parent[last] = make(parent[last])
    except (KeyError, IndexError, ValueError, TypeError) as err:
        raise MessageError(f"{RESTORE}: {pointer!r} does not name a value: {err}") from err


def from_json_value(doc: Any) -> dict:
    """The msgpack map a JSON form stands for (``_restore`` applied and removed)."""
    if not isinstance(doc, dict):
        raise MessageError("a recorded JSON message must be an object")
    doc = dict(doc)
    restore = doc.pop(RESTORE, None) or {}
    if not isinstance(restore, dict):
        raise MessageError(f"{RESTORE} must be an object")
    for pointer in restore.get("bytes", []):
        _replace(doc, pointer, lambda v: base64.b64decode(v, validate=True))
    for pointer, name in dict(restore.get("nonfinite", {})).items():
        if name not in _NONFINITE:
            raise MessageError(f"{RESTORE}: {name!r} is not inf, -inf or nan")
        _replace(doc, pointer, lambda _v, n=name: _NONFINITE[n])
    return doc


def from_json(data: bytes) -> dict:
    try:
        doc = json.loads(data)
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise MessageError(f"not JSON: {err}") from err
    return from_json_value(doc)
