"""When to publish each recorded sample again: the pure part of replay."""

from __future__ import annotations

import math

from rovnav.errors import ConfigError


class ReplayClock:
    """Maps a recording's log times (ns) to offsets (s) from the start of the replay.

    ``speed`` 2.0 plays twice as fast. The first sample is due at offset 0.
    """

    def __init__(self, first_log_time_ns: int, speed: float = 1.0):
        if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
            raise ConfigError(f"replay speed must be a finite number > 0, got {speed!r}")
        self.first_ns = first_log_time_ns
        self.speed = float(speed)

    def due_s(self, log_time_ns: int) -> float:
        return (log_time_ns - self.first_ns) / 1e9 / self.speed
