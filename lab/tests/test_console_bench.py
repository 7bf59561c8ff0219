"""The console benchmark runs the real console and measures what it says (short run). How fast is
for ``make bench`` to print, not for a test on a shared machine to assert."""

from __future__ import annotations

import math

from rovnav_lab.console_bench import measure


def test_measure_reports_rate_and_latency(zenoh_router):
    seconds = 2.0
    result = measure(zenoh_router, browsers=2, seconds=seconds, publish_hz=200.0)
    assert result["browsers"] == 2 and result["seconds"] == seconds
    assert result["updates_hz_min"] > 0  # every browser got state updates
    # the console downsamples to its 20 Hz outbox, never the 200/s published (the count runs
    # 0.2 s past the last publish)
    assert result["samples"] <= 2 * (20 * (seconds + 0.2) + 2)
    assert math.isfinite(result["latency_p50_ms"]) and result["latency_p50_ms"] <= result["latency_max_ms"]
    assert result["console_exit_code"] == 0
