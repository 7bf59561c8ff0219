"""``make bench-nav``: the navigation benchmarks, one table per function, printed in one run.

Each table function returns rows (dicts) and has a matching ``print_*`` that formats them, so a
new table (say, a Monte-Carlo one) is one more pair of functions and one line in :data:`TABLES`.

- :func:`broad_table`: BROAD (real IMU data with optical truth), mean total RMSE per trial for
  the thesis filter, the ESKF and VQF (the reference), BROAD's own metric.
"""

from __future__ import annotations

import argparse
import glob
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from rovnav_lab import broad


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


TABLES: dict[str, Callable[[argparse.Namespace], None]] = {"broad": _broad}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rovnav_lab.bench_nav", description=__doc__)
    parser.add_argument("--table", action="append", choices=sorted(TABLES),
                        help="run only these tables (default: all)")
    parser.add_argument("--broad", nargs="*", default=None, metavar="TRIAL",
                        help=f"BROAD trial files (default: all in {broad.DEFAULT_DATA})")
    args = parser.parse_args(argv)
    for name in args.table or list(TABLES):
        TABLES[name](args)
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
