"""The video service's settings, declared once with unit and range.

``quality`` and ``rate_hz`` can also change at run time through the ``settings`` RPC; the rest
is fixed at start-up (flags, ``--config`` TOML section ``[video]``, ``ROVNAV_VIDEO_<FIELD>``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from rovnav.config import param, updated
from rovnav.errors import ConfigError, RequestError
from rovnav.keys import check_chunk

RUNTIME_SETTINGS = ("quality", "rate_hz")


def check_capture(camera: str, source: str, backoff_initial_s: float, backoff_max_s: float) -> None:
    """The cross-field rules of a capture source's settings (shared by the services that read a
    camera); ConfigError naming the setting."""
    try:
        check_chunk(camera, "camera")
    except ValueError as err:
        raise ConfigError(str(err)) from err
    if not source.strip():
        raise ConfigError("source must not be empty")
    if backoff_max_s < backoff_initial_s:
        raise ConfigError("backoff_max_s must be at least backoff_initial_s")


@dataclass(frozen=True)
class VideoConfig:
    camera: str = param("front", help="camera name, the <camera> chunk of rov/<v>/video/<camera>/jpeg")
    source: str = param("0", help="V4L2 device index (0), a video file, or a stream URL "
                                  "(http://127.0.0.1:7602/front.mjpg in simulation)")
    quality: int = param(80, min=1, max=100, help="JPEG quality")
    rate_hz: float = param(25.0, unit="Hz", min=0.5, max=25.0,
                           help="most frames published per second (PAL gives 25)")
    width: int = param(720, unit="px", min=0, max=4096,
                       help="capture width asked of a V4L2 device (0: device default)")
    height: int = param(576, unit="px", min=0, max=4096,
                        help="capture height asked of a V4L2 device (0: device default)")
    timeout_s: float = param(3.0, unit="s", min=0.2, max=60.0,
                             help="open/read timeout of a stream; a longer silence is a lost source")
    backoff_initial_s: float = param(0.25, unit="s", min=0.01, max=60.0,
                                     help="first retry delay after the source is lost")
    backoff_max_s: float = param(4.0, unit="s", min=0.01, max=300.0,
                                 help="longest retry delay (doubling from backoff_initial_s)")
    status_period_s: float = param(1.0, unit="s", min=0.05, max=60.0,
                                   help="period of rov/<v>/video/status")

    def check(self) -> None:
        check_capture(self.camera, self.source, self.backoff_initial_s, self.backoff_max_s)


def apply_settings(cfg: VideoConfig, request: Mapping[str, Any] | None) -> VideoConfig:
    """The config after a ``settings`` RPC request; RequestError (nothing changed) if invalid.

    ``None`` or ``{}`` (no payload) reads the current settings and returns ``cfg`` unchanged.
    """
    if not request:
        return cfg
    unknown = sorted(set(request) - set(RUNTIME_SETTINGS))
    if unknown:
        raise RequestError(f"unknown setting(s) {', '.join(map(str, unknown))}; "
                           f"settable: {', '.join(RUNTIME_SETTINGS)}")
    try:
        return updated(cfg, dict(request))
    except ConfigError as err:
        raise RequestError(str(err)) from err
