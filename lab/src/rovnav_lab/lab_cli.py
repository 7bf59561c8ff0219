"""``rovnav lab ...``: navigation experiments on the simulator (lockstep, headless).

    rovnav lab montecarlo examples/missions/lawnmower.toml --seeds 5 \
        --conditions calm,current --variants thesis --out out/mc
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
    return p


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
    except (RovnavError, OSError) as err:
        print(f"rovnav lab: {err}", file=sys.stderr)
        return 2
    return 2


if __name__ == "__main__":
    sys.exit(main())
