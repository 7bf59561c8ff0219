"""Which MCAP channels a sample is written to, and the payload a recorded message stands for
(pure: the file I/O is :mod:`rovnav_recorder.mcapfile`'s).

Every channel is ``json`` (Foxglove and Lichtblick read json, not msgpack). For a sample on
key K:

- a payload valid for K's rovnav schema: topic K, schema ``rovnav.messages.<Type>``, the JSON
  form (:mod:`rovnav_recorder.jsonform`); video frames instead as ``foxglove.CompressedImage``;
- another payload with a JSON form (a third-party key, or a map that does not match K's
  schema): topic K, no schema;
- a payload with no JSON form (not msgpack, integer keys...): topic K, schema
  ``rovnav.RawPayload``: ``{"payload_base64": ...}``;
- plus the derived well-known messages (:mod:`rovnav_recorder.foxglove_view`) on
  ``rov/<v>/foxglove/...`` channels marked ``rovnav.derived``, which replay skips.

Recordings made before the JSON layout (``msgpack`` channels) are read as they are.
"""

from __future__ import annotations

import base64
import functools
import json
from dataclasses import dataclass

from rovnav.errors import MessageError
from rovnav.messages import SCHEMAS, from_dict, pack, unpack
from rovnav.registry import schema_class

from rovnav_recorder import foxglove_schemas as fx
from rovnav_recorder import foxglove_view as view
from rovnav_recorder.jsonform import NotJson, from_json, json_value
from rovnav_recorder.schemas import json_schema, schema_name

JSON = "json"
MSGPACK = "msgpack"  # the encoding of recordings made before the JSON layout
RAW_SCHEMA = "rovnav.RawPayload"
DERIVED_META = {"rovnav.derived": "true"}
_RAW_DOC = {"title": RAW_SCHEMA, "type": "object", "required": ["payload_base64"],
            "description": "a payload with no JSON form, as published (base64)",
            "properties": {"payload_base64": {"type": "string", "contentEncoding": "base64"}}}
_ROVNAV = {schema_name(cls): cls for cls in SCHEMAS}


@dataclass(frozen=True)
class Entry:
    topic: str
    schema: str | None  # None: schemaless JSON
    data: bytes
    derived: bool = False


def _dumps(doc: dict) -> bytes:
    return json.dumps(doc, separators=(",", ":"), allow_nan=False).encode("utf-8")


def schema_data(name: str) -> bytes:
    """The JSON Schema bytes of a schema name this layout uses."""
    if name in fx.SCHEMAS:
        return fx.schema_bytes(name)
    if name == RAW_SCHEMA:
        return json.dumps(_RAW_DOC, sort_keys=True).encode("utf-8")
    if name in _ROVNAV:
        return json_schema(_ROVNAV[name])
    raise KeyError(name)


@functools.lru_cache(maxsize=4096)
def _schema_class(key: str) -> type | None:
    return schema_class(key)  # the registry matches patterns: once per key, not per sample


def entries(key: str, payload: bytes, log_time_ns: int) -> list[Entry]:
    """The messages one sample on ``key`` is recorded as."""
    try:
        value = unpack(payload)
        doc = json_value(value)
    except (MessageError, NotJson):
        return [Entry(key, RAW_SCHEMA,
                      _dumps({"payload_base64": base64.b64encode(payload).decode("ascii")}))]
    cls = _schema_class(key)
    schema = None
    if cls is not None:
        try:
            from_dict(cls, value)
            schema = schema_name(cls)
        except MessageError:
            pass  # kept, on the key's schemaless channel
    out = []
    image = view.video_image(value) if schema == "rovnav.messages.VideoFrame" else None
    if image is not None:
        out.append(Entry(key, fx.COMPRESSED_IMAGE, _dumps(image)))
    else:
        out.append(Entry(key, schema, _dumps(doc)))
    if schema is not None:
        _, vehicle, suffix = key.split("/", 2)
        out.extend(Entry(d.topic, d.schema, _dumps(d.doc), derived=True)
                   for d in view.derived(vehicle, suffix, value, log_time_ns))
    return out


def mission_entry(vehicle: str, mission: dict, log_time_ns: int) -> Entry | None:
    scene = view.mission_scene(vehicle, mission, log_time_ns / 1e9)
    return None if scene is None else Entry(scene.topic, scene.schema, _dumps(scene.doc), True)


def payload_of(schema: str | None, encoding: str, data: bytes) -> bytes:
    """The published payload a recorded message stands for; MessageError if unreadable."""
    if encoding == MSGPACK:
        return bytes(data)
    if encoding != JSON:
        raise MessageError(f"message encoding {encoding!r} is not one rovnav records")
    if schema == RAW_SCHEMA:
        try:
            return base64.b64decode(json.loads(data)["payload_base64"], validate=True)
        except (ValueError, KeyError, TypeError) as err:
            raise MessageError(f"bad {RAW_SCHEMA} message: {err}") from err
    if schema == fx.COMPRESSED_IMAGE:
        try:
            doc = json.loads(data)
        except ValueError as err:
            raise MessageError(f"not JSON: {err}") from err
        return pack(view.video_payload(doc))
    return pack(from_json(data))
