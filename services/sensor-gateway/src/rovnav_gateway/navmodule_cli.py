"""``rovnav navmodule ...``: command the navigation module through the gateway's RPC.

    rovnav navmodule reset
    rovnav navmodule rate 200
    rovnav navmodule imu --range 150 [--taps 2] [--bias-null] [--smpl-prd 1]
    rovnav navmodule compass cal_start|cal_stop|set_rate|set_declination [ARG]
    rovnav navmodule status
    rovnav navmodule surface [PA]

Prints the reply as JSON; exit code 0 when the reply is ok, 1 when refused, 2 when nobody
answered.
"""

from __future__ import annotations

import argparse
import json
import sys

from rovnav import rpc
from rovnav.errors import ConfigError, LinkError
from rovnav.keys import VehicleKeys
from rovnav.session import add_session_args, open_session, options_from

from rovnav_gateway.gateway import SERVICE

RPC_TIMEOUT_S = 3.0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rovnav navmodule", description="Command the navigation module.")
    add_session_args(p)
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
    surface = sub.add_parser("surface", help="read or set the surface pressure used for depth")
    surface.add_argument("surface_pa", type=float, nargs="?", help="Pa, absolute")
    return p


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
    if args.action == "surface":
        return "surface", None if args.surface_pa is None else {"surface_pa": args.surface_pa}
    return "status", None


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    name, request = request_for(args)
    try:
        opts = options_from(args)
        session = open_session(opts)
    except (ConfigError, LinkError) as err:
        print(f"rovnav navmodule: {err}", file=sys.stderr)
        return 2
    try:
        reply = rpc.call(session, VehicleKeys(opts.vehicle).rpc(SERVICE, name), request, RPC_TIMEOUT_S)
    except LinkError as err:
        print(f"rovnav navmodule: {err} (is the sensor-gateway running?)", file=sys.stderr)
        return 2
    finally:
        session.close()
    print(json.dumps(reply, indent=2, default=lambda v: v.hex() if isinstance(v, bytes) else str(v)))
    return 0 if reply.get("ok") else 1
