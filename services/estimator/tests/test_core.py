"""The pure estimator: convergence, bias, yaw continuity, depth, dead reckoning, validation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from rovnav.errors import ConfigError, RequestError
from rovnav.protocol.pressure import STANDARD_ATMOSPHERE_PA, adc_to_pa, pa_to_adc

from rovnav_estimator import Estimator, EstimatorParams

ROLL, PITCH = math.radians(8.0), math.radians(-5.0)
BIAS = np.array([0.01, -0.02, 0.015])  # rad/s, BODY


def run(est, samples):
    return [est.update(s) for s in samples]


def test_static_tilt_converges_and_bias_is_estimated(rest_samples):
    # Zero thresholds: the coarse auto-alignment never counts as "at rest", so the gyro bias
    # starts at zero and must be found by the filter itself.
    est = Estimator(EstimatorParams(calib_max_gyro_std_rad_s=0.0))
    states = run(est, rest_samples(6000, 100.0, roll_rad=ROLL, pitch_rad=PITCH, heading_deg=30.0,
                                   gyro_body_rad_s=BIAS))
    late = states[3000:]
    roll = np.mean([s.roll_rad for s in late])
    pitch = np.mean([s.pitch_rad for s in late])
    yaw = np.mean([s.yaw_rad for s in late])
    bias = np.mean([s.gyro_bias_rad_s for s in late], axis=0)
    print("thesis tuning: roll", math.degrees(roll), "pitch", math.degrees(pitch),
          "yaw", math.degrees(yaw), "bias", bias)
    assert roll == pytest.approx(ROLL, abs=math.radians(0.5))
    assert pitch == pytest.approx(PITCH, abs=math.radians(0.5))
    assert yaw == pytest.approx(math.radians(30.0), abs=math.radians(1.5))
    # The thesis's Markov bias (T = 5 s, Q = 0.015 per step) pulls the estimate towards zero;
    # it still finds the sign and most of the size.
    assert np.all(np.sign(bias) == np.sign(BIAS))
    assert np.all(np.abs(bias) > 0.5 * np.abs(BIAS)) and np.all(np.abs(bias) < 1.3 * np.abs(BIAS))
    assert all(math.isfinite(v) for s in states for v in s.covariance_diag)


def test_tuned_filter_estimates_bias_closely(rest_samples):
    params = EstimatorParams(calib_max_gyro_std_rad_s=0.0, bias_time_constant_s=1e5,
                             q_diag=[1e-6, 1e-9, 1e-6, 1e-9, 1e-6, 1e-9],
                             r_diag=[0.005 ** 2, 0.005 ** 2, 0.03 ** 2], p0_diag=[0.01, 1e-3] * 3)
    est = Estimator(params)
    states = run(est, rest_samples(3000, 50.0, roll_rad=ROLL, pitch_rad=PITCH, heading_deg=30.0,
                                   gyro_body_rad_s=BIAS))
    bias = np.array(states[-1].gyro_bias_rad_s)
    # Channels are in the tilted T-ish frame of eq. 2.7, so compare with R(roll, pitch, 0) BIAS.
    from rovnav_estimator.model import rates_to_tangent
    expected = rates_to_tangent(BIAS, ROLL, PITCH)
    print("tuned bias", bias, "expected", expected)
    np.testing.assert_allclose(bias, expected, atol=0.002)


def test_calibration_seeds_bias_and_attitude(rest_samples):
    est = Estimator(EstimatorParams())
    reply = est.calibrate(rest_samples(200, roll_rad=ROLL, pitch_rad=PITCH, heading_deg=359.0,
                                       gyro_body_rad_s=BIAS))
    assert reply["samples"] == 200
    assert reply["roll_rad"] == pytest.approx(ROLL, abs=0.005)
    assert reply["pitch_rad"] == pytest.approx(PITCH, abs=0.005)
    assert math.degrees(reply["yaw_rad"]) % 360 == pytest.approx(359.0, abs=0.5)
    np.testing.assert_allclose(reply["gyro_bias_rad_s"], BIAS, atol=0.003)
    assert reply["surface_pa"] == pytest.approx(adc_to_pa(pa_to_adc(STANDARD_ATMOSPHERE_PA)))
    state = est.update(rest_samples(1, t0=10.0, roll_rad=ROLL, pitch_rad=PITCH)[0])
    assert state.calibrated and state.aligned


@pytest.mark.parametrize("kind", ["turning", "shaking", "tumbling"])
def test_calibration_refuses_motion(rest_samples, sample_maker, kind):
    est = Estimator(EstimatorParams())
    rng = np.random.default_rng(3)
    if kind == "turning":  # a steady 20 deg/s turn: small spread, large mean rate
        samples = rest_samples(100, gyro_body_rad_s=(0.0, 0.0, 0.35))
    elif kind == "shaking":
        samples = [sample_maker(i / 100, accel_noise=2.0, rng=rng) for i in range(100)]
    else:
        samples = [sample_maker(i / 100, gyro_body_rad_s=rng.normal(0, 0.5, 3), rng=rng) for i in range(100)]
    before = dataclasses.asdict(est.params)
    with pytest.raises(RequestError, match="not at rest"):
        est.calibrate(samples)
    assert not est.calibrated and dataclasses.asdict(est.params) == before


def test_calibration_refuses_no_samples(sample_maker):
    est = Estimator(EstimatorParams())
    with pytest.raises(RequestError, match="no usable"):
        est.calibrate([])
    bad = sample_maker(0.0)
    bad.gyro_body_rad_s = [float("nan"), 0.0, 0.0]
    with pytest.raises(RequestError, match="no usable"):
        est.calibrate([bad])


@pytest.mark.parametrize("start_deg, expected_end_deg", [
    (340.0, 60.0),  # compass 359 -> 0: yaw starts at -20 deg (nearest to 0) and goes to +60
    (150.0, 230.0),  # through 180: yaw keeps growing past pi instead of jumping to -pi
])
def test_yaw_stays_continuous_through_north(sample_maker, start_deg, expected_end_deg):
    est = Estimator(EstimatorParams())
    rate = math.radians(10.0)  # 10 deg/s clockwise for 8 s
    states = []
    for i in range(801):
        t = i / 100
        heading = (start_deg + math.degrees(rate * t)) % 360.0
        states.append(est.update(sample_maker(t, heading_deg=heading, gyro_body_rad_s=(0, 0, rate))))
    yaw = np.array([s.yaw_rad for s in states])
    raw = np.array([s.yaw_unfiltered_rad for s in states])
    assert np.max(np.abs(np.diff(yaw))) < math.radians(1.0)
    assert np.max(np.abs(np.diff(raw))) < math.radians(1.0)
    assert math.degrees(yaw[-1]) == pytest.approx(expected_end_deg, abs=1.0)
    assert math.degrees(raw[-1]) == pytest.approx(expected_end_deg, abs=1e-6)


def test_stale_compass_predicts_yaw_from_gyro(sample_maker):
    est = Estimator(EstimatorParams(align_window_s=0.0))
    est.update(sample_maker(0.0, heading_deg=90.0))
    rate = math.radians(5.0)
    for i in range(1, 201):  # 2 s at 5 deg/s with a stuck, invalid compass reading 0
        state = est.update(sample_maker(i / 100, heading_deg=0.0, compass_valid=False,
                                        gyro_body_rad_s=(0, 0, rate)))
    assert math.degrees(state.yaw_rad) == pytest.approx(100.0, abs=0.2)
    assert state.compass_used is False


@pytest.mark.parametrize("true_depth_m", [0.20, 0.50, 0.70, 0.90])
def test_depth_against_the_thesis_table(rest_samples, true_depth_m):
    est = Estimator(EstimatorParams())
    est.calibrate(rest_samples(50))
    surface_pa = est.params.surface_pa
    adc = pa_to_adc(surface_pa + est.params.gamma_n_m3 * true_depth_m)
    state = est.update(rest_samples(1, t0=5.0, pressure_adc=adc)[0])
    one_count_m = adc_to_pa(1) / est.params.gamma_n_m3  # 6.87 cm
    print(f"depth {true_depth_m:.2f} m reads {state.z_m:.3f} m (one count {one_count_m:.4f} m)")
    assert abs(state.z_m - true_depth_m) <= one_count_m


def test_dead_reckoning_along_known_yaw(rest_samples):
    est = Estimator(EstimatorParams(surge_speed_m_s=1.2))
    est.calibrate(rest_samples(50, heading_deg=60.0))
    est.set_thrusters(0.5, 0.5)  # 0.6 m/s
    states = run(est, rest_samples(1001, 100.0, t0=1.0, heading_deg=60.0))
    last = states[-1]
    assert last.speed_m_s == pytest.approx(0.6)
    assert last.x_m == pytest.approx(6.0 * math.cos(math.radians(60)), abs=0.05)
    assert last.y_m == pytest.approx(6.0 * math.sin(math.radians(60)), abs=0.05)


def test_uncertainty_grows_without_fixes_and_resets_on_fix(rest_samples):
    est = Estimator(EstimatorParams(position_sigma_growth=[0.2, 0.05]))
    est.calibrate(rest_samples(50))
    est.set_thrusters(0.5, 0.5)  # 0.5 m/s
    states = run(est, rest_samples(1000, 100.0, t0=1.0))
    sigma = np.array([s.position_sigma_m for s in states])
    assert np.all(np.diff(sigma) > 0)
    t, d = states[-1].time_since_fix_s, 0.5 * states[-1].time_since_fix_s
    assert t == pytest.approx(9.99, abs=0.02)
    assert sigma[-1] == pytest.approx(math.hypot(0.2 * d, 0.05 * t), rel=1e-6)
    est.fix_position(3.0, -4.0)
    state = est.update(rest_samples(1, t0=11.0)[0])
    assert state.position_sigma_m < 0.01 and state.time_since_fix_s < 0.02
    assert state.x_m == pytest.approx(3.0, abs=0.01) and state.y_m == pytest.approx(-4.0, abs=0.01)
    with pytest.raises(ValueError):
        est.fix_position(float("nan"), 0.0)


@pytest.mark.parametrize("changes", [
    {"q_diag": [0.01] * 5},
    {"q_diag": [0.01, 0.01, float("nan"), 0.01, 0.01, 0.01]},
    {"r_diag": [0.1, 0.1, -0.5]},
    {"r_diag": [0.1, 0.1, 0.0]},
    {"bias_time_constant_s": float("nan")},
    {"bias_time_constant_s": 0.0},
    {"surge_speed_m_s": "fast"},
    {"position_sigma_growth": [0.1]},
    {"r_diag": [0.1, 0.1, 0.1], "no_such_setting": 1},
])
def test_bad_params_change_nothing(changes):
    est = Estimator(EstimatorParams())
    before = dataclasses.asdict(est.params)
    with pytest.raises(ConfigError):
        est.set_params(changes)
    assert dataclasses.asdict(est.params) == before


def test_params_apply_and_q_shorthand():
    est = Estimator(EstimatorParams())
    p = est.set_params({"q_diag": 0.02, "r_diag": [0.1, 0.2, 0.3], "bias_time_constant_s": 10})
    assert p.q_diag == [0.02] * 6 and p.r_diag == [0.1, 0.2, 0.3] and p.bias_time_constant_s == 10.0


def test_nan_sample_is_dropped_not_propagated(rest_samples):
    est = Estimator(EstimatorParams())
    good = rest_samples(100, roll_rad=ROLL)
    run(est, good)
    bad = rest_samples(1, t0=2.0)[0]
    bad.accel_body_m_s2 = [float("nan"), 0.0, -9.81]
    before = est.kf.x.copy()
    state = est.update(bad)
    assert est.dropped["non_finite"] == 1
    np.testing.assert_array_equal(est.kf.x, before)
    late = rest_samples(1, t0=0.5)[0]  # older than the last accepted sample
    est.update(late)
    assert est.dropped["time_not_increasing"] == 1
    state = est.update(rest_samples(1, t0=2.01, roll_rad=ROLL)[0])
    assert all(math.isfinite(v) for v in (state.roll_rad, state.pitch_rad, state.yaw_rad, state.x_m))


def test_variable_sample_rate(rest_samples):
    # 10 Hz then 905 Hz: phi and Delta follow the actual dT, the attitude stays put.
    est = Estimator(EstimatorParams())
    run(est, rest_samples(50, 10.0, roll_rad=ROLL, pitch_rad=PITCH, heading_deg=200.0))
    states = run(est, rest_samples(2000, 905.0, t0=5.0, roll_rad=ROLL, pitch_rad=PITCH, heading_deg=200.0))
    assert states[-1].roll_rad == pytest.approx(ROLL, abs=math.radians(1.0))
    assert math.degrees(states[-1].yaw_rad) % 360 == pytest.approx(200.0, abs=2.0)


@pytest.mark.parametrize("transform", ["thesis", "euler"])
def test_gyro_transform_yaw_rate(sample_maker, transform):
    # Tilted vehicle turning about its own z axis, compass stale: yaw follows the chosen input.
    roll, pitch, r = math.radians(30.0), math.radians(20.0), math.radians(10.0)
    est = Estimator(EstimatorParams(align_window_s=0.0, gyro_transform=transform,
                                    q_diag=[1e-9] * 6, r_diag=[1e-6, 1e-6, 1.0]))
    est.update(sample_maker(0.0, roll_rad=roll, pitch_rad=pitch, heading_deg=0.0))
    for i in range(1, 101):
        state = est.update(sample_maker(i / 100, roll_rad=roll, pitch_rad=pitch, compass_valid=False,
                                        gyro_body_rad_s=(0.0, 0.0, r)))
    if transform == "thesis":  # eq. 2.7: z row of R(roll, pitch, 0) @ [0, 0, r]
        expected = math.cos(roll) * math.cos(pitch) * r
    else:  # Euler rates: psi_dot = (sin(roll) q + cos(roll) r) / cos(pitch)
        expected = math.cos(roll) / math.cos(pitch) * r
    assert state.yaw_rad == pytest.approx(expected * 1.0, rel=0.01)


def test_accel_gate_skips_tilt_while_accelerating(sample_maker):
    est = Estimator(EstimatorParams(align_window_s=0.0, accel_gate_m_s2=1.0))
    est.update(sample_maker(0.0))
    for i in range(1, 101):  # 1 s of a 5 m/s^2 surge acceleration: eq. 2.6 would read a pitch
        s = sample_maker(i / 100)
        s.accel_body_m_s2 = [5.0, 0.0, -9.81]
        state = est.update(s)
    assert abs(state.pitch_rad) < 1e-6 and abs(state.pitch_unfiltered_rad) > 0.4
    est.set_params({"accel_gate_m_s2": 0.0})
    for i in range(101, 200):
        s = sample_maker(i / 100)
        s.accel_body_m_s2 = [5.0, 0.0, -9.81]
        state = est.update(s)
    assert state.pitch_rad > 0.4  # the thesis filter follows it: a surge looks like nose up
