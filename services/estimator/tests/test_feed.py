"""The estimator's glue on an injected clock: which thrusters it assumes, the calibration window."""

import math

import pytest
from rovnav.errors import RequestError

from rovnav_estimator import Estimator, EstimatorParams
from rovnav_estimator.feed import CalibrationWindow, EstimatorFeed, ThrusterSelection


def test_written_thrusters_win_and_the_demand_is_only_a_fallback():
    sel = ThrusterSelection(gateway_timeout_s=1.0)
    assert sel.select(0.0).source == "none" and sel.select(0.0).port == 0.0
    sel.on_demand(0.4, 0.4, 0.0)  # nothing from the gateway yet
    s = sel.select(0.0)
    assert (s.port, s.source) == (0.4, "demand")
    sel.on_written(0.1, 0.2, 0.1)
    sel.on_demand(0.4, 0.4, 0.2)  # the gateway is fresh: the demand is ignored
    s = sel.select(0.2)
    assert (s.port, s.starboard, s.source) == (0.1, 0.2, "written")
    sel.on_demand(0.4, 0.4, 1.5)  # gateway silent for 1.4 s: fall back to the demand
    assert sel.select(1.5).source == "demand" and sel.select(1.5).port == 0.4


def test_with_nothing_fresh_the_last_value_is_held():
    """The ICB keeps acting on its last command when the PC stops sending."""
    sel = ThrusterSelection(gateway_timeout_s=1.0)
    sel.on_written(0.3, 0.3, 0.0)
    s = sel.select(5.0)
    assert (s.port, s.starboard, s.source) == (0.3, 0.3, "held")


@pytest.mark.parametrize("bad", [math.nan, math.inf, "fast", None])
def test_non_finite_thrusters_are_counted_and_change_nothing(bad):
    sel = ThrusterSelection()
    sel.on_written(0.2, 0.2, 0.0)
    assert sel.on_written(bad, 0.1, 0.1) is False and sel.on_demand(0.1, bad, 0.1) is False
    assert sel.refused == 2 and sel.select(0.1).port == 0.2


def test_the_feed_gives_the_core_the_selected_thrusters(rest_samples):
    feed = EstimatorFeed(Estimator(EstimatorParams()), gateway_timeout_s=1.0)
    samples = rest_samples(3)
    feed.on_written(0.5, 0.5, 0.0)
    state = feed.on_navmodule(samples[0], 0.0)
    assert state.speed_m_s == pytest.approx(0.5) and state.thrusters_source == "written"
    feed.on_demand(0.1, 0.1, 0.5)  # ignored: the gateway spoke 0.5 s ago
    assert feed.on_navmodule(samples[1], 0.5).speed_m_s == pytest.approx(0.5)
    # at 1.2 s the gateway is 1.2 s silent, the demand 0.7 s old: the fallback
    assert feed.on_navmodule(samples[2], 1.2).thrusters_source == "demand"
    assert feed.estimator.speed_m_s == pytest.approx(0.1)


def test_a_stopped_or_refused_sample_publishes_nothing(rest_samples, sample_maker):
    feed = EstimatorFeed(Estimator(EstimatorParams()))
    first = rest_samples(1)[0]
    assert feed.on_navmodule(first, 0.0) is not None
    assert feed.on_navmodule(first, 0.01) is None  # same t: refused by the core, counted
    assert feed.estimator.dropped["time_not_increasing"] == 1
    feed.running = False
    assert feed.on_navmodule(sample_maker(1.0), 1.0) is None


def test_calibration_keeps_the_samples_received_inside_the_window(rest_samples):
    feed = EstimatorFeed(Estimator(EstimatorParams()))
    samples = rest_samples(300, t0=10.0)
    window = feed.begin_calibration({"duration_s": 1.0}, now_s=10.5)
    for s in samples:
        feed.on_navmodule(s, s.t)  # received at its own time
        if feed.calibration_due(s.t):
            break
    assert len(window.samples) == 100  # t in [10.5, 11.5) at 100 Hz
    reply = feed.finish_calibration()
    assert reply["samples"] == 100 and feed.estimator.calibrated and feed.window is None


def test_calibration_refusals_match_the_rpc(rest_samples):
    feed = EstimatorFeed(Estimator(EstimatorParams()))
    for bad in ({"duration_s": 0.01}, {"duration_s": 61.0}, {"duration_s": "2"},
                {"duration_s": math.nan}, {"duration_s": True}, {"reset_position": "yes"}):
        with pytest.raises(RequestError):
            feed.begin_calibration(bad, 0.0)
        assert feed.window is None
    feed.begin_calibration(None, 0.0)  # defaults: 2 s
    assert feed.window.end_s == 2.0
    with pytest.raises(RequestError, match="already running"):
        feed.begin_calibration({}, 0.5)
    # nothing arrived: refused, and the window is closed all the same
    with pytest.raises(RequestError, match="no usable"):
        feed.finish_calibration()
    assert feed.window is None and not feed.estimator.calibrated


def test_a_moving_vehicle_is_refused_by_the_core_checks(rest_samples):
    feed = EstimatorFeed(Estimator(EstimatorParams()))
    feed.begin_calibration({"duration_s": 0.5}, 0.0)
    for s in rest_samples(60, gyro_body_rad_s=(0.0, 0.0, 0.4)):
        feed.on_navmodule(s, s.t)
    with pytest.raises(RequestError, match="not at rest"):
        feed.finish_calibration()


def test_window_bounds():
    w = CalibrationWindow(1.0, start_s=5.0)
    assert not w.closed(5.999) and w.closed(6.0)


@pytest.mark.parametrize("attitude,position", [("thesis", "thesis"), ("eskf", "model")])
def test_state_rate_decimates_states_but_integrates_every_sample(rest_samples, attitude, position):
    samples = rest_samples(905, rate_hz=905.0, heading_deg=30.0)
    every = EstimatorFeed(Estimator(EstimatorParams(attitude=attitude, position=position)))
    slow = EstimatorFeed(Estimator(EstimatorParams(attitude=attitude, position=position,
                                                   state_rate_hz=100.0)))
    all_states = [every.on_navmodule(s, float(s.t)) for s in samples]
    batch = slow.on_navmodule_batch([(s, float(s.t)) for s in samples])
    assert all(s is not None for s in all_states) and len(all_states) == 905
    # 100 states a second on average (samples are 1.1 ms apart), each counting every sample
    assert 99 <= len(batch) <= 101
    assert all(0.0099 - 1.0 / 905 <= b.t - a.t <= 0.0101 + 1.0 / 905 for a, b in zip(batch, batch[1:]))
    assert batch[-1].samples_taken == round(batch[-1].t * 905.0) + 1
    # the same filter ran on every sample: the state at a common time is the same
    by_t = {s.t: s for s in all_states}
    for state in batch:
        ref = by_t[state.t]
        assert (state.roll_rad, state.yaw_rad, state.x_m) == (ref.roll_rad, ref.yaw_rad, ref.x_m)
        assert state.samples_taken == ref.samples_taken


def test_refused_samples_are_not_counted_as_taken(rest_samples):
    feed = EstimatorFeed(Estimator(EstimatorParams()))
    samples = rest_samples(3)
    assert feed.on_navmodule(samples[1], 0.0) is not None
    assert feed.on_navmodule(samples[0], 0.0) is None  # time going back: refused
    assert feed.on_navmodule(samples[2], 0.0).samples_taken == 2
