"""The console's HTTP side: static UI, login, RPC proxy, control, mission files and the browser
WebSocket.

``create_app(bridge, auth)`` builds the FastAPI app; it does no Zenoh I/O of its own beyond
calling ``bridge.call`` for RPCs (in a worker thread, the call blocks), ``bridge.control`` for
who holds control, and attaching each browser to ``bridge.hub``.

The doors (doors.py): watching is open to anyone. Reads are an explicit list (``read`` RPCs of
the registry, with an empty body) and run in their own small pool with a short timeout, so a
crowd of slow anonymous reads never delays an operator. Everything else is a command and needs
an operator token (cookie ``rovnav_operator`` from ``POST /api/login``, or ``Authorization:
Bearer <token>``) and control of the vehicle (control.py). Every POST with a body must say
``Content-Type: application/json``; a POST or WebSocket whose ``Origin`` is not the console's own
is refused (403). Refusals answer ``{"ok": false, "error": ...}``.
"""

from __future__ import annotations

import asyncio
import json
import logging
from importlib import resources
from typing import Any, Iterable

import anyio

from fastapi import FastAPI, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles

from rovnav.errors import LinkError, RequestError

from rovnav_console import wire
from rovnav_console.auth import COOKIE_NAME, OperatorAuth
from rovnav_console.bridge import Bridge
from rovnav_console.doors import OriginPolicy, is_json_content_type, needs_operator
from rovnav_console.missionfile import FORMATS, format_mission, origin_from, parse_mission

log = logging.getLogger("rovnav.console.app")

MAX_RPC_TIMEOUT_S = 30.0  # calibration takes its duration plus a margin
# Anonymous reads: a few at a time, a short wait each, and a bounded queue; beyond it they are
# refused (503) rather than queued, so they cost operators nothing.
ANON_READ_WORKERS = 4
ANON_READ_QUEUE = 16
ANON_READ_TIMEOUT_S = 3.0
OPERATOR_WORKERS = 16


def _error(status: int, text: str, **extra: Any) -> JSONResponse:
    return JSONResponse({"ok": False, "error": text, **extra}, status_code=status)


def _token(request: Request | WebSocket) -> str | None:
    header = request.headers.get("authorization", "")
    if header.lower().startswith("bearer "):
        return header[7:].strip()
    return request.cookies.get(COOKIE_NAME)


def _client(request: Request | WebSocket) -> str:
    return request.client.host if request.client else "?"


async def _json_body(request: Request) -> tuple[Any, JSONResponse | None]:
    raw = await request.body()
    if not raw.strip():
        return None, None
    if not is_json_content_type(request.headers.get("content-type")):
        return None, _error(415, "send the body as Content-Type: application/json")
    try:
        return json.loads(raw), None
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        return None, _error(400, f"request body is not valid JSON: {err}")


def create_app(bridge: Bridge, auth: OperatorAuth, allowed_origins: Iterable[str] = ()) -> FastAPI:
    app = FastAPI(title="rovnav console", docs_url=None, redoc_url=None)
    static_dir = resources.files("rovnav_console") / "static"
    app.mount("/static", StaticFiles(directory=str(static_dir)), name="static")
    app.state.bridge = bridge
    app.state.auth = auth
    origins = OriginPolicy(allowed_origins)
    control = bridge.control
    anon_limiter = anyio.CapacityLimiter(ANON_READ_WORKERS)
    operator_limiter = anyio.CapacityLimiter(OPERATOR_WORKERS)
    anon_busy = [0]  # anonymous reads admitted and not finished (one event loop: no lock)

    @app.middleware("http")
    async def same_origin_only(request: Request, call_next):
        if request.method not in ("GET", "HEAD", "OPTIONS"):
            why = origins.check(request.headers.get("origin"), request.headers.get("host"),
                                request.url.scheme)
            if why is not None:
                return _error(403, why)
        return await call_next(request)

    def operator_session(request: Request) -> str | None:
        return auth.session_id(_token(request))

    def holder_name(request: Request) -> str:
        return f"operator at {_client(request)} on console {control.console_id}"

    @app.get("/")
    async def index() -> FileResponse:
        return FileResponse(str(static_dir / "index.html"), headers={"Cache-Control": "no-cache"})

    @app.get("/api/info")
    async def info(request: Request) -> dict:
        session = operator_session(request)
        return {"ok": True, "authenticated": session is not None, "session": session,
                "control": control.snapshot(),
                **bridge.alive_message("info"), "dropped": dict(bridge.dropped),
                "received": bridge.received, "clients": bridge.hub.clients,
                "video_subscriptions": bridge.video_subscriptions()}

    @app.post("/api/login")
    async def login(request: Request) -> Response:
        body, err = await _json_body(request)
        if err is not None:
            return err
        password = body.get("password") if isinstance(body, dict) else None
        if not isinstance(password, str):
            return _error(400, "send {\"password\": \"...\"}")
        client = _client(request)
        locked = auth.locked_for_s(client)
        if locked > 0:
            return _error(429, f"too many wrong passwords from {client}: try again in {locked:.0f} s")
        token = auth.login(password, client)
        if token is None:
            return _error(401, "wrong operator password")
        resp = JSONResponse({"ok": True, "token": token, "session": auth.session_id(token)})
        resp.set_cookie(COOKIE_NAME, token, httponly=True, samesite="strict",
                        secure=request.url.scheme == "https", max_age=int(auth.token_ttl_s))
        return resp

    @app.post("/api/logout")
    async def logout(request: Request) -> Response:
        control.release(operator_session(request))
        auth.logout(_token(request))
        resp = JSONResponse({"ok": True})
        resp.delete_cookie(COOKIE_NAME)
        return resp

    @app.post("/api/rpc/{service}/{name}")
    async def rpc_proxy(service: str, name: str, request: Request,
                        vehicle: str | None = None, timeout_s: float | None = None) -> Response:
        body, err = await _json_body(request)
        if err is not None:
            return err
        if body is not None and not isinstance(body, dict):
            return _error(400, f"request must be a JSON object, got {type(body).__name__}")
        if timeout_s is not None and not 0.1 <= timeout_s <= MAX_RPC_TIMEOUT_S:
            return _error(400, f"timeout_s must be 0.1..{MAX_RPC_TIMEOUT_S} s, got {timeout_s}")
        session = operator_session(request)
        if needs_operator(service, name, body):
            if session is None:
                return _error(401, "operator login required to send commands")
            why = control.may_command(session, holder_name(request), service, name, body)
            if why is not None:
                return _error(409, why, control=control.snapshot())
        anonymous = session is None
        if anonymous:
            if anon_busy[0] >= ANON_READ_QUEUE:
                return _error(503, "console busy with reads: try again shortly")
            timeout_s = min(timeout_s or ANON_READ_TIMEOUT_S, ANON_READ_TIMEOUT_S)
        anon_busy[0] += anonymous
        try:
            reply = await anyio.to_thread.run_sync(
                bridge.call, service, name, body, vehicle, timeout_s,
                limiter=anon_limiter if anonymous else operator_limiter)
        except RequestError as exc:
            return _error(400, str(exc))
        except LinkError as exc:
            return _error(504, f"{exc} ({bridge.unreachable_hint(service)})")
        finally:
            anon_busy[0] -= anonymous
        return JSONResponse(wire.jsonable(reply))

    @app.post("/api/control")
    async def control_change(request: Request) -> Response:
        """``{"take": true}`` takes control (from whoever holds it), ``{"take": false}`` gives
        it up; the reply is who holds it now."""
        body, err = await _json_body(request)
        if err is not None:
            return err
        session = operator_session(request)
        if session is None:
            return _error(401, "operator login required to take control")
        take = body.get("take") if isinstance(body, dict) else None
        if not isinstance(take, bool):
            return _error(400, "send {\"take\": true} or {\"take\": false}")
        snap = control.take(session, holder_name(request)) if take else control.release(session)
        return JSONResponse({"ok": True, **snap})

    @app.post("/api/heartbeat")
    async def heartbeat(request: Request, vehicle: str | None = None) -> Response:
        """A logged-in page's "operator here", once a second: put on ``operator/heartbeat``
        for the pilot's failsafe (rov/<v>/operator/heartbeat, docs/api.md)."""
        body, err = await _json_body(request)
        if err is not None:
            return err
        if not auth.check(_token(request)):
            return _error(401, "operator login required")
        target = body.get("vehicle") if isinstance(body, dict) else None
        try:
            bridge.operator_heartbeat(target if isinstance(target, str) and target else vehicle)
        except RequestError as exc:
            return _error(400, str(exc))
        return JSONResponse({"ok": True})

    @app.post("/api/mission/parse")
    async def mission_parse(request: Request) -> Response:
        body, err = await _json_body(request)
        if err is not None:
            return err
        if not isinstance(body, dict) or not isinstance(body.get("text"), str):
            return _error(400, "send {\"text\": file contents, \"filename\": name}")
        try:
            mission = parse_mission(body["text"], str(body.get("filename", "")),
                                    origin_from(body.get("origin")))
        except RequestError as exc:
            return _error(400, str(exc))
        return JSONResponse({"ok": True, "mission": mission})

    @app.post("/api/mission/format")
    async def mission_format(request: Request) -> Response:
        body, err = await _json_body(request)
        if err is not None:
            return err
        if not isinstance(body, dict):
            return _error(400, "send {\"mission\": {...}, \"format\": \"json\"|\"toml\"|\"plan\"|\"wpl\"}")
        fmt = body.get("format", "json")
        if fmt not in FORMATS:
            return _error(400, f"format must be one of {', '.join(FORMATS)}, got {fmt!r}")
        try:
            text, media = format_mission(body.get("mission"), fmt, origin_from(body.get("origin")))
        except RequestError as exc:
            return _error(400, str(exc))
        return Response(text, media_type=media)

    @app.websocket("/ws")
    async def ws(websocket: WebSocket) -> None:
        why = origins.check(websocket.headers.get("origin"), websocket.headers.get("host"),
                            websocket.url.scheme)
        if why is not None:
            log.warning("browser socket refused: %s", why)
            await websocket.close(code=1008, reason=why[:120])
            return
        await websocket.accept()
        await serve_browser(websocket, bridge)

    return app


async def serve_browser(websocket: WebSocket, bridge: Bridge) -> None:
    """Pump one browser's outbox until it disconnects."""
    loop = asyncio.get_running_loop()
    wake = asyncio.Event()

    def notify() -> None:
        loop.call_soon_threadsafe(wake.set)

    box = bridge.attach(notify)
    sender = asyncio.create_task(_send_loop(websocket, box, wake, bridge))
    try:
        while True:
            event = await websocket.receive()
            if event["type"] == "websocket.disconnect":
                break
            if event.get("text"):  # binary frames from a browser mean nothing: ignored
                _on_browser_message(bridge, box, event["text"])
    except WebSocketDisconnect:
        pass
    except RuntimeError as err:  # receive after close
        log.debug("browser socket ended: %s", err)
    finally:
        bridge.detach(box)
        sender.cancel()
        try:
            await sender
        except (asyncio.CancelledError, Exception):  # noqa: BLE001 - the socket is gone anyway
            pass


def _on_browser_message(bridge: Bridge, box, text: str) -> None:
    try:
        msg = json.loads(text)
    except json.JSONDecodeError:
        return  # a browser's garbage changes nothing
    if not isinstance(msg, dict):
        return
    if msg.get("type") == "ack":
        box.ack_video(str(msg.get("vehicle")), str(msg.get("topic")))
    elif msg.get("type") == "select":
        vehicle = msg.get("vehicle")
        bridge.select(box, vehicle if isinstance(vehicle, str) and vehicle else None)


async def _send_loop(websocket: WebSocket, box, wake: asyncio.Event, bridge: Bridge) -> None:
    await websocket.send_text(wire.dumps(bridge.alive_message("hello")))
    await websocket.send_text(wire.dumps({"type": "control", "reason": "hello",
                                          "previous": None, **bridge.control.snapshot()}))
    while True:
        wake.clear()  # before take(): a sample offered after take() sets it again
        msgs, wait_s = box.take()
        for msg in msgs:
            if msg.kind == "video":
                await websocket.send_bytes(wire.encode_video(msg))
            else:
                await websocket.send_text(wire.encode_text(msg))
        if msgs:
            continue
        try:
            await asyncio.wait_for(wake.wait(), timeout=wait_s)
        except TimeoutError:
            pass
