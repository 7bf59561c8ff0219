"""``rovnav lab chapter7``: run every chapter-7 experiment for both estimators, write a
markdown report with the comparison table and matplotlib figures."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rovnav_lab import chapter7 as c7


@dataclass(frozen=True)
class Plan:
    seed: int = 0
    stationary_s: float = 600.0
    depth_hold_s: float = 20.0
    heading_s: float = 60.0
    track_camera: bool = True
    square_mission: Path = c7.SQUARE_MISSION


def run_all(plan: Plan) -> dict[str, dict[str, c7.Outcome]]:
    """experiment -> variant -> outcome."""
    out: dict[str, dict[str, c7.Outcome]] = {}
    for variant, est in c7.VARIANTS.items():
        out.setdefault("stationary", {})[variant] = c7.stationary(est, plan.seed, plan.stationary_s)
        out.setdefault("depth", {})[variant] = c7.depth_steps(est, plan.seed, plan.depth_hold_s)
        for ki in c7.HEADING_KI:
            out.setdefault(f"heading_ki_{ki:.2f}", {})[variant] = c7.heading_step(
                est, plan.seed, ki, plan.heading_s)
        out.setdefault("square", {})[variant] = c7.square(est, plan.seed, plan.track_camera,
                                                          plan.square_mission)
    return out


def table_rows(results: dict[str, dict[str, c7.Outcome]], plan: Plan) -> list[tuple[str, str, str, str]]:
    """(experiment, thesis, seed estimator, default estimator) rows."""
    def both(exp: str, fmt: Any) -> tuple[str, str]:
        return fmt(results[exp]["seed"].figures), fmt(results[exp]["default"].figures)

    minutes = plan.stationary_s / 60.0
    def drift(f: dict) -> str:
        return f"{f['yaw_drift_rad']:.3f} rad (max {f['yaw_max_drift_rad']:.3f})"

    def ranges(f: dict) -> str:
        return f"±{f['roll_half_range_rad']:.1e} / ±{f['pitch_half_range_rad']:.1e} rad"

    rows = [(f"stationary, yaw drift in {minutes:g} min", "0.15 rad in 10 min", *both("stationary", drift)),
            ("stationary, filtered roll / pitch range", "within ±2.0e-3", *both("stationary", ranges))]
    for depth, thesis in zip(c7.DEPTHS_M, c7.THESIS_DEPTHS_M):
        key = f"{depth:.2f}"
        rows.append((f"depth held at {depth:.2f} m", f"{thesis:.2f} m",
                     *both("depth", lambda f, k=key: f"{f[k]:.3f} m")))
    for ki in c7.HEADING_KI:
        rows.append((f"90° heading step, Kp 0.30, Ki {ki:.2f}", c7.THESIS_HEADING[ki],
                     *both(f"heading_ki_{ki:.2f}", lambda f: f"steady error {f['steady_error_deg']:.1f}°, "
                           f"oscillation ±{f['oscillation_deg']:.1f}°")))

    def square_text(f: dict) -> str:
        text = (f"final est.-true {f['final_error_m']:.2f} m, max {f['max_error_m']:.2f} m, "
                f"{'complete' if f['complete'] else 'not complete'} in {f['duration_s']:.0f} s")
        if "tracker_rms_m" in f:
            text += f"; tracker RMS {100 * f['tracker_rms_m']:.1f} cm"
        return text

    rows.append((f"2.5 m square, {c7.CABLE_M:g} m cable", "edges too short/long, pulled sideways "
                 "(Fig. 7.10; no figure in metres)", *both("square", square_text)))
    return rows


def markdown(rows: list[tuple[str, str, str, str]], plan: Plan, plots: list[str]) -> str:
    lines = ["# Chapter 7 re-run on the simulator", "",
             f"Seed {plan.seed}; lockstep runs (`rovnav lab chapter7`). *Seed estimator*: the "
             "thesis's filter (5.4) pinned; *default*: `EstimatorParams()` as shipped.", "",
             "| experiment | thesis | rovnav, seed estimator | rovnav, default estimator |",
             "|---|---|---|---|"]
    lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    lines += ["", "The thesis's depth figures are its sensor's readings of known depths; ours are the "
              "estimator's depth with the module held at rest at that depth. The heading step's "
              "error is the true yaw's against the 90° setpoint, over the last third of the run. "
              "The square's tracked track is the overhead camera's (App. C) on frames rendered "
              "from the true track.", ""]
    lines += [f"![{p}]({p})" for p in plots]
    return "\n".join(lines) + "\n"


def write_report(results: dict[str, dict[str, c7.Outcome]], plan: Plan, out: Path) -> str:
    from rovnav_lab.chapter7_plots import plot_all

    out.mkdir(parents=True, exist_ok=True)
    plots = plot_all(results, out)
    rows = table_rows(results, plan)
    text = markdown(rows, plan, plots)
    (out / "report.md").write_text(text)
    figures = {exp: {v: o.figures for v, o in by.items()} for exp, by in results.items()}
    (out / "figures.json").write_text(json.dumps(figures, indent=1, default=_plain) + "\n")
    return text


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON: {type(value).__name__}")
