"""``rovnav-video``: capture a camera and publish JPEG frames on ``rov/<v>/video/<camera>/jpeg``."""

from __future__ import annotations

import argparse
import logging
import os

import cv2

from rovnav.config import load, parse_set_args
from rovnav.runner import Service, run_service
from rovnav.service import ServiceShell

from rovnav_video.config import VideoConfig
from rovnav_video.service import VideoService

log = logging.getLogger("rovnav.video")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--source", help="V4L2 device index, video file or stream URL "
                                         "(default 0; simulation: http://127.0.0.1:7602/front.mjpg)")
    parser.add_argument("--camera", help="camera name in the key (default front)")
    parser.add_argument("--quality", type=int, help="JPEG quality 1..100 (default 80)")
    parser.add_argument("--rate-hz", type=float, dest="rate_hz",
                        help="most frames per second, 0.5..25 (default 25)")
    parser.add_argument("--config", help="TOML file with a [video] section")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="any other setting (repeatable), e.g. --set timeout_s=5")


def config_from(args: argparse.Namespace) -> VideoConfig:
    overrides: dict = parse_set_args(args.set)
    for name in ("source", "camera", "quality", "rate_hz"):
        value = getattr(args, name)
        if value is not None:
            overrides[name] = value
    return load(VideoConfig, file=args.config, section="video", env_prefix="ROVNAV_VIDEO",
                overrides=overrides)


def configure(args: argparse.Namespace) -> VideoConfig:
    if log.getEffectiveLevel() > logging.DEBUG:
        # FFmpeg and OpenCV print every failed reconnect to stderr; the service already logs
        # a lost source once per backoff step, so keep theirs for --log-level DEBUG.
        os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)
    return config_from(args)


def run(shell: ServiceShell, cfg: VideoConfig) -> None:
    service = VideoService(shell, cfg).start()
    log.info("video %s from %s on %s", cfg.camera, cfg.source, service.key)
    try:
        shell.run_until_stopped()
    finally:
        service.stop()


SERVICE = Service("video", __doc__, add_arguments, configure, run)


def main(argv: list[str] | None = None) -> int:
    return run_service(SERVICE, argv)
