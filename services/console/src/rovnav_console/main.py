"""``rovnav-console``: serve the operator console over HTTP and bridge it to Zenoh."""

from __future__ import annotations

import argparse
import logging
import sys
import threading

import uvicorn

from rovnav.errors import ConfigError, RovnavError
from rovnav.service import ServiceShell
from rovnav.session import add_session_args, options_from

from rovnav_console.app import create_app
from rovnav_console.auth import PASSWORD_ENV, OperatorAuth, resolve_password
from rovnav_console.bridge import Bridge
from rovnav_console.server import ShellServer


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rovnav-console", description=__doc__)
    add_session_args(parser)
    parser.add_argument("--http-host", default="127.0.0.1",
                        help="address to serve the console on (default 127.0.0.1; 0.0.0.0 for all)")
    parser.add_argument("--http-port", type=int, default=8080, help="http port (default 8080)")
    parser.add_argument("--operator-password", default=None,
                        help=f"password for sending commands (default ${PASSWORD_ENV}; "
                             "if neither is set a new one is generated and printed)")
    parser.add_argument("--rpc-timeout", type=float, default=3.0, metavar="S",
                        help="seconds to wait for an RPC reply (default 3)")
    parser.add_argument("--log-level", default="INFO")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), format="%(asctime)s %(name)s %(message)s")
    try:
        if not 0 < args.http_port < 65536:
            raise ConfigError(f"--http-port must be 1..65535, got {args.http_port}")
        if not 0.1 <= args.rpc_timeout <= 60:
            raise ConfigError(f"--rpc-timeout must be 0.1..60 s, got {args.rpc_timeout}")
        opts = options_from(args)
        password, generated = resolve_password(args.operator_password)
    except ConfigError as err:
        print(f"rovnav-console: {err}", file=sys.stderr)
        return 2
    try:
        shell = ServiceShell("console", opts)
    except RovnavError as err:
        print(f"rovnav-console: {err}", file=sys.stderr)
        return 1
    with shell:
        bridge = Bridge(shell.session, opts.vehicle, rpc_timeout_s=args.rpc_timeout).start()
        try:
            app = create_app(bridge, OperatorAuth(password))
            config = uvicorn.Config(app, host=args.http_host, port=args.http_port,
                                    log_level="warning", ws_ping_interval=20.0)
            server = ShellServer(config)
            print(f"rovnav console: http://{args.http_host}:{args.http_port}/ "
                  f"(zenoh {opts.mode}, connect={','.join(opts.connect)}, vehicle {opts.vehicle})",
                  flush=True)
            if generated:
                print(f"rovnav console: operator password {password} "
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
            except SystemExit:  # uvicorn exits when it cannot bind the port
                print(f"rovnav-console: could not serve on {args.http_host}:{args.http_port}",
                      file=sys.stderr)
                return 1
            finally:
                shell.stop_event.set()
            if not server.started:
                print(f"rovnav-console: could not serve on {args.http_host}:{args.http_port}",
                      file=sys.stderr)
                return 1
        finally:
            bridge.close()
    return 0
