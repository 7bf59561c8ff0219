"""Quasi-static tether drag (pure).

The tether is taken as a straight line from the deployment point (at the surface) to the
vehicle, of deployed length L = max(paid-out length, distance): the operator pays out as the
vehicle goes. A point at fraction s of the way moves with s times the vehicle's ground velocity
(the surface end is fixed). Each metre feels the normal drag
``f_n = 0.5 rho C_n d |U_n| U_n`` and the small tangential drag ``0.5 rho C_t pi d |U_t| U_t``
(models.md, after Kojima et al.). Taking moments about the deployment point, the vehicle end
carries ``integral_0^1 s f(s) L ds`` of it (about half for a uniform current, as models.md's
"half at the ROV end").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

WATER_DENSITY_KG_M3 = 1025.0  # seawater
_QUADRATURE = 8  # midpoint rule along the tether; the integrand is smooth


@dataclass
class TetherParams:
    diameter_m: float = 0.0075  # models.md example (7.5 mm); VideoRay's neutral tether ~7.6 mm
    normal_drag_coefficient: float = 1.2  # cylinder (models.md; measured tethers up to 2.0)
    tangential_drag_coefficient: float = 0.01  # models.md
    # The tether plugs into the rear of the vehicle: 15 cm behind the centre (half the 30.5 cm
    # length). A side pull there yaws the vehicle (thesis ch. 7: a steady yaw error).
    attach_x_m: float = -0.15


def tether_force_t_n(params: TetherParams, rel_pos_t_m: tuple[float, float, float],
                     vehicle_ground_vel_t_m_s: tuple[float, float, float],
                     current_ne_m_s: tuple[float, float], paid_out_m: float
                     ) -> tuple[tuple[float, float, float], float]:
    """Force of the tether on the vehicle (N, T frame: north, east, down) and the deployed
    length (m). ``rel_pos_t_m``: vehicle minus deployment point (T frame, z = depth)."""
    dx, dy, dz = rel_pos_t_m
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    length = max(paid_out_m, dist)
    if length <= 0.0 or dist < 1e-6:
        return (0.0, 0.0, 0.0), length
    tx, ty, tz = dx / dist, dy / dist, dz / dist
    vx, vy, vz = vehicle_ground_vel_t_m_s
    cn, ce = current_ne_m_s
    kn = 0.5 * WATER_DENSITY_KG_M3 * params.normal_drag_coefficient * params.diameter_m
    kt = 0.5 * WATER_DENSITY_KG_M3 * params.tangential_drag_coefficient * math.pi * params.diameter_m
    fx = fy = fz = 0.0
    ds = 1.0 / _QUADRATURE
    for i in range(_QUADRATURE):
        s = (i + 0.5) * ds
        # water velocity relative to this piece of tether
        ux, uy, uz = cn - s * vx, ce - s * vy, -s * vz
        ut = ux * tx + uy * ty + uz * tz
        nx, ny, nz = ux - ut * tx, uy - ut * ty, uz - ut * tz
        un = math.sqrt(nx * nx + ny * ny + nz * nz)
        w = s * ds * length  # moment share carried by the vehicle end, times segment length
        normal, tangential = kn * un, kt * abs(ut) * ut  # (the products as the terms group them)
        fx += w * (normal * nx + tangential * tx)
        fy += w * (normal * ny + tangential * ty)
        fz += w * (normal * nz + tangential * tz)
    return (fx, fy, fz), length
