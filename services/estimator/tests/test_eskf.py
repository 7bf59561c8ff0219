"""The quaternion ESKF on synthetic, seeded IMU data with a known truth."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from rovnav.config import updated
from rovnav.errors import ConfigError
from rovnav.messages import NavModuleSample

from rovnav_estimator import Estimator, EstimatorParams
from rovnav_estimator.attitude import EskfAttitude
from rovnav_estimator.attitude import quaternion as quat

RATE_HZ = 100.0
DT = 1.0 / RATE_HZ
G = 9.81
# Earth field, NED, uT: horizontal 20 north, 45 down (dip about 66 deg)
MAG_NED = np.array([20.0, 0.0, 45.0])


def eskf(**changes) -> EskfAttitude:
    return EskfAttitude(updated(EstimatorParams(), {"attitude": "eskf", **changes}))


class Truth:
    """A vehicle turning at ``rate_body`` (rad/s) from ``rpy``; seeded sensor readings."""

    def __init__(self, rpy=(0.0, 0.0, 0.0), rate_body=(0.0, 0.0, 0.0), bias=(0.0, 0.0, 0.0),
                 seed: int = 0):
        self.q = quat.from_euler_zyx(*rpy)
        self.rate = np.array(rate_body, float)
        self.bias = np.array(bias, float)
        self.rng = random.Random(seed)

    def step(self) -> None:
        self.q = quat.normalized(quat.multiply(self.q, quat.from_rotation_vector(*(self.rate * DT))))

    @property
    def R(self) -> np.ndarray:
        return np.array(quat.rotation_matrix(self.q)).reshape(3, 3)

    def gyro(self) -> list[float]:
        return [w + b + self.rng.gauss(0.0, 0.005) for w, b in zip(self.rate, self.bias)]

    def accel(self, accel_nav=(0.0, 0.0, 0.0)) -> list[float]:
        f = self.R.T @ (np.asarray(accel_nav) - np.array([0.0, 0.0, G]))
        return [v + self.rng.gauss(0.0, 0.05) for v in f]

    def mag(self, disturbance_body=(0.0, 0.0, 0.0)) -> list[float]:
        m = self.R.T @ MAG_NED + np.asarray(disturbance_body)
        return [v + self.rng.gauss(0.0, 0.3) for v in m]

    def heading(self) -> float:
        return quat.euler_zyx(quat.rotation_matrix(self.q))[2] + self.rng.gauss(0.0, math.radians(1.5))

    def euler(self) -> tuple[float, float, float]:
        return quat.euler_zyx(quat.rotation_matrix(self.q))


def attitude_error_deg(f: EskfAttitude, truth: Truth) -> float:
    """Angle of the rotation between estimate and truth."""
    e = quat.multiply(f.q, (truth.q[0], -truth.q[1], -truth.q[2], -truth.q[3]))
    return math.degrees(2.0 * math.acos(min(1.0, abs(e[0]))))


def tilt_error_deg(f: EskfAttitude, truth: Truth) -> float:
    """Angle between the estimated and true vertical in BODY."""
    a = np.array(quat.rotation_matrix(f.q)).reshape(3, 3)[2]
    b = truth.R[2]
    return math.degrees(math.acos(min(1.0, float(a @ b))))


def run(f: EskfAttitude, truth: Truth, seconds: float, compass_every: int = 10, **kw) -> None:
    for i in range(int(seconds * RATE_HZ)):
        truth.step()
        heading = truth.heading() if i % compass_every == 0 else None
        f.step(truth.gyro(), truth.accel(), DT, heading_rad=heading, **kw)


def test_converges_from_a_30_deg_initial_error():
    truth = Truth(rpy=(math.radians(10), math.radians(-5), math.radians(40)), seed=1)
    f = eskf(eskf_p0_attitude_rad=0.6, eskf_heading_gate_nis=0.0)
    roll, pitch, yaw = truth.euler()
    f.reset(roll + math.radians(30), pitch - math.radians(20), yaw + math.radians(30), [0.0] * 3)
    assert attitude_error_deg(f, truth) > 30.0
    run(f, truth, 30.0)
    assert attitude_error_deg(f, truth) < 1.0


def test_follows_a_tilted_turn_with_the_gyro():
    # Roll 20 deg, turning about BODY z at 30 deg/s: yaw, pitch and roll all change with time.
    truth = Truth(rpy=(math.radians(20), 0.0, 0.0), rate_body=(0.0, 0.0, math.radians(30)), seed=2)
    f = eskf()
    f.reset(*truth.euler(), [0.0] * 3)
    worst = 0.0
    for _ in range(20):
        run(f, truth, 1.0)
        worst = max(worst, attitude_error_deg(f, truth))
    assert worst < 1.5


def test_rejects_a_3_g_translation():
    truth = Truth(seed=3)
    f = eskf()
    f.reset(0.0, 0.0, 0.0, [0.0] * 3)
    run(f, truth, 5.0)
    for i in range(int(2.0 * RATE_HZ)):  # 3 g surge for 2 s
        truth.step()
        f.step(truth.gyro(), truth.accel((3 * G, 0.0, 0.0)), DT,
               heading_rad=truth.heading() if i % 10 == 0 else None)
        assert tilt_error_deg(f, truth) < 0.5
    assert f.rejected["accel_norm"] >= 199
    # Without the norm test and the adaptive R the same push tilts the estimate by degrees.
    g = eskf(eskf_accel_reject_m_s2=100.0, eskf_accel_dynamic_s=0.0)
    g.reset(0.0, 0.0, 0.0, [0.0] * 3)
    for _ in range(int(2.0 * RATE_HZ)):
        g.step(truth.gyro(), truth.accel((3 * G, 0.0, 0.0)), DT)
    assert tilt_error_deg(g, truth) > 3.0


def test_detects_a_magnetic_disturbance_and_keeps_the_heading():
    truth = Truth(rpy=(0.0, 0.0, math.radians(60)), seed=4)
    f = eskf(eskf_heading_gate_nis=0.0)
    f.reset(*truth.euler(), [0.0] * 3)
    for _ in range(int(3.0 * RATE_HZ)):  # learns the reference at rest
        truth.step()
        f.step(truth.gyro(), truth.accel(), DT, mag_body=truth.mag())
    assert f.mag_reference.norm == pytest.approx(float(np.linalg.norm(MAG_NED)), rel=0.02)
    flagged = 0
    for _ in range(int(5.0 * RATE_HZ)):  # a magnet beside the sensor: 30 uT sideways in BODY
        truth.step()
        f.step(truth.gyro(), truth.accel(), DT, mag_body=truth.mag((0.0, -30.0, 0.0)))
        flagged += f.mag_disturbed
    assert flagged > 0.95 * 5.0 * RATE_HZ
    assert abs(math.degrees(f.euler()[2] - truth.euler()[2])) < 1.0
    # Unchecked, the same field turns the heading by tens of degrees.
    g = eskf(eskf_mag_norm_gate=10.0, eskf_mag_dip_gate_rad=3.14, eskf_heading_gate_nis=0.0)
    g.reset(*truth.euler(), [0.0] * 3)
    for _ in range(int(5.0 * RATE_HZ)):
        g.step(truth.gyro(), truth.accel(), DT, mag_body=truth.mag((0.0, -30.0, 0.0)))
    assert abs(math.degrees(g.euler()[2] - truth.euler()[2])) > 10.0


def test_adaptive_r_alone_limits_the_tilt_of_a_3_g_push():
    truth = Truth(seed=3)
    f = eskf(eskf_accel_reject_m_s2=100.0)  # no norm test: only R grows with (|f| - g)^2
    f.reset(0.0, 0.0, 0.0, [0.0] * 3)
    run(f, truth, 5.0)
    for _ in range(int(2.0 * RATE_HZ)):
        truth.step()
        f.step(truth.gyro(), truth.accel((3 * G, 0.0, 0.0)), DT)
    assert tilt_error_deg(f, truth) < 1.0


def test_estimates_a_known_gyro_bias():
    bias = (0.01, -0.02, 0.015)  # rad/s: 0.6, 1.1, 0.9 deg/s
    truth = Truth(rpy=(math.radians(5), math.radians(3), 1.0), bias=bias, seed=5)
    f = eskf()
    f.reset(*truth.euler(), [0.0] * 3)
    run(f, truth, 120.0)
    for est, true in zip(f.b, bias):
        assert est == pytest.approx(true, abs=1e-3)
    assert attitude_error_deg(f, truth) < 0.5
    # the covariance says so too: 1 sigma below the tolerance
    assert max(f.covariance_diag()[1::2]) < (1e-3) ** 2


def test_innovations_and_their_variance_are_published():
    truth = Truth(seed=6)
    f = eskf()
    f.reset(0.0, 0.0, 0.0, [0.0] * 3)
    nis = []
    for i in range(int(20 * RATE_HZ)):
        truth.step()
        heading = truth.heading() if i % 10 == 0 else None
        f.step(truth.gyro(), truth.accel(), DT, heading_rad=heading)
        if f.heading_used and i > RATE_HZ:
            nis.append(f.heading_innovation ** 2 / f.heading_innovation_var)
    assert f.accel_innovation_var[0] > 0.0
    # 1.5 deg compass noise vs the density 0.01 rad/sqrt(Hz) at 10 Hz (1.8 deg): NIS about 0.7
    assert 0.3 < float(np.mean(nis)) < 1.5


def _sample(t: float, seq: int, **kw) -> NavModuleSample:
    base = dict(t=t, seq=seq, accel_body_m_s2=[0.0, 0.0, -G], gyro_body_rad_s=[0.0, 0.0, 0.0],
                heading_deg=90.0, temperature_c=20.0, pressure_adc=150, pressure_pa=101325.0,
                compass_valid=True, compass_fresh=True)
    base.update(kw)
    return NavModuleSample(**base)


def test_estimator_selects_the_eskf_and_publishes_its_innovations():
    with pytest.raises(ConfigError):
        Estimator(EstimatorParams()).set_params({"attitude": "kalman"})
    est = Estimator(updated(EstimatorParams(), {"attitude": "eskf"}))
    est.calibrate([_sample(i * DT, i) for i in range(100)])
    state = None
    for i in range(100, 400):
        state = est.update(_sample(i * DT, i, heading_deg=92.0, compass_fresh=i % 10 == 0))
    assert state is not None
    assert math.degrees(state.yaw_rad) == pytest.approx(92.0, abs=0.5)
    assert state.heading_innovation_var_rad2 > 0.0
    assert len(state.accel_innovation_m_s2) == 3 and len(state.covariance_diag) == 6
    # switched back at run time, the thesis filter carries on from the ESKF's estimate
    est.set_params({"attitude": "thesis"})
    state = est.update(_sample(400 * DT, 400, heading_deg=92.0))
    assert est.attitude is None
    assert math.degrees(state.yaw_rad) == pytest.approx(92.0, abs=0.5)


def test_a_malformed_magnetometer_is_counted_and_dropped():
    est = Estimator(updated(EstimatorParams(), {"attitude": "eskf"}))
    est.calibrate([_sample(i * DT, i) for i in range(100)])
    for i, bad in enumerate(([1.0, 2.0], ["x", 1.0, 2.0], [math.nan, 0.0, 1.0], 5)):
        state = est.update(_sample((100 + i) * DT, 100 + i, extra={"mag_body": bad}))
        assert math.isfinite(state.yaw_rad)
    assert est.dropped["mag_body"] == 4
    state = est.update(_sample(110 * DT, 110, extra={"mag_body": [20.0, 0.0, 45.0]}))
    assert math.isfinite(state.yaw_rad)


def test_rest_detection_reads_the_bias_off_the_gyro():
    bias = (0.004, -0.003, 0.005)
    truth = Truth(rpy=(0.1, -0.05, 2.0), bias=bias, seed=7)
    slow = eskf()
    fast = eskf(eskf_rest_s=1.0)
    for f in (slow, fast):
        f.reset(*truth.euler(), [0.0] * 3)
    for i in range(int(10 * RATE_HZ)):
        truth.step()
        g, a = truth.gyro(), truth.accel()
        heading = truth.heading() if i % 10 == 0 else None
        slow.step(g, a, DT, heading_rad=heading)
        fast.step(g, a, DT, heading_rad=heading)
    fast_error = max(abs(e - t) for e, t in zip(fast.b, bias))
    slow_error = max(abs(e - t) for e, t in zip(slow.b, bias))
    assert fast_error < 3e-4 < slow_error
