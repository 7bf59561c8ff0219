"""``rovnav-tracker``: an overhead camera to ``rov/<v>/tracker/position`` (thesis App. C, 7.1)."""

from __future__ import annotations

import argparse
import logging
import os
from dataclasses import dataclass

import cv2

from rovnav import runner
from rovnav.config import load, parse_set_args
from rovnav.runner import Service
from rovnav.service import ServiceShell

from rovnav_tracker.calibration import Calibration, load_calibration
from rovnav_tracker.config import TrackerConfig, split_overrides
from rovnav_tracker.core import PositionTracker
from rovnav_tracker.service import TrackerService
from rovnav_tracker.tracking import DetectorConfig

NAME = "tracker"
log = logging.getLogger("rovnav.tracker")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--source", help="V4L2 device index, video file or stream URL "
                                         "(default: the simulator's http://127.0.0.1:7605/overhead.mjpg)")
    parser.add_argument("--calibration", help="calibration TOML file (four or more point pairs)")
    parser.add_argument("--v-min", type=int, dest="v_min",
                        help="V-channel threshold 0..255 (default 160)")
    parser.add_argument("--config", help="TOML file with [tracker] and [detector] sections")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="any other setting (repeatable), e.g. --set min_area_px=100")


def build_parser() -> argparse.ArgumentParser:
    return runner.build_parser("rovnav-tracker", __doc__ or "", add_arguments)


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


@dataclass(frozen=True)
class Settings:
    cfg: TrackerConfig
    detector: DetectorConfig
    calibration: Calibration


def configure(args: argparse.Namespace) -> Settings:
    if log.getEffectiveLevel() > logging.DEBUG:  # OpenCV's own chatter only when debugging
        os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)
    cfg, detector = configs_from(args)
    return Settings(cfg, detector, load_calibration(cfg.calibration))


def run(shell: ServiceShell, settings: Settings) -> None:
    cfg, calibration = settings.cfg, settings.calibration
    log.info("calibration %s: %d points, reprojection %.4f m RMS", cfg.calibration,
             len(calibration.pairs), calibration.rms_error_m)
    service = TrackerService(shell, cfg, PositionTracker(calibration, settings.detector)).start()
    shell.announce()  # docs/api.md: every running service holds rov/<v>/@alive/<service>
    log.info("tracking %s on %s", cfg.source, shell.keys.tracker_position)
    try:
        shell.run_until_stopped()
    finally:
        service.stop()


SERVICE = Service(NAME, __doc__ or "", add_arguments, configure, run, prog="rovnav-tracker")


def main(argv: list[str] | None = None) -> int:
    return runner.run_service(SERVICE, argv)
