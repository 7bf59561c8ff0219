"""``rovnav-console``: serve the operator console over HTTP and bridge it to Zenoh."""

from __future__ import annotations

import argparse
import os
import threading
from dataclasses import dataclass

import uvicorn

from rovnav.errors import ConfigError, LinkError
from rovnav.runner import Service, run_service
from rovnav.service import ServiceShell

from rovnav_console.app import create_app
from rovnav_console.auth import PASSWORD_ENV, OperatorAuth, resolve_password
from rovnav_console.bridge import Bridge
from rovnav_console.doors import OriginPolicy
from rovnav_console.server import ShellServer


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--http-host", default="127.0.0.1",
                        help="address to serve the console on (default 127.0.0.1; 0.0.0.0 for all)")
    parser.add_argument("--http-port", type=int, default=8080, help="http port (default 8080)")
    parser.add_argument("--operator-password", default=None,
                        help=f"password for sending commands (default ${PASSWORD_ENV}; "
                             "if neither is set a new one is generated and printed)")
    parser.add_argument("--rpc-timeout", type=float, default=3.0, metavar="S",
                        help="seconds to wait for an RPC reply (default 3)")
    parser.add_argument("--tls-cert", default=None, metavar="PEM",
                        help="serve HTTPS with this certificate (chain) file, e.g. from rovnav pki")
    parser.add_argument("--tls-key", default=None, metavar="PEM",
                        help="the private key of --tls-cert")
    parser.add_argument("--allow-origin", action="append", default=[], metavar="URL",
                        help="another origin (scheme://host:port) whose pages may send commands, "
                             "e.g. a reverse proxy's; repeatable (default: only the console's own)")


@dataclass
class Settings:
    http_host: str
    http_port: int
    rpc_timeout_s: float
    password: str
    generated: bool
    tls_cert: str | None = None
    tls_key: str | None = None
    allow_origins: tuple[str, ...] = ()

    @property
    def scheme(self) -> str:
        return "https" if self.tls_cert else "http"


def configure(args: argparse.Namespace) -> Settings:
    if not 0 < args.http_port < 65536:
        raise ConfigError(f"--http-port must be 1..65535, got {args.http_port}")
    if not 0.1 <= args.rpc_timeout <= 60:
        raise ConfigError(f"--rpc-timeout must be 0.1..60 s, got {args.rpc_timeout}")
    if (args.tls_cert is None) != (args.tls_key is None):
        raise ConfigError("--tls-cert and --tls-key go together")
    for path in (args.tls_cert, args.tls_key):
        if path is not None and not os.path.isfile(path):
            raise ConfigError(f"no such file: {path}")
    try:
        OriginPolicy(args.allow_origin)
    except ValueError as err:
        raise ConfigError(f"--allow-origin: {err}") from err
    password, generated = resolve_password(args.operator_password)
    return Settings(args.http_host, args.http_port, args.rpc_timeout, password, generated,
                    args.tls_cert, args.tls_key, tuple(args.allow_origin))


def run(shell: ServiceShell, s: Settings) -> None:
    opts = shell.opts
    shell.announce()
    bridge = Bridge(shell.session, opts.vehicle, rpc_timeout_s=s.rpc_timeout_s).start()
    where = f"{s.http_host}:{s.http_port}"
    try:
        app = create_app(bridge, OperatorAuth(s.password), allowed_origins=s.allow_origins)
        config = uvicorn.Config(app, host=s.http_host, port=s.http_port,
                                log_level="warning", ws_ping_interval=20.0,
                                ssl_certfile=s.tls_cert, ssl_keyfile=s.tls_key)
        server = ShellServer(config)
        print(f"rovnav console: {s.scheme}://{where}/ "
              f"(zenoh {opts.mode}, connect={','.join(opts.connect)}, vehicle {opts.vehicle})",
              flush=True)
        if s.generated:
            print(f"rovnav console: operator password {s.password} "
                  f"(set --operator-password or ${PASSWORD_ENV} to choose one)", flush=True)
        # SIGINT/SIGTERM set the shell's stop event; the watcher turns that into a graceful
        # uvicorn shutdown, then the bridge and the session are closed below.
        shell.install_signal_handlers()

        def stop_server_on_signal() -> None:
            shell.stop_event.wait()
            server.should_exit = True

        threading.Thread(target=stop_server_on_signal, name="console-stop", daemon=True).start()
        try:
            server.run()
        except SystemExit as exc:  # uvicorn exits when it cannot bind the port
            raise LinkError(f"could not serve on {where}") from exc
        finally:
            shell.stop_event.set()
        if not server.started:
            raise LinkError(f"could not serve on {where}")
    finally:
        bridge.close()


SERVICE = Service("console", __doc__, add_arguments, configure, run)


def main(argv: list[str] | None = None) -> int:
    return run_service(SERVICE, argv)
