"""Pure USBL driver core: Underwater GPS HTTP replies in, :class:`UsblFix` messages (T frame) out.

The topside's acoustic frame has x along its 'forward' mark, y to the right of that, z down
(depth), origin at the topside (Water Linked, "Reference frames"). With the topside at
(``origin_x_m``, ``origin_y_m``) in T and its forward mark at ``heading_deg`` from north, a
fix maps to T as north = origin_x + x cos h - y sin h, east = origin_y + x sin h + y cos h.

The reply has no time stamp, so the fix's time of validity is estimated: the receipt time less
the device's latency (``latency_s``, a setting: measure it for the real system) and half a poll
period (the mean wait between the fix appearing and the poll that sees it). The API keeps
returning the last fix until a new one comes; an unchanged reply is counted as ``repeats`` and
not published again. HTTP errors (the topside answers 500 while it hears no locator) and
malformed bodies are counted and dropped.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

from rovnav.errors import MessageError
from rovnav.messages import UsblFix
from rovnav.protocol import waterlinked as wl


@dataclass
class UsblDriverConfig:
    origin_x_m: float = 0.0
    origin_y_m: float = 0.0
    heading_deg: float = 0.0
    latency_s: float = 0.65
    poll_hz: float = 4.0

    def check(self) -> None:
        for name in ("origin_x_m", "origin_y_m", "heading_deg", "latency_s", "poll_hz"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite")
        if not 0.0 <= self.latency_s <= 10.0:
            raise ValueError(f"latency_s must be in [0, 10] s, got {self.latency_s}")
        if not 0.1 <= self.poll_hz <= 50.0:
            raise ValueError(f"poll_hz must be in [0.1, 50] Hz, got {self.poll_hz}")


class UsblDriver:
    def __init__(self, config: UsblDriverConfig | None = None):
        self.c = config or UsblDriverConfig()
        self.c.check()
        h = math.radians(self.c.heading_deg)
        self._cos, self._sin = math.cos(h), math.sin(h)
        self.counts: Counter[str] = Counter()
        self.last_error = ""
        self._last_key: tuple | None = None

    def t_frame(self, x_m: float, y_m: float) -> tuple[float, float]:
        """Acoustic frame (x forward mark, y right) to T (north, east)."""
        return (self.c.origin_x_m + self._cos * x_m - self._sin * y_m,
                self.c.origin_y_m + self._sin * x_m + self._cos * y_m)

    def _bad(self, counter: str, why: str) -> None:
        self.counts[counter] += 1
        self.last_error = why

    def on_reply(self, status: int, body: bytes, now_s: float) -> UsblFix | None:
        """One poll's reply; the new fix, or None (error, malformed, or the same fix again)."""
        self.counts["polls"] += 1
        if status != 200:
            self._bad("http_errors", f"HTTP {status}")
            return None
        try:
            p = wl.parse_ugps_position(wl.loads_object(body))
        except MessageError as err:
            self._bad("bad_replies", str(err))
            return None
        if p.std_m < 0.0 or p.z_m < -1.0:
            self._bad("bad_replies", f"std {p.std_m} or depth {p.z_m} out of range")
            return None
        key = (p.x_m, p.y_m, p.z_m, p.std_m, p.position_valid)
        if key == self._last_key:
            self.counts["repeats"] += 1
            return None
        self._last_key = key
        self.counts["fixes"] += 1
        if not p.position_valid:
            self.counts["invalid"] += 1
        x, y = self.t_frame(p.x_m, p.y_m)
        return UsblFix(t=now_s, seq=0, x_m=x, y_m=y, z_m=p.z_m, sigma_m=p.std_m,
                       measured_t=now_s - self.c.latency_s - 0.5 / self.c.poll_hz,
                       valid=p.position_valid,
                       acoustic_x_m=p.x_m, acoustic_y_m=p.y_m,
                       temperature_c=p.temp_c if math.isfinite(p.temp_c) else None,
                       http_errors=self.counts["http_errors"],
                       bad_replies=self.counts["bad_replies"])
