"""Request/reply over Zenoh queryables under ``rov/<v>/@rpc/<service>/<name>``.

A request is a msgpack map (or a UTF-8 JSON object, for hand-written clients), or no payload at
all (a read of the current value). Every request is bounded (:mod:`rovnav.bounds`: 64 KiB, no
duplicate or non-string keys, bounded nesting) and, when the RPC declares one, checked against
its schema (:mod:`rovnav.requests`: each field's type and range) before the handler runs; an
empty map ``{}`` is the same request as no payload: the handler gets None (a read, where the
RPC has one). The reply is always a map with ``ok``: ``{"ok": true, ...}`` or ``{"ok": false,
"error": "why"}`` (a schema refusal names the field first); it is encoded like the request
(JSON for JSON). A handler raises :class:`rovnav.errors.RequestError` to refuse (its ``fields``
go into the error reply); any other exception becomes an ``internal error`` reply and is logged,
so a caller never waits on silence.

Handlers may block (wait for a MSG_ACK, collect seconds of samples): :func:`serve` with a
``pool`` runs them there, and Zenoh's callback thread only hands the query over. Zenoh calls one
queryable's callback one query at a time, so a handler blocking on that thread would hold every
later query of the same RPC behind it (a second ``calibrate`` could not even be refused).
:class:`rovnav.service.ServiceShell` always serves with its pool.
"""

from __future__ import annotations

import json
import logging
from concurrent.futures import Executor
from typing import Any, Callable

import zenoh

from rovnav.bounds import loads_json, unpack_bounded
from rovnav.errors import LinkError, MessageError, RequestError
from rovnav.messages import pack, unpack
from rovnav.requests import Record, validate

log = logging.getLogger(__name__)

Handler = Callable[[dict | None], dict]


def parse_request(raw: bytes | None) -> tuple[dict | None, bool]:
    """Decode a request payload; returns ``(request, is_json)``."""
    if not raw:
        return None, False
    is_json = raw[:1] == b"{"
    try:
        value = loads_json(raw) if is_json else unpack_bounded(raw)
    except MessageError as err:
        raise RequestError(f"request refused: {err}") from err
    if not isinstance(value, dict):
        raise RequestError(f"request must be a map, got {type(value).__name__}")
    return value, is_json


def encode_reply(reply: dict, as_json: bool) -> bytes:
    if as_json:
        return json.dumps(reply, default=_json_default).encode("utf-8")
    return pack(reply)


def _json_default(value: Any) -> Any:
    if isinstance(value, (bytes, bytearray)):
        return value.hex()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def handle(handler: Handler, raw: bytes | None,
           schema: Record | None = None) -> tuple[dict, bool]:
    """Run one request through ``handler`` (after checking it against ``schema``, if any);
    never raises."""
    is_json = raw is not None and raw[:1] == b"{"
    try:
        request, is_json = parse_request(raw)
        if not request:
            request = None  # ``{}`` is a read, like no payload: every handler reads on None
        elif schema is not None:
            validate(schema, request)
        result = handler(request) or {}
        reply = {"ok": True, **result}
    except RequestError as err:
        reply = {**getattr(err, "fields", {}), "ok": False, "error": str(err)}
    except Exception as err:  # noqa: BLE001 - an RPC must always answer
        log.exception("rpc handler failed")
        reply = {"ok": False, "error": f"internal error: {type(err).__name__}: {err}"}
    return reply, is_json


STOPPING_REPLY = {"ok": False, "error": "service is stopping"}


def serve(session: zenoh.Session, key: str, handler: Handler, pool: Executor | None = None,
          schema: Record | None = None) -> Any:
    """Declare a queryable on ``key`` that answers with ``handler``; returns the queryable.
    ``schema``: the request's declared fields (:func:`rovnav.requests.schema_for`).

    With ``pool`` the handler runs in it; a query that arrives after the pool was shut down is
    answered :data:`STOPPING_REPLY` without running the handler. Without ``pool`` the handler
    runs on Zenoh's callback thread and must not block."""

    def answer(query: zenoh.Query, raw: bytes | None, body: dict | None = None) -> None:
        if body is None:
            body, is_json = handle(handler, raw, schema)
        else:
            is_json = raw is not None and raw[:1] == b"{"
        try:
            query.reply(key, encode_reply(body, is_json))
        except zenoh.ZError as err:
            log.warning("could not reply on %s: %s", key, err)
        finally:
            query.drop()  # ends the reply stream now, not when the object is collected

    def on_query(query: zenoh.Query) -> None:
        raw = query.payload.to_bytes() if query.payload is not None else None
        if pool is None:
            answer(query, raw)
            return
        try:
            pool.submit(answer, query, raw)
        except RuntimeError:  # the pool is shut down: the service is stopping
            answer(query, raw, STOPPING_REPLY)

    return session.declare_queryable(key, on_query)


def call(session: zenoh.Session, key: str, request: dict | None = None,
         timeout_s: float = 3.0) -> dict:
    """Send one request and return the first reply map; LinkError if nobody answers."""
    payload = pack(request) if request is not None else None
    kwargs: dict[str, Any] = {"timeout": timeout_s}
    if payload is not None:
        kwargs["payload"] = payload
    for reply in session.get(key, **kwargs):
        if reply.ok is None:
            continue
        try:
            value = unpack(reply.ok.payload.to_bytes())
        except MessageError as err:
            raise LinkError(f"unreadable reply from {key}: {err}") from err
        if isinstance(value, dict):
            return value
    raise LinkError(f"no reply from {key} within {timeout_s} s")
