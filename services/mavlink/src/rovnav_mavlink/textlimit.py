"""Rate limit for the pilot's reasons as STATUSTEXT (pure, clock-injected).

The pilot's ``reason`` changes whenever its situation does, and some situations flap (a
position sigma hovering at the mission's limit, a state going stale and fresh): each change
would be a STATUSTEXT, which QGC shows as a pop-up and speaks aloud. So the same text is not
repeated within ``repeat_s``, and texts are a token bucket: ``burst`` at once, then
``rate_per_s``. The bridge holds back only the current reason and tells it once the limit
allows (a superseded one is dropped and counted: a late reason is a wrong one), so the
steady state, such as "mission complete: holding", is always told.
"""

from __future__ import annotations


class TextLimiter:
    def __init__(self, repeat_s: float = 10.0, rate_per_s: float = 0.5, burst: int = 3):
        if repeat_s < 0 or rate_per_s <= 0 or burst < 1:
            raise ValueError("repeat_s >= 0, rate_per_s > 0 and burst >= 1 are needed")
        self.repeat_s, self.rate_per_s, self.burst = repeat_s, rate_per_s, burst
        self._tokens = float(burst)
        self._last_s: float | None = None
        self._sent_at: dict[str, float] = {}

    def allow(self, text: str, now_s: float) -> bool:
        """True if ``text`` may go out at ``now_s`` (and take a token); False: not yet."""
        if self._last_s is not None:
            self._tokens = min(self.burst, self._tokens + (now_s - self._last_s) * self.rate_per_s)
        self._last_s = now_s
        last = self._sent_at.get(text)
        if (last is not None and now_s - last < self.repeat_s) or self._tokens < 1.0:
            return False
        self._tokens -= 1.0
        self._sent_at = {t: s for t, s in self._sent_at.items() if now_s - s < self.repeat_s}
        self._sent_at[text] = now_s
        return True
