"""Monte-Carlo navigation runs: seeds x missions x conditions x estimator variants, in parallel.

Each run is one deterministic lockstep mission (:func:`rovnav_lab.lockstep.run_mission`), so a
row of the table is reproducible from its mission file, condition, variant and seed. A
*condition* is what the water and the simulated sensors do (current, tether, aiding: simulator
settings); a *variant* is what the software does (estimator parameters and pilot gains), so the
same seeds face every variant and differences between variants are not luck of the draw.

The runs are spread over worker processes (one per core by default): a lockstep run is pure
Python and CPU-bound, so threads would not help.
"""

from __future__ import annotations

import math
import os
import tomllib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rovnav.errors import ConfigError

# What the table shows, in this order; a metric a run did not produce is left blank.
TABLE_METRICS = ("mission_complete", "final_error_pct_distance", "final_position_error_m",
                 "sigma_coverage_1", "sigma_coverage_2", "nees_mean", "cross_track_rms_m",
                 "yaw_rms_error_deg", "duration_s")


@dataclass(frozen=True)
class Condition:
    """Simulator settings for a family of runs (``SimConfig`` field changes)."""

    name: str
    sim: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Variant:
    """Software settings: ``estimator`` (``EstimatorParams`` changes) and ``gains`` (pilot)."""

    name: str
    estimator: dict = field(default_factory=dict)
    gains: dict = field(default_factory=dict)


# The conditions: calm water; a 0.18 m/s cross current with the whole 76 m tether out.
BUILTIN_CONDITIONS = {
    "calm": Condition("calm"),
    "current": Condition("current", {"current_north_m_s": 0.0, "current_east_m_s": 0.18,
                                     "tether_length_m": 76.0}),
    "tether": Condition("tether", {"tether_length_m": 76.0}),
    # the simulator's aiding sensors (services/sim/README.md), in calm water
    "dvl": Condition("dvl", {"dvl_enabled": True}),
    "usbl": Condition("usbl", {"usbl_enabled": True}),
}
# thesis: the thesis's estimator and guidance, spelled out so the row stays the thesis's when the
# defaults change; new: ESKF attitude, the navigation filter and integral LOS (bench-nav compares
# the two, rovnav_lab.navcompare); model: the navigation filter alone
BUILTIN_VARIANTS = {
    "thesis": Variant("thesis", {"attitude": "thesis", "position": "thesis"}, {"guidance": "thesis"}),
    "new": Variant("new", {"attitude": "eskf", "position": "model"}, {"guidance": "ilos"}),
    "model": Variant("model", {"position": "model"}),
}


@dataclass(frozen=True)
class Job:
    mission_file: str
    condition: Condition
    variant: Variant
    seed: int
    max_duration_s: float | None = None


def _table(data: Any, what: str) -> dict:
    if not isinstance(data, dict):
        raise ConfigError(f"{what} must be a table, got {type(data).__name__}")
    return data


def load_plan(path: str | Path) -> tuple[dict[str, Condition], dict[str, Variant]]:
    """Extra conditions and variants from a TOML file::

        [conditions.dvl]           # simulator settings
        dvl_enabled = true
        [variants.model]           # software settings
        estimator = { position = "model" }
        gains = { guidance = "ilos" }
    """
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise ConfigError(f"cannot read Monte-Carlo plan {path}: {err}") from err
    conditions = {name: Condition(name, dict(_table(v, f"[conditions.{name}]")))
                  for name, v in _table(data.get("conditions", {}), "[conditions]").items()}
    variants = {}
    for name, v in _table(data.get("variants", {}), "[variants]").items():
        v = _table(v, f"[variants.{name}]")
        unknown = set(v) - {"estimator", "gains"}
        if unknown:
            raise ConfigError(f"[variants.{name}]: unknown key(s) {', '.join(sorted(unknown))}; "
                              "known: estimator, gains")
        variants[name] = Variant(name, dict(_table(v.get("estimator", {}), f"[variants.{name}].estimator")),
                                 dict(_table(v.get("gains", {}), f"[variants.{name}].gains")))
    return conditions, variants


def run_job(job: Job) -> dict:
    """One lockstep run -> one row (the metrics plus what identifies the run)."""
    from rovnav_lab.lockstep import RunOptions, run_mission
    from rovnav_lab.metrics import mission_metrics
    from rovnav_pilot.mission import load_mission_file

    mission = load_mission_file(job.mission_file)
    options = RunOptions(seed=job.seed, max_duration_s=job.max_duration_s,
                         sim_overrides=dict(job.condition.sim),
                         estimator_overrides=dict(job.variant.estimator), gains=dict(job.variant.gains))
    result = run_mission(mission, options)
    metrics = mission_metrics(result.log, result.planned_xy, len(mission.waypoints),
                              result.waypoints_reached, result.mission_complete, result.duration_s)
    return {"mission": mission.name, "condition": job.condition.name, "variant": job.variant.name,
            "seed": job.seed, **{k: v for k, v in metrics.items() if isinstance(v, (int, float, bool))}}


def run_all(jobs: list[Job], workers: int | None = None) -> list[dict]:
    """Every job, in worker processes; rows come back in the order of ``jobs``."""
    workers = workers or os.cpu_count() or 1
    if workers == 1 or len(jobs) == 1:
        return [run_job(j) for j in jobs]
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
        return list(pool.map(run_job, jobs))


def summarize(rows: list[dict], metrics: tuple[str, ...] = TABLE_METRICS) -> list[dict]:
    """Mean over seeds for each (mission, condition, variant); booleans become fractions."""
    groups: dict[tuple[str, str, str], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["mission"], row["condition"], row["variant"]), []).append(row)
    out = []
    for (mission, condition, variant), members in groups.items():
        line: dict[str, Any] = {"mission": mission, "condition": condition, "variant": variant,
                                "runs": len(members)}
        for m in metrics:
            values = [float(r[m]) for r in members if m in r and r[m] is not None]
            finite = [v for v in values if math.isfinite(v)]
            line[m] = float(np.mean(finite)) if finite else float("nan")
        out.append(line)
    return out


def markdown_table(summary: list[dict], metrics: tuple[str, ...] = TABLE_METRICS) -> str:
    """The summary as a markdown table (blank where a metric is missing)."""
    head = ["mission", "condition", "variant", "runs", *metrics]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for line in summary:
        cells = [str(line["mission"]), line["condition"], line["variant"], str(line["runs"])]
        for m in metrics:
            v = line.get(m, float("nan"))
            cells.append("" if not math.isfinite(v) else f"{v:.3g}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
