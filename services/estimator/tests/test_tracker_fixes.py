"""The overhead-camera tracker as a switchable position fix (thesis App. C, like USBL in a tank)."""

from __future__ import annotations

import pytest

from rovnav.messages import TrackerPosition
from rovnav_estimator.core import Estimator
from rovnav_estimator.params import EstimatorParams


def tracked(t: float, x_m: float, y_m: float, sigma_m: float = 0.02, confidence: float = 0.9,
            valid: bool = True) -> TrackerPosition:
    return TrackerPosition(t=t, seq=0, x_m=x_m, y_m=y_m, sigma_m=sigma_m, u_px=300.0, v_px=200.0,
                           confidence=confidence, valid=valid)


def calibrated(rest_samples, **params) -> tuple[Estimator, float]:
    est = Estimator(EstimatorParams())
    if params:
        est.set_params(params)
    samples = rest_samples(300, 100.0)
    est.calibrate(samples[:100])
    for s in samples[100:]:
        est.update(s)
    return est, samples[-1].t


def test_off_by_default_the_tracker_changes_nothing(rest_samples):
    est, t = calibrated(rest_samples)
    before = (est.position.x_m, est.position.y_m)
    assert est.on_tracker(tracked(t, 1.5, -0.5)) is False
    assert (est.position.x_m, est.position.y_m) == before and est.dropped["tracker"] == 0


def test_dead_reckoning_takes_a_confident_fix_and_counts_lost_or_unsure_ones(rest_samples):
    est, t = calibrated(rest_samples, tracker_fixes=True, tracker_min_confidence=0.6)
    assert est.on_tracker(tracked(t, 1.5, -0.5, sigma_m=0.03))
    assert (est.position.x_m, est.position.y_m) == (1.5, -0.5)
    assert est.position.sigma_fix_m == pytest.approx(0.03)
    assert not est.on_tracker(tracked(t, 9.0, 9.0, confidence=0.3))
    assert not est.on_tracker(tracked(t, 9.0, 9.0, valid=False))
    assert not est.on_tracker(tracked(t, float("nan"), 9.0))
    assert est.dropped["tracker"] == 3 and (est.position.x_m, est.position.y_m) == (1.5, -0.5)


def test_the_navigation_filter_takes_it_as_a_delayed_fix_and_gates_an_outlier(rest_samples):
    est, t = calibrated(rest_samples, tracker_fixes=True, position="model")
    before = est.nav.state_fields()
    x0, y0 = before["x_m"], before["y_m"]
    assert est.on_tracker(tracked(t - 0.1, x0 + 0.05, y0 - 0.05, sigma_m=0.01)), est.nav.counters()
    after = est.nav.state_fields()
    assert after["x_m"] == pytest.approx(x0 + 0.05, abs=0.02)
    assert after["position_sigma_m"] < before["position_sigma_m"]
    # a camera position metres from a confident estimate is an outlier, gated like a USBL one
    assert not est.on_tracker(tracked(t, x0 + 5.0, y0, sigma_m=0.01))
    assert est.nav.counters()["usbl_gated"] == 1
