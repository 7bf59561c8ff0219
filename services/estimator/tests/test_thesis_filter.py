"""The plain-float thesis filter against filterpy's 6-state filter with the thesis matrices."""

import math

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter
from rovnav.protocol.frames import euler_rate_matrix

from rovnav_estimator.model import (input_matrix, measurement_matrix, rates_to_tangent,
                                    transition_matrix)
from rovnav_estimator.thesis_filter import ThesisFilter, euler_rates, tangent_rates


def test_matches_filterpy_sample_by_sample():
    rng = np.random.default_rng(3)
    tau, q = 300.0, [1e-5, 1e-9, 2e-5, 1e-9, 3e-5, 2e-9]
    r, p0 = [0.01, 0.02, 0.05], [0.1, 1e-4, 0.2, 1e-4, 0.3, 2e-4]
    x0 = [0.1, -0.001, -0.2, 0.002, 1.0, 0.0005]
    ref = KalmanFilter(dim_x=6, dim_z=3, dim_u=3)
    ref.x, ref.P = np.array(x0).reshape(6, 1), np.diag(p0)
    fast = ThesisFilter()
    fast.reset(x0, p0)
    for k in range(2000):
        dt = 1.0 / 905.0 * (1.0 + 0.5 * rng.random())
        u = rng.normal(0.0, 0.3, 3)
        ref.predict(u=u.reshape(3, 1), B=input_matrix(dt), F=transition_matrix(dt, (tau,) * 3),
                    Q=np.diag(q))
        fast.predict(tuple(u), dt, tau, q)
        use_tilt, use_yaw = k % 7 != 3, k % 90 == 0
        z = rng.normal(0.0, 0.2, 3)
        zt = np.array([z[0] if use_tilt else 0.0, z[1] if use_tilt else 0.0,
                       z[2] if use_yaw else 0.0])
        ref.update(zt.reshape(3, 1), R=np.diag(r), H=measurement_matrix(use_tilt, use_yaw))
        if use_tilt:
            fast.update_angle(0, z[0], r[0])
            fast.update_angle(1, z[1], r[1])
        if use_yaw:
            y, s = fast.update_angle(2, z[2], r[2])
            assert y == pytest.approx(float(ref.y[2, 0]), abs=1e-12)
            assert s == pytest.approx(float(ref.S[2, 2]), rel=1e-9)
    np.testing.assert_allclose(fast.x, ref.x[:, 0], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(fast.covariance_diag(), np.diag(ref.P), rtol=1e-8, atol=1e-15)
    for i, (_, p01, _) in enumerate(fast.p):
        assert p01 == pytest.approx(ref.P[2 * i, 2 * i + 1], rel=1e-8, abs=1e-15)
    # the off-diagonal blocks stay zero: three independent filters
    block = np.kron(np.eye(3), np.ones((2, 2)))
    assert np.max(np.abs(ref.P * (1 - block))) < 1e-15


@pytest.mark.parametrize("roll,pitch", [(0.0, 0.0), (0.4, -0.3), (-2.5, 1.2)])
def test_rate_transforms_match_the_matrices(roll, pitch):
    w = [0.3, -0.2, 0.7]
    np.testing.assert_allclose(tangent_rates(w, roll, pitch), rates_to_tangent(w, roll, pitch),
                               atol=1e-15)
    np.testing.assert_allclose(euler_rates(w, roll, pitch), euler_rate_matrix(roll, pitch) @ w,
                               atol=1e-12)


def test_refuses_bad_input():
    f = ThesisFilter()
    with pytest.raises(ValueError):
        f.reset([0.0] * 5, [1.0] * 6)
    f.reset([0.0] * 6, [1.0] * 6)
    with pytest.raises(ValueError):
        f.predict((0.0, 0.0, 0.0), math.nan, 300.0, [0.0] * 6)
    with pytest.raises(ValueError):
        euler_rates([0.0, 0.0, 0.0], 0.0, math.pi / 2)
