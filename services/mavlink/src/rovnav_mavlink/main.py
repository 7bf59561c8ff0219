"""``rovnav-mavlink``: rovnav as an ArduSub-like submarine to QGroundControl and Cockpit."""

from __future__ import annotations

import argparse
import logging

from rovnav.config import load, parse_set_args
from rovnav.errors import ConfigError, LinkError
from rovnav.service import ServiceShell
from rovnav.session import add_session_args, options_from
from rovnav.signals import die_with_parent

from rovnav_mavlink.config import MavlinkConfig, parse_endpoints
from rovnav_mavlink.link import load_signing_key, open_links
from rovnav_mavlink.service import MavlinkService

SERVICE = "mavlink"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rovnav-mavlink", description=__doc__)
    parser.add_argument("--endpoints", help="comma-separated MAVLink links "
                                            "(default udpout:127.0.0.1:14550, where QGC listens)")
    parser.add_argument("--origin", metavar="LAT,LON[,ALT]",
                        help="the T frame's origin: WGS-84 degrees, surface altitude in m")
    parser.add_argument("--signing-key-file", dest="signing_key_file",
                        help="MAVLink 2 signing key (64 hex digits or a passphrase)")
    parser.add_argument("--config", help="TOML file with a [mavlink] section")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="any other setting (repeatable), e.g. --set fs_gcs_timeout_s=3")
    parser.add_argument("--log-level", default="INFO")
    add_session_args(parser)
    return parser


def config_from(args: argparse.Namespace) -> MavlinkConfig:
    overrides: dict = parse_set_args(args.set)
    if args.endpoints is not None:
        overrides["endpoints"] = args.endpoints
    if args.signing_key_file is not None:
        overrides["signing_key_file"] = args.signing_key_file
    if args.origin is not None:
        parts = args.origin.split(",")
        if len(parts) not in (2, 3):
            raise ConfigError(f"--origin takes LAT,LON or LAT,LON,ALT, got {args.origin!r}")
        names = ("origin_lat_deg", "origin_lon_deg", "origin_alt_m")
        overrides.update(dict(zip(names, (p.strip() for p in parts))))
    return load(MavlinkConfig, file=args.config, section="mavlink", env_prefix="ROVNAV_MAVLINK",
                overrides=overrides)


def main(argv: list[str] | None = None) -> int:
    die_with_parent()
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(),
                        format="%(asctime)s %(name)s %(levelname)s %(message)s")
    log = logging.getLogger("rovnav.mavlink")
    try:
        cfg = config_from(args)
        opts = options_from(args)
        key = load_signing_key(cfg.signing_key_file) if cfg.signing_key_file else None
    except ConfigError as err:
        log.error("bad configuration: %s", err)
        return 2
    try:
        links = open_links(parse_endpoints(cfg.endpoints), cfg.system_id, cfg.component_id, key,
                           cfg.allow_unsigned)
        shell = ServiceShell(SERVICE, opts, announce=False)
    except LinkError as err:
        log.error("%s", err)
        return 1
    with shell:
        service = MavlinkService(shell, cfg, links)
        log.info("MAVLink bridge on %s, origin %.7f, %.7f", cfg.endpoints, cfg.origin_lat_deg,
                 cfg.origin_lon_deg)
        service.run()
    return 0
