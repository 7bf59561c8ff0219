"""``rovnav-tracker``: an overhead camera to ``rov/<v>/tracker/position`` (thesis App. C, 7.1)."""

from __future__ import annotations

import argparse
import logging
import os

import cv2

from rovnav.config import load, parse_set_args
from rovnav.errors import ConfigError, LinkError
from rovnav.service import ServiceShell
from rovnav.session import add_session_args, options_from
from rovnav.signals import die_with_parent

from rovnav_tracker.calibration import load_calibration
from rovnav_tracker.config import TrackerConfig, split_overrides
from rovnav_tracker.core import PositionTracker
from rovnav_tracker.service import TrackerService
from rovnav_tracker.tracking import DetectorConfig

SERVICE = "tracker"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rovnav-tracker", description=__doc__)
    parser.add_argument("--source", help="V4L2 device index, video file or stream URL "
                                         "(default: the simulator's http://127.0.0.1:7605/overhead.mjpg)")
    parser.add_argument("--calibration", help="calibration TOML file (four or more point pairs)")
    parser.add_argument("--v-min", type=int, dest="v_min",
                        help="V-channel threshold 0..255 (default 160)")
    parser.add_argument("--config", help="TOML file with [tracker] and [detector] sections")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="any other setting (repeatable), e.g. --set min_area_px=100")
    parser.add_argument("--log-level", default="INFO")
    add_session_args(parser)
    return parser


def configs_from(args: argparse.Namespace) -> tuple[TrackerConfig, DetectorConfig]:
    service_over, detector_over = split_overrides(dict(parse_set_args(args.set)))
    for name in ("source", "calibration"):
        if getattr(args, name) is not None:
            service_over[name] = getattr(args, name)
    if args.v_min is not None:
        detector_over["v_min"] = args.v_min
    cfg = load(TrackerConfig, file=args.config, section="tracker", env_prefix="ROVNAV_TRACKER",
               overrides=service_over)
    detector = load(DetectorConfig, file=args.config, section="detector",
                    env_prefix="ROVNAV_TRACKER_DETECTOR", overrides=detector_over)
    detector.check()
    return cfg, detector


def main(argv: list[str] | None = None) -> int:
    die_with_parent()
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(),
                        format="%(asctime)s %(name)s %(levelname)s %(message)s")
    log = logging.getLogger("rovnav.tracker")
    if log.getEffectiveLevel() > logging.DEBUG:
        os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)
    try:
        cfg, detector = configs_from(args)
        calibration = load_calibration(cfg.calibration)
        opts = options_from(args)
    except ConfigError as err:
        log.error("bad configuration: %s", err)
        return 2
    log.info("calibration %s: %d points, reprojection %.4f m RMS", cfg.calibration,
             len(calibration.pairs), calibration.rms_error_m)
    try:
        shell = ServiceShell(SERVICE, opts, announce=False)
    except LinkError as err:
        log.error("%s", err)
        return 1
    with shell:
        service = TrackerService(shell, cfg, PositionTracker(calibration, detector)).start()
        log.info("tracking %s on %s", cfg.source, shell.keys.tracker_position)
        try:
            shell.run_until_stopped()
        finally:
            service.stop()
    return 0
