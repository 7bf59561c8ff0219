"""The discrete matrices of thesis 5.4 against their closed forms, and the measurements."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from rovnav_estimator.model import (H, H_NO_COMPASS, input_matrix, rates_to_tangent,
                                    tilt_compensated_heading, tilt_from_specific_force,
                                    transition_matrix)


def continuous_model(tau_s: float) -> tuple[np.ndarray, np.ndarray]:
    """A and B of theta_dot = omega + b, b_dot = -b/T, for three axes."""
    A = np.zeros((6, 6))
    B = np.zeros((6, 3))
    for i in range(3):
        A[2 * i, 2 * i + 1] = 1.0
        A[2 * i + 1, 2 * i + 1] = -1.0 / tau_s
        B[2 * i, i] = 1.0
    return A, B


@pytest.mark.parametrize("dt_s", [1 / 905, 0.01, 0.1, 1.0])
@pytest.mark.parametrize("tau_s", [5.0, 0.7])
def test_phi_is_the_closed_form_and_expm(dt_s, tau_s):
    phi = transition_matrix(dt_s, (tau_s, tau_s, tau_s))
    decay = math.exp(-dt_s / tau_s)
    closed = np.zeros((6, 6))
    for r in (0, 2, 4):
        closed[r, r] = 1.0
        closed[r, r + 1] = tau_s * (1 - decay)
        closed[r + 1, r + 1] = decay
    np.testing.assert_allclose(phi, closed, rtol=0, atol=1e-15)
    A, _ = continuous_model(tau_s)
    np.testing.assert_allclose(phi, expm(A * dt_s), atol=1e-12)


@pytest.mark.parametrize("dt_s", [1 / 905, 0.05, 1.0])
def test_delta_is_the_integral_of_expm(dt_s):
    A, B = continuous_model(5.0)
    taus = np.linspace(0.0, dt_s, 201)
    integral = np.trapezoid([expm(A * tau) for tau in taus], taus, axis=0) @ B
    expected = np.zeros((6, 3))
    expected[0, 0] = expected[2, 1] = expected[4, 2] = dt_s
    np.testing.assert_allclose(input_matrix(dt_s), expected, atol=0)
    np.testing.assert_allclose(input_matrix(dt_s), integral, atol=1e-9)


def test_h_selects_roll_pitch_yaw():
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    np.testing.assert_array_equal(H @ x, [1.0, 3.0, 5.0])
    np.testing.assert_array_equal(H_NO_COMPASS @ x, [1.0, 3.0, 0.0])


def test_bad_dt_refused():
    with pytest.raises(ValueError):
        transition_matrix(float("nan"), (5.0, 5.0, 5.0))
    with pytest.raises(ValueError):
        input_matrix(-0.1)


def test_tilt_uses_specific_force_sign():
    assert tilt_from_specific_force([0.0, 0.0, -9.81]) == pytest.approx((0.0, 0.0))
    # Nose up 10 deg: gravity has a component along -x BODY, specific force along +x.
    roll, pitch = tilt_from_specific_force([9.81 * math.sin(0.1745), 0.0, -9.81 * math.cos(0.1745)])
    assert pitch == pytest.approx(0.1745, abs=1e-9) and roll == pytest.approx(0.0, abs=1e-12)
    # Starboard down 20 deg (positive roll): gravity along +y BODY, specific force along -y.
    roll, pitch = tilt_from_specific_force([0.0, -9.81 * math.sin(0.349), -9.81 * math.cos(0.349)])
    assert roll == pytest.approx(0.349, abs=1e-9) and pitch == pytest.approx(0.0, abs=1e-12)


def test_rates_to_tangent_level_is_identity():
    np.testing.assert_allclose(rates_to_tangent([0.1, 0.2, 0.3], 0.0, 0.0), [0.1, 0.2, 0.3])


@pytest.mark.parametrize("yaw_deg", [0.0, 45.0, 170.0, -100.0])
def test_tilt_compensated_heading_roundtrip(yaw_deg):
    from rovnav.protocol.frames import rotation_zyx
    field_ned = np.array([20.0, 0.0, 45.0])  # north and strongly down, uT
    roll, pitch, yaw = 0.3, -0.2, math.radians(yaw_deg)
    mag_body = rotation_zyx(roll, pitch, yaw).T @ field_ned
    assert math.degrees(tilt_compensated_heading(mag_body, roll, pitch)) == pytest.approx(yaw_deg, abs=1e-9)
