"""Refuse a second ``rovnav up`` for a vehicle whose services are alive (Zenoh liveliness).

Two pilots or two simulators on one vehicle fight over the thrusters. Before it starts a router,
``rovnav up`` asks whoever answers at its endpoint which ``rov/<v>/@alive/*`` tokens exist; a
token of a service it is about to start means a system (or an orphan of one) runs it for that
vehicle, and the new one refuses to start, naming what is running. Services of the same system
started by other hosts on the same router (the estimator on the surface, the gateway at the
ICB) are not a clash. Nothing answering is the normal case: a quick, silent check.
"""

from __future__ import annotations

import zenoh

from rovnav.errors import LinkError
from rovnav.keys import VehicleKeys, parse_alive
from rovnav.session import SessionOptions, open_session

PROBE_TIMEOUT_S = 1.0


def alive_services(endpoint: str, vehicle: str, timeout_s: float = PROBE_TIMEOUT_S,
                   zenoh_config_file: str | None = None) -> list[str]:
    """Names of the services alive for ``vehicle`` behind a router at ``endpoint`` (an mTLS
    one with the certificates of ``zenoh_config_file``); [] when no router answers there."""
    opts = SessionOptions(mode="client", connect=[endpoint], vehicle=vehicle,
                          zenoh_config_file=zenoh_config_file,
                          cfg=[f"connect/timeout_ms:{int(timeout_s * 1000)}",
                               "connect/exit_on_failure:true"])
    try:
        session = open_session(opts)
    except LinkError:
        return []
    try:
        return alive_in(session, vehicle, timeout_s)
    finally:
        session.close()


def alive_in(session: zenoh.Session, vehicle: str, timeout_s: float = PROBE_TIMEOUT_S) -> list[str]:
    """Names of the services whose liveliness tokens ``session`` sees for ``vehicle``."""
    names = set()
    for reply in session.liveliness().get(VehicleKeys(vehicle).alive_all, timeout=timeout_s):
        if reply.ok is not None:
            try:
                names.add(parse_alive(str(reply.ok.key_expr))[1])
            except ValueError:
                continue
    return sorted(names)


def refusal(vehicle: str, endpoint: str, names: list[str]) -> str:
    return (f"rovnav up: vehicle {vehicle!r} already has services alive at {endpoint}: "
            f"{', '.join(names)}; stop that system first (or pick another --vehicle)")
