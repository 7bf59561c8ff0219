"""``rovnav-pilot``: waypoint guidance and PI control; the only publisher of thruster demands."""

from __future__ import annotations

import argparse
import logging
import sys

from rovnav.errors import ConfigError, LinkError
from rovnav.service import ServiceShell
from rovnav.session import add_session_args, options_from
from rovnav_pilot.mission import load_mission_file
from rovnav_pilot.node import CONTROL_RATE_HZ, STATUS_RATE_HZ, PilotNode
from rovnav_pilot.pilot import Pilot


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rovnav-pilot", description=__doc__)
    add_session_args(parser)
    parser.add_argument("--mission", metavar="FILE", help="TOML mission file to preload")
    parser.add_argument("--rate-hz", type=float, default=CONTROL_RATE_HZ,
                        help=f"control loop and pilot/thrusters rate (default {CONTROL_RATE_HZ:g})")
    parser.add_argument("--status-rate-hz", type=float, default=STATUS_RATE_HZ,
                        help=f"pilot/status rate (default {STATUS_RATE_HZ:g})")
    parser.add_argument("--log-level", default="INFO", help="logging level (default INFO)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), format="%(asctime)s %(name)s %(levelname)s %(message)s")
    log = logging.getLogger("rovnav.pilot")
    try:
        if not 1.0 <= args.rate_hz <= 100.0:
            raise ConfigError(f"--rate-hz must be in [1, 100], got {args.rate_hz:g}")
        if not 0.1 <= args.status_rate_hz <= args.rate_hz:
            raise ConfigError(f"--status-rate-hz must be in [0.1, --rate-hz], got {args.status_rate_hz:g}")
        opts = options_from(args)
        pilot = Pilot()
        if args.mission:
            pilot.set_mission(load_mission_file(args.mission))
    except ConfigError as err:
        print(f"rovnav-pilot: {err}", file=sys.stderr)
        return 2
    try:
        with ServiceShell("pilot", opts, announce=False) as shell:
            # Before the RPCs exist: a client that can reach the pilot can also stop it cleanly.
            shell.install_signal_handlers()
            node = PilotNode(shell, pilot, rate_hz=args.rate_hz, status_rate_hz=args.status_rate_hz)
            log.info("pilot up on %s (vehicle %s), mission %s", opts.connect, opts.vehicle,
                     pilot.mission.name if pilot.mission else "none")
            shell.announce()  # alive once its RPCs answer
            node.run()
    except LinkError as err:
        print(f"rovnav-pilot: {err}", file=sys.stderr)
        return 1
    return 0
