"""``rovnav-pilot``: waypoint guidance and PI control; the only publisher of thruster demands."""

from __future__ import annotations

import argparse
import logging
from dataclasses import dataclass

from rovnav.errors import ConfigError
from rovnav.runner import Service, run_service
from rovnav.service import ServiceShell
from rovnav_pilot.arming import MAX_CAN_DROP_FRACTION, OPERATOR_TIMEOUT_S, Arming
from rovnav_pilot.mission import load_mission_file
from rovnav_pilot.node import CONTROL_RATE_HZ, STATUS_RATE_HZ, PilotNode
from rovnav_pilot.pilot import Pilot

log = logging.getLogger("rovnav.pilot")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--mission", metavar="FILE", help="TOML mission file to preload")
    parser.add_argument("--rate-hz", type=float, default=CONTROL_RATE_HZ,
                        help=f"control loop and pilot/thrusters rate (default {CONTROL_RATE_HZ:g})")
    parser.add_argument("--status-rate-hz", type=float, default=STATUS_RATE_HZ,
                        help=f"pilot/status rate (default {STATUS_RATE_HZ:g})")
    parser.add_argument("--operator-timeout", type=float, metavar="S",
                        default=OPERATOR_TIMEOUT_S,
                        help="disarm when no operator heartbeat came for this long, as ArduSub's "
                             f"FS_GCS_TIMEOUT (s, default {OPERATOR_TIMEOUT_S:g}; 0 turns it off)")
    parser.add_argument("--arm-requires-calibration", action="store_true",
                        help="pre-arm: the estimator's calibrate RPC must have run (default: its "
                             "coarse alignment is enough)")
    parser.add_argument("--max-can-drop", type=float, metavar="FRACTION",
                        default=MAX_CAN_DROP_FRACTION,
                        help="pre-arm: at most this fraction of CAN triplets lost "
                             f"(default {MAX_CAN_DROP_FRACTION:g})")


@dataclass
class Settings:
    pilot: Pilot
    rate_hz: float
    status_rate_hz: float


def configure(args: argparse.Namespace) -> Settings:
    if not 1.0 <= args.rate_hz <= 100.0:
        raise ConfigError(f"--rate-hz must be in [1, 100], got {args.rate_hz:g}")
    if not 0.1 <= args.status_rate_hz <= args.rate_hz:
        raise ConfigError(f"--status-rate-hz must be in [0.1, --rate-hz], got {args.status_rate_hz:g}")
    try:
        arming = Arming(args.operator_timeout, require_calibration=args.arm_requires_calibration,
                        max_can_drop_fraction=args.max_can_drop)
    except ValueError as err:
        raise ConfigError(f"--operator-timeout/--max-can-drop: {err}") from err
    pilot = Pilot(arming=arming)
    if args.mission:
        pilot.set_mission(load_mission_file(args.mission))
    return Settings(pilot, args.rate_hz, args.status_rate_hz)


def run(shell: ServiceShell, s: Settings) -> None:
    node = PilotNode(shell, s.pilot, rate_hz=s.rate_hz, status_rate_hz=s.status_rate_hz)
    log.info("pilot up on %s (vehicle %s), mission %s", shell.opts.connect, shell.opts.vehicle,
             s.pilot.mission.name if s.pilot.mission else "none")
    shell.announce()  # alive once its RPCs answer
    node.run()


SERVICE = Service("pilot", __doc__, add_arguments, configure, run)


def main(argv: list[str] | None = None) -> int:
    return run_service(SERVICE, argv)
