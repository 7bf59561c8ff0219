"""Is the position covariance honest? The ensemble NEES test (Bar-Shalom, Li & Kirubarajan,
"Estimation with Applications to Tracking and Navigation", 5.4.2) on seeded lockstep runs.

    python -m rovnav_lab.nees [--mission FILE] [--seeds 0 1 2 3 4] [--duration 300]
        [--condition calm|current+tether|dvl|usbl] [--set KEY=JSON ...]

For M runs differing only in their seed, the NEES at time k, e_k' P_k^-1 e_k (2-D horizontal
position), averaged over the runs, is chi-square with 2M degrees of freedom divided by M when
the filter is consistent. The script prints the time-averaged NEES (2 when honest), the share
of times whose ensemble NEES lies in the two-sided 95 % band (about 95 % when honest) and the
sigma coverage (39 % / 86 % within 1 / 2 sigma).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2

from rovnav_lab.lockstep import RunOptions, run_mission
from rovnav_lab.metrics import position_nees
from rovnav_lab.navtable import CONDITIONS
from rovnav_pilot.mission import load_mission_file


@dataclass
class NeesResult:
    runs: int
    nees_mean: float  # time and ensemble average
    band: tuple[float, float]  # 95 % band of the ensemble NEES at one time
    share_in_band: float  # share of times whose ensemble NEES is in the band
    coverage_1: float
    coverage_2: float


def ensemble_nees(nees_runs: list[np.ndarray], confidence: float = 0.95) -> NeesResult:
    """``nees_runs``: one NEES series per run, sampled at the same times (cut to the shortest)."""
    if not nees_runs:
        raise ValueError("ensemble_nees needs at least one run")
    n = min(len(r) for r in nees_runs)
    stack = np.vstack([np.asarray(r[:n], float) for r in nees_runs])
    stack = stack[:, np.all(np.isfinite(stack), axis=0)]
    m = stack.shape[0]
    tail = (1.0 - confidence) / 2.0
    lo, hi = chi2.ppf(tail, 2 * m) / m, chi2.ppf(1.0 - tail, 2 * m) / m
    mean_k = stack.mean(axis=0)
    return NeesResult(runs=m, nees_mean=float(mean_k.mean()), band=(float(lo), float(hi)),
                      share_in_band=float(np.mean((mean_k >= lo) & (mean_k <= hi))),
                      coverage_1=float(np.mean(stack <= 1.0)),
                      coverage_2=float(np.mean(stack <= 4.0)))


def run_nees(mission_file: str, seeds: list[int], duration_s: float, condition: str = "calm",
             estimator: dict | None = None) -> NeesResult:
    mission = load_mission_file(mission_file)
    cond = CONDITIONS[condition]
    series = []
    for seed in seeds:
        r = run_mission(mission, RunOptions(
            seed=seed, max_duration_s=duration_s, sim_overrides=cond.get("sim", {}),
            aiding=cond.get("aiding", {}),
            estimator_overrides={"position": "model", **(estimator or {})}))
        log = r.log
        auto = log["t_s"] > 5.0  # after calibration and the first seconds of AUTO (P near 0)
        series.append(position_nees(
            (log["est_x_m"] - log["true_x_m"])[auto], (log["est_y_m"] - log["true_y_m"])[auto],
            log["est_pxx_m2"][auto], log["est_pxy_m2"][auto], log["est_pyy_m2"][auto]))
    return ensemble_nees(series)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m rovnav_lab.nees", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--mission", default="examples/missions/lawnmower-40x30.toml")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    p.add_argument("--duration", type=float, default=300.0)
    p.add_argument("--condition", default="calm", choices=list(CONDITIONS))
    p.add_argument("--set", action="append", default=[], metavar="KEY=JSON")
    args = p.parse_args(argv)
    extra = {k: json.loads(v) for k, _, v in (s.partition("=") for s in args.set)}
    r = run_nees(args.mission, args.seeds, args.duration, args.condition, extra)
    print(f"runs {r.runs}  NEES mean {r.nees_mean:.2f} (honest: 2)  95 % band of the ensemble "
          f"NEES [{r.band[0]:.2f}, {r.band[1]:.2f}]: {100 * r.share_in_band:.0f} % of times inside")
    print(f"coverage within 1 sigma {100 * r.coverage_1:.0f} % (39), within 2 sigma "
          f"{100 * r.coverage_2:.0f} % (86)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
