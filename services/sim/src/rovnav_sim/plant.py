"""VideoRay Pro 3 plant: surge, sway, heave, yaw, small roll/pitch modes, current and tether.

Pure and deterministic: no clock, no I/O. Frames: position in T (x north, y east, z down, m);
velocities ``u, v, w`` (m/s) are BODY velocities *through the water*; the ground velocity is
those rotated by yaw plus the (constant, horizontal) current. Yaw positive clockwise from above.

Model structure after Miskovic/Vukic (LABUST, 2007) and Wang & Clark: each DOF first order with
linear plus quadratic damping, rigid-body/added-mass coupling between surge and sway only.
Integration is semi-implicit Euler (velocities first, then positions with the new velocities)
at a fixed small step, cheap in plain floats.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from rovnav_sim.tether import TetherParams, tether_force_t_n

# --- where the numbers come from -----------------------------------------------------------
MASS_KG = 3.6  # thesis table 3.2, in air
TOP_SPEED_M_S = 1.29  # thesis table 3.2: 2.5 kn at full forward thrust
HALF_THRUSTER_SPACING_M = 0.085  # thesis table 3.2: 17 cm between the horizontal thrusters
LENGTH_M, WIDTH_M = 0.305, 0.225  # thesis table 3.2

# Wang & Clark's inertia terms (X_udot 1.94, Y_vdot 6.05, Z_wdot 3.95, N_rdot 0.0118) are used
# as the *added* mass only: 1.94 kg cannot be the whole surge inertia of a 3.6 kg vehicle. So
# surge inertia = 3.6 + 1.94 kg etc., and yaw = rigid-body Izz of a 30.5 x 22.5 cm box of 3.6 kg
# (m (a^2 + b^2) / 12 = 0.043 kg m^2) + 0.0118. This slows the derived time constants of
# models.md (2.0 s surge, 0.5 s yaw small-signal) to plausible values for a 3.6 kg vehicle.
ADDED_MASS_SURGE_KG = 1.94
ADDED_MASS_SWAY_KG = 6.05
ADDED_MASS_HEAVE_KG = 3.95
ADDED_INERTIA_YAW_KG_M2 = 0.0118
IZZ_RIGID_KG_M2 = MASS_KG * (LENGTH_M ** 2 + WIDTH_M ** 2) / 12.0

# Wang & Clark damping, unchanged (magnitudes; they are negative in their notation).
XU, XUU = 0.95, 6.04
YV, YVV = 5.87, 30.73
ZW, ZWW = 3.70, 26.36
NR, NRR = 0.023, 0.45

# Full forward thrust per horizontal thruster, chosen so that both at full forward give exactly
# the specified top speed with Wang & Clark's surge damping: 2 T = Xu U + Xuu U^2 (= 11.3 N).
# (Wang & Clark's own thrust gives 1.21 m/s at 10 N, close to but below the spec.)
THRUST_FORWARD_MAX_N = (XU * TOP_SPEED_M_S + XUU * TOP_SPEED_M_S ** 2) / 2.0
# LABUST VR3Details.cpp: forward revs = sqrt(T/0.0003), reverse revs = -sqrt(-T/0.0001389):
# for the same command reverse gives 0.0001389/0.0003 = 46 % of the forward thrust.
REVERSE_THRUST_RATIO = 0.0001389 / 0.0003


def thrust_n(command: float, forward_max_n: float = THRUST_FORWARD_MAX_N,
             reverse_ratio: float = REVERSE_THRUST_RATIO) -> float:
    """Thrust (N, positive = the thruster's forward direction) for a normalized command.

    LABUST's mapping: the command sets propeller revs linearly and thrust goes with revs^2,
    weaker in reverse. NaN or out-of-range commands saturate to [-1, 1] (NaN gives 0).
    """
    if not math.isfinite(command):
        return 0.0
    c = max(-1.0, min(1.0, command))
    if c >= 0.0:
        return forward_max_n * c * c
    return -forward_max_n * reverse_ratio * c * c


@dataclass(slots=True)  # read and written 1000 times a simulated second
class PlantParams:
    """Physical parameters (SI). Defaults: see the module constants for their sources."""

    m_surge_kg: float = MASS_KG + ADDED_MASS_SURGE_KG
    m_sway_kg: float = MASS_KG + ADDED_MASS_SWAY_KG
    m_heave_kg: float = MASS_KG + ADDED_MASS_HEAVE_KG
    izz_kg_m2: float = IZZ_RIGID_KG_M2 + ADDED_INERTIA_YAW_KG_M2
    xu: float = XU
    xuu: float = XUU
    yv: float = YV
    yvv: float = YVV
    zw: float = ZW
    zww: float = ZWW
    nr: float = NR
    nrr: float = NRR
    thrust_forward_max_n: float = THRUST_FORWARD_MAX_N
    vertical_thrust_max_n: float = THRUST_FORWARD_MAX_N  # same thruster type as the horizontals
    reverse_ratio: float = REVERSE_THRUST_RATIO
    half_spacing_m: float = HALF_THRUSTER_SPACING_M
    # Net upward force when neutral: the Pro 3 is trimmed slightly positive so that it surfaces
    # on its own (0.15 N gives about 2 m/min up with the heave damping above).
    buoyancy_n: float = 0.15
    # Roll/pitch: damped pendulum modes (metacentric restoring), a few degrees at most.
    roll_pitch_wn_rad_s: float = 3.0
    roll_pitch_zeta: float = 0.4
    roll_per_lateral_accel: float = 0.06  # rad per m/s^2 of u*r (leans into the turn)
    pitch_per_surge_accel: float = 0.025  # rad per m/s^2 of du/dt (nose down accelerating)
    roll_pitch_max_rad: float = math.radians(5.0)
    tether: TetherParams = field(default_factory=TetherParams)


@dataclass(slots=True)  # read and written 1000 times a simulated second
class PlantState:
    x_m: float = 0.0
    y_m: float = 0.0
    z_m: float = 0.0
    yaw_rad: float = 0.0  # unwrapped
    roll_rad: float = 0.0
    pitch_rad: float = 0.0
    u_m_s: float = 0.0
    v_m_s: float = 0.0
    w_m_s: float = 0.0
    r_rad_s: float = 0.0  # yaw rate (Euler yaw rate; equals body z rate at small roll/pitch)
    roll_rate_rad_s: float = 0.0  # Euler roll rate
    pitch_rate_rad_s: float = 0.0  # Euler pitch rate
    # last accelerations, BODY, for the accelerometer model (m/s^2)
    u_dot: float = 0.0
    v_dot: float = 0.0
    w_dot: float = 0.0


@dataclass(slots=True)  # read and written 1000 times a simulated second
class Environment:
    current_north_m_s: float = 0.0
    current_east_m_s: float = 0.0
    tether_length_m: float = 0.0  # paid out; the deployed length is at least the distance
    tether_enabled: bool = True
    deploy_x_m: float = 0.0  # where the tether enters the water (T frame, at the surface)
    deploy_y_m: float = 0.0


class Plant:
    """The vehicle. ``step(dt_s, port, starboard, vertical)`` with normalized commands
    (port/starboard positive = forward force, vertical positive = down)."""

    def __init__(self, params: PlantParams | None = None, state: PlantState | None = None,
                 env: Environment | None = None, tether_period_s: float = 0.02):
        self.p = params or PlantParams()
        self.s = state or PlantState()
        self.env = env or Environment()
        self.tether_period_s = tether_period_s
        self._tether_age_s = math.inf
        self.tether_force_t_n = (0.0, 0.0, 0.0)  # north, east, down (N) on the vehicle
        self.tether_deployed_m = 0.0
        self._forces_for: tuple[float, float, float] | None = None  # the command _forces maps
        self._forces = (0.0, 0.0, 0.0)

    def reset(self, state: PlantState) -> None:
        """Replace the state (e.g. a pose reset); the tether is recomputed on the next step."""
        self.s = state
        self._tether_age_s = math.inf

    def ground_velocity_t(self) -> tuple[float, float, float]:
        s, e = self.s, self.env
        c, sn = math.cos(s.yaw_rad), math.sin(s.yaw_rad)
        return (c * s.u_m_s - sn * s.v_m_s + e.current_north_m_s,
                sn * s.u_m_s + c * s.v_m_s + e.current_east_m_s, s.w_m_s)

    def _update_tether(self) -> None:
        s, e = self.s, self.env
        if not e.tether_enabled:
            self.tether_force_t_n, self.tether_deployed_m = (0.0, 0.0, 0.0), 0.0
            return
        self.tether_force_t_n, self.tether_deployed_m = tether_force_t_n(
            self.p.tether, (s.x_m - e.deploy_x_m, s.y_m - e.deploy_y_m, s.z_m),
            self.ground_velocity_t(), (e.current_north_m_s, e.current_east_m_s),
            e.tether_length_m)

    def thrust_n(self, port: float, starboard: float, vertical: float) -> dict[str, float]:
        """Each thruster's force (N, positive = forward / down) for normalized force commands."""
        p = self.p
        return {"port": thrust_n(port, p.thrust_forward_max_n, p.reverse_ratio),
                "starboard": thrust_n(starboard, p.thrust_forward_max_n, p.reverse_ratio),
                "vertical": thrust_n(vertical, p.vertical_thrust_max_n, p.reverse_ratio)}

    def step(self, dt_s: float, port: float, starboard: float, vertical: float) -> None:
        self.steps((dt_s,), port, starboard, vertical)

    def steps(self, dts_s: Sequence[float], port: float, starboard: float, vertical: float) -> None:
        """``step`` for each of ``dts_s`` in turn, with one command (the same arithmetic, in
        the same order). Hot: 1000 steps per simulated second, so the state and parameters
        live in locals for the whole run of steps and go back to ``s`` at the end."""
        p, s, e = self.p, self.s, self.env
        command = (port, starboard, vertical)
        if command != self._forces_for:  # the command holds for many steps: map it once
            forces = self.thrust_n(port, starboard, vertical)
            self._forces = (forces["port"], forces["starboard"], forces["vertical"])
            self._forces_for = command
        f_port, f_stbd, f_vert = self._forces
        m_surge, m_sway, m_heave, izz = p.m_surge_kg, p.m_sway_kg, p.m_heave_kg, p.izz_kg_m2
        xu, xuu, yv, yvv, zw, zww, nr, nrr = p.xu, p.xuu, p.yv, p.yvv, p.zw, p.zww, p.nr, p.nrr
        attach_x, half_spacing, buoyancy = p.tether.attach_x_m, p.half_spacing_m, p.buoyancy_n
        lim, k_roll, k_pitch = p.roll_pitch_max_rad, p.roll_per_lateral_accel, p.pitch_per_surge_accel
        wn, z2 = p.roll_pitch_wn_rad_s, 2.0 * p.roll_pitch_zeta * p.roll_pitch_wn_rad_s
        neg_wn2 = -wn * wn  # (-wn) * wn, as -wn * wn * x groups it
        current_n, current_e = e.current_north_m_s, e.current_east_m_s
        x, y, z, yaw = s.x_m, s.y_m, s.z_m, s.yaw_rad
        roll, pitch, roll_rate, pitch_rate = s.roll_rad, s.pitch_rad, s.roll_rate_rad_s, s.pitch_rate_rad_s
        u, v, w, r = s.u_m_s, s.v_m_s, s.w_m_s, s.r_rad_s
        u_dot, v_dot, w_dot = s.u_dot, s.v_dot, s.w_dot
        cos, sin = math.cos, math.sin
        c, sn = cos(yaw), sin(yaw)  # of the yaw at the start of each step (the last one's end)
        for dt_s in dts_s:
            # The tether is quasi-static: its force changes slowly, so refresh it at 50 Hz.
            self._tether_age_s += dt_s
            if self._tether_age_s >= self.tether_period_s:
                self._tether_age_s = 0.0
                s.x_m, s.y_m, s.z_m, s.yaw_rad = x, y, z, yaw
                s.u_m_s, s.v_m_s, s.w_m_s = u, v, w
                self._update_tether()

            # tether pull, T frame -> BODY (yaw only: roll/pitch are a few degrees)
            tn, te, td = self.tether_force_t_n
            tx, ty = c * tn + sn * te, -sn * tn + c * te
            # it pulls at the attachment point behind the centre, so a side pull also yaws
            n_tether = attach_x * ty

            x_force = f_port + f_stbd + tx
            n_moment = half_spacing * (f_port - f_stbd) + n_tether
            z_force = f_vert - buoyancy + td
            # m_u du/dt = m_v v r - (Xu + Xuu|u|) u + X ; m_v dv/dt = -m_u u r - (Yv + Yvv|v|) v + Y
            u_dot = (m_sway * v * r - (xu + xuu * abs(u)) * u + x_force) / m_surge
            v_dot = (-m_surge * u * r - (yv + yvv * abs(v)) * v + ty) / m_sway
            w_dot = (-(zw + zww * abs(w)) * w + z_force) / m_heave
            r_dot = (-(nr + nrr * abs(r)) * r + n_moment) / izz

            # roll/pitch pendulum modes, excited by turning and surge acceleration (with the
            # velocities before this step; each equilibrium clamped to +-lim, as
            # max(-lim, min(lim, x)) would)
            roll_eq = k_roll * u * r
            roll_eq = roll_eq if roll_eq < lim else lim
            roll_eq = roll_eq if roll_eq > -lim else -lim
            pitch_eq = -k_pitch * u_dot
            pitch_eq = pitch_eq if pitch_eq < lim else lim
            pitch_eq = pitch_eq if pitch_eq > -lim else -lim
            roll_rate += (neg_wn2 * (roll - roll_eq) - z2 * roll_rate) * dt_s
            pitch_rate += (neg_wn2 * (pitch - pitch_eq) - z2 * pitch_rate) * dt_s
            roll += roll_rate * dt_s
            pitch += pitch_rate * dt_s

            u, v, w, r = u + u_dot * dt_s, v + v_dot * dt_s, w + w_dot * dt_s, r + r_dot * dt_s
            yaw += r * dt_s
            # ground velocity (as ground_velocity_t) with the new yaw and velocities
            c, sn = cos(yaw), sin(yaw)
            x += (c * u - sn * v + current_n) * dt_s
            y += (sn * u + c * v + current_e) * dt_s
            z += w * dt_s
            if z < 0.0:  # the surface: the vehicle floats there, it cannot fly
                z = 0.0
                if w < 0.0:
                    w = 0.0
                    w_dot = 0.0
        s.x_m, s.y_m, s.z_m, s.yaw_rad = x, y, z, yaw
        s.roll_rad, s.pitch_rad, s.roll_rate_rad_s, s.pitch_rate_rad_s = roll, pitch, roll_rate, pitch_rate
        s.u_m_s, s.v_m_s, s.w_m_s, s.r_rad_s = u, v, w, r
        s.u_dot, s.v_dot, s.w_dot = u_dot, v_dot, w_dot

    def body_rates_rad_s(self) -> tuple[float, float, float]:
        """(p, q, r) BODY angular rates from the Euler rates (inverse of T(Theta))."""
        s = self.s
        sr, cr = math.sin(s.roll_rad), math.cos(s.roll_rad)
        sp, cp = math.sin(s.pitch_rad), math.cos(s.pitch_rad)
        dphi, dth, dpsi = s.roll_rate_rad_s, s.pitch_rate_rad_s, s.r_rad_s
        return (dphi - dpsi * sp, dth * cr + dpsi * cp * sr, -dth * sr + dpsi * cp * cr)

    def specific_force_body_m_s2(self, gravity_m_s2: float = 9.80665,
                                 body_rates_rad_s: tuple[float, float, float] | None = None
                                 ) -> tuple[float, float, float]:
        """What an ideal accelerometer at the centre reads: a - g in BODY (m/s^2).

        At rest and level this is (0, 0, -g). The current is constant, so the inertial
        acceleration is that of the through-water velocities plus the turning terms.
        ``body_rates_rad_s``: :meth:`body_rates_rad_s` of this state, if the caller has it.
        """
        s = self.s
        p_, q_, r_ = self.body_rates_rad_s() if body_rates_rad_s is None else body_rates_rad_s
        u, v, w = s.u_m_s, s.v_m_s, s.w_m_s
        ax = s.u_dot + q_ * w - r_ * v
        ay = s.v_dot + r_ * u - p_ * w
        az = s.w_dot + p_ * v - q_ * u
        sr, cr = math.sin(s.roll_rad), math.cos(s.roll_rad)
        sp, cp = math.sin(s.pitch_rad), math.cos(s.pitch_rad)
        # gravity (0, 0, g) in T, expressed in BODY: R^T g
        gx, gy, gz = -sp * gravity_m_s2, cp * sr * gravity_m_s2, cp * cr * gravity_m_s2
        return ax - gx, ay - gy, az - gz
