"""Gains and the PI controllers of thesis 5.5 (eqs. 5.7-5.11) in rovnav's force convention.

Force convention (``pilot/thrusters``, docs/api.md): port/starboard positive = forward force,
vertical positive = downward force. With yaw positive clockwise seen from above, a positive yaw
error needs more port than starboard thrust, so

    u_psi = Kp e_psi + Ki int(e_psi)          port = surge + u_psi,  starboard = surge - u_psi
    u_z   = Kpz e_z  + Kiz int(e_z)           vertical = u_z  (e_z = z_d - z, positive = go deeper)

The thesis writes the same controllers in control-input terms, a positive input being a
direction bit of 1 on the RS-232 wire. Its propellers "are mounted in opposite directions",
so a positive input drives the starboard thruster forward and the port thruster backward:
surge is +Kpx on starboard and -Kpx on port, and the yaw term enters both with the same sign
(eqs. 5.8-5.11). In force terms that is the mix above. The pilot never sees direction bits:
the gateway maps force to bits through the vehicle file (``vehicles/*.toml``, port reversed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rovnav.config import param

GUIDANCE_LAWS = ("thesis", "los", "ilos")


@dataclass(frozen=True)
class Gains:
    """Pilot gains; every field is checked by ``rovnav.config`` against the range beside it."""

    yaw_kp: float = param(0.30, unit="1/rad", min=0.0, max=5.0,
                          help="yaw proportional gain (thesis chapter 7: 0.30)")
    # Thesis chapter 7: Ki 0.10 removed the tether's 32 deg offset but was marginally stable and
    # 0.25 oscillated; 0.02 keeps the integral's zero (Ki/Kp = 0.07 rad/s) far below the yaw loop.
    yaw_ki: float = param(0.02, unit="1/(rad s)", min=0.0, max=2.0, help="yaw integral gain")
    # Heave time constant about 1.1 s (reference/models.md). Kpz 1.0 gives full thrust at 1 m
    # error while one pressure count (6.87 cm) moves the thruster by only 7 %, so quantization
    # does not make the vertical thruster chatter.
    depth_kp: float = param(1.0, unit="1/m", min=0.0, max=10.0, help="depth proportional gain")
    # Trims the buoyancy bias (delta in the LABUST heave model); zero at Kiz/Kpz = 0.1 rad/s.
    depth_ki: float = param(0.1, unit="1/(m s)", min=0.0, max=5.0, help="depth integral gain")
    surge: float = param(0.4, unit="normalized", min=0.0, max=0.9,
                         help="forward thrust in AUTO (Kpx); < 1 leaves headroom for yaw")
    yaw_gate_deg: float = param(45.0, unit="deg", min=1.0, max=180.0,
                                help="surge is zero after a waypoint switch until |yaw error| < this "
                                     "(line laws: full below this, falling to zero at twice it)")
    # The thesis's tether offset needed a stationary differential of about 0.2; 0.3 covers it.
    integral_limit: float = param(0.3, unit="normalized", min=0.0, max=1.0,
                                  help="clamp on each integrator's contribution (anti-windup)")
    guidance: str = param("thesis", choices=GUIDANCE_LAWS,
                          help="heading law: thesis (eq. 5.4, aim at the waypoint), los (follow the "
                               "leg's line), ilos (los with an integral against current and tether)")
    # About ten vehicle lengths: short enough to hold a 5 m lawnmower spacing, long enough that the
    # heading demand does not chatter with the estimate's noise (reference/models.md, Fossen).
    los_lookahead_m: float = param(3.0, unit="m", min=0.5, max=50.0, help="LOS lookahead distance Delta")
    ilos_kappa: float = param(0.5, unit="", min=0.0, max=5.0,
                              help="integral LOS gain kappa (Borhaug, Pavlov, Pettersen 2008)")
    # About the turn the VideoRay makes under way at the default surge (0.3 m/s, 90 deg in ~5 s):
    # 1 m keeps a 90 deg corner's arc within 0.3 m of the legs; 0 switches at the waypoint.
    los_turn_radius_m: float = param(1.0, unit="m", min=0.0, max=10.0,
                                     help="line laws: corners up to 120 deg are led by "
                                          "R tan(turn/2) (turn anticipation); 0 = none")
    # The default surge makes 0.44 m/s in open water; on the 40 x 30 m lawnmower's far legs the
    # tether's drag slows it to 0.21 m/s. Holding the line the vehicle cannot slide towards the
    # deployment point as the thesis's law does, so it needs thrust to keep going.
    los_min_speed_m_s: float = param(0.3, unit="m/s", min=0.0, max=1.0,
                                     help="line laws, with the navigation filter's surge speed: "
                                          "surge rises (up to los_surge_max) while it is below this; "
                                          "0 = constant surge")
    # 0.6 leaves 0.4 of headroom for yaw, about twice what the tether's yaw moment takes.
    los_surge_max: float = param(0.6, unit="normalized", min=0.0, max=0.9,
                                 help="the most forward thrust the speed floor may ask for")


def clamp(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


class PI:
    """A PI controller with conditional-integration anti-windup.

    ``integral`` holds the integral *contribution* (Ki times the integrated error, normalized
    thrust), so changing Ki does not bump the output, and it is clamped to +-``limit``.
    """

    def __init__(self) -> None:
        self.integral = 0.0

    def reset(self) -> None:
        self.integral = 0.0

    def update(self, error: float, dt_s: float, kp: float, ki: float, limit: float,
               u_max: float = 1.0, integrate: bool = True) -> float:
        """The output for ``error`` after ``dt_s`` seconds; ``u_max`` is the output magnitude at
        which the actuator downstream saturates (integration stops there if the error pushes
        further the same way); ``integrate`` False holds the integral where it is."""
        p = kp * error
        candidate = clamp(self.integral + ki * error * dt_s * integrate, -limit, limit)
        u = p + candidate
        pushing_out = (u > u_max and error > 0.0) or (u < -u_max and error < 0.0)
        if not pushing_out:
            self.integral = candidate
        return p + self.integral


def mix(surge: float, u_yaw: float, u_vertical: float) -> tuple[float, float, float]:
    """(port, starboard, vertical), each saturated to [-1, 1]."""
    return (clamp(surge + u_yaw, -1.0, 1.0), clamp(surge - u_yaw, -1.0, 1.0),
            clamp(u_vertical, -1.0, 1.0))


# Extra surge thrust per m/s below the speed floor: du/d(thrust) of the vehicle near 0.25 m/s
# against the tether is about 0.5 m/s per unit, so the loop gain is ~1, well damped through the
# filter's 2 s surge lag, and it halves a speed deficit (proportional: no windup to unwind).
SPEED_FLOOR_GAIN = 2.0


def speed_floor_surge(surge: float, u_m_s: float, min_speed_m_s: float, surge_max: float) -> float:
    """``surge`` raised by ``SPEED_FLOOR_GAIN`` per m/s that the surge speed ``u_m_s`` is below
    ``min_speed_m_s``, at most to ``surge_max`` (never below ``surge``); ``surge`` itself when
    the floor is 0 or the speed not finite."""
    if min_speed_m_s <= 0.0 or not math.isfinite(u_m_s):
        return surge
    boost = SPEED_FLOOR_GAIN * max(0.0, min_speed_m_s - u_m_s)
    return max(surge, min(surge + boost, surge_max))


def yaw_headroom(surge: float) -> float:
    """Largest |u_yaw| for which neither port nor starboard saturates at this surge."""
    return max(0.0, 1.0 - abs(surge))
