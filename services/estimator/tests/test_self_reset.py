"""The estimator watches itself: extreme parameters are refused, a non-finite or diverged state
re-aligns the filter, and one sample stamped far from the receiver's clock poisons nothing."""

from __future__ import annotations

import dataclasses
import math
import time

import pytest
from rovnav import requests, rpc
from rovnav.errors import ConfigError
from rovnav.messages import EstimatorState, pack

from rovnav_estimator import Estimator, EstimatorParams
from rovnav_estimator.health import unhealthy_reason
from rovnav_estimator.service import EstimatorService


def finite(state: EstimatorState) -> bool:
    return unhealthy_reason(state) == ""


def test_q_diag_1e308_is_refused_and_changes_nothing():
    est = Estimator(EstimatorParams())
    before = est.params_dict()
    with pytest.raises(ConfigError, match=r"q_diag\[0\] must be in \[0.0, 1.0\]"):
        est.set_params({"q_diag": 1e308})
    assert est.params_dict() == before
    service = EstimatorService(est, publish=lambda s: None)
    schema = requests.schema_for("estimator", "params", EstimatorParams)
    reply, _ = rpc.handle(service.handle_params, pack({"q_diag": 1e308}), schema)
    assert reply["ok"] is False and reply["error"].startswith("q_diag ")
    assert est.params_dict() == before


def test_a_sample_the_module_cannot_produce_is_refused_and_counted(rest_samples):
    est = Estimator(EstimatorParams(align_window_s=0.2))
    samples = rest_samples(200, heading_deg=40.0)
    for s in samples[:100]:
        est.update(s)
    # finite but absurd: 1e300 rad/s would overflow the filter to inf/NaN
    wild = dataclasses.replace(samples[100], gyro_body_rad_s=[1e300, -1e300, 1e300])
    est.update(wild)
    assert est.dropped["out_of_range"] == 1 and est.resets == 0
    later = [est.update(s) for s in samples[101:]]
    assert all(finite(s) for s in later) and later[-1].resets == 0
    assert later[-1].yaw_rad == pytest.approx(math.radians(40.0), abs=math.radians(5.0))


@pytest.mark.parametrize("gyro_range_rad_s, refused", [(20.0, 1), (35.0, 0)])
def test_the_gyro_range_is_the_imus(rest_samples, gyro_range_rad_s, refused):
    # 25 rad/s: beyond the ADIS16354 (the default range refuses it), within a 2000 deg/s IMU's
    est = Estimator(EstimatorParams(align_window_s=0.2, imu_gyro_range_rad_s=gyro_range_rad_s))
    samples = rest_samples(120, heading_deg=40.0)
    for s in samples[:100]:
        est.update(s)
    est.update(dataclasses.replace(samples[100], gyro_body_rad_s=[0.0, 0.0, 25.0]))
    assert est.dropped["out_of_range"] == refused


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # numpy on the poisoned numbers
@pytest.mark.parametrize("attitude", ["thesis", "eskf"])
def test_a_poisoned_filter_re_aligns_instead_of_poisoning_every_later_state(rest_samples, attitude):
    est = Estimator(EstimatorParams(attitude=attitude, align_window_s=0.2))
    samples = rest_samples(300, heading_deg=40.0)
    for s in samples[:100]:
        est.update(s)
    est.calibrated = True  # as after a calibration: a reset must say it is no longer
    assert est.filter_ready and finite(est.update(samples[100]))
    if attitude == "eskf":
        est.attitude.b = [math.inf, 0.0, 0.0]  # the step raises: a rotation by an infinite angle
    else:
        est.kf.x[1] = math.inf
    state = est.update(samples[101])
    assert state.resets == 1 and state.reset_reason in ("non_finite", "filter_error")
    assert finite(state) and not state.aligned and not state.calibrated
    later = [est.update(s) for s in samples[102:]]
    assert all(finite(s) for s in later) and later[-1].aligned
    assert later[-1].resets == 1
    assert later[-1].yaw_rad == pytest.approx(math.radians(40.0), abs=math.radians(5.0))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_a_filter_blown_up_by_its_parameters_resets_and_recovers(rest_samples):
    # even inside the declared ranges a filter can be pushed past sense; poison P directly
    est = Estimator(EstimatorParams(align_window_s=0.2))
    samples = rest_samples(200)
    for s in samples[:50]:
        est.update(s)
    est.kf.p[0][0] = math.inf  # roll variance
    state = est.update(samples[50])
    assert state.resets == 1 and state.reset_reason == "non_finite" and finite(state)
    assert all(finite(est.update(s)) for s in samples[51:])
    assert est.filter_ready and est.resets == 1


def test_the_position_restarts_where_it_last_was_sound(rest_samples):
    est = Estimator(EstimatorParams(align_window_s=0.1))
    samples = rest_samples(100)
    for s in samples[:40]:
        est.update(s)
    est.fix_position(12.0, -3.0, 1.0)
    est.update(samples[40])
    est.kf.x[4] = math.nan
    state = est.update(samples[41])
    assert state.resets == 1
    assert (state.x_m, state.y_m) == pytest.approx((12.0, -3.0), abs=0.01)
    assert state.position_sigma_m >= 1.0


def test_a_far_future_sample_time_is_refused_and_counted_not_poisoning(sample_maker):
    wall = [1_000_000.0]
    published: list[EstimatorState] = []
    est = Estimator(EstimatorParams(align_window_s=0.1))
    service = EstimatorService(est, published.append, wall=lambda: wall[0])
    make_sample = sample_maker
    service.on_navmodule(make_sample(1e308))
    assert est.dropped["clock_offset"] == 1 and published == []
    for _ in range(50):
        wall[0] += 0.01
        service.on_navmodule(make_sample(wall[0]))
    assert len(published) == 50 and published[-1].aligned
    assert published[-1].samples_dropped == 1


def test_the_default_gate_uses_the_wall_clock(sample_maker):
    published: list[EstimatorState] = []
    est = Estimator(EstimatorParams(align_window_s=0.1))
    service = EstimatorService(est, published.append)
    make_sample = sample_maker
    service.on_navmodule(make_sample(1e308))
    t0 = time.time()
    for i in range(20):
        service.on_navmodule(make_sample(t0 + 0.01 * i))
    assert len(published) == 20 and est.dropped["clock_offset"] == 1
