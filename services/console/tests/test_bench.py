"""The benchmark helper runs and measures what it says (short run)."""

from __future__ import annotations

from rovnav_console.bench import measure


def test_measure_reports_rate_and_latency(zenoh_router):
    result = measure(zenoh_router, browsers=2, seconds=2.0, publish_hz=200.0)
    assert result["browsers"] == 2 and result["samples"] > 40
    assert 15.0 <= result["updates_hz_min"] <= 21.0  # downsampled to about 20 Hz
    assert 0.0 <= result["latency_p50_ms"] < 100.0
    assert result["console_exit_code"] == 0
