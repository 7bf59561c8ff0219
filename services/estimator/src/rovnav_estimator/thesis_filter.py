"""The thesis 5.4 attitude Kalman filter in plain floats: three 2-state filters, exactly.

The 6-state filter x = [roll, b_roll, pitch, b_pitch, yaw, b_yaw] has a block-diagonal
transition (one [[1, T(1 - e^{-dT/T})], [0, e^{-dT/T}]] block per axis), a diagonal Q, a
diagonal R and an H that picks one angle per row; started from a diagonal P0, P stays
block-diagonal for ever. So the filter *is* three independent 2-state filters, and written out
per axis in floats it gives filterpy's 6-state result (to rounding: the tests compare the two
sample by sample) at a fraction of the cost: numpy's per-call overhead on 6x6 matrices was
about 130 us per sample at 905 samples/s.

Per axis, with angle a, bias state b (added to the rate), c = T(1 - e), e = e^{-dT/T}::

    predict:  a = a + c b + dT u ;  b = e b
              P = F P F' + Q
    update:   y = z - a ;  S = P00 + r ;  K = [P00, P01] / S
              x = x + K y ;  P = (I - K H) P (I - K H)' + K r K'   (Joseph form)
"""

from __future__ import annotations

import math

__all__ = ["ThesisFilter", "tangent_rates"]


def tangent_rates(gyro_body_rad_s, roll_rad: float, pitch_rad: float) -> tuple[float, float, float]:
    """Eq. 2.7: omega* = R(roll, pitch, 0) omega_body (rad/s), written out."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    wx, wy, wz = float(gyro_body_rad_s[0]), float(gyro_body_rad_s[1]), float(gyro_body_rad_s[2])
    return (cp * wx + sp * sr * wy + cr * sp * wz,
            cr * wy - sr * wz,
            -sp * wx + cp * sr * wy + cp * cr * wz)


def euler_rates(gyro_body_rad_s, roll_rad: float, pitch_rad: float) -> tuple[float, float, float]:
    """T(Theta) omega_body, the Euler-angle rates (Fossen); pitch must be short of +-90 deg."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp = math.cos(pitch_rad)
    if abs(cp) < 1e-6:
        raise ValueError("pitch at +-90 deg: Euler rates undefined")
    tp = math.tan(pitch_rad)
    wx, wy, wz = float(gyro_body_rad_s[0]), float(gyro_body_rad_s[1]), float(gyro_body_rad_s[2])
    return (wx + sr * tp * wy + cr * tp * wz, cr * wy - sr * wz, (sr * wy + cr * wz) / cp)


class ThesisFilter:
    """State ``x`` (6 floats, thesis order) and, per axis, P as (P00, P01, P11)."""

    def __init__(self) -> None:
        self.x = [0.0] * 6
        self.p = [[0.0, 0.0, 0.0] for _ in range(3)]
        self.yaw_innovation = 0.0  # y and S of the latest compass update
        self.yaw_innovation_var = 0.0

    def reset(self, x: list[float], p0_diag: list[float]) -> None:
        if len(x) != 6 or len(p0_diag) != 6:
            raise ValueError(f"x and p0_diag need 6 entries, got {len(x)} and {len(p0_diag)}")
        self.x = [float(v) for v in x]
        self.p = [[float(p0_diag[2 * i]), 0.0, float(p0_diag[2 * i + 1])] for i in range(3)]

    def covariance_diag(self) -> list[float]:
        """diag(P) in the thesis order."""
        p = self.p
        return [p[0][0], p[0][2], p[1][0], p[1][2], p[2][0], p[2][2]]

    def predict(self, u: tuple[float, float, float], dt_s: float, tau_s: float,
                q_diag: list[float]) -> None:
        """x = phi x + Delta u ;  P = phi P phi' + Q, with ``u`` the tangent-frame rates."""
        if not (dt_s >= 0.0 and math.isfinite(dt_s)):
            raise ValueError(f"dt_s must be finite and >= 0, got {dt_s!r}")
        e = math.exp(-dt_s / tau_s)
        c = tau_s * (1.0 - e)
        x = self.x
        for i in range(3):
            a, b = 2 * i, 2 * i + 1
            x[a] = x[a] + c * x[b] + dt_s * u[i]
            x[b] = e * x[b]
            p = self.p[i]
            p00, p01, p11 = p
            p[0] = p00 + 2.0 * c * p01 + c * c * p11 + q_diag[a]
            p[1] = e * (p01 + c * p11)
            p[2] = e * e * p11 + q_diag[b]

    def update_angle(self, axis: int, z: float, r: float) -> tuple[float, float]:
        """Measure angle ``axis`` (0 roll, 1 pitch, 2 yaw) as ``z`` with variance ``r``;
        returns the innovation and its variance (y, S)."""
        x = self.x
        a, b = 2 * axis, 2 * axis + 1
        p = self.p[axis]
        p00, p01, p11 = p
        y = z - x[a]
        s = p00 + r
        k0, k1 = p00 / s, p01 / s
        x[a] += k0 * y
        x[b] += k1 * y
        g = 1.0 - k0
        p[0] = g * g * p00 + k0 * k0 * r
        p[1] = -g * k1 * p00 + g * p01 + k0 * k1 * r
        p[2] = k1 * k1 * p00 - 2.0 * k1 * p01 + p11 + k1 * k1 * r
        if axis == 2:
            self.yaw_innovation, self.yaw_innovation_var = y, s
        return y, s
