"""The console's HTTP side: static UI, login, RPC proxy, mission files and the browser WebSocket.

``create_app(bridge, auth)`` builds the FastAPI app; it does no Zenoh I/O of its own beyond
calling ``bridge.call`` for RPCs (in a worker thread, the call blocks) and attaching each browser
to ``bridge.hub``.

Watching is open to anyone. Commands need an operator token (cookie ``rovnav_operator`` from
``POST /api/login``, or ``Authorization: Bearer <token>``): every RPC with a request body, except
a pattern preview (``pattern`` with ``upload`` false), which only computes waypoints. Reads (no
body) are open. A refused request answers 401 ``{"ok": false, "error": ...}``.
"""

from __future__ import annotations

import asyncio
import json
import logging
from importlib import resources
from typing import Any

from fastapi import FastAPI, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from starlette.concurrency import run_in_threadpool

from rovnav.errors import LinkError, RequestError

from rovnav_console import wire
from rovnav_console.auth import COOKIE_NAME, OperatorAuth
from rovnav_console.bridge import Bridge
from rovnav_console.missionfile import format_json, format_toml, parse_mission

log = logging.getLogger("rovnav.console.app")

MAX_RPC_TIMEOUT_S = 30.0  # calibration takes its duration plus a margin


def _error(status: int, text: str, **extra: Any) -> JSONResponse:
    return JSONResponse({"ok": False, "error": text, **extra}, status_code=status)


def _token(request: Request | WebSocket) -> str | None:
    header = request.headers.get("authorization", "")
    if header.lower().startswith("bearer "):
        return header[7:].strip()
    return request.cookies.get(COOKIE_NAME)


def needs_operator(name: str, body: dict | None) -> bool:
    """True if this RPC changes something (so it needs an operator)."""
    if body is None:
        return False  # a read of the current value
    if name == "pattern" and body.get("upload") is False:
        return False  # a preview: the pilot only computes waypoints
    return True


async def _json_body(request: Request) -> tuple[Any, JSONResponse | None]:
    raw = await request.body()
    if not raw.strip():
        return None, None
    try:
        return json.loads(raw), None
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        return None, _error(400, f"request body is not valid JSON: {err}")


def create_app(bridge: Bridge, auth: OperatorAuth) -> FastAPI:
    app = FastAPI(title="rovnav console", docs_url=None, redoc_url=None)
    static_dir = resources.files("rovnav_console") / "static"
    app.mount("/static", StaticFiles(directory=str(static_dir)), name="static")
    app.state.bridge = bridge
    app.state.auth = auth

    @app.get("/")
    async def index() -> FileResponse:
        return FileResponse(str(static_dir / "index.html"), headers={"Cache-Control": "no-cache"})

    @app.get("/api/info")
    async def info(request: Request) -> dict:
        return {"ok": True, "authenticated": auth.check(_token(request)),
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
        locked = auth.locked_for_s()
        if locked > 0:
            return _error(429, f"too many wrong passwords: try again in {locked:.0f} s")
        token = auth.login(password)
        if token is None:
            return _error(401, "wrong operator password")
        resp = JSONResponse({"ok": True, "token": token})
        resp.set_cookie(COOKIE_NAME, token, httponly=True, samesite="strict",
                        max_age=int(auth.token_ttl_s))
        return resp

    @app.post("/api/logout")
    async def logout(request: Request) -> Response:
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
        if needs_operator(name, body) and not auth.check(_token(request)):
            return _error(401, "operator login required to send commands")
        if timeout_s is not None and not 0.1 <= timeout_s <= MAX_RPC_TIMEOUT_S:
            return _error(400, f"timeout_s must be 0.1..{MAX_RPC_TIMEOUT_S} s, got {timeout_s}")
        try:
            reply = await run_in_threadpool(bridge.call, service, name, body, vehicle, timeout_s)
        except RequestError as exc:
            return _error(400, str(exc))
        except LinkError as exc:
            return _error(504, f"{exc} (is the {service} service running?)")
        return JSONResponse(wire.jsonable(reply))

    @app.post("/api/mission/parse")
    async def mission_parse(request: Request) -> Response:
        body, err = await _json_body(request)
        if err is not None:
            return err
        if not isinstance(body, dict) or not isinstance(body.get("text"), str):
            return _error(400, "send {\"text\": file contents, \"filename\": name}")
        try:
            mission = parse_mission(body["text"], str(body.get("filename", "")))
        except RequestError as exc:
            return _error(400, str(exc))
        return JSONResponse({"ok": True, "mission": mission})

    @app.post("/api/mission/format")
    async def mission_format(request: Request) -> Response:
        body, err = await _json_body(request)
        if err is not None:
            return err
        if not isinstance(body, dict):
            return _error(400, "send {\"mission\": {...}, \"format\": \"json\"|\"toml\"}")
        fmt = body.get("format", "json")
        if fmt not in ("json", "toml"):
            return _error(400, f"format must be json or toml, got {fmt!r}")
        try:
            text = (format_toml if fmt == "toml" else format_json)(body.get("mission"))
        except RequestError as exc:
            return _error(400, str(exc))
        media = "application/toml" if fmt == "toml" else "application/json"
        return Response(text, media_type=media)

    @app.websocket("/ws")
    async def ws(websocket: WebSocket) -> None:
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
