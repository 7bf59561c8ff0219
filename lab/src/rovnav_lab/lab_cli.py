"""``rovnav lab ...``: navigation experiments on the simulator (lockstep, headless).

    rovnav lab montecarlo examples/missions/lawnmower.toml --seeds 5 \
        --conditions calm,current --variants thesis --out out/mc
    rovnav lab chapter7 --out out/chapter7          # the thesis's tank experiments, a report
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from rovnav.errors import RovnavError
from rovnav_lab import montecarlo as mc


def _names(text: str) -> list[str]:
    return [n.strip() for n in text.split(",") if n.strip()]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rovnav lab", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    m = sub.add_parser("montecarlo", help="seeds x missions x conditions x variants, in parallel")
    m.add_argument("missions", nargs="+", type=Path, help="mission files")
    m.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 (default 5)")
    m.add_argument("--conditions", type=_names, default=["calm"],
                   help=f"comma-separated; built in: {', '.join(mc.BUILTIN_CONDITIONS)}")
    m.add_argument("--variants", type=_names, default=["thesis"],
                   help=f"comma-separated; built in: {', '.join(mc.BUILTIN_VARIANTS)}")
    m.add_argument("--plan", type=Path, help="TOML file with more [conditions.*] and [variants.*]")
    m.add_argument("--jobs", type=int, default=None, help="worker processes (default: one per core)")
    m.add_argument("--max-duration", type=float, default=None, metavar="S",
                   help="give up a run after S simulated seconds of AUTO")
    m.add_argument("--out", type=Path, required=True, help="folder for rows.json, summary.json, table.md")
    c = sub.add_parser("chapter7", help="the thesis's chapter-7 experiments: markdown report + plots")
    c.add_argument("--out", type=Path, required=True, help="folder for report.md, figures.json, PNGs")
    c.add_argument("--seed", type=int, default=0)
    c.add_argument("--stationary-s", type=float, default=600.0, metavar="S",
                   help="length of the stationary test (thesis: 10 minutes)")
    c.add_argument("--depth-hold-s", type=float, default=20.0, metavar="S")
    c.add_argument("--heading-s", type=float, default=60.0, metavar="S")
    c.add_argument("--square-mission", type=Path, default=None,
                   help="mission file of the search pattern (default examples/missions/thesis-square.toml)")
    c.add_argument("--no-camera", action="store_true",
                   help="skip filming the square with the simulated overhead camera")
    return p


def chapter7_main(args: argparse.Namespace) -> int:
    from rovnav_lab import chapter7_report as report

    for name in ("stationary_s", "depth_hold_s", "heading_s"):
        if getattr(args, name) <= 1.0:
            print(f"rovnav lab: --{name.replace('_', '-')} must be more than 1 s", file=sys.stderr)
            return 2
    plan = report.Plan(seed=args.seed, stationary_s=args.stationary_s, depth_hold_s=args.depth_hold_s,
                       heading_s=args.heading_s, track_camera=not args.no_camera,
                       square_mission=args.square_mission or report.c7.SQUARE_MISSION)
    started = time.monotonic()
    text = report.write_report(report.run_all(plan), plan, args.out)
    sys.stdout.write(text)
    print(f"chapter 7 in {time.monotonic() - started:.0f} s; written to {args.out}")
    return 0


def montecarlo_main(args: argparse.Namespace) -> int:
    conditions, variants = dict(mc.BUILTIN_CONDITIONS), dict(mc.BUILTIN_VARIANTS)
    if args.plan:
        extra_c, extra_v = mc.load_plan(args.plan)
        conditions.update(extra_c)
        variants.update(extra_v)
    for kind, wanted, known in (("condition", args.conditions, conditions),
                                ("variant", args.variants, variants)):
        missing = [n for n in wanted if n not in known]
        if missing:
            print(f"rovnav lab: unknown {kind}(s) {', '.join(missing)}; known: {', '.join(known)}",
                  file=sys.stderr)
            return 2
    if args.seeds < 1:
        print("rovnav lab: --seeds must be at least 1", file=sys.stderr)
        return 2
    jobs = [mc.Job(str(f), conditions[c], variants[v], seed, args.max_duration)
            for f in args.missions for c in args.conditions for v in args.variants
            for seed in range(args.seeds)]
    started = time.monotonic()
    rows = mc.run_all(jobs, args.jobs)
    summary = mc.summarize(rows)
    table = mc.markdown_table(summary)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "rows.json").write_text(json.dumps(rows, indent=1) + "\n")
    (args.out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    (args.out / "table.md").write_text(table)
    sys.stdout.write(table)
    print(f"{len(rows)} runs in {time.monotonic() - started:.0f} s; written to {args.out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.command == "montecarlo":
            return montecarlo_main(args)
        if args.command == "chapter7":
            return chapter7_main(args)
    except (RovnavError, OSError) as err:
        print(f"rovnav lab: {err}", file=sys.stderr)
        return 2
    return 2


if __name__ == "__main__":
    sys.exit(main())
