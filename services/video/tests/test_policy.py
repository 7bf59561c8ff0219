"""The capture policy on its own: a fake clock, no devices."""

from __future__ import annotations

import pytest

from rovnav_video.policy import GRAB, IDLE, OPEN, RELEASE, WAIT, CapturePolicy


def test_idle_without_subscribers_and_release_when_they_leave():
    p = CapturePolicy(25.0)
    assert p.next_action(0.0, wanted=False).kind == IDLE
    assert p.next_action(0.0, wanted=True).kind == OPEN
    p.on_opened(0.0)
    assert p.next_action(0.0, wanted=True).kind == GRAB
    assert p.next_action(0.1, wanted=False).kind == RELEASE
    p.on_released()
    assert p.next_action(0.2, wanted=False).kind == IDLE
    assert p.state(0.2) == "idle"


def test_retry_backoff_doubles_up_to_the_cap_and_resets_on_a_frame():
    p = CapturePolicy(25.0, backoff_initial_s=0.5, backoff_max_s=2.0)
    now, delays = 0.0, []
    for _ in range(5):
        assert p.next_action(now, True).kind == OPEN
        p.on_open_failed(now, "refused")
        action = p.next_action(now, True)
        assert action.kind == WAIT
        delays.append(action.wait_s)
        now += action.wait_s
    assert delays == [0.5, 1.0, 2.0, 2.0, 2.0]
    assert p.state(now) == "retrying" and "refused" in p.error and p.failures == 5
    p.on_opened(now)
    assert p.state(now) == "opening" and not p.online(now)
    p.on_frame(now)
    assert p.online(now) and p.error == "" and p.failures == 0
    p.on_read_failed(now, "stream ended")
    assert p.next_action(now, True) == p.next_action(now, True)  # pure: asking twice is the same
    assert p.next_action(now, True).wait_s == pytest.approx(0.5)  # delay was reset
    assert "source lost" in p.error and not p.online(now)


def test_new_subscriber_after_release_opens_at_once():
    p = CapturePolicy(25.0, backoff_initial_s=1.0)
    p.on_open_failed(0.0, "refused")
    p.on_released()
    assert p.next_action(0.1, True).kind == OPEN


def run(p: CapturePolicy, source_fps: float, seconds: float, jitter_s: float = 0.0) -> int:
    published = 0
    n = int(source_fps * seconds)
    for i in range(n):
        wobble = jitter_s * (1 if i % 3 == 0 else -1 if i % 3 == 1 else 0)
        if p.on_frame(100.0 + i / source_fps + wobble):
            published += 1
    return published


def test_25_fps_source_at_25_hz_publishes_every_frame_despite_jitter():
    assert run(CapturePolicy(25.0), 25.0, 4.0, jitter_s=0.008) == 100


def test_clumped_delivery_is_not_thinned():
    # A stream that hands over frames in pairs (2 ms apart, every 80 ms) is still 25 fps.
    p = CapturePolicy(25.0)
    times = [100.0 + 0.08 * k + d for k in range(50) for d in (0.0, 0.002)]
    assert sum(p.on_frame(t) for t in times) >= 99


def test_publishing_never_outruns_the_rate_for_long():
    p = CapturePolicy(5.0)
    published = [t for t in (100.0 + i * 0.001 for i in range(10000)) if p.on_frame(t)]
    assert len(published) <= 5 * 10 + 2  # 10 s of a 1 kHz source


@pytest.mark.parametrize("rate_hz", [0.5, 5.0, 10.0, 12.5, 20.0])
def test_publish_rate_is_limited_to_rate_hz(rate_hz):
    p = CapturePolicy(rate_hz)
    published = run(p, 25.0, 20.0)
    assert published == pytest.approx(rate_hz * 20.0, abs=2)


def test_slow_source_publishes_everything():
    p = CapturePolicy(25.0)
    assert run(p, 10.0, 5.0) == 50


def test_fps_estimate_and_staleness():
    p = CapturePolicy(25.0, fps_window_s=2.0, stale_s=2.0)
    p.on_opened(0.0)
    for i in range(100):
        p.on_frame(i * 0.04)
    assert p.fps(3.99) == pytest.approx(25.0, abs=1.0)
    assert p.online(4.0)
    assert not p.online(7.0) and p.fps(7.0) == 0.0


def test_set_rate_applies_at_once_and_is_checked():
    p = CapturePolicy(1.0)
    assert p.on_frame(0.0)
    assert not p.on_frame(0.04)
    p.set_rate(25.0)
    assert p.on_frame(0.08)
    with pytest.raises(ValueError):
        p.set_rate(float("nan"))
    with pytest.raises(ValueError):
        CapturePolicy(25.0, backoff_initial_s=2.0, backoff_max_s=1.0)


def test_a_silent_open_device_is_reported_stalled():
    p = CapturePolicy(25.0, stale_s=1.0)
    p.on_opened(0.0)
    p.on_frame(0.1)
    assert p.state(0.5) == "streaming" and p.problem(0.5) == ""
    assert p.state(1.6) == "stalled" and not p.online(1.6)
    assert p.problem(1.6) == "no frame for 1.5 s"
