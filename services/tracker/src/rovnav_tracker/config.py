"""The tracker service's settings (``--config`` TOML section ``[tracker]``, ``ROVNAV_TRACKER_*``,
``--set``). The detector's own settings (:class:`DetectorConfig`) are read from the same file's
``[detector]`` section and from ``--set`` keys that name them."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

from rovnav.config import param
from rovnav.errors import ConfigError
from rovnav_video.config import check_capture

from rovnav_tracker.tracking import DetectorConfig

DETECTOR_KEYS = frozenset(f.name for f in fields(DetectorConfig))


@dataclass(frozen=True)
class TrackerConfig:
    source: str = param("http://127.0.0.1:7605/overhead.mjpg",
                        help="overhead camera: V4L2 device index, video file or stream URL "
                             "(the simulator's overhead camera by default)")
    calibration: str = param("", help="calibration TOML file ([[calibration.points]])")
    camera: str = param("overhead", help="camera name: frames go to rov/<v>/video/<camera>/jpeg")
    frames_rate_hz: float = param(5.0, unit="Hz", min=0.2, max=25.0,
                                  help="most annotated frames per second published for viewers "
                                       "(only while somebody subscribes)")
    quality: int = param(75, min=1, max=100, help="JPEG quality of the published frames")
    timeout_s: float = param(3.0, unit="s", min=0.2, max=60.0, help="stream open/read timeout")
    backoff_initial_s: float = param(0.25, unit="s", min=0.01, max=60.0,
                                     help="first retry delay after the source is lost")
    backoff_max_s: float = param(4.0, unit="s", min=0.01, max=300.0, help="longest retry delay")

    def check(self) -> None:
        check_capture(self.camera, self.source, self.backoff_initial_s, self.backoff_max_s)
        if not self.calibration.strip():
            raise ConfigError("calibration is required: a TOML file with four or more point pairs")


def split_overrides(overrides: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``--set`` values for the service and for the detector."""
    service = {k: v for k, v in overrides.items() if k not in DETECTOR_KEYS}
    detector = {k: v for k, v in overrides.items() if k in DETECTOR_KEYS}
    return service, detector
