"""Attitude filters side by side on one simulated, stationary vehicle: the same navigation-module
samples (through the real firmware and CAN decoder) feed each filter, so only the filter differs.

    python -m rovnav_lab.stationary [--duration-s 600] [--seed 0]

prints yaw/roll/pitch RMS error and the yaw's peak-to-peak swing per filter (after calibration).
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np
from rovnav.config import updated
from rovnav.messages import NavModuleSample
from rovnav.protocol import rovcom
from rovnav_estimator.core import Estimator
from rovnav_estimator.params import EstimatorParams
from rovnav_gateway.navmodule_core import NavModuleDecoder
from rovnav_sim.config import SimConfig
from rovnav_sim.world import World

from rovnav_lab.lockstep import TICK_S
from rovnav_lab.metrics import rms, wrap_pi


def run_stationary(duration_s: float, seed: int = 0, calibrate_s: float = 3.0,
                   filters: tuple[str, ...] = ("thesis", "eskf")) -> dict[str, dict]:
    """Errors (deg) of each attitude filter on the same samples of a vehicle at rest."""
    world = World(SimConfig(seed=seed), seed=seed)
    decoder = NavModuleDecoder()
    estimators = {f: Estimator(updated(EstimatorParams(), {"attitude": f})) for f in filters}
    calib: list[NavModuleSample] = []
    errors: dict[str, list[tuple[float, float, float, float]]] = {f: [] for f in filters}
    spent = {f: 0.0 for f in filters}  # wall s in Estimator.update
    calibrated = False
    next_exchange = 0.0
    while world.t < calibrate_s + duration_s:
        for frame_t, frame_id, data in world.step(TICK_S):
            msg = decoder.feed(frame_id, data, frame_t)
            if not isinstance(msg, NavModuleSample):
                continue
            if not calibrated:
                calib.append(msg)
            truth = world.truth()
            for name, est in estimators.items():
                start = time.perf_counter()
                st = est.update(msg)
                spent[name] += time.perf_counter() - start
                if calibrated:
                    errors[name].append((st.yaw_rad, st.yaw_rad - truth["yaw_rad"],
                                         st.roll_rad - truth["roll_rad"],
                                         st.pitch_rad - truth["pitch_rad"]))
        if not calibrated and world.t >= calibrate_s:
            for est in estimators.values():
                est.calibrate(calib)
            calibrated = True
        if world.t >= next_exchange:
            world.icb_exchange(rovcom.encode_command(rovcom.NEUTRAL))
            next_exchange += rovcom.EXCHANGE_S
    out = {}
    for name, rows in errors.items():
        a = np.array(rows)
        out[name] = {"yaw_rms_deg": math.degrees(rms(wrap_pi(a[:, 1]))),
                     "yaw_peak_to_peak_deg": math.degrees(float(np.ptp(a[:, 0]))),
                     "roll_rms_deg": math.degrees(rms(wrap_pi(a[:, 2]))),
                     "pitch_rms_deg": math.degrees(rms(wrap_pi(a[:, 3]))),
                     "samples": len(rows), "update_us": 1e6 * spent[name] / max(1, len(rows))}
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rovnav_lab.stationary", description=__doc__)
    parser.add_argument("--duration-s", type=float, default=600.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    for name, r in run_stationary(args.duration_s, args.seed).items():
        print(f"{name:8s} yaw RMS {r['yaw_rms_deg']:.3f} deg, yaw peak-to-peak "
              f"{r['yaw_peak_to_peak_deg']:.3f} deg, roll RMS {r['roll_rms_deg']:.3f}, pitch RMS "
              f"{r['pitch_rms_deg']:.3f} deg over {r['samples']} samples, "
              f"Estimator.update {r['update_us']:.1f} us per sample (wall)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
