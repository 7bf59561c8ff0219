"""Fit the navigation filter's surge/sway model (``nav_*`` estimator parameters) on a run.

    python -m rovnav_lab.calibrate_nav [--seconds 400] [--seed 0]

Drives the simulator open loop with random port/starboard steps (held 3-8 s: forward, reverse,
turning) with the tether slack, records the through-water velocities u, v, the yaw rate r and
the thrust commands *as written on the RS-232* (quantized), and fits by least squares the
regressions that are linear in their parameters::

    du/dt =  a1 v r - a2 u - a3 |u| u + a4 sum(c^2, c > 0) - a5 sum(c^2, c < 0)
    dv/dt = -b1 u r - b2 v - b3 |v| v

With the surge inertia m_u fixed (mass + added mass: only ratios are identifiable from motion):
X_u = a2 m_u, X_uu = a3 m_u, T_max = a4 m_u, reverse ratio = a5 / a4, m_v = a1 m_u (checked
against m_u / b1), Y_v = b2 m_v, Y_vv = b3 m_v. It prints the fit as ``--set`` arguments and its
residuals. On the real vehicle the same regression runs on a log from a tank with the overhead
tracker or a DVL (docs/operator-guide.md, "Calibrating the navigation model").
"""

from __future__ import annotations

import argparse
import random

import numpy as np
from rovnav.protocol import rovcom
from rovnav_sim.config import SimConfig
from rovnav_sim.world import World

SAMPLE_S = 0.01
M_SURGE_KG = 3.6 + 1.94  # thesis table 3.2 mass + Wang & Clark's X_udot


def record(seconds: float, seed: int) -> dict[str, np.ndarray]:
    """Open-loop random thrust steps in the simulator; arrays sampled every SAMPLE_S."""
    rng = random.Random(seed)
    world = World(SimConfig(seed=seed, tether_enabled=False), seed=seed)
    rows: list[tuple[float, ...]] = []
    next_change = next_exchange = 0.0
    written = rovcom.NEUTRAL
    demand = rovcom.Command()
    while world.t < seconds:
        if world.t >= next_change:
            surge = rng.uniform(-0.9, 0.9)
            turn = rng.choice((0.0, 0.0, rng.uniform(-0.4, 0.4)))
            demand = rovcom.Command(port=max(-1.0, min(1.0, surge + turn)),
                                    starboard=max(-1.0, min(1.0, surge - turn)))
            next_change += rng.uniform(3.0, 8.0)
        if world.t >= next_exchange:
            raw = rovcom.encode_command(demand)
            world.icb_exchange(raw)
            written = rovcom.decode_command(raw)
            next_exchange += rovcom.EXCHANGE_S
        world.step(SAMPLE_S)
        s = world.plant.s
        rows.append((world.t, s.u_m_s, s.v_m_s, s.r_rad_s, written.port, written.starboard))
    cols = np.array(rows).T
    return dict(zip(("t", "u", "v", "r", "port", "starboard"), cols))


def fit(log: dict[str, np.ndarray], m_surge_kg: float = M_SURGE_KG) -> dict[str, float]:
    """The ``nav_*`` parameters from a log with t, u, v, r, port, starboard (see module doc)."""
    t, u, v, r = log["t"], log["u"], log["v"], log["r"]
    dt = np.gradient(t)
    du, dv = np.gradient(u) / dt, np.gradient(v) / dt
    cmds = np.column_stack([log["port"], log["starboard"]])
    fwd = np.sum(np.where(cmds > 0, cmds ** 2, 0.0), axis=1)
    rev = np.sum(np.where(cmds < 0, cmds ** 2, 0.0), axis=1)
    # Central differences straddle a command change: drop the samples next to one.
    change = np.r_[False, np.any(np.diff(cmds, axis=0) != 0, axis=1)]
    keep = ~(change | np.roll(change, -1) | np.roll(change, 1))
    a_reg = np.column_stack([v * r, -u, -np.abs(u) * u, fwd, -rev])[keep]
    a, *_ = np.linalg.lstsq(a_reg, du[keep], rcond=None)
    b_reg = np.column_stack([-u * r, -v, -np.abs(v) * v])[keep]
    b, *_ = np.linalg.lstsq(b_reg, dv[keep], rcond=None)
    m_sway = a[0] * m_surge_kg
    return {
        "nav_m_surge_kg": m_surge_kg, "nav_m_sway_kg": float(m_sway),
        "nav_xu": float(a[1] * m_surge_kg), "nav_xuu": float(a[2] * m_surge_kg),
        "nav_thrust_max_n": float(a[3] * m_surge_kg), "nav_reverse_ratio": float(a[4] / a[3]),
        "nav_yv": float(b[1] * m_sway), "nav_yvv": float(b[2] * m_sway),
        "m_sway_from_sway_kg": float(m_surge_kg / b[0]) if b[0] else float("nan"),
        "surge_residual_rms_m_s2": float(np.sqrt(np.mean((a_reg @ a - du[keep]) ** 2))),
        "sway_residual_rms_m_s2": float(np.sqrt(np.mean((b_reg @ b - dv[keep]) ** 2))),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m rovnav_lab.calibrate_nav", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seconds", type=float, default=400.0)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    result = fit(record(args.seconds, args.seed))
    for key, value in result.items():
        print(f"{key:26s} {value:.4f}")
    print(" ".join(f"--set {k}={v:.4g}" for k, v in result.items() if k.startswith("nav_")))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
