"""Open a Zenoh session the same way in every rovnav program.

Endpoints are explicit and multicast scouting is off: a rovnav system is a router (started by
``rovnav up`` or the ``zenoh`` container) with services connecting to it. Precedence, highest
first: command-line flags, environment (``ROVNAV_CONNECT``, ``ROVNAV_LISTEN`` as comma-separated
endpoints, ``ROVNAV_MODE``, ``ROVNAV_VEHICLE``), defaults (client mode, connect to
``tcp/127.0.0.1:7447``).

Anything else Zenoh can do (TLS and its certificates, access control, transport limits) passes
through as zenoh's own examples take it: ``--zenoh-config FILE`` (or ``ROVNAV_ZENOH_CONFIG``) is
the base configuration, a JSON5 file in zenoh's format; rovnav's settings (mode, endpoints,
multicast off, keep retrying the router) go on top where a flag or the environment gave them, or
where the file leaves zenoh's default; then every ``--cfg KEY:VALUE`` (a zenoh config path and a
JSON5 value, e.g. ``--cfg 'transport/unicast/max_links:2'``), last, wins over both.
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
    zenoh_config_file: str | None = None  # zenoh's JSON5 config, the base of the session's
    cfg: list[str] = field(default_factory=list)  # KEY:VALUE overrides, applied last
    explicit: frozenset[str] = frozenset()  # of mode/connect/listen: given by a flag or env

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
        zenoh_config(self)  # a bad file or --cfg stops start-up here, not at the first open
        return self


def parse_cfg(item: str) -> tuple[str, str]:
    """``KEY:VALUE`` -> ``(KEY, VALUE)``, split at the first colon (values such as endpoints
    have colons of their own); ConfigError for anything else."""
    key, sep, value = item.partition(":")
    if not sep or not key.strip() or not value.strip():
        raise ConfigError(f"--cfg takes KEY:VALUE (a zenoh config path and a JSON5 value), "
                          f"got {item!r}")
    return key.strip(), value.strip()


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
    group.add_argument("--zenoh-config", metavar="FILE",
                       help="zenoh JSON5 config file as the base (default $ROVNAV_ZENOH_CONFIG)")
    group.add_argument("--cfg", action="append", metavar="KEY:VALUE",
                       help="set one zenoh config path to a JSON5 value, applied last "
                            "(repeatable), e.g. --cfg 'transport/unicast/max_links:2'")


def options_from(args: argparse.Namespace | None = None,
                 env: Mapping[str, str] | None = None) -> SessionOptions:
    """Merge flags, environment and defaults into checked SessionOptions."""
    env = os.environ if env is None else env
    opts = SessionOptions()
    explicit: set[str] = set()
    if (v := _split(env.get("ROVNAV_CONNECT"))) is not None:
        opts.connect = v
        explicit.add("connect")
    if (v := _split(env.get("ROVNAV_LISTEN"))) is not None:
        opts.listen = v
        explicit.add("listen")
    if env.get("ROVNAV_MODE"):
        opts.mode = env["ROVNAV_MODE"]
        explicit.add("mode")
    if env.get("ROVNAV_VEHICLE"):
        opts.vehicle = env["ROVNAV_VEHICLE"]
    opts.zenoh_config_file = env.get("ROVNAV_ZENOH_CONFIG") or None
    if args is not None:
        for name in ("connect", "listen"):
            if getattr(args, name, None):
                setattr(opts, name, list(getattr(args, name)))
                explicit.add(name)
        if getattr(args, "mode", None):
            opts.mode = args.mode
            explicit.add("mode")
        if getattr(args, "vehicle", None):
            opts.vehicle = args.vehicle
        if getattr(args, "zenoh_config", None):
            opts.zenoh_config_file = args.zenoh_config
        opts.cfg = list(getattr(args, "cfg", None) or [])
    if opts.mode == "router" and opts.connect == [DEFAULT_ROUTER_ENDPOINT]:
        opts.connect = []  # a router does not connect to itself
    opts.explicit = frozenset(explicit)
    return opts.validate()


def zenoh_config(opts: SessionOptions) -> zenoh.Config:
    """The session's zenoh.Config (see the module docstring for the layers); ConfigError for
    an unreadable file or a bad ``--cfg``."""
    if opts.zenoh_config_file:
        try:
            conf = zenoh.Config.from_file(opts.zenoh_config_file)
        except (zenoh.ZError, OSError, ValueError) as err:
            raise ConfigError(f"--zenoh-config {opts.zenoh_config_file}: {_zenoh_text(err)}") from err
    else:
        conf = zenoh.Config()
    stock = zenoh.Config()
    # Start even when the router is not up yet (compose start order, router restarts) and keep
    # retrying in the background instead of failing the service.
    ours = (("mode", json.dumps(opts.mode), "mode"),
            ("connect/endpoints", json.dumps(opts.connect), "connect"),
            ("listen/endpoints", json.dumps(opts.listen), "listen"),
            ("scouting/multicast/enabled", "false", None),
            ("connect/exit_on_failure", "false", None),
            ("connect/timeout_ms", "-1", None))
    for key, value, flag in ours:
        given = flag is not None and flag in opts.explicit
        if not opts.zenoh_config_file or given or conf.get_json(key) == stock.get_json(key):
            conf.insert_json5(key, value)
    for item in opts.cfg:
        key, value = parse_cfg(item)
        try:
            conf.insert_json5(key, value)
        except (zenoh.ZError, ValueError) as err:
            raise ConfigError(f"--cfg {item!r}: {_zenoh_text(err)}") from err
    return conf


def _zenoh_text(err: Exception) -> str:
    """zenoh's error text without the Rust source location it appends."""
    return str(err).split(" at /")[0]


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
