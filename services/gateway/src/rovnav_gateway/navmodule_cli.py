"""``rovnav navmodule ...``: command the navigation module through the gateway's RPC.

    rovnav navmodule reset
    rovnav navmodule rate 200
    rovnav navmodule imu --range 150 [--taps 2] [--bias-null] [--smpl-prd 1]
    rovnav navmodule compass cal_start|cal_stop|set_rate|set_declination [ARG]
    rovnav navmodule status

Prints the reply as JSON. Exit codes as every rovnav program (:mod:`rovnav.runner`): 0 when the
reply is ok, 1 when it was refused or nobody answered, 2 for bad usage.
"""

from __future__ import annotations

import argparse
import json

from rovnav import rpc
from rovnav.errors import LinkError
from rovnav.keys import VehicleKeys
from rovnav.runner import EXIT_FAILURE, EXIT_OK, build_parser as runner_parser, run_program
from rovnav.session import open_session, options_from

from rovnav_gateway.gateway import SERVICE

RPC_TIMEOUT_S = 3.0


def build_parser() -> argparse.ArgumentParser:
    return runner_parser("rovnav navmodule", "Command the navigation module.", _add_arguments)


def _add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="action", required=True)
    sub.add_parser("reset", help="reset the module (it answers, then reboots)")
    rate = sub.add_parser("rate", help="set the sampling rate")
    rate.add_argument("rate_hz", type=int, help="samples/s, 1..905")
    imu = sub.add_parser("imu", help="configure the ADIS16354")
    imu.add_argument("--range", dest="gyro_range_deg_s", type=int, required=True, choices=(300, 150, 75))
    imu.add_argument("--taps", dest="filter_taps_log2", type=int, default=0, help="2^N filter taps, N 0..4")
    imu.add_argument("--bias-null", action="store_true", help="run the gyro bias null first")
    imu.add_argument("--smpl-prd", type=int, default=1, help="SMPL_PRD register, 1..255")
    compass = sub.add_parser("compass", help="configure the OS4000-T")
    compass.add_argument("compass_action", choices=("cal_start", "cal_stop", "set_rate", "set_declination"))
    compass.add_argument("arg", type=int, nargs="?", default=0,
                         help="Hz for set_rate (1..40), 0.1 deg for set_declination (-1800..1800)")
    sub.add_parser("status", help="the gateway's counters")


def request_for(args: argparse.Namespace) -> tuple[str, dict | None]:
    """The RPC name and request map for parsed arguments."""
    if args.action == "reset":
        return "navmodule", {"command": "reset"}
    if args.action == "rate":
        return "navmodule", {"command": "config_sampling", "rate_hz": args.rate_hz}
    if args.action == "imu":
        return "navmodule", {"command": "config_imu", "gyro_range_deg_s": args.gyro_range_deg_s,
                             "filter_taps_log2": args.filter_taps_log2, "bias_null": args.bias_null,
                             "smpl_prd": args.smpl_prd}
    if args.action == "compass":
        return "navmodule", {"command": "config_compass", "action": args.compass_action, "arg": args.arg}
    return "status", None


def _command(args: argparse.Namespace) -> int:
    name, request = request_for(args)
    opts = options_from(args)
    session = open_session(opts)
    try:
        reply = rpc.call(session, VehicleKeys(opts.vehicle).rpc(SERVICE, name), request, RPC_TIMEOUT_S)
    except LinkError as err:
        raise LinkError(f"{err} (is the gateway running?)") from err
    finally:
        session.close()
    print(json.dumps(reply, indent=2, default=lambda v: v.hex() if isinstance(v, bytes) else str(v)))
    return EXIT_OK if reply.get("ok") else EXIT_FAILURE


def main(argv: list[str] | None = None) -> int:
    return run_program("rovnav navmodule", build_parser(), _command, argv)
