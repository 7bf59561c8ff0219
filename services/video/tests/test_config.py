"""Settings: declared ranges, start-up loading and the settings RPC's validation."""

from __future__ import annotations

import pytest

from rovnav.config import load
from rovnav.errors import ConfigError, RequestError
from rovnav_video.config import VideoConfig, apply_settings


def test_defaults_are_pal_at_25_hz():
    cfg = load(VideoConfig)
    assert (cfg.width, cfg.height, cfg.rate_hz, cfg.camera) == (720, 576, 25.0, "front")


def test_env_and_overrides():
    cfg = load(VideoConfig, env_prefix="ROVNAV_VIDEO", env={"ROVNAV_VIDEO_QUALITY": "55"},
               overrides={"rate_hz": "5"})
    assert cfg.quality == 55 and cfg.rate_hz == 5.0


@pytest.mark.parametrize("bad", [{"quality": 0}, {"rate_hz": 30.0}, {"camera": "front/left"},
                                 {"source": " "}, {"backoff_initial_s": 5.0, "backoff_max_s": 1.0}])
def test_bad_startup_values_are_refused(bad):
    with pytest.raises(ConfigError):
        load(VideoConfig, overrides=bad)


def test_settings_update_and_read():
    cfg = VideoConfig()
    new = apply_settings(cfg, {"quality": 40, "rate_hz": 2})
    assert (new.quality, new.rate_hz) == (40, 2.0) and cfg.quality == 80
    assert apply_settings(new, None) is new and apply_settings(new, {}) is new


@pytest.mark.parametrize("bad", [{"quality": 101}, {"quality": 0}, {"quality": 50.5},
                                 {"quality": True}, {"rate_hz": 0.1}, {"rate_hz": 26},
                                 {"rate_hz": float("nan")}, {"rate_hz": "fast"},
                                 {"source": "/dev/video1"}, {"colour": "red"}])
def test_bad_settings_are_refused(bad):
    with pytest.raises(RequestError):
        apply_settings(VideoConfig(), bad)
