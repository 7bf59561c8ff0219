"""Extended Kalman filter for horizontal position, velocity through the water and current.

State (textbook names, filterpy's conventions)::

    x = [p_n, p_e, u, v, c_n, c_e]
        p_n, p_e  position, T frame (x north, y east), m
        u, v      velocity through the water, BODY (surge forward, sway starboard), m/s
        c_n, c_e  water current, T frame, m/s (random walk: nothing but aiding observes it)

Process (``vehicle_model``), with yaw psi and yaw rate r taken from the attitude filter::

    p_n' = cos(psi) u - sin(psi) v + c_n        u' = f_u(u, v, r, thrust, tether)
    p_e' = sin(psi) u + cos(psi) v + c_e        v' = f_v(u, v, r, tether)
    c_n' = w_cn,  c_e' = w_ce

Discretised by Euler at the sample period (10 ms at 100 Hz, far below the 2 s surge lag):
``x = x + f(x) dT``, ``F = I + A dT`` with A the Jacobian of f, ``Q = diag(q) dT``.

Measurements (all optional):

    position fix (USBL, the ``position`` RPC):   z = [p_n, p_e]
    DVL bottom track, BODY over ground:          z = [u + cos(psi) c_n + sin(psi) c_e,
                                                      v - sin(psi) c_n + cos(psi) c_e]

A measurement carries the time it was *measured*: the filter keeps a short history of its
states and inputs, applies the update at that time and re-runs the predictions since
(re-propagation: exact for a linear(ised) filter, and cheap for a 6-state one). Each update is
gated on its normalised innovation squared y' S^-1 y against a chi-square bound; gated
measurements are counted. After ``max_consecutive_rejects`` gated fixes in a row the filter
decides it, not the sensor, is lost: it inflates P by y y' and takes the fix.
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass, field

import numpy as np

from rovnav_estimator.navfilter.vehicle_model import VehicleModel

N_STATES = 6
PN, PE, U, V, CN, CE = range(N_STATES)
_EYE = np.eye(N_STATES)
H_POSITION = np.array([[1.0, 0, 0, 0, 0, 0], [0, 1.0, 0, 0, 0, 0]])
H_WATER_VELOCITY = np.array([[0, 0, 1.0, 0, 0, 0], [0, 0, 0, 1.0, 0, 0]])


@dataclass(frozen=True)
class StepInputs:
    """What drives one prediction step: its length, the attitude and the thrust written."""

    dt_s: float
    yaw_rad: float
    yaw_rate_rad_s: float
    port: float  # normalized, positive forward
    starboard: float
    depth_m: float
    at_rest: bool = False  # neutral thrust, quiet IMU: no unmodelled motion (rest.py)
    # DVL bottom track taken recently (tracker.py, nav_dvl_aid_timeout_s): the velocity over
    # ground is measured, so the model's speed-scale error no longer displaces the position
    velocity_aided: bool = False


@dataclass(frozen=True)
class NavNoise:
    """Process noise spectral densities and the initial uncertainty."""

    q_position_m2_s: float  # unmodelled position motion (yaw error, waves)
    q_surge_m2_s3: float  # surge model error (thrust, damping)
    q_sway_m2_s3: float
    q_current_m2_s3: float  # how fast the current may change
    current_sigma0_m_s: float  # prior on the current, per axis
    heading_error_rad: float = 0.0  # slow heading error, 1-sigma: across-track displacement
    heading_error_time_s: float = 0.0  # how long it persists
    speed_scale_error_frac: float = 0.0  # thrust->speed model's scale error: along-track
    sideslip_error_frac: float = 0.0  # the model's sway (crab) error: across-track
    speed_error_time_s: float = 0.0  # how long the model's speed errors persist
    accel_error_frac: float = 0.0  # model's acceleration (inertia, surge lag) wrong by this
    deploy_ne_m: tuple[float, float] = (0.0, 0.0)  # where the tether enters the water


@dataclass
class _Entry:
    t: float
    x: np.ndarray
    P: np.ndarray
    inputs: StepInputs | None  # the step that ended at t (None: an initial/reset state)
    # measurements applied at t, (z, H, R): re-applied when an older one re-runs the history
    updates: list = field(default_factory=list)


class NavFilter:
    """Pure and clock-injected: time is only what the caller passes."""

    def __init__(self, model: VehicleModel, noise: NavNoise, gate_chi2: float = 13.8,
                 history_s: float = 5.0, max_consecutive_rejects: int = 5):
        self.model = model
        self.noise = noise
        self.gate_chi2 = gate_chi2
        self.history_s = history_s
        self.max_consecutive_rejects = max_consecutive_rejects
        self.counters: Counter[str] = Counter()
        self.last_nis: dict[str, float] = {}
        self._consecutive_rejects: Counter[str] = Counter()
        self.t = 0.0
        # x and P are replaced on every change, never modified in place once published here
        # (the tracker keeps the state's numbers for the arrays they came from)
        self.x = np.zeros(N_STATES)
        self.P = np.zeros((N_STATES, N_STATES))
        self._history: deque[_Entry] = deque()
        self.reset(0.0, 0.0, 0.0, 0.0)

    # --- state ------------------------------------------------------------------------------
    def reset(self, t: float, x_m: float, y_m: float, sigma_m: float,
              keep_current: bool = False) -> None:
        """At rest at (x_m, y_m) with 1-sigma ``sigma_m``; the current keeps its estimate if
        ``keep_current``, else goes back to its prior."""
        c = self.x[CN:CE + 1].copy() if keep_current else np.zeros(2)
        pc = self.P[CN:CE + 1, CN:CE + 1].copy() if keep_current else (
            np.eye(2) * self.noise.current_sigma0_m_s ** 2)
        self.t = float(t)
        self.x = np.array([x_m, y_m, 0.0, 0.0, c[0], c[1]], dtype=float)
        self.P = np.diag([sigma_m ** 2, sigma_m ** 2, 1e-4, 1e-4, 0.0, 0.0])
        self.P[CN:CE + 1, CN:CE + 1] = pc
        self._history = deque([_Entry(self.t, self.x.copy(), self.P.copy(), None)])

    @property
    def position_cov_m2(self) -> np.ndarray:
        return self.P[PN:PE + 1, PN:PE + 1]

    @property
    def position_sigma_m(self) -> float:
        """sqrt of the mean per-axis variance (m): a circular 1-sigma."""
        return math.sqrt(max(0.0, 0.5 * (self.P[PN, PN] + self.P[PE, PE])))

    def sigmas(self) -> np.ndarray:
        return np.sqrt(np.maximum(np.diag(self.P), 0.0))

    # --- prediction -------------------------------------------------------------------------
    def predict(self, t: float, inputs: StepInputs) -> None:
        """Advance to ``t`` with ``inputs`` (its dt_s is the step length) and remember it."""
        self.x, self.P = self._propagate(self.x, self.P, inputs)
        self.t = float(t)
        self._history.append(_Entry(self.t, self.x.copy(), self.P.copy(), inputs))
        while len(self._history) > 1 and self._history[1].t < self.t - self.history_s:
            self._history.popleft()

    def _propagate(self, x: np.ndarray, P: np.ndarray, inp: StepInputs
                   ) -> tuple[np.ndarray, np.ndarray]:
        m, n, dt = self.model, self.noise, inp.dt_s
        pn, pe, u, v, cn, ce = x.tolist()
        c, s = math.cos(inp.yaw_rad), math.sin(inp.yaw_rad)
        r = inp.yaw_rate_rad_s
        # at rest (rest.py) the vehicle goes where the water goes: u, v do not move it
        cu, su = (0.0, 0.0) if inp.at_rest else (c, s)
        vn, ve = cu * u - su * v + cn, su * u + cu * v + ce
        fn, fe = m.tether_force_t_n((pn - n.deploy_ne_m[0], pe - n.deploy_ne_m[1]), inp.depth_m,
                                    (vn, ve), (cn, ce))
        thrust = m.thrust_n(inp.port) + m.thrust_n(inp.starboard)
        du, dv = m.accelerations(u, v, r, thrust, (c * fn + s * fe, -s * fn + c * fe))
        # x = x + f(x) dT
        x_new = np.array([pn + vn * dt, pe + ve * dt, u + du * dt, v + dv * dt, cn, ce])
        # F = I + A dT, A = df/dx (the tether's slow dependence on the state is left out)
        a_uu, a_uv, a_vu, a_vv = m.damping_jacobian(u, v, r)
        F = _EYE.copy()
        F[PN, U], F[PN, V], F[PN, CN] = cu * dt, -su * dt, dt
        F[PE, U], F[PE, V], F[PE, CE] = su * dt, cu * dt, dt
        F[U, U], F[U, V] = 1.0 + a_uu * dt, a_uv * dt
        F[V, U], F[V, V] = a_vu * dt, 1.0 + a_vv * dt
        # Q = diag(q) dT (white-noise spectral densities)
        # (at rest nothing moves the vehicle but the water: no unmodelled position motion)
        # model error that scales with the motion (params.py, "noise"), each a random walk on
        # position of density 2 tau (sigma |V|)^2 (an error sigma held for tau): a heading error
        # rotates the velocity it acts on (through the water; over ground when a DVL measures
        # it) and displaces the vehicle across it; the model's speed error displaces it along
        # (scale) and across (sideslip) its velocity through the water, and is measured away
        # while a DVL aids. An acceleration error of accel_error_frac x the modelled
        # acceleration while the vehicle accelerates (white on u, v with q = (frac du)^2 / |a|:
        # an error that lasts the damping's 1/|a|)
        if inp.at_rest:
            q_pos = q_nn = q_ee = q_ne = 0.0
        else:
            q_pos = n.q_position_m2_s
            q_across = 2.0 * n.heading_error_time_s * n.heading_error_rad ** 2
            if inp.velocity_aided:
                hn, he, q_along = vn, ve, 0.0  # the heading error acts on the DVL's velocity
            else:  # through the water, where the sideslip error lies too
                hn, he = vn - cn, ve - ce
                tau2 = 2.0 * n.speed_error_time_s
                q_across += tau2 * n.sideslip_error_frac ** 2
                q_along = tau2 * n.speed_scale_error_frac ** 2
            # across (-he, hn) (-he, hn)' q_across  +  along (hn, he) (hn, he)' q_along
            q_nn = q_across * he * he + q_along * hn * hn
            q_ee = q_across * hn * hn + q_along * he * he
            q_ne = (q_along - q_across) * hn * he
        acc2 = n.accel_error_frac ** 2
        q_u = n.q_surge_m2_s3 + acc2 * du * du / max(abs(a_uu), 1e-3)
        q_v = n.q_sway_m2_s3 + acc2 * dv * dv / max(abs(a_vv), 1e-3)
        q = np.array([q_pos + q_nn, q_pos + q_ee, q_u, q_v, n.q_current_m2_s3,
                      n.q_current_m2_s3]) * dt
        # P = F P F' + Q
        P_new = F @ P @ F.T
        P_new.flat[::N_STATES + 1] += q  # the diagonal
        if q_ne != 0.0:
            q_ne *= dt
            P_new[PN, PE] += q_ne
            P_new[PE, PN] += q_ne
        return x_new, P_new

    # --- measurements -----------------------------------------------------------------------
    def update_position(self, measured_t: float, x_m: float, y_m: float, sigma_m: float,
                        source: str = "fix") -> bool:
        """A horizontal position (T frame) measured at ``measured_t``; True if taken."""
        R = np.eye(2) * max(sigma_m, 0.01) ** 2
        return self._delayed_update(measured_t, np.array([x_m, y_m]), lambda _inp: H_POSITION,
                                    R, source)

    def update_dvl(self, measured_t: float, vx_m_s: float, vy_m_s: float, sigma_m_s: float,
                   source: str = "dvl") -> bool:
        """Bottom-track velocity over ground in BODY (forward, starboard) measured at
        ``measured_t``; True if taken."""
        R = np.eye(2) * max(sigma_m_s, 1e-3) ** 2
        return self._delayed_update(measured_t, np.array([vx_m_s, vy_m_s]), _h_dvl, R, source)

    def update_at_rest(self, sigma_m_s: float = 0.05) -> bool:
        """At rest (neutral thrust, quiet IMU) now: velocity through the water u = v = 0."""
        R = np.eye(2) * sigma_m_s ** 2
        return self._delayed_update(self.t, np.zeros(2), lambda _inp: H_WATER_VELOCITY, R, "rest")

    def _delayed_update(self, measured_t: float, z: np.ndarray, h_of, R: np.ndarray,
                        source: str) -> bool:
        hist = self._history
        if not math.isfinite(measured_t) or measured_t < hist[0].t:
            self.counters[f"{source}_too_old"] += 1
            return False
        k = len(hist) - 1
        while k > 0 and hist[k].t > measured_t:
            k -= 1
        entry = hist[k]
        inputs = entry.inputs or (hist[k + 1].inputs if k + 1 < len(hist) else None)
        H = h_of(inputs)
        taken, x, P = self._update(entry.x, entry.P, z, H, R, source)
        if not taken:
            return False
        entry.x, entry.P = x, P
        entry.updates.append((z, H, R))
        # re-run the predictions since measured_t with the inputs they had, and the
        # measurements taken since (already gated once: applied as they were)
        for later in (list(hist)[k + 1:] if k + 1 < len(hist) else ()):
            if later.inputs is None:  # only a reset has none, and a reset ends the history
                continue
            x, P = self._propagate(x, P, later.inputs)
            for z_l, H_l, R_l in later.updates:
                x, P = _kalman_update(x, P, z_l, H_l, R_l)
            later.x, later.P = x, P
        self.x, self.P = x.copy(), P.copy()
        return True

    def _update(self, x: np.ndarray, P: np.ndarray, z: np.ndarray, H: np.ndarray, R: np.ndarray,
                source: str) -> tuple[bool, np.ndarray, np.ndarray]:
        # y = z - H x ;  S = H P H' + R
        y = z - H @ x
        S = H @ P @ H.T + R
        nis = float(y @ _solve(S, y))
        self.last_nis[source] = nis
        if nis > self.gate_chi2:
            self._consecutive_rejects[source] += 1
            if self._consecutive_rejects[source] < self.max_consecutive_rejects:
                self.counters[f"{source}_gated"] += 1
                return False, x, P
            # Persistently inconsistent: the filter is lost. Widen it to the innovation.
            self.counters[f"{source}_reinit"] += 1
            Hp = np.linalg.pinv(H)
            P = P + Hp @ np.outer(y, y) @ Hp.T
            S = H @ P @ H.T + R
        self._consecutive_rejects[source] = 0
        self.counters[f"{source}_used"] += 1
        x, P = _kalman_update(x, P, z, H, R)
        return True, x, P


def _kalman_update(x: np.ndarray, P: np.ndarray, z: np.ndarray, H: np.ndarray, R: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    # y = z - H x ;  S = H P H' + R ;  K = P H' S^-1 ;  x = x + K y
    y = z - H @ x
    S = H @ P @ H.T + R
    K = _solve(S, H @ P).T
    x = x + K @ y
    # P = (I - K H) P (I - K H)' + K R K'   (Joseph form: stays symmetric positive)
    I_KH = _EYE - K @ H
    P = I_KH @ P @ I_KH.T + K @ R @ K.T
    return x, P


def _solve(S: np.ndarray, b: np.ndarray) -> np.ndarray:
    """S^-1 b. Every measurement here is 2-D: the 2x2 inverse written out costs a fraction of
    numpy.linalg.solve's call (whose checks dominate at this size); LinAlgError if singular."""
    if S.shape != (2, 2):
        return np.linalg.solve(S, b)
    (a, c), (d, e) = S.tolist()
    det = a * e - c * d
    if det == 0.0 or not math.isfinite(det):
        return np.linalg.solve(S, b)  # its LinAlgError (or the same NaNs) for such an S
    return np.array(((e / det, -c / det), (-d / det, a / det))) @ b


def _h_dvl(inputs: StepInputs | None) -> np.ndarray:
    yaw = inputs.yaw_rad if inputs is not None else 0.0
    c, s = math.cos(yaw), math.sin(yaw)
    # BODY ground velocity = [u, v] + R(psi)' [c_n, c_e]
    return np.array([[0, 0, 1.0, 0, c, s], [0, 0, 0, 1.0, -s, c]])
