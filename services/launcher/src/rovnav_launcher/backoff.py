"""Restart policy for crashed children: exponential backoff, forgiven after a stable run."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class Backoff:
    """Delay before the n-th consecutive restart: 0 for the first ``at_once`` restarts, then
    ``base_s * 2**(n-1-at_once)``, capped at ``max_s``.

    A child that ran for at least ``stable_s`` before exiting starts again from ``base_s``, so a
    service that crashes once a day is not held back by yesterday's crashes.
    """

    base_s: float = 0.5
    max_s: float = 30.0
    stable_s: float = 10.0
    failures: int = 0
    at_once: int = 0

    def next_delay_s(self, ran_for_s: float) -> float:
        if ran_for_s >= self.stable_s:
            self.failures = 0
        self.failures += 1
        if self.failures <= self.at_once:
            return 0.0
        return min(self.max_s, self.base_s * 2 ** (self.failures - 1 - self.at_once))
