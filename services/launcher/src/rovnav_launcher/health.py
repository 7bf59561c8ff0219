"""``rovnav health SERVICE [SERVICE ...]``: exit 0 when every named service is alive.

A container HEALTHCHECK (and any script) asks the router whether ``rov/<v>/@alive/<service>``
tokens exist: a service declares its token once its RPCs answer and loses it when it dies or
its session drops, so liveliness is the health Zenoh itself keeps. Exit codes: 0 all alive, 1
some not alive (named on stderr), 2 bad usage or no router reachable.
"""

from __future__ import annotations

import argparse
import sys

from rovnav.errors import ConfigError, LinkError
from rovnav.keys import check_chunk
from rovnav.session import add_session_args, open_session, options_from
from rovnav_launcher.already import alive_in

TIMEOUT_S = 2.0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rovnav health", description=__doc__.split("\n")[0])
    p.add_argument("services", nargs="+", metavar="SERVICE", help="liveliness names, e.g. gateway")
    p.add_argument("--timeout", type=float, default=TIMEOUT_S, metavar="S",
                   help=f"how long to wait for the router and its answers (default {TIMEOUT_S:g} s)")
    add_session_args(p)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        for name in args.services:
            check_chunk(name, "service")
        if not 0.1 <= args.timeout <= 60:
            raise ConfigError(f"--timeout must be in [0.1, 60] s, got {args.timeout:g}")
        opts = options_from(args)
        opts.cfg = [*opts.cfg, f"connect/timeout_ms:{int(args.timeout * 1000)}",
                    "connect/exit_on_failure:true"]
        session = open_session(opts)
    except (ConfigError, ValueError) as err:
        print(f"rovnav health: {err}", file=sys.stderr)
        return 2
    except LinkError as err:
        print(f"rovnav health: no router: {err}", file=sys.stderr)
        return 2
    try:
        alive = set(alive_in(session, opts.vehicle, args.timeout))
    finally:
        session.close()
    missing = [n for n in args.services if n not in alive]
    if missing:
        print(f"rovnav health: not alive on {opts.vehicle}: {', '.join(missing)} "
              f"(alive: {', '.join(sorted(alive)) or 'none'})", file=sys.stderr)
        return 1
    print(f"alive: {', '.join(args.services)}")
    return 0
