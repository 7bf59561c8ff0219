"""Rotations between the S (sensor), BODY and T (tangent: x north, y east, z down) frames,
zyx Euler convention as in thesis 2.1: R = Rz(psi) Ry(theta) Rx(phi)."""

from __future__ import annotations

import math

import numpy as np

from rovnav.protocol.rotation import THESIS_MOUNTING_RPY_RAD, mounting_rows, rotation_zyx_rows

__all__ = ["THESIS_MOUNTING_RPY_RAD", "euler_rate_matrix", "r_body_from_sensor", "rotation_zyx",
           "unwrap_to", "wrap_pi"]


def rotation_zyx(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """R such that v_to = R @ v_from, for the attitude (roll, pitch, yaw) of 'from' in 'to'."""
    return np.array(rotation_zyx_rows(roll_rad, pitch_rad, yaw_rad))


def r_body_from_sensor(mounting_rpy_rad: tuple[float, float, float] = THESIS_MOUNTING_RPY_RAD) -> np.ndarray:
    return np.array(mounting_rows(mounting_rpy_rad))  # the exact axis swaps kept exact


def euler_rate_matrix(roll_rad: float, pitch_rad: float) -> np.ndarray:
    """T(Theta): Euler-angle rates = T @ body rates (Fossen). Singular at pitch = +-90 deg."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp = math.cos(pitch_rad)
    tp = math.tan(pitch_rad)
    if abs(cp) < 1e-6:
        raise ValueError("pitch at +-90 deg: Euler rates undefined")
    return np.array([[1.0, sr * tp, cr * tp], [0.0, cr, -sr], [0.0, sr / cp, cr / cp]])


def wrap_pi(angle_rad: float) -> float:
    """Angle in (-pi, pi]."""
    a = math.fmod(angle_rad + math.pi, 2 * math.pi)
    if a <= 0:
        a += 2 * math.pi
    return a - math.pi


def unwrap_to(angle_rad: float, reference_rad: float) -> float:
    """The angle equal to ``angle_rad`` modulo 2 pi that is nearest ``reference_rad``."""
    return reference_rad + wrap_pi(angle_rad - reference_rad)
