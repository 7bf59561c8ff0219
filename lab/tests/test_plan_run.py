"""A QGroundControl .plan flies in a lockstep run like a TOML mission."""

import json
from pathlib import Path

from rovnav_lab.mission import main

MISSIONS = Path(__file__).resolve().parents[2] / "examples" / "missions"


def test_qgc_plan_flies_to_the_end(tmp_path):
    out = tmp_path / "report"
    assert main(["run", str(MISSIONS / "lake-square.plan"), "--report", str(out), "--no-plots"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["mission"] == "lake-square"
    assert metrics["mission_complete"] is True
    assert metrics["waypoints_reached"] == metrics["waypoints_total"] == 4
    assert metrics["depth_rms_error_m"] < 0.15
