"""``rovnav replay-can FILE.asc|.log|.blf --report DIR``: a recorded CAN log through the
gateway's and the estimator's cores, offline, with the report of a mission run.

The log is read by python-can's own ``can.LogReader`` (any format it knows: Vector ASC and BLF,
candump ``.log``, CSV, TRC, MF4...), as ``can_logger`` writes it from a real adapter or from
the simulator's SLCAN port. Each frame goes to :class:`NavModuleDecoder` (the gateway's core)
at its logged time; each completed triplet to :class:`EstimatorFeed` (the estimator's), which
first calibrates on ``--calibrate-s`` seconds at the start of the log (the vehicle at rest at
the surface, as an operator would; 0 skips it). The report folder gets ``metrics.json`` and,
unless ``--no-plots``, ``track.png``, ``attitude.png`` and ``depth.png``.

A CAN log carries no thruster commands (they go over RS-232), so the position is dead
reckoning at zero thrust: the track shows what the estimator alone makes of the log.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import can
import numpy as np

from rovnav import config
from rovnav.config import parse_set_args
from rovnav.errors import ConfigError, RequestError, RovnavError
from rovnav.messages import NavModuleSample
from rovnav_estimator.core import Estimator
from rovnav_estimator.feed import EstimatorFeed
from rovnav_estimator.params import EstimatorParams
from rovnav_gateway.navmodule_core import NavModuleDecoder

LOG_PERIOD_S = 0.1
COLUMNS = ("t_s", "est_x_m", "est_y_m", "est_z_m", "est_roll_rad", "est_pitch_rad",
           "est_yaw_rad", "raw_roll_rad", "raw_pitch_rad", "raw_yaw_rad", "est_sigma_m",
           "heading_deg")


def replay_log(path: Path, calibrate_s: float = 2.0,
               estimator_overrides: dict | None = None) -> tuple[dict, dict]:
    """(log columns as arrays, metrics) of one CAN log; ConfigError for an unreadable file."""
    if not path.is_file():
        raise ConfigError(f"no CAN log at {path}")
    try:
        reader = can.LogReader(str(path))
    except (ValueError, OSError) as err:
        raise ConfigError(f"cannot read {path} as a CAN log: {err}") from err
    decoder = NavModuleDecoder()
    estimator = Estimator(EstimatorParams())
    if estimator_overrides:
        estimator.set_params(estimator_overrides)
    feed = EstimatorFeed(estimator)
    rows: list[tuple] = []
    frames = skipped = samples = states = 0
    t0: float | None = None
    t = 0.0
    next_log = 0.0
    calibration: dict = {"requested_s": calibrate_s}
    try:
        for msg in reader:
            if msg.is_error_frame or msg.is_remote_frame or msg.is_extended_id:
                skipped += 1
                continue
            t0 = msg.timestamp if t0 is None else t0
            t = msg.timestamp - t0
            frames += 1
            if calibrate_s > 0 and frames == 1:
                feed.begin_calibration({"duration_s": calibrate_s}, t)
            if feed.calibration_due(t):
                try:
                    calibration.update(feed.finish_calibration())
                except RequestError as err:
                    calibration["refused"] = str(err)
            out = decoder.feed(msg.arbitration_id, bytes(msg.data), t)
            if not isinstance(out, NavModuleSample):
                continue
            samples += 1
            state = feed.on_navmodule(out, t)
            if state is None:
                continue
            states += 1
            if t >= next_log:
                rows.append((t, state.x_m, state.y_m, state.z_m, state.roll_rad,
                             state.pitch_rad, state.yaw_rad, state.roll_unfiltered_rad,
                             state.pitch_unfiltered_rad, state.yaw_unfiltered_rad,
                             state.position_sigma_m, out.heading_deg))
                next_log = t + LOG_PERIOD_S
    finally:
        stop = getattr(reader, "stop", None)
        if callable(stop):
            stop()
    cols: list = list(zip(*rows)) if rows else [[] for _ in COLUMNS]
    log = {name: np.asarray(col, dtype=float) for name, col in zip(COLUMNS, cols)}
    metrics = _metrics(log, path, frames, skipped, samples, states, t, calibration,
                       decoder.counters(), dict(estimator.dropped))
    return log, metrics


def _stats(values: np.ndarray, scale: float = 1.0) -> dict:
    if values.size == 0:
        return {}
    v = values * scale
    return {"min": float(v.min()), "max": float(v.max()), "mean": float(v.mean()),
            "std": float(v.std())}


def _metrics(log, path, frames, skipped, samples, states, duration_s, calibration, gateway,
             dropped) -> dict:
    deg = 180.0 / math.pi
    return {"log": str(path), "duration_s": float(duration_s), "can_frames": frames,
            "can_frames_skipped": skipped, "navmodule_samples": samples,
            "estimator_states": states,
            "sample_rate_hz": samples / duration_s if duration_s > 0 else 0.0,
            "calibration": calibration, "roll_deg": _stats(log["est_roll_rad"], deg),
            "pitch_deg": _stats(log["est_pitch_rad"], deg),
            "yaw_deg": _stats(log["est_yaw_rad"], deg), "depth_m": _stats(log["est_z_m"]),
            "position_sigma_m_final": float(log["est_sigma_m"][-1]) if log["t_s"].size else 0.0,
            "counters": {"gateway": gateway, "estimator_dropped": dropped}}


def write_report(path: Path, out_dir: Path, calibrate_s: float = 2.0,
                 estimator_overrides: dict | None = None, plots: bool = True) -> dict:
    log, metrics = replay_log(path, calibrate_s, estimator_overrides)
    out_dir.mkdir(parents=True, exist_ok=True)
    if plots and log["t_s"].size:
        from rovnav_lab.replay_can_plots import write_all  # matplotlib: only when plotting

        metrics["plots"] = write_all(log, out_dir, path.name)
    (out_dir / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    return metrics


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rovnav replay-can", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", type=Path, help="CAN log (.asc, .log, .blf, ... as python-can reads)")
    p.add_argument("--report", type=Path, required=True, help="folder for metrics.json and plots")
    p.add_argument("--calibrate-s", type=float, default=2.0, metavar="S",
                   help="calibrate on the first S seconds (at rest, at the surface); 0: none")
    p.add_argument("--estimator", "--set", action="append", default=[], metavar="KEY=VALUE",
                   dest="estimator", help="estimator parameter, e.g. attitude=eskf (repeatable)")
    p.add_argument("--no-plots", action="store_true")
    return p


def main(argv: list[str] | None = None) -> int:
    """Exit 0 report written, 1 the log held no navigation-module samples, 2 bad usage or an
    unreadable file."""
    args = build_parser().parse_args(argv)
    try:
        if not (args.calibrate_s == 0 or 0.05 <= args.calibrate_s <= 60):
            raise ConfigError(f"--calibrate-s must be 0 or in [0.05, 60] s, got {args.calibrate_s}")
        sets = parse_set_args(args.estimator)
        checked = config.load(EstimatorParams, overrides=sets)
        overrides = {key: getattr(checked, key) for key in sets}
        metrics = write_report(args.file, args.report, args.calibrate_s, overrides,
                               plots=not args.no_plots)
    except (RovnavError, OSError) as err:
        print(f"rovnav replay-can: {err}", file=sys.stderr)
        return 2
    for key in ("duration_s", "can_frames", "navmodule_samples", "estimator_states",
                "sample_rate_hz"):
        value = metrics[key]
        print(f"{key:28s} {value:.3f}" if isinstance(value, float) else f"{key:28s} {value}")
    for key in ("roll_deg", "pitch_deg", "depth_m"):
        if metrics[key]:
            print(f"{key:28s} mean {metrics[key]['mean']:.2f} std {metrics[key]['std']:.2f}")
    if "refused" in metrics["calibration"]:
        print(f"calibration refused: {metrics['calibration']['refused']}", file=sys.stderr)
    print(f"report written to {args.report}")
    return 0 if metrics["navmodule_samples"] else 1


if __name__ == "__main__":
    sys.exit(main())
