"""Headless lockstep mission runs: the thesis square and every shipped pattern complete."""

import json
from pathlib import Path

import pytest

from rovnav_lab.lockstep import RunOptions, run_mission
from rovnav_lab.metrics import distance_to_polyline, mission_metrics
from rovnav_lab.mission import main
from rovnav_pilot.mission import load_mission_file

REPO = Path(__file__).resolve().parents[2]
MISSIONS = REPO / "examples" / "missions"
REQUIRED = ("waypoints_total", "waypoints_reached", "mission_complete", "duration_s",
            "roll_rms_error_deg", "pitch_rms_error_deg", "yaw_rms_error_deg", "depth_rms_error_m",
            "final_position_error_m", "max_position_error_m", "cross_track_rms_m")


def test_thesis_square_completes_with_report(tmp_path, capsys):
    out = tmp_path / "report"
    rc = main(["run", str(MISSIONS / "thesis-square.toml"), "--report", str(out), "--seed", "1"])
    assert rc == 0
    metrics = json.loads((out / "metrics.json").read_text())
    for key in REQUIRED:
        assert key in metrics
    assert metrics["mission_complete"] is True
    assert metrics["waypoints_reached"] == metrics["waypoints_total"] == 4
    # attitude and depth are observable: they must be good; position is dead reckoning
    assert metrics["roll_rms_error_deg"] < 3 and metrics["pitch_rms_error_deg"] < 3
    assert metrics["yaw_rms_error_deg"] < 5
    assert metrics["depth_rms_error_m"] < 0.15
    assert metrics["cross_track_rms_m"] < 1.5
    for png in ("track.png", "attitude.png", "depth.png", "thrusters.png"):
        data = (out / png).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert "mission_complete" in capsys.readouterr().out


def test_runs_are_deterministic_per_seed():
    mission = load_mission_file(MISSIONS / "thesis-square.toml")
    a = run_mission(mission, RunOptions(seed=3))
    b = run_mission(mission, RunOptions(seed=3))
    c = run_mission(mission, RunOptions(seed=4))
    assert (a.log["true_x_m"] == b.log["true_x_m"]).all()
    assert (a.log["est_yaw_rad"] == b.log["est_yaw_rad"]).all()
    assert (a.log["true_x_m"].shape != c.log["true_x_m"].shape
            or (a.log["true_x_m"] != c.log["true_x_m"]).any())
    # the ICB exchange is the gateway's, over the simulated line: one command in flight, each
    # answered, so no timeouts, nothing overrun, and the vehicle acts on fresh demands
    icb = a.counters["icb"]
    assert icb["timeouts"] == 0 and icb["bytes_overrun"] == 0 and icb["unexpected_replies"] == 0
    assert icb["exchanges"] >= 40 * a.duration_s  # the line's 64/s at the runner's 5 ms ticks
    assert icb["command_age_s"] < 0.1


def test_position_uncertainty_grows_while_dead_reckoning():
    mission = load_mission_file(MISSIONS / "thesis-square.toml")
    r = run_mission(mission, RunOptions(seed=2))
    sigma = r.log["est_sigma_m"]
    assert sigma[-1] > sigma[0] + 0.5
    # the honest claim: the true error stays inside a few sigma
    err = ((r.log["est_x_m"] - r.log["true_x_m"]) ** 2 + (r.log["est_y_m"] - r.log["true_y_m"]) ** 2) ** 0.5
    assert (err <= 3 * sigma + 0.3).mean() > 0.95


def test_a_current_pushes_the_true_track_off_the_plan():
    mission = load_mission_file(MISSIONS / "thesis-square.toml")
    calm = run_mission(mission, RunOptions(seed=1))
    pushed = run_mission(mission, RunOptions(seed=1, sim_overrides={"current_east_m_s": 0.1}))
    m_calm = mission_metrics(calm.log, calm.planned_xy, 4, calm.waypoints_reached, calm.mission_complete,
                             calm.duration_s)
    m_push = mission_metrics(pushed.log, pushed.planned_xy, 4, pushed.waypoints_reached,
                             pushed.mission_complete, pushed.duration_s)
    assert m_push["final_position_error_m"] > m_calm["final_position_error_m"]


def test_distance_to_polyline():
    path = [[0, 0], [0, 2], [2, 2]]
    d = distance_to_polyline([[1, 0], [0, 1], [3, 2], [1, 3]], path)
    assert list(d) == pytest.approx([1.0, 0.0, 1.0, 1.0])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["square", "line", "lawnmower", "expanding-square"])
def test_every_pattern_mission_completes(name, tmp_path):
    mission = load_mission_file(MISSIONS / f"{name}.toml")
    r = run_mission(mission, RunOptions(seed=0))
    assert r.mission_complete, f"{name}: reached {r.waypoints_reached}/{len(mission.waypoints)}"


def test_lockstep_runs_the_pilots_own_cadence():
    """The pilot steps at its service's rate (PilotTicker), its first AUTO step within a period
    of the switch; another rate is another run."""
    mission = load_mission_file(MISSIONS / "thesis-square.toml")
    r = run_mission(mission, RunOptions(seed=0))
    flown_s = r.auto_t_s + r.duration_s
    assert r.counters["pilot_steps"] / flown_s == pytest.approx(20.0, rel=0.01)
    assert r.counters["pilot_steps_skipped"] == 0
    assert 0.0 <= r.first_auto_step_t_s - r.auto_t_s < 0.05
    slow = run_mission(mission, RunOptions(seed=0, pilot_rate_hz=5.0))
    assert slow.counters["pilot_steps"] / (slow.auto_t_s + slow.duration_s) == pytest.approx(5.0, rel=0.02)
    assert (slow.log["true_x_m"].shape != r.log["true_x_m"].shape
            or (slow.log["true_x_m"] != r.log["true_x_m"]).any())


def test_estimator_settings_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "eskf"
    rc = main(["run", str(MISSIONS / "line.toml"), "--report", str(out), "--seed", "0",
               "--no-plots", "--estimator", "attitude=eskf"])
    assert rc == 0
    metrics = json.loads((out / "metrics.json").read_text())
    # measured 0.28 deg with the ESKF (thesis filter: 1.5 deg) on this seed
    assert metrics["yaw_rms_error_deg"] < 0.7
    assert main(["run", str(MISSIONS / "line.toml"), "--report", str(out),
                 "--estimator", "attitude=kalman"]) == 2
    assert "attitude" in capsys.readouterr().err
