"""``python -m rovnav_dvl``: a Water Linked DVL A50 on TCP (real or simulated) to Zenoh.

Connects to the DVL's TCP JSON API, publishes every velocity report on ``rov/<v>/dvl/velocity``
and reconnects (with backoff) when the device goes away, so it may start before the DVL does.
"""

from __future__ import annotations

import argparse
import logging
import socket
import threading
import time
from collections.abc import Callable

from rovnav.errors import ConfigError
from rovnav.protocol.waterlinked import DVL_TCP_PORT
from rovnav.runner import Service, run_service
from rovnav.service import ServiceShell

from rovnav_dvl.driver import TIME_SOURCES, DvlDriver

log = logging.getLogger("rovnav.dvl")
RETRY_MIN_S, RETRY_MAX_S = 0.5, 5.0


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--host", default="192.168.194.95",
                   help="DVL address (the A50's factory address; 127.0.0.1 for the simulator)")
    p.add_argument("--port", type=int, default=DVL_TCP_PORT, help="TCP JSON API port")
    p.add_argument("--time-source", choices=TIME_SOURCES, default="receipt",
                   help="measured_t from the receipt time less the report's own age (receipt, "
                   "right for any DVL clock) or the DVL's time_of_validity (device: NTP-synced)")


def run_link(host: str, port: int, driver: DvlDriver, publish: Callable, stop: threading.Event,
             clock: Callable[[], float] = time.time) -> None:
    """Read the device until ``stop``; every connection failure is logged and retried."""
    delay = RETRY_MIN_S
    while not stop.is_set():
        try:
            sock = socket.create_connection((host, port), timeout=2.0)
        except OSError as err:
            log.info("DVL %s:%d not reachable (%s); retrying in %.1f s", host, port, err, delay)
            stop.wait(delay)
            delay = min(RETRY_MAX_S, delay * 2)
            continue
        log.info("DVL connected at %s:%d", host, port)
        delay = RETRY_MIN_S
        driver.reset()
        with sock:
            sock.settimeout(0.2)
            while not stop.is_set():
                try:
                    data = sock.recv(65536)
                except TimeoutError:
                    continue
                except OSError as err:
                    log.info("DVL read failed: %s", err)
                    break
                if not data:
                    log.info("DVL closed the connection")
                    break
                for msg in driver.feed(data, clock()):
                    publish(msg)


def configure(args: argparse.Namespace) -> argparse.Namespace:
    if not 0 < args.port <= 65535:
        raise ConfigError(f"--port must be in [1, 65535], got {args.port}")
    return args


def run(shell: ServiceShell, args: argparse.Namespace) -> None:
    driver = DvlDriver(args.time_source)
    try:
        pub = shell.publisher(shell.keys.dvl_velocity)
        shell.announce()
        run_link(args.host, args.port, driver, pub.put, shell.stop_event)
    finally:
        log.info("DVL driver stopped: %s", dict(driver.counts))


SERVICE = Service("dvl", "Water Linked DVL A50/A125 TCP JSON API to rov/<v>/dvl/velocity",
                  add_arguments, configure, run)


def main(argv: list[str] | None = None) -> int:
    return run_service(SERVICE, argv)
