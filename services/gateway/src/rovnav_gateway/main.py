"""``python -m rovnav_gateway``: the sensor gateway service."""

from __future__ import annotations

import argparse
import logging
import os
from dataclasses import dataclass

from rovnav.errors import ConfigError
from rovnav.runner import Service, run_service
from rovnav.service import ServiceShell
from rovnav.vehicle import ENV_FILE, Vehicle, load_vehicle

from rovnav_gateway.can_link import bus_overrides
from rovnav_gateway.gateway import SERVICE as NAME
from rovnav_gateway.gateway import Gateway
from rovnav_gateway.sdnotify import notify, watchdog_period_s
from rovnav_gateway.thrust_link import STALE_AFTER_S

DEFAULT_SERIAL_URL = "socket://127.0.0.1:7601"  # the simulator's ICB device in `rovnav up`
log = logging.getLogger(f"rovnav.{NAME}")


def add_arguments(p: argparse.ArgumentParser) -> None:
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


@dataclass
class Settings:
    bus_kwargs: dict | None
    serial_url: str | None
    stale_after_s: float
    vehicle: Vehicle


def configure(args: argparse.Namespace) -> Settings:
    if args.can_bitrate is not None and args.can_bitrate <= 0:
        raise ConfigError("--can-bitrate must be a positive number of bit/s")
    if not (0.05 <= args.stale_after <= 10.0):
        raise ConfigError("--stale-after must be in [0.05, 10] s")
    bus_kwargs = None if args.no_can else \
        bus_overrides(args.can_interface, args.can_channel, args.can_bitrate, args.can_option)
    return Settings(bus_kwargs, None if args.no_serial else args.serial, args.stale_after,
                    load_vehicle(args.vehicle_file))


def run(shell: ServiceShell, s: Settings) -> None:
    gateway = Gateway(shell, s.bus_kwargs, s.serial_url, stale_after_s=s.stale_after_s,
                      vehicle=s.vehicle).start()
    log.info("gateway up: vehicle %s (%s), CAN %s, ICB %s", shell.opts.vehicle, s.vehicle.path,
             "off" if s.bus_kwargs is None else (s.bus_kwargs or "python-can config"),
             s.serial_url or "off")
    try:
        shell.install_signal_handlers()
        shell.announce()
        notify("READY=1")
        period_s = watchdog_period_s()
        while not shell.stop_event.wait(period_s or 1.0):
            # under systemd's watchdog: ping only while the ICB link thread turns (a hung
            # gateway is restarted, and a new one writes neutral first)
            if period_s is not None and gateway.turning(within_s=2 * period_s + 1.0):
                notify("WATCHDOG=1")
        notify("STOPPING=1")
    finally:
        gateway.stop()


SERVICE = Service(NAME, __doc__, add_arguments, configure, run, prog="rovnav-gateway")


def main(argv: list[str] | None = None) -> int:
    return run_service(SERVICE, argv)
