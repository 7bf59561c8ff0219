"""``rovnav tracker ...``: the overhead-camera tracker offline.

    rovnav tracker calibrate cal.toml                       check a calibration, print its error
    rovnav tracker track VIDEO --calibration cal.toml --out track.csv
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from rovnav.config import load, parse_set_args
from rovnav.errors import RovnavError

from rovnav_tracker.calibration import load_calibration
from rovnav_tracker.offline import track_video
from rovnav_tracker.tracking import DetectorConfig


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rovnav tracker", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("calibrate", help="check a calibration file and print its reprojection error")
    c.add_argument("calibration", type=Path)
    t = sub.add_parser("track", help="track a recorded overhead video to CSV")
    t.add_argument("video", type=Path)
    t.add_argument("--calibration", type=Path, required=True)
    t.add_argument("--out", type=Path, required=True, help="CSV file to write")
    t.add_argument("--fps", type=float, help="frame rate for t (default: the file's)")
    t.add_argument("--v-min", type=int, dest="v_min", help="V-channel threshold (default 160)")
    t.add_argument("--set", action="append", metavar="KEY=VALUE", help="a detector setting")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        cal = load_calibration(args.calibration)
        if args.command == "calibrate":
            print(json.dumps(cal.summary(), indent=1))
            print(f"{args.calibration}: {len(cal.pairs)} points, reprojection error "
                  f"{cal.rms_error_m * 100:.2f} cm RMS ({cal.rms_error_px:.2f} px)")
            return 0
        values: dict = dict(parse_set_args(args.set))
        if args.v_min is not None:
            values["v_min"] = args.v_min
        detector = load(DetectorConfig, overrides=values)
        detector.check()
        result = track_video(args.video, cal, args.out, detector, args.fps)
    except (RovnavError, OSError, ValueError) as err:
        print(f"rovnav tracker: {err}", file=sys.stderr)
        return 2
    print(f"{args.video}: {result.frames} frames, {result.positions} positions, "
          f"{result.lost} lost, {result.reacquisitions} re-acquisitions -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
