"""``make bench-nav``: the navigation benchmarks, one table per function, printed in one run.

Each table function returns rows (dicts) and has a matching ``print_*`` that formats them, so a
new table is one more pair of functions and one line in :data:`TABLES`.

- :func:`broad_table`: BROAD (real IMU data with optical truth), mean total RMSE per trial for
  the thesis filter, the ESKF and VQF (the reference), BROAD's own metric.
- :mod:`rovnav_lab.navcompare`: the Monte-Carlo table, thesis vs new estimator and guidance, each
  flying its own lockstep runs per condition and seed, and the verdict line that decides the
  defaults ("new better on every row").

Default Monte-Carlo: 5 seeds x up to 1200 s x 4 fixed-water conditions x 2 variants = 40 runs,
plus 20 sites x 2 variants for current-from-prior; with BROAD, about 20 min on a 2-core machine.
"""

from __future__ import annotations

import argparse
import glob
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from rovnav_lab import broad, navcompare


def broad_table(paths: list[str], engines: tuple[str, ...] = broad.ENGINES) -> list[dict]:
    """One row per trial: ``{"trial", <engine>: total RMSE deg, <engine>_us: us per sample}``."""
    rows = []
    for path in paths:
        data = broad.load_trial(path)
        row: dict = {"trial": Path(path).stem}
        for engine in engines:
            stats: dict = {}
            q = broad.engine_quat(data, engine, stats)
            row[f"{engine}_us"] = stats["update_us"]
            row[engine] = broad.score(data, q)["total_rmse_deg"]
        rows.append(row)
    return rows


def print_broad_table(rows: list[dict], engines: tuple[str, ...] = broad.ENGINES) -> None:
    print("BROAD: total RMSE (deg) over the movement phases, BROAD's metric")
    print(f"{'trial':<48}" + "".join(f"{e:>10}" for e in engines))
    for r in rows:
        print(f"{r['trial']:<48}" + "".join(f"{r[e]:10.2f}" for e in engines))
    if rows:
        print(f"{'mean':<48}" + "".join(f"{np.mean([r[e] for r in rows]):10.2f}" for e in engines))
        print(f"{'CPU us per sample (median of trials)':<48}"
              + "".join(f"{np.median([r[e + '_us'] for r in rows]):10.1f}" for e in engines))
    print("(vqf: the reference, offline, C++; thesis and eskf: Estimator.update in Python, "
          "the whole update including its EstimatorState; the ESKF runs with the BROAD "
          "tuning of rovnav_lab.broad.BROAD_ESKF)")


def _broad(args: argparse.Namespace) -> None:
    paths = args.broad or sorted(glob.glob(f"{broad.DEFAULT_DATA}/*.hdf5"))
    if not paths:
        print(f"BROAD: no trials in {broad.DEFAULT_DATA}, table skipped")
        return
    print_broad_table(broad_table(paths))


def _montecarlo(args: argparse.Namespace) -> None:
    seeds, sites = list(range(args.seeds)), list(range(args.sites))
    started = time.monotonic()
    summary = navcompare.run(args.mission, seeds, args.duration, args.jobs, args.conditions,
                             args.new_guidance, sites)
    runs = sum(len(sites if navcompare.per_site(c) else seeds) for c in args.conditions) * 2
    print(f"Monte-Carlo: thesis vs new ({runs} lockstep runs in "
          f"{time.monotonic() - started:.0f} s)")
    print(navcompare.table(summary))
    with_sites = any(navcompare.per_site(c) for c in args.conditions)
    print(navcompare.legend(args.new_guidance, seeds, args.duration, args.mission,
                            sites if with_sites else ()))
    print(navcompare.verdict_line(summary))


TABLES: dict[str, Callable[[argparse.Namespace], None]] = {"broad": _broad,
                                                           "montecarlo": _montecarlo}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rovnav_lab.bench_nav", description=__doc__)
    parser.add_argument("--table", action="append", choices=sorted(TABLES),
                        help="run only these tables (default: all)")
    parser.add_argument("--broad", nargs="*", default=None, metavar="TRIAL",
                        help=f"BROAD trial files (default: all in {broad.DEFAULT_DATA})")
    mc = parser.add_argument_group("Monte-Carlo table")
    mc.add_argument("--mission", default=navcompare.DEFAULT_MISSION)
    mc.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 (default 5)")
    mc.add_argument("--sites", type=int, default=navcompare.SITES,
                    help="current-from-prior: sites 0..N-1, each its current drawn from the "
                         f"navigation filter's default prior (default {navcompare.SITES})")
    mc.add_argument("--duration", type=float, default=1200.0, metavar="S",
                    help="at most this many simulated seconds of AUTO per run (default 1200: "
                         "the line laws take about 750 s on the 40 x 30 m lawnmower); a run "
                         "ends when its mission completes")
    mc.add_argument("--jobs", type=int, default=None,
                    help="worker processes (default: one per core)")
    mc.add_argument("--conditions", nargs="+", default=list(navcompare.CONDITIONS),
                    choices=list(navcompare.CONDITIONS))
    mc.add_argument("--new-guidance", default="ilos", choices=navcompare.NEW_GUIDANCE,
                    help="the new variant's guidance law (default ilos)")
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.sites < 1 or args.duration <= 0 or (args.jobs is not None and args.jobs < 1):
        parser.error("--seeds, --sites and --jobs must be at least 1, --duration more than 0")
    for name in args.table or list(TABLES):
        TABLES[name](args)
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
