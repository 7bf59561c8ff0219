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

Measurements, each optional per sample: the specific force (gravity direction; a sample is
skipped while its norm is far from g, an update when its innovation fails a chi-square gate), a
heading (the OS4000-T gives a tilt-compensated heading, not a field), or a raw magnetometer
vector whose field norm and dip angle are checked against a reference learned just after
alignment (the vehicle at rest). Headings correct only the rotation about the vertical
(H = e_z' R), so a wrong heading cannot tilt the estimate.

As inertial navigation systems do, the nominal quaternion is integrated at every IMU sample in
plain floats, while the Kalman filter (P's propagation and the updates) runs at
``eskf_update_hz``: between filter steps the accepted specific forces and levelled magnetometer
fields are averaged in the T frame. With noise densities that is the same information (an
average over dT has variance N^2 / dT) at a fraction of the cost.
"""

from __future__ import annotations

import math

import numpy as np

from estimator_reference import quaternion as quat
from rovnav_estimator.attitude.magnetic import MagReference
from rovnav_estimator.params import EstimatorParams

GRAVITY_M_S2 = 9.81
_I6 = np.eye(6)


def _wrap_pi(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class EskfAttitude:
    """Quaternion attitude and gyro bias. :meth:`step` per IMU sample; angles with :meth:`euler`.

    After each filter update, ``accel_innovation`` (T frame, m/s^2: the averaged specific force
    rotated to T, minus [0, 0, -g]) with ``accel_innovation_var`` (diag S) and
    ``heading_innovation`` (rad) with ``heading_innovation_var`` (S) hold the innovations.
    """

    def __init__(self, params: EstimatorParams):
        self.params = params
        self.q: quat.Quat = (1.0, 0.0, 0.0, 0.0)
        self.b = [0.0, 0.0, 0.0]
        self.P = np.zeros((6, 6))
        self._R: quat.Mat3 = quat.rotation_matrix(self.q)
        self.accel_innovation = [0.0, 0.0, 0.0]
        self.accel_innovation_var = [0.0, 0.0, 0.0]
        self.heading_innovation = 0.0
        self.heading_innovation_var = 0.0
        self.accel_used = False
        self.heading_used = False
        self.mag_disturbed = False
        self.rejected = {"accel_norm": 0, "accel_gate": 0, "heading_gate": 0, "mag_disturbed": 0}
        self.reset(0.0, 0.0, 0.0, [0.0, 0.0, 0.0])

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
        self._accel_reject_s = self._heading_reject_s = 0.0
        self.mag_reference = MagReference(p.eskf_mag_norm_gate, p.eskf_mag_dip_gate_rad,
                                          p.eskf_mag_learn_s, p.eskf_mag_new_field_s)
        self._heading_age_s = 0.0
        self._dyn_m2_s4 = 0.0
        self._rest_s = 0.0  # how long the vehicle has looked still
        self._clear_accel()
        self._clear_interval()

    def _clear_accel(self) -> None:
        self._f_sum = [0.0, 0.0, 0.0]  # accepted specific forces in T, and their time
        self._f_s = 0.0
        self._f_window_s = 0.0

    def _clear_interval(self) -> None:
        self._dq: quat.Quat = (1.0, 0.0, 0.0, 0.0)  # BODY rotation since the last filter step
        self._interval_s = 0.0
        self._m_sum = [0.0, 0.0, 0.0]  # undisturbed levelled fields in T, and their time
        self._m_s = 0.0
        self._heading_y: float | None = None  # latest compass innovation, and its interval
        self._heading_y_age_s = 0.0
        self._rest_gyro = [0.0, 0.0, 0.0]  # gyro sum while at rest, and its time
        self._rest_sum_s = 0.0

    def euler(self) -> tuple[float, float, float]:
        """(roll, pitch, yaw) rad, zyx; yaw in (-pi, pi]."""
        return quat.euler_zyx(self._R)

    def covariance_diag(self) -> list[float]:
        """diag(P) in the thesis's interleaved order [th_x, b_x, th_y, b_y, th_z, b_z]."""
        d = self.P.diagonal().tolist()
        return [d[0], d[3], d[1], d[4], d[2], d[5]]

    # --- per IMU sample ----------------------------------------------------------------------
    def step(self, gyro_body_rad_s: list[float], accel_body_m_s2: list[float], dt_s: float,
             heading_rad: float | None = None, mag_body: list[float] | None = None) -> None:
        """One IMU sample over ``dt_s``; ``heading_rad`` a fresh compass reading (0 north,
        clockwise), ``mag_body`` a raw field (BODY, any unit). A filter step runs when
        ``1 / eskf_update_hz`` has passed."""
        self.accel_used = self.heading_used = False
        if dt_s > 0.0:
            b = self.b
            dq = quat.from_rotation_vector((gyro_body_rad_s[0] - b[0]) * dt_s,
                                           (gyro_body_rad_s[1] - b[1]) * dt_s,
                                           (gyro_body_rad_s[2] - b[2]) * dt_s)
            # q <- q ⊗ q{(omega_m - b) dT}
            self.q = quat.normalized(quat.multiply(self.q, dq))
            self._dq = quat.multiply(self._dq, dq)
            self._R = quat.rotation_matrix(self.q)
            self._interval_s += dt_s
            self._heading_age_s += dt_s
            self._f_window_s += dt_s
        R = self._R
        fx, fy, fz = accel_body_m_s2
        excess = math.sqrt(fx * fx + fy * fy + fz * fz) - GRAVITY_M_S2
        # The vehicle's own acceleration, as a peak of (|f| - g)^2 that decays with
        # eskf_accel_dynamic_s: it raises the accelerometer's R for a while after any shaking.
        tau = self.params.eskf_accel_dynamic_s
        if tau > 0.0:
            self._dyn_m2_s4 = max(excess * excess, self._dyn_m2_s4 * (1.0 - min(1.0, dt_s / tau)))
        if abs(excess) > self.params.eskf_accel_reject_m_s2:
            self.rejected["accel_norm"] += 1  # translating: the reading is not gravity
            self._accel_reject_s += dt_s
        else:
            f = self._f_sum
            f[0] += (R[0] * fx + R[1] * fy + R[2] * fz) * dt_s
            f[1] += (R[3] * fx + R[4] * fy + R[5] * fz) * dt_s
            f[2] += (R[6] * fx + R[7] * fy + R[8] * fz) * dt_s
            self._f_s += dt_s
        if self.params.eskf_rest_s > 0.0:
            self._detect_rest(gyro_body_rad_s, excess, dt_s)
        if mag_body is not None:
            self._add_mag(mag_body, dt_s)
        elif heading_rad is not None:
            yaw = math.atan2(R[3], R[0])
            self._heading_y = _wrap_pi(heading_rad - yaw)
            self._heading_y_age_s, self._heading_age_s = self._heading_age_s, 0.0
        if self._interval_s * self.params.eskf_update_hz >= 1.0:
            self._filter_step()

    def _detect_rest(self, gyro_body_rad_s: list[float], accel_excess_m_s2: float, dt_s: float) -> None:
        """Still (rate and specific force near rest) for eskf_rest_s: the gyro reads its bias."""
        p = self.params
        b = self.b
        gx, gy, gz = (gyro_body_rad_s[0] - b[0], gyro_body_rad_s[1] - b[1], gyro_body_rad_s[2] - b[2])
        if (gx * gx + gy * gy + gz * gz > p.eskf_rest_gyro_rad_s ** 2
                or abs(accel_excess_m_s2) > p.eskf_rest_accel_m_s2):
            self._rest_s = 0.0
            self._rest_gyro = [0.0, 0.0, 0.0]
            self._rest_sum_s = 0.0
            return
        self._rest_s += dt_s
        if self._rest_s >= p.eskf_rest_s:
            r = self._rest_gyro
            r[0] += gyro_body_rad_s[0] * dt_s
            r[1] += gyro_body_rad_s[1] * dt_s
            r[2] += gyro_body_rad_s[2] * dt_s
            self._rest_sum_s += dt_s

    def _rest_update(self) -> None:
        # z = mean gyro at rest ;  h(x) = b ;  H = [0, I] ;  R = N_g^2 / T
        p = self.params
        T = self._rest_sum_s
        y = np.array([v / T for v in self._rest_gyro]) - np.array(self.b)
        r = p.eskf_gyro_noise_rad_s_sqrt_hz ** 2 / T
        PHt = self.P[:, 3:]
        S = self.P[3:, 3:] + r * np.eye(3)
        K = PHt @ np.linalg.inv(S)
        H = np.zeros((3, 6))
        H[0, 3] = H[1, 4] = H[2, 5] = 1.0
        self._correct(K, H, y, r * (K @ K.T))
        self._rest_gyro = [0.0, 0.0, 0.0]
        self._rest_sum_s = 0.0

    def _add_mag(self, mag_body: list[float], dt_s: float) -> None:
        R = self._R
        mx, my, mz = mag_body
        nx = R[0] * mx + R[1] * my + R[2] * mz
        ny = R[3] * mx + R[4] * my + R[5] * mz
        nz = R[6] * mx + R[7] * my + R[8] * mz
        horizontal = math.hypot(nx, ny)
        norm = math.sqrt(horizontal * horizontal + nz * nz)
        if not norm > 0.0:
            return
        undisturbed = self.mag_reference.observe(norm, math.atan2(nz, horizontal), dt_s)
        self.mag_disturbed = not undisturbed
        if not undisturbed:
            self.rejected["mag_disturbed"] += 1
            return
        # as unit vectors, so a field that varies in strength is averaged by direction
        m = self._m_sum
        m[0] += nx / norm * dt_s
        m[1] += ny / norm * dt_s
        self._m_s += dt_s

    # --- filter step -------------------------------------------------------------------------
    def _filter_step(self) -> None:
        p = self.params
        dt = self._interval_s
        # F = [[dR', -dT (I + dR') / 2], [0, I]]  (dR: the BODY rotation over the interval;
        # the bias term at the interval's midpoint)
        r = quat.rotation_matrix(self._dq)
        F = np.eye(6)
        F[:3, :3] = ((r[0], r[3], r[6]), (r[1], r[4], r[7]), (r[2], r[5], r[8]))
        F[:3, 3:] = -0.5 * dt * (F[:3, :3] + _I6[:3, :3])
        # P = F P F' + Q,  Q = diag(N_g^2 dT I, N_b^2 dT I)
        P = F @ self.P @ F.T
        qg = p.eskf_gyro_noise_rad_s_sqrt_hz ** 2 * dt
        qb = p.eskf_gyro_bias_walk_rad_s2_sqrt_hz ** 2 * dt
        P[0, 0] += qg
        P[1, 1] += qg
        P[2, 2] += qg
        P[3, 3] += qb
        P[4, 4] += qb
        P[5, 5] += qb
        self.P = P
        if self._f_window_s >= p.eskf_accel_window_s:
            if self._f_s > 0.0:
                self._accel_update()
            self._clear_accel()
        if self._rest_sum_s > 0.0:
            self._rest_update()
        if self._m_s > 0.0:
            m = self._m_sum
            self._heading_update(_wrap_pi(-math.atan2(m[1], m[0])), self._m_s)
        elif self._heading_y is not None:
            self._heading_update(self._heading_y, self._heading_y_age_s)
        self._clear_interval()

    def _accel_update(self) -> None:
        p = self.params
        R = self._R
        w = 1.0 / self._f_s
        vx, vy, vz = self._f_sum[0] * w, self._f_sum[1] * w, self._f_sum[2] * w
        # z = mean(R f_b) ;  h(x) = [0, 0, -g] ;  y = z - h(x)
        y = np.array((vx, vy, vz + GRAVITY_M_S2))
        # R_true f = (I + [R dtheta]x) R f  =>  z = h + [z]x R dtheta:  H = [[z]x R, 0]
        Ht = np.array(((0.0, -vz, vy), (vz, 0.0, -vx), (-vy, vx, 0.0))) @ np.array(R).reshape(3, 3)
        # The mean over f_s seconds of white noise N_a^2 plus the vehicle's own acceleration
        # A^2 correlated over tau: R = (N_a^2 + A^2 tau) / f_s (adaptive R)
        r = (p.eskf_accel_noise_m_s2_sqrt_hz ** 2 + self._dyn_m2_s4 * p.eskf_accel_dynamic_s) / self._f_s
        # S = H P H' + R ;  K = P H' S^-1
        PHt = self.P[:, :3] @ Ht.T
        S = Ht @ PHt[:3]
        S[0, 0] += r
        S[1, 1] += r
        S[2, 2] += r
        S_inv = np.linalg.inv(S)
        nis = float(y @ S_inv @ y)
        self.accel_innovation = [float(v) for v in y]
        self.accel_innovation_var = [float(S[0, 0]), float(S[1, 1]), float(S[2, 2])]
        if 0.0 < p.eskf_accel_gate_nis < nis and self._accel_reject_s < p.eskf_reject_max_s:
            self.rejected["accel_gate"] += 1
            self._accel_reject_s += self._interval_s
            return
        self._accel_reject_s = 0.0
        K = PHt @ S_inv
        H = np.zeros((3, 6))
        H[:, :3] = Ht
        self._correct(K, H, y, r * (K @ K.T))
        self.accel_used = True

    def _heading_update(self, y: float, age_s: float) -> None:
        """y = heading innovation (rad), standing for the ``age_s`` since the previous one."""
        p = self.params
        R = self._R
        # A reading stands for the interval since the previous one (a density over that
        # interval), but after a gap one reading is not worth more than about a second of them.
        age = min(max(age_s, 1e-4), 1.0)
        # H = [e_z' R, 0]: a small BODY-frame rotation dtheta turns about the vertical by (R dtheta)_z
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
            return
        self._heading_reject_s = 0.0
        K = (PHt / S).reshape(6, 1)
        if not p.eskf_heading_updates_bias:
            # A heading with slowly varying errors (a magnetometer's residual iron, seen from
            # ever-changing attitudes) would teach the bias, and through it the tilt, its
            # errors. Zero gain on the bias is still a valid update: Joseph form holds for any K.
            K[3:] = 0.0
        H = np.zeros((1, 6))
        H[0, :3] = h
        self._correct(K, H, np.array([y]), r * (K @ K.T))
        self.heading_used = True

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


def make_attitude(params: EstimatorParams) -> EskfAttitude | None:
    if params.attitude == "eskf":
        return EskfAttitude(params)
    return None
