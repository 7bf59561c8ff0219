"""Error-state Kalman filter for attitude with gyro bias (Sola, "Quaternion kinematics for the
error-state Kalman filter", 2017, sections 5-7; local, BODY-frame attitude error).

Nominal state: the quaternion ``q`` (BODY in the T frame, see :mod:`.quaternion`) and the gyro
bias ``b`` (rad/s, BODY, the sensor's bias: true rate = gyro - b). The Kalman filter runs on the
6-state error ``x = [dtheta (rad, BODY), db (rad/s)]`` with covariance ``P``; after every update
the error is injected into the nominal state and reset to zero.

Noise is given per second (continuous-time spectral densities) and discretised with the actual
dT, so the behaviour does not depend on the sample rate:

- gyro white noise N_g (rad/s/sqrt(Hz)): Q_theta = N_g^2 dT
- gyro bias random walk N_b (rad/s^2/sqrt(Hz)): Q_b = N_b^2 dT
- accelerometer as a gravity direction N_a (m/s^2/sqrt(Hz)): R_a = N_a^2 / dT
- heading (compass or levelled magnetometer) N_h (rad/sqrt(Hz)): R_h = N_h^2 / (time since the
  previous heading measurement)

Measurements, each optional per step: the specific force (gravity direction; rejected while its
norm is far from g or its innovation fails a chi-square gate), a heading (the OS4000-T gives a
tilt-compensated heading, not a field), or a raw magnetometer vector whose field norm and dip
angle are checked against a reference learned just after alignment (the vehicle at rest).
Headings correct only the rotation about the vertical (H = e_z' R), so a wrong heading cannot
tilt the estimate.
"""

from __future__ import annotations

import math

import numpy as np

from rovnav_estimator.attitude import quaternion as quat
from rovnav_estimator.params import EstimatorParams

GRAVITY_M_S2 = 9.81
_I6 = np.eye(6)


def _wrap_pi(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class MagReference:
    """Field norm and dip angle of the undisturbed field, learned while accepted.

    ``observe`` averages the first ``learn_s`` of fields (the vehicle at rest after alignment);
    later a field is 'disturbed' when its norm or dip leaves the gates. A new field that stays
    self-consistent (norm and dip within the gates of the candidate's own running mean) for
    ``new_field_s`` becomes the reference: the vehicle has moved somewhere the field differs.
    """

    def __init__(self, norm_gate: float, dip_gate_rad: float, learn_s: float, new_field_s: float):
        self.norm_gate = norm_gate
        self.dip_gate_rad = dip_gate_rad
        self.learn_s = learn_s
        self.new_field_s = new_field_s
        self.norm: float | None = None
        self.dip_rad = 0.0
        self._learn_t = 0.0
        self._sum = [0.0, 0.0, 0.0]  # norm, dip, count while learning or as a candidate
        self._candidate_t = 0.0

    def _close(self, norm: float, dip: float, ref_norm: float, ref_dip: float) -> bool:
        return abs(norm / ref_norm - 1.0) <= self.norm_gate and abs(dip - ref_dip) <= self.dip_gate_rad

    def observe(self, norm: float, dip_rad: float, dt_s: float) -> bool:
        """Feed one field (norm in any unit, dip rad); True if it is undisturbed."""
        if self.norm is None or self._learn_t < self.learn_s:
            self._learn_t += dt_s
            s = self._sum
            s[0] += norm
            s[1] += dip_rad
            s[2] += 1.0
            self.norm, self.dip_rad = s[0] / s[2], s[1] / s[2]
            if self._learn_t >= self.learn_s:
                self._sum = [0.0, 0.0, 0.0]
            return True
        if self._close(norm, dip_rad, self.norm, self.dip_rad):
            self._sum = [0.0, 0.0, 0.0]
            self._candidate_t = 0.0
            return True
        s = self._sum
        if s[2] > 0 and not self._close(norm, dip_rad, s[0] / s[2], s[1] / s[2]):
            s[0] = s[1] = s[2] = 0.0  # not one steady new field: start over
            self._candidate_t = 0.0
        s[0] += norm
        s[1] += dip_rad
        s[2] += 1.0
        self._candidate_t += dt_s
        if self._candidate_t >= self.new_field_s:
            self.norm, self.dip_rad = s[0] / s[2], s[1] / s[2]
            self._sum = [0.0, 0.0, 0.0]
            self._candidate_t = 0.0
            return True
        return False


class EskfAttitude:
    """Quaternion attitude and gyro bias; ``predict`` per IMU sample, ``update_*`` when a
    measurement comes. Angles out with :meth:`euler`; innovations of the latest updates in
    ``accel_innovation``/``accel_innovation_var`` and ``heading_innovation``/``heading_innovation_var``."""

    def __init__(self, params: EstimatorParams):
        self.params = params
        self.q: quat.Quat = (1.0, 0.0, 0.0, 0.0)
        self.b = [0.0, 0.0, 0.0]
        self.P = np.zeros((6, 6))
        self._F = np.eye(6)
        self._R: quat.Mat3 = quat.rotation_matrix(self.q)
        self._heading_age_s = 0.0
        self.accel_innovation = [0.0, 0.0, 0.0]
        self.accel_innovation_var = [0.0, 0.0, 0.0]
        self.heading_innovation = 0.0
        self.heading_innovation_var = 0.0
        self.accel_used = False
        self.heading_used = False
        self.mag_disturbed = False
        self.rejected = {"accel_norm": 0, "accel_gate": 0, "heading_gate": 0, "mag_disturbed": 0}
        self._accel_reject_s = 0.0
        self._heading_reject_s = 0.0
        self.mag_reference = MagReference(params.eskf_mag_norm_gate, params.eskf_mag_dip_gate_rad,
                                          params.eskf_mag_learn_s, params.eskf_mag_new_field_s)

    # --- state -------------------------------------------------------------------------------
    def reset(self, roll_rad: float, pitch_rad: float, yaw_rad: float,
              gyro_bias_body_rad_s: list[float]) -> None:
        """Start from an alignment: attitude, the sensor's gyro bias (BODY), P from params."""
        p = self.params
        self.q = quat.from_euler_zyx(roll_rad, pitch_rad, yaw_rad)
        self._R = quat.rotation_matrix(self.q)
        self.b = [float(v) for v in gyro_bias_body_rad_s]
        a2, b2 = p.eskf_p0_attitude_rad ** 2, p.eskf_p0_gyro_bias_rad_s ** 2
        self.P = np.diag([a2, a2, a2, b2, b2, b2])
        self._heading_age_s = 0.0
        self._accel_reject_s = self._heading_reject_s = 0.0
        self.mag_reference = MagReference(p.eskf_mag_norm_gate, p.eskf_mag_dip_gate_rad,
                                          p.eskf_mag_learn_s, p.eskf_mag_new_field_s)

    def euler(self) -> tuple[float, float, float]:
        """(roll, pitch, yaw) rad, zyx; yaw in (-pi, pi]."""
        return quat.euler_zyx(self._R)

    def covariance_diag(self) -> list[float]:
        """diag(P) in the thesis's interleaved order [th_x, b_x, th_y, b_y, th_z, b_z]."""
        d = self.P.diagonal()
        return [float(d[0]), float(d[3]), float(d[1]), float(d[4]), float(d[2]), float(d[5])]

    # --- predict -----------------------------------------------------------------------------
    def predict(self, gyro_body_rad_s: list[float], dt_s: float) -> None:
        """Integrate one gyro sample over ``dt_s`` (the rate held constant over the step)."""
        self._heading_age_s += dt_s
        self.accel_used = self.heading_used = False
        if dt_s <= 0.0:
            return
        p = self.params
        b = self.b
        wx, wy, wz = ((gyro_body_rad_s[0] - b[0]) * dt_s, (gyro_body_rad_s[1] - b[1]) * dt_s,
                      (gyro_body_rad_s[2] - b[2]) * dt_s)
        dq = quat.from_rotation_vector(wx, wy, wz)
        # q <- q ⊗ q{(omega_m - b) dT}
        self.q = quat.normalized(quat.multiply(self.q, dq))
        self._R = quat.rotation_matrix(self.q)
        # F = [[R{(omega_m - b) dT}', -I dT], [0, I]]
        r = quat.rotation_matrix(dq)
        F = self._F
        F[:3, :3] = ((r[0], r[3], r[6]), (r[1], r[4], r[7]), (r[2], r[5], r[8]))
        F[0, 3] = F[1, 4] = F[2, 5] = -dt_s
        # P = F P F' + Q,  Q = diag(N_g^2 dT I, N_b^2 dT I)
        P = F @ self.P @ F.T
        qg = p.eskf_gyro_noise_rad_s_sqrt_hz ** 2 * dt_s
        qb = p.eskf_gyro_bias_walk_rad_s2_sqrt_hz ** 2 * dt_s
        P[0, 0] += qg
        P[1, 1] += qg
        P[2, 2] += qg
        P[3, 3] += qb
        P[4, 4] += qb
        P[5, 5] += qb
        self.P = P

    # --- updates -----------------------------------------------------------------------------
    def update_accel(self, accel_body_m_s2: list[float], dt_s: float) -> bool:
        """Correct tilt with one specific-force sample (m/s^2, BODY); False if rejected."""
        p = self.params
        fx, fy, fz = accel_body_m_s2
        if abs(math.sqrt(fx * fx + fy * fy + fz * fz) - GRAVITY_M_S2) > p.eskf_accel_reject_m_s2:
            self.rejected["accel_norm"] += 1  # translating: the reading is not gravity
            self._accel_reject_s += dt_s
            return False
        R = self._R
        # h(x) = R' [0, 0, -g]: specific force at rest; y = z - h(x)
        hx, hy, hz = -GRAVITY_M_S2 * R[6], -GRAVITY_M_S2 * R[7], -GRAVITY_M_S2 * R[8]
        y = np.array([fx - hx, fy - hy, fz - hz])
        # H = [[h]x, 0]: R_true' = (I - [dtheta]x) R', so dh = [h]x dtheta
        Ht = np.array(((0.0, -hz, hy), (hz, 0.0, -hx), (-hy, hx, 0.0)))
        H = np.zeros((3, 6))
        H[:, :3] = Ht
        r = p.eskf_accel_noise_m_s2_sqrt_hz ** 2 / max(dt_s, 1e-4)
        # S = H P H' + R ;  K = P H' S^-1
        PHt = self.P[:, :3] @ Ht.T
        S = Ht @ PHt[:3] + r * np.eye(3)
        S_inv = np.linalg.inv(S)
        nis = float(y @ S_inv @ y)
        self.accel_innovation = [float(v) for v in y]
        self.accel_innovation_var = [float(S[0, 0]), float(S[1, 1]), float(S[2, 2])]
        if 0.0 < p.eskf_accel_gate_nis < nis and self._accel_reject_s < p.eskf_reject_max_s:
            self.rejected["accel_gate"] += 1
            self._accel_reject_s += dt_s
            return False
        self._accel_reject_s = 0.0
        K = PHt @ S_inv
        self._correct(K, H, y, r * (K @ K.T))
        self.accel_used = True
        return True

    def update_heading(self, heading_rad: float) -> bool:
        """Correct the rotation about the vertical with a tilt-compensated heading (rad, 0 north,
        clockwise: the OS4000-T's), False if it fails the gate."""
        yaw = math.atan2(self._R[3], self._R[0])
        age, self._heading_age_s = self._heading_age_s, 0.0
        return self._heading_update(_wrap_pi(heading_rad - yaw), age)

    def update_mag(self, mag_body: list[float]) -> bool:
        """Correct heading with a raw magnetometer vector (BODY, any unit), levelled with the
        current attitude; False when the field is disturbed (norm or dip) or fails the gate."""
        R = self._R
        mx, my, mz = mag_body
        nx = R[0] * mx + R[1] * my + R[2] * mz
        ny = R[3] * mx + R[4] * my + R[5] * mz
        nz = R[6] * mx + R[7] * my + R[8] * mz
        horizontal = math.hypot(nx, ny)
        norm = math.sqrt(horizontal * horizontal + nz * nz)
        if not norm > 0.0:
            return False
        age, self._heading_age_s = self._heading_age_s, 0.0
        undisturbed = self.mag_reference.observe(norm, math.atan2(nz, horizontal), age)
        self.mag_disturbed = not undisturbed
        if not undisturbed:
            self.rejected["mag_disturbed"] += 1
            return False
        # The levelled field points to magnetic north: the heading error is minus its azimuth.
        return self._heading_update(_wrap_pi(-math.atan2(ny, nx)), age)

    def _heading_update(self, y: float, age_s: float) -> bool:
        """y = heading innovation (rad); age_s = time since the previous heading reading."""
        p = self.params
        R = self._R
        # A reading stands for the interval since the previous one (a density over that
        # interval), but after a gap one reading is not worth more than about a second of them.
        age = min(max(age_s, 1e-4), 1.0)
        # H = [e_z' R, 0]: a small BODY-frame rotation dtheta turns the vertical by (R dtheta)_z
        h = np.array((R[6], R[7], R[8]))
        r = p.eskf_heading_noise_rad_sqrt_hz ** 2 / age
        # S = H P H' + R  (scalar) ;  K = P H' / S
        PHt = self.P[:, :3] @ h
        S = float(h @ PHt[:3]) + r
        nis = y * y / S
        self.heading_innovation, self.heading_innovation_var = y, S
        if 0.0 < p.eskf_heading_gate_nis < nis and self._heading_reject_s < p.eskf_reject_max_s:
            self.rejected["heading_gate"] += 1
            self._heading_reject_s += age
            return False
        self._heading_reject_s = 0.0
        K = (PHt / S).reshape(6, 1)
        H = np.zeros((1, 6))
        H[0, :3] = h
        self._correct(K, H, np.array([y]), r * (K @ K.T))
        self.heading_used = True
        return True

    def _correct(self, K: np.ndarray, H: np.ndarray, y: np.ndarray, KRKt: np.ndarray) -> None:
        # x = K y ;  P = (I - K H) P (I - K H)' + K R K'  (Joseph form)
        x = K @ y
        IKH = _I6 - K @ H
        self.P = IKH @ self.P @ IKH.T + KRKt
        # Inject: q <- q ⊗ q{dtheta}, b <- b + db; the error resets to zero. The reset's
        # Jacobian G = I - [dtheta / 2]x is left out: dtheta is small at every step here.
        self.q = quat.normalized(quat.multiply(self.q, quat.from_rotation_vector(x[0], x[1], x[2])))
        self._R = quat.rotation_matrix(self.q)
        b = self.b
        b[0] += float(x[3])
        b[1] += float(x[4])
        b[2] += float(x[5])

    def step(self, gyro_body_rad_s: list[float], accel_body_m_s2: list[float], dt_s: float,
             heading_rad: float | None = None, mag_body: list[float] | None = None) -> None:
        """One IMU sample: predict, tilt from the accelerometer, then the magnetometer if given,
        else the heading if given (a fresh compass reading)."""
        self.predict(gyro_body_rad_s, dt_s)
        self.update_accel(accel_body_m_s2, dt_s)
        if mag_body is not None:
            self.update_mag(mag_body)
        elif heading_rad is not None:
            self.update_heading(heading_rad)
