"""The gateway's RPC handlers: ``navmodule``, ``status`` and ``surface``.

``navmodule`` waits up to a second for the module's MSG_ACK, so it is served from a small
worker pool (:func:`serve_in_workers`) instead of Zenoh's callback thread, which also carries
the thruster demands and must never be held up.
"""

from __future__ import annotations

import logging
import math
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Callable

import zenoh

from rovnav import rpc
from rovnav.errors import LinkError, RequestError

from rovnav_gateway.can_link import AckWaiter
from rovnav_gateway.navmodule_core import NavModuleDecoder
from rovnav_gateway.navmodule_requests import RefusedError, command_frame

ACK_TIMEOUT_S = 1.0
SURFACE_PA_RANGE = (50_000.0, 150_000.0)  # any plausible atmosphere, with margin
log = logging.getLogger("rovnav.sensor-gateway.rpc")


class GatewayRpc:
    """Handlers taking the decoded request (or None) and returning the reply fields.

    ``send(frame_id, data)`` puts one CAN frame on the bus (LinkError if it cannot);
    ``counters()`` gives ``{"can": {...}, "icb": {...}}``.
    """

    def __init__(self, decoder: NavModuleDecoder, waiter: AckWaiter, send: Callable[[int, bytes], None],
                 counters: Callable[[], dict], ack_timeout_s: float = ACK_TIMEOUT_S):
        self.decoder, self.waiter, self.send = decoder, waiter, send
        self.counters, self.ack_timeout_s = counters, ack_timeout_s

    def navmodule(self, request: dict | None) -> dict:
        # validate before taking a token, so a bad request costs nothing and sends nothing
        command = command_frame(request, 0).command
        token = self.waiter.expect(command)
        frame = command_frame(request, token)
        try:
            self.send(frame.frame_id, frame.data)
        except LinkError as err:
            self.waiter.cancel(token, frame.command)
            raise RequestError(str(err)) from err
        ack = self.waiter.wait(token, frame.command, self.ack_timeout_s)
        if ack is None:
            raise RequestError(f"no MSG_ACK from the navigation module within {self.ack_timeout_s:g} s "
                               f"({frame.command}, token {token})")
        if not ack.accepted:
            raise RefusedError(ack.result, ack.value)
        return {"command": frame.command, "result": ack.result, "value": ack.value, "token": token}

    def status(self, request: dict | None) -> dict:
        return self.counters()

    def surface(self, request: dict | None) -> dict:
        if request is None:
            return {"surface_pa": self.decoder.scaling.surface_pa}
        value = request.get("surface_pa")
        lo, hi = SURFACE_PA_RANGE
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                or not lo <= value <= hi:
            raise RequestError(f"surface_pa must be a number of Pa in [{lo:g}, {hi:g}], got {value!r}")
        self.decoder.set_surface_pa(float(value))
        return {"surface_pa": float(value)}


def answer(handler: rpc.Handler, raw: bytes | None) -> tuple[dict, bool]:
    """Like :func:`rovnav.rpc.handle`, but a module refusal also carries ``result``/``value``."""
    is_json = raw is not None and raw[:1] == b"{"
    try:
        request, is_json = rpc.parse_request(raw)
        return {"ok": True, **(handler(request) or {})}, is_json
    except RefusedError as err:
        return {"ok": False, "error": str(err), "result": err.result, "value": err.value}, is_json
    except RequestError as err:
        return {"ok": False, "error": str(err)}, is_json
    except Exception as err:  # noqa: BLE001 - an RPC must always answer
        log.exception("rpc handler failed")
        return {"ok": False, "error": f"internal error: {type(err).__name__}: {err}"}, is_json


def serve_in_workers(session: zenoh.Session, key: str, handler: rpc.Handler,
                     pool: ThreadPoolExecutor) -> Any:
    """A queryable on ``key`` whose ``handler`` runs in ``pool``; returns the queryable."""

    def reply(query: zenoh.Query, raw: bytes | None) -> None:
        body, is_json = answer(handler, raw)
        try:
            query.reply(key, rpc.encode_reply(body, is_json))
        except zenoh.ZError as err:
            log.warning("could not reply on %s: %s", key, err)
        finally:
            query.drop()

    def on_query(query: zenoh.Query) -> None:
        raw = query.payload.to_bytes() if query.payload is not None else None
        try:
            pool.submit(reply, query, raw)
        except RuntimeError:  # pool shut down: the service is stopping
            reply(query, raw)

    return session.declare_queryable(key, on_query)
