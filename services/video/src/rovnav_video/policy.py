"""When to open, grab, publish, retry or idle: the capture policy, pure and clock-injected.

The shell asks :meth:`CapturePolicy.next_action` what to do, does it, and reports the outcome
(``on_opened``, ``on_open_failed``, ``on_frame``, ``on_read_failed``, ``on_released``). Times are
seconds on any monotonic clock, passed in by the caller; nothing here sleeps or does I/O.

- Nobody subscribed: release the device and idle (no capture, no encoding).
- Somebody subscribed: open the device, grab every frame it delivers (a live grabber must be
  drained or its buffer lags), and publish at most ``rate_hz`` of them on average.
- The device fails to open or stops delivering: retry after a delay doubling from
  ``backoff_initial_s`` up to ``backoff_max_s``; the first good frame resets the delay.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

RELEASE = "release"  # close the device: nobody is watching
IDLE = "idle"  # nothing to do until somebody subscribes
OPEN = "open"  # try to open the device now
GRAB = "grab"  # read the next frame
WAIT = "wait"  # retry later: sleep ``wait_s``

STREAMING, OPENING, STALLED, RETRYING, IDLING = "streaming", "opening", "stalled", "retrying", "idle"

_BURST_S = 0.1  # publishing may run this far ahead of rate_hz for a moment


@dataclass(frozen=True)
class Action:
    kind: str
    wait_s: float = 0.0


class CapturePolicy:
    """Capture state machine and frame pacing.

    ``rate_hz``: most published frames per second. ``fps_window_s``: window of the published
    frame-rate estimate. ``stale_s``: a device open but silent this long is not ``online``.
    """

    def __init__(self, rate_hz: float, backoff_initial_s: float = 0.25, backoff_max_s: float = 4.0,
                 fps_window_s: float = 2.0, stale_s: float = 2.0):
        if backoff_initial_s <= 0 or backoff_max_s < backoff_initial_s:
            raise ValueError("need 0 < backoff_initial_s <= backoff_max_s")
        self._tokens = math.inf  # a full bucket, clipped by set_rate
        self._bucket_t: float | None = None
        self.set_rate(rate_hz)
        self.backoff_initial_s = backoff_initial_s
        self.backoff_max_s = backoff_max_s
        self.fps_window_s = fps_window_s
        self.stale_s = stale_s
        self.is_open = False
        self.error = ""
        self.failures = 0  # consecutive failed opens/reads since the last good frame
        self.open_attempts = 0
        self.frames_grabbed = 0
        self.frames_published = 0
        self._backoff_s = backoff_initial_s
        self._retry_at = -math.inf
        self._last_frame_t: float | None = None
        self._published_t: deque[float] = deque()

    # --- settings ------------------------------------------------------------------------
    def set_rate(self, rate_hz: float) -> None:
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise ValueError(f"rate_hz must be a positive number, got {rate_hz!r}")
        self.rate_hz = float(rate_hz)
        # Token bucket: credit accrues at rate_hz, one frame costs one token. The small burst
        # allowance lets frames that a stream delivers in clumps through, while the long-run
        # average never exceeds rate_hz.
        self._capacity = 1.0 + _BURST_S * self.rate_hz
        self._tokens = min(self._tokens, self._capacity)

    # --- decisions -----------------------------------------------------------------------
    def next_action(self, now: float, wanted: bool) -> Action:
        """What to do at ``now``; ``wanted``: somebody subscribes to the frames."""
        if not wanted:
            return Action(RELEASE) if self.is_open else Action(IDLE)
        if self.is_open:
            return Action(GRAB)
        if now < self._retry_at:
            return Action(WAIT, self._retry_at - now)
        return Action(OPEN)

    def on_opened(self, now: float) -> None:
        self.open_attempts += 1
        self.is_open = True
        self._last_frame_t = None

    def on_open_failed(self, now: float, error: str) -> None:
        self.open_attempts += 1
        self._fail(now, f"cannot open source: {error}")

    def on_read_failed(self, now: float, error: str) -> None:
        """The device stopped delivering; the caller closes it."""
        self.is_open = False
        self._fail(now, f"source lost: {error}")

    def on_released(self) -> None:
        """The device was closed because nobody subscribes; the next subscriber opens at once."""
        self.is_open = False
        self.error = ""
        self.failures = 0
        self._retry_at = -math.inf
        self._backoff_s = self.backoff_initial_s
        self._last_frame_t = None
        self._tokens, self._bucket_t = self._capacity, None

    def on_frame(self, now: float) -> bool:
        """A frame was grabbed at ``now``; True if it is due for publishing (then publish it)."""
        self.frames_grabbed += 1
        self._last_frame_t = now
        self.failures = 0
        self.error = ""
        self._backoff_s = self.backoff_initial_s
        if self._bucket_t is not None:
            self._tokens = min(self._capacity, self._tokens + (now - self._bucket_t) * self.rate_hz)
        self._bucket_t = now
        if self._tokens < 1.0 - 1e-9:
            return False
        self._tokens -= 1.0
        self.frames_published += 1
        self._published_t.append(now)
        self._trim(now)
        return True

    def _fail(self, now: float, error: str) -> None:
        self.failures += 1
        self.error = error
        self._retry_at = now + self._backoff_s
        self._backoff_s = min(2.0 * self._backoff_s, self.backoff_max_s)

    def _trim(self, now: float) -> None:
        while self._published_t and self._published_t[0] <= now - self.fps_window_s:
            self._published_t.popleft()

    # --- reporting -----------------------------------------------------------------------
    def fps(self, now: float) -> float:
        """Published frames per second over the last ``fps_window_s``."""
        self._trim(now)
        return len(self._published_t) / self.fps_window_s

    def online(self, now: float) -> bool:
        """The device is open and delivered a frame within ``stale_s``."""
        return (self.is_open and self._last_frame_t is not None
                and now - self._last_frame_t <= self.stale_s)

    def stalled(self, now: float) -> bool:
        """Open and delivered frames before, but none within ``stale_s``."""
        return (self.is_open and self._last_frame_t is not None
                and now - self._last_frame_t > self.stale_s)

    def problem(self, now: float) -> str:
        """Why the source is not delivering, or "" (for the status ``error`` field)."""
        if self.stalled(now) and self._last_frame_t is not None:
            return f"no frame for {now - self._last_frame_t:.1f} s"
        return self.error

    def state(self, now: float) -> str:
        if self.online(now):
            return STREAMING
        if self.stalled(now):
            return STALLED
        if self.is_open:
            return OPENING
        if self.error:
            return RETRYING
        return IDLING

    def retry_in_s(self, now: float) -> float:
        return max(0.0, self._retry_at - now) if not self.is_open and self.error else 0.0
