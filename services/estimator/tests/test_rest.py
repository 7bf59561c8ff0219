"""At rest on neutral thrust the position sigma does not grow; moving, it does."""

import math

import pytest

from rovnav_estimator import Estimator, EstimatorParams
from rovnav_estimator.rest import RestDetector

LEVEL = (0.0, 0.0, -9.81)


def test_detector_needs_neutral_thrust_and_a_quiet_imu_for_the_hold_time():
    d = RestDetector(hold_s=2.0, gyro_rad_s=0.03, accel_m_s2=0.3)
    assert not any(d.observe((0.0, 0.0, 0.0), LEVEL, 0.0, 0.0, 0.1) for _ in range(19))
    assert d.observe((0.0, 0.0, 0.0), LEVEL, 0.0, 0.0, 0.1)  # 2.0 s
    assert not d.observe((0.0, 0.0, 0.0), LEVEL, 0.2, 0.0, 0.1)  # thrust: restarts
    assert not d.at_rest and [d.observe((0.0, 0.0, 0.0), LEVEL, 0.0, 0.0, 0.1) for _ in range(20)][-1]
    assert d.observe((0.0, 0.0, 0.2), LEVEL, 0.0, 0.0, 0.01)  # one spike is smoothed out...
    assert not [d.observe((0.0, 0.0, 0.05), LEVEL, 0.0, 0.0, 0.01) for _ in range(100)][-1]  # a turn
    d = RestDetector(hold_s=2.0, gyro_rad_s=0.03, accel_m_s2=0.3)
    assert not any(d.observe((0.0, 0.0, 0.0), (0.0, 0.0, -10.5), 0.0, 0.0, 0.1)
                   for _ in range(50))  # accelerating
    assert not RestDetector(0.0, 0.03, 0.3).observe((0.0, 0.0, 0.0), LEVEL, 0.0, 0.0, 100.0)
    with pytest.raises(ValueError):
        RestDetector(math.nan, 0.03, 0.3)


def _sigmas(est, samples, port=0.0):
    est.set_thrusters(port, port)
    return [est.update(s).position_sigma_m for s in samples]


@pytest.mark.parametrize("position", ["thesis", "model"])
def test_sigma_holds_at_rest_and_grows_when_moving(rest_samples, position):
    # nav_current_sigma0_m_s 0: still water, so only the drift terms can grow the sigma
    params = dict(position=position, nav_current_sigma0_m_s=0.0, nav_q_current_m2_s3=0.0)
    samples = rest_samples(100 * 120, rate_hz=100.0)  # 2 min still
    est = Estimator(EstimatorParams(**params))
    est.calibrate(samples[:200])
    sig = _sigmas(est, samples[200:])
    after_hold = sig[1000]  # 10 s in: past the 5 s hold
    assert sig[-1] <= after_hold * 1.01 + 1e-3
    no_rest = Estimator(EstimatorParams(rest_hold_s=0.0, **params))
    no_rest.calibrate(samples[:200])
    sig_no_rest = _sigmas(no_rest, samples[200:])
    assert sig_no_rest[-1] > 2.0 * sig[-1] + 0.05
    # driven, the same quiet IMU is not rest: the sigma grows
    moving = Estimator(EstimatorParams(**params))
    moving.calibrate(samples[:200])
    sig_moving = _sigmas(moving, samples[200:], port=0.5)
    assert sig_moving[-1] > 2.0 * sig[-1] + 0.05


def test_a_gyro_bias_does_not_hide_rest(rest_samples):
    samples = rest_samples(100 * 60, rate_hz=100.0, gyro_body_rad_s=(0.01, -0.02, 0.05))
    est = Estimator(EstimatorParams(attitude="eskf"))
    est.calibrate(samples[:200])  # learns the bias
    sig = _sigmas(est, samples[200:])
    assert est._rest.at_rest and sig[-1] <= sig[1000] * 1.01 + 1e-3
