"""``python -m rovnav_usbl``: a Water Linked Underwater GPS topside (real or simulated) to Zenoh.

Polls the topside's acoustic position over HTTP at ``--poll-hz`` and publishes each new fix on
``rov/<v>/usbl/fix``; an unreachable topside is retried on every poll.
"""

from __future__ import annotations

import argparse
import logging
import threading
import time
import urllib.error
import urllib.request
from collections.abc import Callable

from rovnav.protocol import waterlinked as wl
from rovnav.runner import Service, run_service
from rovnav.service import ServiceShell

from rovnav_usbl.driver import UsblDriver, UsblDriverConfig

log = logging.getLogger("rovnav.usbl")
PATHS = {"raw": wl.UGPS_RAW_PATH, "filtered": wl.UGPS_FILTERED_PATH}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--url", default="http://192.168.2.94",
                   help="topside base URL (the UGPS default; http://127.0.0.1:7604 for the sim)")
    p.add_argument("--endpoint", choices=sorted(PATHS), default="raw",
                   help="raw: each acoustic fix (independent errors, for the navigation "
                   "filter); filtered: the topside's own Kalman filter")
    p.add_argument("--poll-hz", type=float, default=4.0, help="HTTP polls per second")
    p.add_argument("--latency-s", type=float, default=0.65,
                   help="fix age at the topside's reply (s): time of validity = receipt - this")
    p.add_argument("--origin-x-m", type=float, default=0.0, help="topside position, T north (m)")
    p.add_argument("--origin-y-m", type=float, default=0.0, help="topside position, T east (m)")
    p.add_argument("--heading-deg", type=float, default=0.0,
                   help="topside forward mark (acoustic x axis), degrees from north")


def fetch(url: str, timeout_s: float) -> tuple[int, bytes]:
    """HTTP GET: (status, body); status 0 when the topside cannot be reached."""
    try:
        with urllib.request.urlopen(url, timeout=timeout_s) as reply:
            return reply.status, reply.read(wl.MAX_LINE_BYTES + 1)
    except urllib.error.HTTPError as err:
        return err.code, b""
    except (urllib.error.URLError, OSError) as err:
        log.debug("topside unreachable: %s", err)
        return 0, b""


def run_poller(url: str, driver: UsblDriver, publish: Callable, stop: threading.Event,
               clock: Callable[[], float] = time.time) -> None:
    period = 1.0 / driver.c.poll_hz
    next_t = time.monotonic()
    while not stop.is_set():
        status, body = fetch(url, timeout_s=min(1.0, 2 * period))
        fix = driver.on_reply(status, body, clock())
        if fix is not None:
            publish(fix)
        next_t = max(next_t + period, time.monotonic())
        stop.wait(max(0.0, next_t - time.monotonic()))


def configure(args: argparse.Namespace) -> tuple[UsblDriver, str, float]:
    """The driver (ValueError for a bad setting: exit code 2), the poll URL and rate."""
    driver = UsblDriver(UsblDriverConfig(
        origin_x_m=args.origin_x_m, origin_y_m=args.origin_y_m,
        heading_deg=args.heading_deg, latency_s=args.latency_s, poll_hz=args.poll_hz))
    return driver, args.url.rstrip("/") + PATHS[args.endpoint], args.poll_hz


def run(shell: ServiceShell, setup: tuple[UsblDriver, str, float]) -> None:
    driver, url, poll_hz = setup
    try:
        pub = shell.publisher(shell.keys.usbl_fix)
        shell.announce()
        log.info("polling %s at %.1f Hz", url, poll_hz)
        run_poller(url, driver, pub.put, shell.stop_event)
    finally:
        log.info("USBL driver stopped: %s", dict(driver.counts))


SERVICE = Service("usbl", "Water Linked Underwater GPS HTTP API to rov/<v>/usbl/fix",
                  add_arguments, configure, run)


def main(argv: list[str] | None = None) -> int:
    return run_service(SERVICE, argv)
