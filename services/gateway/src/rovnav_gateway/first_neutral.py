"""Neutral on the ICB's wire before anything else: the first thing a (re)started gateway does.

The ICB keeps the last command it received (thesis Appendix A; so does the simulator's), so a
gateway that died mid-flight leaves the thrusters running until something writes again. Importing
the gateway (zenoh, python-can, numpy) takes seconds on a loaded vehicle computer; this module
imports only pyserial and the ROVCOM codec and writes one neutral command on the configured port
first, then the service starts as usual (and writes neutral again first after its own open).

The port is the one the service will use: ``--serial URL`` (or ``--serial=URL``), else
``$ROVNAV_GATEWAY_SERIAL``, else the simulator's default; nothing with ``--no-serial``. A port
that cannot be opened now is not an error here: the service's link thread retries it.
"""

from __future__ import annotations

import os
import sys
import time
from typing import Callable

import serial

from rovnav.protocol import rovcom

DEFAULT_SERIAL_URL = "socket://127.0.0.1:7601"  # the simulator's ICB device in `rovnav up`
OPEN_TIMEOUT_S = 0.3


def serial_url(argv: list[str], env: dict[str, str] | os._Environ[str]) -> str | None:
    """The ICB port the gateway will open with these arguments, None with ``--no-serial``."""
    if "--no-serial" in argv:
        return None
    url = None
    for i, arg in enumerate(argv):
        if arg == "--serial" and i + 1 < len(argv):
            url = argv[i + 1]
        elif arg.startswith("--serial="):
            url = arg.split("=", 1)[1]
    return url or env.get("ROVNAV_GATEWAY_SERIAL") or DEFAULT_SERIAL_URL


def write_neutral(url: str, open_port: Callable[..., serial.SerialBase] = serial.serial_for_url,
                  clock: Callable[[], float] = time.monotonic) -> float | None:
    """Write one neutral command on ``url``; the seconds it took, None if the port failed."""
    start = clock()
    try:
        port = open_port(url, baudrate=rovcom.BAUD, timeout=OPEN_TIMEOUT_S,
                         write_timeout=OPEN_TIMEOUT_S)
    except (serial.SerialException, OSError, ValueError):
        return None
    try:
        port.write(rovcom.encode_command(rovcom.NEUTRAL))
        port.flush()
        port.read(rovcom.REPLY_LEN)  # let the ICB answer before the port closes
    except (serial.SerialException, OSError):
        return None
    finally:
        try:
            port.close()
        except (serial.SerialException, OSError):
            pass
    return clock() - start


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    if "-h" in args or "--help" in args:
        return
    url = serial_url(args, os.environ)
    if url is not None:
        took_s = write_neutral(url)
        state = "failed (the link retries)" if took_s is None else f"written in {took_s * 1000:.0f} ms"
        print(f"rovnav-gateway: first neutral on {url}: {state}", file=sys.stderr, flush=True)


def run() -> int:
    """The ``rovnav-gateway`` entry point: neutral first, then import and run the service."""
    main()
    from rovnav_gateway.main import main as service_main

    return service_main()
