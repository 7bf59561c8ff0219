"""The rovnav router: Zenoh in router mode, plain on loopback, mTLS with ACL otherwise.

``rovnav up`` runs it in-process; ``rovnav router`` runs it alone (on the vehicle, as a
systemd unit), so it can die and be restarted while the services keep retrying and reconnect
on their own. Both build the same configuration from a PKI folder (:mod:`zenoh_config`).

Listening anywhere but loopback without certificates lets anyone on the network fly the
vehicle, so it is refused unless ``--insecure`` says that is meant.
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
from pathlib import Path
from typing import TextIO

import zenoh

from rovnav.errors import ConfigError, LinkError
from rovnav.session import SessionOptions, zenoh_config
from rovnav.signals import set_on_stop_signals

from rovnav_launcher import pki, zenoh_config as zc
from rovnav_launcher.services import ROUTER_PORT

PLAIN_LISTEN = f"tcp/127.0.0.1:{ROUTER_PORT}"
TLS_LISTEN = f"tls/127.0.0.1:{ROUTER_PORT}"
INSECURE_WARNING = ("WARNING: --insecure: the router listens on {eps} without TLS or access "
                    "control; anyone who reaches it can command the vehicle")


def check_listen(listen: list[str], pki_dir: str | None, insecure: bool) -> str | None:
    """ConfigError if ``listen`` reaches beyond this machine with neither certificates nor
    ``insecure``; the warning to print when ``insecure`` allows it, else None."""
    if pki_dir:
        zc.check_tls_endpoints(listen)
        return None
    remote = [ep for ep in listen if not zc.is_loopback(ep)]
    if not remote:
        return None
    if not insecure:
        raise ConfigError(f"listening on {', '.join(remote)} (not loopback) requires TLS: give "
                          "--pki DIR (made with `rovnav pki init DIR`), or --insecure to run "
                          "without it")
    return INSECURE_WARNING.format(eps=", ".join(remote))


def default_listen(pki_dir: str | None) -> list[str]:
    return [TLS_LISTEN if pki_dir else PLAIN_LISTEN]


def ensure_identities(pki_dir: str | Path, names: list[str], hosts: list[str],
                      router: bool = True) -> list[str]:
    """Issue each service's certificate (and with ``router`` the router's) that the folder
    lacks (needs the CA key there); the names issued."""
    have = {i.name for i in pki.identities(pki_dir)}
    issued = []
    if router and pki.ROUTER_NAME not in have:
        pki.issue(pki_dir, pki.ROUTER_NAME, "router", hosts=hosts)
        issued.append(pki.ROUTER_NAME)
    for name in names:
        if name not in have:
            pki.issue(pki_dir, name, "service")
            issued.append(name)
    return issued


def router_zenoh_config(listen: list[str], pki_dir: str | None) -> zenoh.Config:
    if not pki_dir:
        return zenoh_config(SessionOptions(mode="router", connect=[], listen=list(listen)))
    try:
        return zenoh.Config.from_json5(json.dumps(zc.router_config(pki_dir, listen)))
    except zenoh.ZError as err:
        raise ConfigError(f"router configuration: {err}") from err


def open_router(listen: list[str], pki_dir: str | None) -> zenoh.Session:
    """The router session; LinkError when it cannot listen."""
    conf = router_zenoh_config(listen, pki_dir)
    try:
        return zenoh.open(conf)
    except zenoh.ZError as err:
        raise LinkError(f"cannot start the router on {', '.join(listen)}: {err}") from err


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--listen", action="append", metavar="ENDPOINT",
                   help=f"endpoint (repeatable; default {PLAIN_LISTEN}, with --pki {TLS_LISTEN})")
    p.add_argument("--pki", metavar="DIR",
                   help="PKI folder (rovnav pki init): mTLS with access control")
    p.add_argument("--insecure", action="store_true",
                   help="allow a plain listen endpoint that is not loopback")
    p.add_argument("--san", action="append", default=[], metavar="HOST",
                   help="with --pki: names/addresses clients reach the router at, for its "
                        "certificate when it is issued")
    p.add_argument("--print-config", action="store_true",
                   help="print the router's zenoh configuration (with its ACL) and exit")


def main(argv: list[str] | None = None, out: TextIO | None = None) -> int:
    out = sys.stdout if out is None else out
    parser = argparse.ArgumentParser(prog="rovnav router", description=__doc__.split("\n")[0])
    add_arguments(parser)
    args = parser.parse_args(argv)
    listen = args.listen or default_listen(args.pki)
    try:
        warning = check_listen(listen, args.pki, args.insecure)
        if args.pki and not (Path(args.pki) / f"{pki.ROUTER_NAME}.crt").exists():
            pki.issue(args.pki, pki.ROUTER_NAME, "router", hosts=args.san)
        if args.print_config:
            doc = zc.router_config(args.pki, listen) if args.pki else {
                "mode": "router", "listen": {"endpoints": listen},
                "scouting": {"multicast": {"enabled": False}}}
            out.write(json.dumps(doc, indent=2) + "\n")
            return 0
        stop = threading.Event()
        set_on_stop_signals(stop)
        router = open_router(listen, args.pki)
    except (ConfigError, ValueError) as err:
        print(f"rovnav router: {err}", file=sys.stderr)
        return 2
    except LinkError as err:
        print(f"rovnav router: {err}", file=sys.stderr)
        return 1
    if warning:
        print(f"rovnav router: {warning}", file=sys.stderr)
    mode = "mTLS + access control" if args.pki else "plain"
    out.write(f"rovnav router: listening on {', '.join(listen)} ({mode})\n")
    out.flush()
    try:
        stop.wait()
    finally:
        router.close()
    return 0
