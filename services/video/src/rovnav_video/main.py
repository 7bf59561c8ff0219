"""``rovnav-video``: capture a camera and publish JPEG frames on ``rov/<v>/video/<camera>/jpeg``."""

from __future__ import annotations

import argparse
import logging
import os

import cv2

from rovnav.config import load, parse_set_args
from rovnav.errors import ConfigError, LinkError
from rovnav.service import ServiceShell
from rovnav.session import add_session_args, options_from

from rovnav_video.config import VideoConfig
from rovnav_video.service import VideoService

SERVICE = "video"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rovnav-video", description=__doc__)
    parser.add_argument("--source", help="V4L2 device index, video file or stream URL "
                                         "(default 0; simulation: http://127.0.0.1:7602/front.mjpg)")
    parser.add_argument("--camera", help="camera name in the key (default front)")
    parser.add_argument("--quality", type=int, help="JPEG quality 1..100 (default 80)")
    parser.add_argument("--rate-hz", type=float, dest="rate_hz",
                        help="most frames per second, 0.5..25 (default 25)")
    parser.add_argument("--config", help="TOML file with a [video] section")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="any other setting (repeatable), e.g. --set timeout_s=5")
    parser.add_argument("--log-level", default="INFO")
    add_session_args(parser)
    return parser


def config_from(args: argparse.Namespace) -> VideoConfig:
    overrides: dict = parse_set_args(args.set)
    for name in ("source", "camera", "quality", "rate_hz"):
        value = getattr(args, name)
        if value is not None:
            overrides[name] = value
    return load(VideoConfig, file=args.config, section="video", env_prefix="ROVNAV_VIDEO",
                overrides=overrides)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(),
                        format="%(asctime)s %(name)s %(levelname)s %(message)s")
    log = logging.getLogger("rovnav.video")
    if log.getEffectiveLevel() > logging.DEBUG:
        # FFmpeg and OpenCV print every failed reconnect to stderr; the service already logs
        # a lost source once per backoff step, so keep theirs for --log-level DEBUG.
        os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)
    try:
        cfg = config_from(args)
        opts = options_from(args)
    except ConfigError as err:
        log.error("bad configuration: %s", err)
        return 2
    try:
        shell = ServiceShell(SERVICE, opts, announce=False)
    except LinkError as err:
        log.error("%s", err)
        return 1
    with shell:
        service = VideoService(shell, cfg).start()
        log.info("video %s from %s on %s", cfg.camera, cfg.source, service.key)
        try:
            shell.run_until_stopped()
        finally:
            service.stop()
    return 0
