"""``python -m rovnav_gateway``: the sensor gateway service."""

from __future__ import annotations

import argparse
import logging
import os
import sys

from rovnav.errors import ConfigError, LinkError
from rovnav.service import ServiceShell
from rovnav.session import add_session_args, options_from
from rovnav.vehicle import ENV_FILE, load_vehicle

from rovnav_gateway.can_link import bus_overrides
from rovnav_gateway.gateway import SERVICE, Gateway
from rovnav_gateway.thrust_link import STALE_AFTER_S

DEFAULT_SERIAL_URL = "socket://127.0.0.1:7601"  # the simulator's ICB device in `rovnav up`


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rovnav-gateway", description=__doc__)
    add_session_args(p)
    can_g = p.add_argument_group("CAN (python-can; unset flags come from its config/env)")
    can_g.add_argument("--can-interface", help="python-can interface, e.g. socketcan, slcan, pcan, kvaser")
    can_g.add_argument("--can-channel", help="channel, e.g. can0 or socket://127.0.0.1:7600 for slcan")
    can_g.add_argument("--can-bitrate", type=int, help="bit/s (the navigation module runs 250000)")
    can_g.add_argument("--can-option", action="append", metavar="KEY=VALUE",
                       help="extra can.Bus argument, repeatable (e.g. sleep_after_open=0 for slcan)")
    can_g.add_argument("--no-can", action="store_true", help="do not open a CAN bus")
    ser_g = p.add_argument_group("RS-232 to the VideoRay ICB (pyserial URL)")
    ser_g.add_argument("--serial", metavar="URL",
                       default=os.environ.get("ROVNAV_GATEWAY_SERIAL", DEFAULT_SERIAL_URL),
                       help="e.g. /dev/ttyUSB0 or socket://HOST:PORT (default $ROVNAV_GATEWAY_SERIAL "
                            f"or {DEFAULT_SERIAL_URL})")
    ser_g.add_argument("--no-serial", action="store_true", help="do not open the ICB port")
    p.add_argument("--vehicle-file", metavar="FILE",
                   help=f"vehicle description (vehicles/*.toml: thruster slots and directions); "
                        f"default ${ENV_FILE} or videoray-pro3")
    p.add_argument("--stale-after", type=float, default=STALE_AFTER_S, metavar="S",
                   help="neutral thrust when no demand arrived for this long (s, default 0.5)")
    p.add_argument("--log-level", default="INFO", help="logging level (default INFO)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), format="%(asctime)s %(name)s %(levelname)s %(message)s")
    log = logging.getLogger(f"rovnav.{SERVICE}")
    if args.can_bitrate is not None and args.can_bitrate <= 0:
        print("--can-bitrate must be a positive number of bit/s", file=sys.stderr)
        return 2
    if not (0.05 <= args.stale_after <= 10.0):
        print("--stale-after must be in [0.05, 10] s", file=sys.stderr)
        return 2
    try:
        bus_kwargs = None if args.no_can else \
            bus_overrides(args.can_interface, args.can_channel, args.can_bitrate, args.can_option)
        vehicle = load_vehicle(args.vehicle_file)
        opts = options_from(args)
        shell = ServiceShell(SERVICE, opts, announce=False)
    except (ConfigError, LinkError) as err:
        print(f"sensor-gateway: {err}", file=sys.stderr)
        return 2
    serial_url = None if args.no_serial else args.serial
    with shell:
        gateway = Gateway(shell, bus_kwargs, serial_url, stale_after_s=args.stale_after,
                          vehicle=vehicle).start()
        log.info("sensor-gateway up: vehicle %s (%s), CAN %s, ICB %s", opts.vehicle, vehicle.path,
                 "off" if bus_kwargs is None else (bus_kwargs or "python-can config"), serial_url or "off")
        try:
            shell.run_until_stopped()
        finally:
            gateway.stop()
    return 0
