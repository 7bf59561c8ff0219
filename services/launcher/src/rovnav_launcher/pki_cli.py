"""``rovnav pki``: the CA, one certificate per identity, and zenoh config files that use them.

    rovnav pki init DIR                                  a new CA in DIR
    rovnav pki issue NAME --role service|operator|viewer|router [--dir DIR] [--san HOST]
    rovnav pki services [--dir DIR] [--san HOST]         the router and every service of the table
    rovnav pki list [--dir DIR]                          identities and what the ACL lets them do
    rovnav pki client-config NAME --connect tls/HOST:PORT [--mount PATH] [--out FILE]
    rovnav pki router-config --listen tls/HOST:PORT [--mount PATH] [--out FILE]
    rovnav pki compose [--dir DIR]                       DIR/zenoh/*.json5 for docker compose

DIR defaults to $ROVNAV_PKI, else ./pki.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from rovnav.errors import ConfigError

from rovnav_launcher import acl, compose, pki
from rovnav_launcher import services as table
from rovnav_launcher import zenoh_config as zc
from rovnav_launcher.router import ensure_identities


def _dir(args: argparse.Namespace) -> str:
    return args.dir or os.environ.get("ROVNAV_PKI") or "pki"


def _emit(doc: dict, out_file: str | None) -> None:
    if out_file:
        zc.write(Path(out_file), doc)
        print(out_file)
    else:
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")


def write_compose_configs(pki_dir: str) -> list[Path]:
    """The router's and every compose service's config, with the PKI folder mounted at
    ``compose.PKI_MOUNT`` in each container."""
    names = [s.name for s in table.table(False)] + [
        s.name for s in table.table(True) if s.name not in {x.name for x in table.table(False)}]
    ensure_identities(pki_dir, names, hosts=[compose.ROUTER_SERVICE])
    out = Path(pki_dir) / "zenoh"
    written = [zc.write(out / "router.json5", zc.router_config(
        pki_dir, [compose.ROUTER_LISTEN], mount=compose.PKI_MOUNT))]
    for name in names:
        written.append(zc.write(out / f"{name}.json5", zc.client_config(
            pki_dir, name, [compose.ROUTER_CONNECT], mount=compose.PKI_MOUNT)))
    return written


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rovnav pki", description=__doc__.split("\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog=__doc__.split("\n", 1)[1])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    p = sub.add_parser("init", help="create a CA")
    p.add_argument("folder", nargs="?")
    p.add_argument("--force", action="store_true", help="replace an existing CA")
    p.add_argument("--name", default="rovnav CA", help="the CA's common name")
    p = sub.add_parser("issue", help="issue one identity's certificate (CN = NAME)")
    p.add_argument("name")
    p.add_argument("--role", required=True, choices=pki.ROLES)
    p.add_argument("--san", action="append", default=[], metavar="HOST",
                   help="DNS name or address the identity is reached at (repeatable)")
    p.add_argument("--days", type=int, default=pki.DEFAULT_DAYS)
    p = sub.add_parser("services", help="issue the router's and every service's certificate")
    p.add_argument("--san", action="append", default=[], metavar="HOST",
                   help="names/addresses of the router (repeatable)")
    sub.add_parser("list", help="identities and what the ACL lets each do")
    p = sub.add_parser("client-config", help="a client's zenoh config file")
    p.add_argument("name")
    p.add_argument("--connect", action="append", required=True, metavar="ENDPOINT")
    p.add_argument("--mount", help="where DIR is seen by the program that reads the file")
    p.add_argument("--out", metavar="FILE")
    p = sub.add_parser("router-config", help="the router's zenoh config file (with its ACL)")
    p.add_argument("--listen", action="append", required=True, metavar="ENDPOINT")
    p.add_argument("--mount", help="where DIR is seen by the router that reads the file")
    p.add_argument("--out", metavar="FILE")
    sub.add_parser("compose", help="config files for docker-compose.yml in DIR/zenoh/")
    for action in sub.choices.values():
        action.add_argument("--dir", help="PKI folder (default $ROVNAV_PKI, else ./pki)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.command == "init" and args.folder:
        args.dir = args.folder
    folder = _dir(args)
    try:
        if args.command == "init":
            print(pki.init(folder, name=args.name, force=args.force))
        elif args.command == "issue":
            ident = pki.issue(folder, args.name, args.role, hosts=args.san, days=args.days)
            print(f"{ident.cert} {ident.key}")
        elif args.command == "services":
            names = [s.name for s in table.table(False)]
            for name in ensure_identities(folder, names, hosts=args.san):
                print(f"issued {name}")
        elif args.command == "list":
            for line in acl.describe(pki.identities(folder)):
                print(line)
        elif args.command == "client-config":
            _emit(zc.client_config(folder, args.name, args.connect, mount=args.mount), args.out)
        elif args.command == "router-config":
            _emit(zc.router_config(folder, args.listen, mount=args.mount), args.out)
        elif args.command == "compose":
            for path in write_compose_configs(folder):
                print(path)
    except (ConfigError, ValueError, OSError) as err:
        print(f"rovnav pki: {err}", file=sys.stderr)
        return 2
    return 0
