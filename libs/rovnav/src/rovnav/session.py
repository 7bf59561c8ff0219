"""Open a Zenoh session the same way in every rovnav program.

Endpoints are explicit and multicast scouting is off: a rovnav system is a router (started by
``rovnav up`` or the ``zenoh`` container) with services connecting to it. Precedence, highest
first: command-line flags, environment (``ROVNAV_CONNECT``, ``ROVNAV_LISTEN`` as comma-separated
endpoints, ``ROVNAV_MODE``, ``ROVNAV_VEHICLE``), defaults (client mode, connect to
``tcp/127.0.0.1:7447``).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import threading
import time
from dataclasses import dataclass, field
from typing import Mapping

import zenoh

from rovnav.errors import ConfigError, LinkError
from rovnav.keys import DEFAULT_VEHICLE, check_chunk

log = logging.getLogger(__name__)

DEFAULT_ROUTER_ENDPOINT = "tcp/127.0.0.1:7447"
MODES = ("client", "peer", "router")


@dataclass
class SessionOptions:
    mode: str = "client"
    connect: list[str] = field(default_factory=lambda: [DEFAULT_ROUTER_ENDPOINT])
    listen: list[str] = field(default_factory=list)
    vehicle: str = DEFAULT_VEHICLE

    def validate(self) -> SessionOptions:
        if self.mode not in MODES:
            raise ConfigError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        for ep in self.connect + self.listen:
            if "/" not in ep:
                raise ConfigError(f"endpoint must look like tcp/HOST:PORT, got {ep!r}")
        try:
            check_chunk(self.vehicle, "vehicle")
        except ValueError as err:
            raise ConfigError(str(err)) from err
        if self.mode == "router" and not self.listen:
            raise ConfigError("router mode needs at least one --listen endpoint")
        return self


def _split(value: str | None) -> list[str] | None:
    if value is None:
        return None
    return [part.strip() for part in value.split(",") if part.strip()]


def add_session_args(parser: argparse.ArgumentParser) -> None:
    """The shared ``--connect/--listen/--mode/--vehicle`` flags."""
    group = parser.add_argument_group("zenoh session")
    group.add_argument("--connect", "-e", action="append", metavar="ENDPOINT",
                       help=f"endpoint to connect to (repeatable; default {DEFAULT_ROUTER_ENDPOINT})")
    group.add_argument("--listen", "-l", action="append", metavar="ENDPOINT",
                       help="endpoint to listen on (repeatable)")
    group.add_argument("--mode", "-m", choices=MODES, help="zenoh mode (default client)")
    group.add_argument("--vehicle", help=f"vehicle id (default {DEFAULT_VEHICLE})")


def options_from(args: argparse.Namespace | None = None,
                 env: Mapping[str, str] | None = None) -> SessionOptions:
    """Merge flags, environment and defaults into checked SessionOptions."""
    env = os.environ if env is None else env
    opts = SessionOptions()
    if (v := _split(env.get("ROVNAV_CONNECT"))) is not None:
        opts.connect = v
    if (v := _split(env.get("ROVNAV_LISTEN"))) is not None:
        opts.listen = v
    if env.get("ROVNAV_MODE"):
        opts.mode = env["ROVNAV_MODE"]
    if env.get("ROVNAV_VEHICLE"):
        opts.vehicle = env["ROVNAV_VEHICLE"]
    if args is not None:
        if getattr(args, "connect", None):
            opts.connect = list(args.connect)
        if getattr(args, "listen", None):
            opts.listen = list(args.listen)
        if getattr(args, "mode", None):
            opts.mode = args.mode
        if getattr(args, "vehicle", None):
            opts.vehicle = args.vehicle
    if opts.mode == "router" and opts.connect == [DEFAULT_ROUTER_ENDPOINT]:
        opts.connect = []  # a router does not connect to itself
    return opts.validate()


def zenoh_config(opts: SessionOptions) -> zenoh.Config:
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps(opts.mode))
    conf.insert_json5("connect/endpoints", json.dumps(opts.connect))
    conf.insert_json5("listen/endpoints", json.dumps(opts.listen))
    conf.insert_json5("scouting/multicast/enabled", "false")
    # Start even when the router is not up yet (compose start order, router restarts) and keep
    # retrying in the background instead of failing the service.
    conf.insert_json5("connect/exit_on_failure", "false")
    conf.insert_json5("connect/timeout_ms", "-1")
    return conf


def open_session(opts: SessionOptions, wait: bool = False,
                 stop: threading.Event | None = None, attempt_s: float = 1.0) -> zenoh.Session:
    """Open a session. A client needs a reachable router to open at all; with ``wait`` it
    keeps trying (``attempt_s`` per try, logging once) until it connects or ``stop`` is set,
    so a service may start before its router (compose start order, router restarts)."""
    conf = zenoh_config(opts)
    if wait and opts.mode == "client":
        conf.insert_json5("connect/timeout_ms", str(int(attempt_s * 1000)))
    logged = False
    while True:
        try:
            return zenoh.open(conf)
        except zenoh.ZError as err:
            if not (wait and opts.mode == "client"):
                raise LinkError(f"cannot open zenoh session ({opts.mode}, connect={opts.connect}, "
                                f"listen={opts.listen}): {err}") from err
            if stop is not None and stop.is_set():
                raise LinkError(f"stopped while waiting for a router at {opts.connect}") from err
            if not logged:
                log.warning("no router at %s yet; retrying every %.1f s", ", ".join(opts.connect),
                            attempt_s)
                logged = True
            if stop is not None:
                stop.wait(0.2)
            else:
                time.sleep(0.2)
