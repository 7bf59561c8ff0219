"""``rovnav mission run FILE --report DIR``: a headless lockstep run with metrics and plots."""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import fields, replace
from pathlib import Path

from rovnav import config
from rovnav.config import parse_set_args
from rovnav.errors import ConfigError, RovnavError
from rovnav.mission.document import load_mission_file, read_mission_file
from rovnav_lab.lockstep import RunOptions, run_mission
from rovnav_lab.metrics import mission_metrics
from rovnav_estimator.params import EstimatorParams
from rovnav_pilot.control import Gains
from rovnav_sim.config import SimConfig

AIDING_KEYS = ("dvl", "usbl")


def _pair(text: str) -> tuple[float, float]:
    north, _, east = text.partition(",")
    return float(north), float(east)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rovnav mission", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="fly a mission file in deterministic lockstep")
    run.add_argument("file", type=Path, help="mission file: TOML, JSON, QGC .plan or WPL 110 "
                     "(geodetic ones are placed around the file's home)")
    run.add_argument("--report", type=Path, required=True, help="folder for metrics.json and plots")
    run.add_argument("--seed", type=int, default=0)
    run.add_argument("--max-duration", type=float, default=None, metavar="S",
                     help="give up after S simulated seconds of AUTO")
    run.add_argument("--current", type=_pair, default=None, metavar="N,E",
                     help="water current north,east in m/s")
    run.add_argument("--tether-length", type=float, default=None, metavar="M",
                     help="tether paid out (m)")
    run.add_argument("--gain", action="append", default=[], metavar="KEY=VALUE",
                     help="pilot gain change, repeatable (e.g. --gain guidance=ilos)")
    run.add_argument("--estimator", "--set", action="append", default=[], metavar="KEY=VALUE",
                     dest="estimator",
                     help="estimator parameter for the run, e.g. attitude=eskf or position=model "
                          "(repeatable; lists comma-separated)")
    run.add_argument("--dvl", action="store_true", help="DVL bottom-track aiding")
    run.add_argument("--usbl", action="store_true", help="USBL fixes")
    run.add_argument("--no-plots", action="store_true")
    return p


def sim_table(file: Path) -> tuple[dict, dict]:
    """The mission file's optional ``[sim]`` table as (SimConfig overrides, aiding switches).

    ``[sim]`` holds SimConfig fields (``current_north_m_s``, ``tether_length_m``, ...) and the
    aiding sensors ``dvl``/``usbl`` (true/false); anything else is a ConfigError naming it.
    """
    table = read_mission_file(file).sim  # any format of the mission contract; .plan has none
    known = {f.name for f in fields(SimConfig)}
    unknown = sorted(set(table) - known - set(AIDING_KEYS))
    if unknown:
        raise ConfigError(f"mission file {file}: unknown [sim] key(s) {', '.join(unknown)}")
    aiding = {k: table[k] for k in AIDING_KEYS if k in table}
    for k, v in aiding.items():
        if not isinstance(v, bool):
            raise ConfigError(f"mission file {file}: [sim] {k} must be true or false, got {v!r}")
    return {k: v for k, v in table.items() if k in known}, aiding


def run_to_report(file: Path, out_dir: Path, options: RunOptions, plots: bool = True) -> dict:
    mission = load_mission_file(file)
    sim, aiding = sim_table(file)
    # the command line wins over the file
    options = replace(options, sim_overrides={**sim, **options.sim_overrides},
                      aiding={**aiding, **options.aiding})
    result = run_mission(mission, options)
    metrics = mission_metrics(result.log, result.planned_xy, len(mission.waypoints),
                              result.waypoints_reached, result.mission_complete, result.duration_s)
    metrics.update({"mission": mission.name, "seed": options.seed, "counters": result.counters})
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    if plots:
        from rovnav_lab import report  # matplotlib costs seconds to import: only when plotting

        radii = [w.radius_m for w in mission.waypoints]
        metrics["plots"] = report.write_all(result.log, result.planned_xy, radii, out_dir,
                                            f"{mission.name} (seed {options.seed})")
    return metrics


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    sim = {}
    if args.current is not None:
        sim["current_north_m_s"], sim["current_east_m_s"] = args.current
    if args.tether_length is not None:
        sim["tether_length_m"] = args.tether_length
    aiding = {k: True for k in AIDING_KEYS if getattr(args, k)}
    try:
        changed = parse_set_args(args.gain)
        checked = config.load(Gains, overrides=changed)  # strings to typed values, ranges checked
        gains = {key: getattr(checked, key) for key in changed}
        sets = parse_set_args(args.estimator)
        estimator_checked = config.load(EstimatorParams, overrides=sets)
        estimator = {key: getattr(estimator_checked, key) for key in sets}
        options = RunOptions(seed=args.seed, max_duration_s=args.max_duration, sim_overrides=sim,
                             gains=gains, aiding=aiding, estimator_overrides=estimator)
        metrics = run_to_report(args.file, args.report, options, plots=not args.no_plots)
    except (RovnavError, OSError) as err:
        print(f"rovnav mission: {err}", file=sys.stderr)
        return 2
    shown = {k: v for k, v in metrics.items() if k not in ("counters", "plots")}
    for key, value in shown.items():
        print(f"{key:28s} {value:.3f}" if isinstance(value, float) else f"{key:28s} {value}")
    print(f"report written to {args.report}")
    return 0 if metrics["mission_complete"] else 1


if __name__ == "__main__":
    sys.exit(main())
