"""``rovnav run foxglove`` / ``python -m rovnav_foxglove``: the live Foxglove bridge."""

from __future__ import annotations

import argparse
import logging

from rovnav.errors import ConfigError
from rovnav.keys import ALL_SAMPLES
from rovnav.runner import Service, run_service
from rovnav.service import ServiceShell

from rovnav_foxglove.bridge import Bridge
from rovnav_foxglove.servers import PROTOCOLS, start_server

log = logging.getLogger("rovnav.foxglove")
DEFAULT_PORT = 8765  # Foxglove's own default for a WebSocket connection


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--host", default="127.0.0.1",
                   help="address the WebSocket server listens on (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=DEFAULT_PORT,
                   help=f"WebSocket port (default {DEFAULT_PORT}; 0: any free port)")
    p.add_argument("--key", default=ALL_SAMPLES, help=f"key expression (default {ALL_SAMPLES})")
    p.add_argument("--protocol", choices=PROTOCOLS, default="sdk",
                   help="sdk: foxglove-sdk's server (subprotocol foxglove.sdk.v1, default); "
                        "websocket.v1: foxglove-websocket's (foxglove.websocket.v1, for older "
                        "Lichtblick releases)")


def _configure(args: argparse.Namespace) -> argparse.Namespace:
    if not 0 <= args.port <= 65535:
        raise ConfigError(f"--port must be in [0, 65535], got {args.port}")
    return args


def _run(shell: ServiceShell, args: argparse.Namespace) -> None:
    server = start_server(args.protocol, args.host, args.port)
    bridge = Bridge(shell.session, server, args.key)
    shell.announce()
    log.info("Foxglove WebSocket server on ws://%s:%d (%s), %s", args.host, server.port,
             "foxglove.sdk.v1" if args.protocol == "sdk" else "foxglove.websocket.v1", args.key)
    try:
        shell.stop_event.wait()
    finally:
        bridge.close()
        server.stop()
    log.info("forwarded %d samples (%d failed)", bridge.samples, bridge.errors)


SERVICE = Service("foxglove", "Serve rov/** samples to Foxglove over WebSocket.", _arguments,
                  _configure, _run, prog="python -m rovnav_foxglove")


def main(argv: list[str] | None = None) -> int:
    return run_service(SERVICE, argv)
