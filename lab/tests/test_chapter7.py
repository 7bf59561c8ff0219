"""`rovnav lab chapter7`: the thesis's tank experiments re-run in lockstep, short versions."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from rovnav_lab import chapter7 as c7
from rovnav_lab import lab_cli


def test_depth_held_reads_the_depth_like_the_thesis_sensor():
    o = c7.depth_steps(c7.SEED_ESTIMATOR, seed=1, hold_s=3.0)
    for depth in c7.DEPTHS_M:
        assert o.figures[f"{depth:.2f}_true"] == pytest.approx(depth, abs=1e-6)  # held there
        # thesis 7.2: readings within 0.02 m of the known depths
        assert abs(o.figures[f"{depth:.2f}"] - depth) < 0.03


def test_stationary_roll_pitch_stay_small_and_yaw_is_compass_bounded():
    o = c7.stationary(c7.SEED_ESTIMATOR, seed=1, duration_s=20.0)
    assert o.figures["roll_half_range_rad"] < 0.02 and o.figures["pitch_half_range_rad"] < 0.02
    assert 0.0 < o.figures["yaw_max_drift_rad"] < 0.15  # the thesis's 10-minute drift
    assert o.series["t_s"][-1] == pytest.approx(20.0, abs=0.2)


def test_heading_step_turns_to_ninety_degrees():
    o = c7.heading_step(c7.SEED_ESTIMATOR, seed=1, ki=0.0, duration_s=20.0)
    assert abs(o.figures["steady_error_deg"]) < 20.0
    assert o.series["yaw_deg"][0] == pytest.approx(0.0, abs=5.0)  # a real step from north


@pytest.mark.slow
def test_square_is_filmed_and_tracked_within_the_tracker_target():
    o = c7.square(c7.SEED_ESTIMATOR, seed=1)
    log, tracked = o.series["log"], o.series["tracked_xy"]
    assert o.figures["tracker_rms_m"] < 0.03
    assert len(tracked) > 20
    # the tracked track ends where the vehicle truly ended, not where it believed it was
    end_true = (log["true_x_m"][-1], log["true_y_m"][-1])
    assert math.dist(tracked[-1], end_true) < 0.1
    assert o.figures["tracked_final_error_m"] == pytest.approx(o.figures["final_error_m"], abs=0.1)


@pytest.mark.slow
def test_cli_writes_the_report(tmp_path, capsys):
    out = tmp_path / "c7"
    assert lab_cli.main(["chapter7", "--out", str(out), "--stationary-s", "5", "--depth-hold-s", "2",
                         "--heading-s", "5", "--no-camera"]) == 0
    text = (out / "report.md").read_text()
    assert "| experiment | thesis | rovnav, seed estimator | rovnav, default estimator |" in text
    assert "| depth held at 0.90 m | 0.92 m |" in text
    assert "constant error 32.4 deg" in text
    for png in ("stationary.png", "depth.png", "heading.png", "square.png"):
        assert (out / png).read_bytes()[:4] == b"\x89PNG"
    figures = json.loads((out / "figures.json").read_text())
    assert set(figures) == {"stationary", "depth", "heading_ki_0.00", "heading_ki_0.10",
                            "heading_ki_0.25", "square"}
    assert np.isfinite(figures["square"]["seed"]["final_error_m"])
    assert lab_cli.main(["chapter7", "--out", str(out), "--heading-s", "0.5"]) == 2
    assert "--heading-s must be more than 1 s" in capsys.readouterr().err
