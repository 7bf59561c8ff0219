"""The two Foxglove WebSocket servers the bridge can serve through, behind one small interface.

- ``sdk`` (default): foxglove-sdk's server (maintained; subprotocol ``foxglove.sdk.v1``, which
  current Foxglove and Lichtblick speak);
- ``websocket.v1``: the ``foxglove-websocket`` package's server (subprotocol
  ``foxglove.websocket.v1`` of the ws-protocol spec), for clients that only know that name, such
  as Lichtblick releases before its foxglove.sdk.v1 support. Same messages on the wire.

Both take ``open_channel(topic, schema_name, schema_bytes, metadata)`` -> handle and
``log(handle, data, log_time_ns)``, callable from any thread.
"""

from __future__ import annotations

import asyncio
import json
import logging
import threading
from typing import Any

PROTOCOLS = ("sdk", "websocket.v1")
log = logging.getLogger("rovnav.foxglove")


class SdkServer:
    def __init__(self, host: str, port: int, name: str = "rovnav"):
        import foxglove

        self._fx = foxglove
        self.context = foxglove.Context()
        self._server = foxglove.start_server(name=name, host=host, port=port,
                                             context=self.context)
        self.port = int(self._server.port)
        self._channels: list[Any] = []

    def open_channel(self, topic: str, schema_name: str | None, schema: bytes | None,
                     metadata: dict[str, str]) -> Any:
        fx_schema = None if schema_name is None else self._fx.Schema(
            name=schema_name, encoding="jsonschema", data=schema or b"")
        channel = self._fx.Channel(topic, message_encoding="json", schema=fx_schema,
                                   context=self.context, metadata=metadata or None)
        self._channels.append(channel)
        return channel

    def log(self, handle: Any, data: bytes, log_time_ns: int) -> None:
        handle.log(data, log_time=log_time_ns)

    def stop(self) -> None:
        for channel in self._channels:
            channel.close()
        self._server.stop()


class WsProtocolServer:
    """foxglove-websocket's asyncio server on an event loop of its own thread."""

    def __init__(self, host: str, port: int, name: str = "rovnav"):
        from foxglove_websocket.server import FoxgloveServer

        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, name="foxglove-ws",
                                        daemon=True)
        self._thread.start()

        async def start() -> tuple[Any, int]:
            server = FoxgloveServer(host, port, name, supported_encodings=["json"])
            server.start()
            ws = await server.wait_opened()
            return server, int(ws.sockets[0].getsockname()[1])

        self._server, self.port = self._call(start(), timeout_s=10.0)

    def _call(self, coro: Any, timeout_s: float = 5.0) -> Any:
        return asyncio.run_coroutine_threadsafe(coro, self._loop).result(timeout_s)

    def open_channel(self, topic: str, schema_name: str | None, schema: bytes | None,
                     metadata: dict[str, str]) -> Any:
        # the spec's channels have no metadata field; a schemaless channel gets an empty schema
        return self._call(self._server.add_channel({
            "topic": topic, "encoding": "json", "schemaName": schema_name or "",
            "schema": (schema or b"").decode("utf-8") or json.dumps({}),
            "schemaEncoding": "jsonschema"}))

    def log(self, handle: Any, data: bytes, log_time_ns: int) -> None:
        asyncio.run_coroutine_threadsafe(
            self._server.send_message(handle, log_time_ns, data), self._loop)

    def stop(self) -> None:
        async def close() -> None:
            self._server.close()
            await self._server.wait_closed()

        try:
            self._call(close())
        finally:
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(timeout=5.0)


def start_server(protocol: str, host: str, port: int) -> SdkServer | WsProtocolServer:
    if protocol == "sdk":
        return SdkServer(host, port)
    if protocol == "websocket.v1":
        return WsProtocolServer(host, port)
    raise ValueError(f"protocol must be one of {', '.join(PROTOCOLS)}, got {protocol!r}")
