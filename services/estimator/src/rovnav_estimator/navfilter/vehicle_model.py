"""The estimator's own surge/sway model of the VideoRay Pro 3 (pure functions of floats).

Structure after Wang & Clark and Miskovic et al. (reference/models.md): surge and sway through
the water, first order with linear plus quadratic damping and the rigid-body/added-mass
coupling of a turning vehicle::

    m_u du/dt =  m_v v r - (X_u + X_uu |u|) u + T(port) + T(starboard) + F_tether,x
    m_v dv/dt = -m_u u r - (Y_v + Y_vv |v|) v                          + F_tether,y

The surge inertia m_u is what lags the speed behind the thrust ("surge lag", about 2 s at
cruise). Thrust per thruster follows the propeller law (thrust goes with revs squared, the
command sets revs), weaker in reverse: T(c) = T_max c^2 forward, -rho T_max c^2 in reverse.

The numbers are *calibrated*, not copied: ``lab/src/rovnav_lab/calibrate_nav.py`` fits them by
least squares on a recorded run (the simulator's, or a real vehicle's with a tracker or DVL:
see docs/operator-guide.md, "Calibrating the navigation model"). Only ratios to m_u are
identifiable from motion data, so m_u is fixed at the vehicle's mass plus added mass.

The tether pull is the quasi-static normal and tangential drag of a straight tether from the deployment point
(Kojima et al. via models.md), the vehicle end carrying int_0^1 s f(s) L ds of it; it depends on
the deployed length, the vehicle's ground velocity and the (estimated) current.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

WATER_DENSITY_KG_M3 = 1025.0
_TETHER_POINTS = 6  # midpoint quadrature along the tether; the integrand is smooth


@dataclass(frozen=True)
class VehicleModel:
    """Surge/sway parameters (SI: kg, N s/m, N s^2/m^2, N) and the tether's."""

    m_surge_kg: float
    m_sway_kg: float
    xu: float
    xuu: float
    yv: float
    yvv: float
    thrust_max_n: float  # one horizontal thruster at full forward command
    reverse_ratio: float  # reverse thrust / forward thrust for the same |command|
    tether_diameter_m: float = 0.0075
    tether_normal_drag: float = 1.2
    tether_tangential_drag: float = 0.01  # small, but along the tether it is all there is
    tether_paid_out_m: float = 0.0  # deployed length is max(paid out, distance)
    tether_enabled: bool = True

    def thrust_n(self, command: float) -> float:
        """Thrust (N, positive forward) of one thruster for a normalized command."""
        c = max(-1.0, min(1.0, command))
        if c >= 0.0:
            return self.thrust_max_n * c * c
        return -self.thrust_max_n * self.reverse_ratio * c * c

    def accelerations(self, u: float, v: float, r: float, x_force_n: float,
                      tether_body_n: tuple[float, float]) -> tuple[float, float]:
        """(du/dt, dv/dt) in m/s^2 for BODY velocities through the water u, v (m/s), yaw rate r
        (rad/s), total thruster force (N) and the tether pull in BODY (N)."""
        du = (self.m_sway_kg * v * r - (self.xu + self.xuu * abs(u)) * u + x_force_n
              + tether_body_n[0]) / self.m_surge_kg
        dv = (-self.m_surge_kg * u * r - (self.yv + self.yvv * abs(v)) * v
              + tether_body_n[1]) / self.m_sway_kg
        return du, dv

    def damping_jacobian(self, u: float, v: float, r: float) -> tuple[float, float, float, float]:
        """d(du/dt)/du, d(du/dt)/dv, d(dv/dt)/du, d(dv/dt)/dv (1/s), tether pull held fixed."""
        return (-(self.xu + 2.0 * self.xuu * abs(u)) / self.m_surge_kg,
                self.m_sway_kg * r / self.m_surge_kg,
                -self.m_surge_kg * r / self.m_sway_kg,
                -(self.yv + 2.0 * self.yvv * abs(v)) / self.m_sway_kg)

    def tether_force_t_n(self, rel_ne_m: tuple[float, float], depth_m: float,
                         ground_vel_ne_m_s: tuple[float, float],
                         current_ne_m_s: tuple[float, float]) -> tuple[float, float]:
        """Horizontal tether pull on the vehicle (N, T frame north/east). ``rel_ne_m``: the
        vehicle minus the deployment point."""
        if not self.tether_enabled:
            return 0.0, 0.0
        dx, dy, dz = rel_ne_m[0], rel_ne_m[1], depth_m
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        length = max(self.tether_paid_out_m, dist)
        if dist < 1e-6:
            return 0.0, 0.0
        tx, ty, tz = dx / dist, dy / dist, dz / dist
        k = 0.5 * WATER_DENSITY_KG_M3 * self.tether_normal_drag * self.tether_diameter_m
        kt = 0.5 * WATER_DENSITY_KG_M3 * self.tether_tangential_drag * math.pi * self.tether_diameter_m
        fx = fy = 0.0
        ds = 1.0 / _TETHER_POINTS
        for i in range(_TETHER_POINTS):
            s = (i + 0.5) * ds
            # water velocity relative to this piece of tether (the surface end is fixed)
            ux = current_ne_m_s[0] - s * ground_vel_ne_m_s[0]
            uy = current_ne_m_s[1] - s * ground_vel_ne_m_s[1]
            ut = ux * tx + uy * ty
            nx, ny, nz = ux - ut * tx, uy - ut * ty, -ut * tz
            un = math.sqrt(nx * nx + ny * ny + nz * nz)
            w = s * ds * length
            fx += w * (k * un * nx + kt * abs(ut) * ut * tx)
            fy += w * (k * un * ny + kt * abs(ut) * ut * ty)
        return fx, fy
