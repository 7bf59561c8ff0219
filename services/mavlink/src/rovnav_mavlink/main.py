"""``rovnav-mavlink``: rovnav as an ArduSub-like submarine to QGroundControl and Cockpit."""

from __future__ import annotations

import argparse
import logging
from dataclasses import dataclass

from rovnav import runner
from rovnav.config import load, parse_set_args
from rovnav.errors import ConfigError
from rovnav.runner import Service
from rovnav.service import ServiceShell

from rovnav_mavlink.config import MavlinkConfig, parse_endpoints
from rovnav_mavlink.link import load_signing_key, open_links
from rovnav_mavlink.service import MavlinkService

NAME = "mavlink"
log = logging.getLogger("rovnav.mavlink")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--endpoints", help="comma-separated MAVLink links "
                                            "(default udpout:127.0.0.1:14550, where QGC listens)")
    parser.add_argument("--origin", metavar="LAT,LON[,ALT]",
                        help="the T frame's origin while the estimator has none: WGS-84 degrees, "
                             "surface altitude in m")
    parser.add_argument("--signing-key-file", dest="signing_key_file",
                        help="MAVLink 2 signing key (64 hex digits or a passphrase)")
    parser.add_argument("--config", help="TOML file with a [mavlink] section")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="any other setting (repeatable), e.g. --set fs_gcs_timeout_s=3")


def build_parser() -> argparse.ArgumentParser:
    return runner.build_parser("rovnav-mavlink", __doc__ or "", add_arguments)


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


@dataclass(frozen=True)
class Settings:
    cfg: MavlinkConfig
    signing_key: bytes | None


def configure(args: argparse.Namespace) -> Settings:
    cfg = config_from(args)
    key = load_signing_key(cfg.signing_key_file) if cfg.signing_key_file else None
    return Settings(cfg, key)


def run(shell: ServiceShell, settings: Settings) -> None:
    cfg = settings.cfg
    links = open_links(parse_endpoints(cfg.endpoints), cfg.system_id, cfg.component_id,
                       settings.signing_key, cfg.allow_unsigned)
    service = MavlinkService(shell, cfg, links)
    log.info("MAVLink bridge on %s, configured origin %.7f, %.7f", cfg.endpoints, cfg.origin_lat_deg,
             cfg.origin_lon_deg)
    service.run()


SERVICE = Service(NAME, __doc__ or "", add_arguments, configure, run, prog="rovnav-mavlink")


def main(argv: list[str] | None = None) -> int:
    return runner.run_service(SERVICE, argv)
