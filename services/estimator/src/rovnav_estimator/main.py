"""``rovnav-estimator``: subscribe navmodule samples and thrusters, publish estimator states."""

from __future__ import annotations

import argparse
import logging
import sys

from rovnav.config import load, parse_set_args
from rovnav.errors import ConfigError, LinkError
from rovnav.service import ServiceShell
from rovnav.session import add_session_args, options_from

from rovnav_estimator.core import Estimator
from rovnav_estimator.params import EstimatorParams
from rovnav_estimator.service import wire


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rovnav-estimator",
        description="Thesis 5.4 attitude Kalman filter, depth (eq. 5.3) and surge dead reckoning.")
    add_session_args(parser)
    parser.add_argument("--config", metavar="FILE", help="TOML file; settings in its [estimator] table")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="override one estimator parameter (repeatable), "
                             "e.g. q_diag=0.01,0,0.01,0,0.01,0")
    parser.add_argument("--gateway-timeout-s", type=float, default=1.0,
                        help="use pilot/thrusters when gateway/thrusters is silent this long (default 1.0)")
    parser.add_argument("--log-level", default="INFO", help="logging level (default INFO)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), format="%(asctime)s %(name)s %(levelname)s %(message)s")
    log = logging.getLogger("rovnav.estimator")
    try:
        opts = options_from(args)
        params = load(EstimatorParams, file=args.config, section="estimator",
                      env_prefix="ROVNAV_ESTIMATOR", overrides=parse_set_args(args.set))
        if not args.gateway_timeout_s > 0:
            raise ConfigError(f"--gateway-timeout-s must be > 0, got {args.gateway_timeout_s}")
    except ConfigError as err:
        print(f"rovnav-estimator: {err}", file=sys.stderr)
        return 2
    try:
        with ServiceShell("estimator", opts, announce=False) as shell:
            shell.install_signal_handlers()  # before any RPC can answer, so a stop is never lost
            service = wire(shell, Estimator(params), gateway_timeout_s=args.gateway_timeout_s)
            log.info("estimator up on vehicle %s (connect %s)", opts.vehicle, opts.connect)
            shell.run_until_stopped()
            log.info("estimator stopping; %d samples refused, %s", service.estimator.samples_dropped,
                     dict(service.estimator.dropped))
    except LinkError as err:
        print(f"rovnav-estimator: {err}", file=sys.stderr)
        return 1
    return 0
