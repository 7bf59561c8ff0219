"""``rovnav-estimator``: subscribe navmodule samples and thrusters, publish estimator states."""

from __future__ import annotations

import argparse
import logging
from dataclasses import dataclass

from rovnav.config import load, parse_set_args
from rovnav.errors import ConfigError
from rovnav.runner import Service, run_service
from rovnav.service import ServiceShell

from rovnav_estimator.core import Estimator
from rovnav_estimator.params import EstimatorParams
from rovnav_estimator.service import MAX_CLOCK_OFFSET_S, wire

log = logging.getLogger("rovnav.estimator")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", metavar="FILE", help="TOML file; settings in its [estimator] table")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="override one estimator parameter (repeatable), "
                             "e.g. q_diag=0.01,0,0.01,0,0.01,0")
    parser.add_argument("--gateway-timeout-s", type=float, default=1.0,
                        help="use pilot/thrusters when gateway/thrusters is silent this long (default 1.0)")
    parser.add_argument("--max-clock-offset-s", type=float, default=MAX_CLOCK_OFFSET_S,
                        help="refuse (and count) navmodule samples whose t is further than this "
                             f"from this host's clock (default {MAX_CLOCK_OFFSET_S}; 0 = off)")


@dataclass
class Settings:
    params: EstimatorParams
    gateway_timeout_s: float
    max_clock_offset_s: float | None = MAX_CLOCK_OFFSET_S


def configure(args: argparse.Namespace) -> Settings:
    params = load(EstimatorParams, file=args.config, section="estimator",
                  env_prefix="ROVNAV_ESTIMATOR", overrides=parse_set_args(args.set))
    if not args.gateway_timeout_s > 0:
        raise ConfigError(f"--gateway-timeout-s must be > 0, got {args.gateway_timeout_s}")
    offset = args.max_clock_offset_s
    if not (offset >= 0 and offset < float("inf")):
        raise ConfigError(f"--max-clock-offset-s must be >= 0 (0 = off), got {offset}")
    return Settings(params, args.gateway_timeout_s, offset or None)


def run(shell: ServiceShell, settings: Settings) -> None:
    service = wire(shell, Estimator(settings.params), gateway_timeout_s=settings.gateway_timeout_s,
                   max_clock_offset_s=settings.max_clock_offset_s)
    log.info("estimator up on vehicle %s (connect %s)", shell.opts.vehicle, shell.opts.connect)
    shell.run_until_stopped()
    log.info("estimator stopping; %d samples refused, %s", service.estimator.samples_dropped,
             dict(service.estimator.dropped))


SERVICE = Service("estimator", "Thesis 5.4 attitude Kalman filter, depth (eq. 5.3) and surge "
                  "dead reckoning.", add_arguments, configure, run)


def main(argv: list[str] | None = None) -> int:
    return run_service(SERVICE, argv)
