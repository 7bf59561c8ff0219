"""``rovnav replay-can`` on logs written with python-can's own writers (no processes)."""

from __future__ import annotations

import json

import can
import pytest

from rovnav_lab.replay_can import main, replay_log
from rovnav_sim.config import SimConfig
from rovnav_sim.world import World


def write_log(path, seconds: float, extra: list[can.Message] = ()) -> int:
    """The simulated module's frames for ``seconds`` at rest into ``path`` (format by its
    extension); returns how many frames."""
    world = World(SimConfig(seed=3), seed=3)
    n = 0
    with can.Logger(str(path)) as writer:
        for m in extra:
            writer.on_message_received(m)
        while world.t < seconds:
            for t, frame_id, data in world.step(0.01):
                writer.on_message_received(can.Message(timestamp=1000.0 + t,
                                                       arbitration_id=frame_id, data=data,
                                                       is_extended_id=False))
                n += 1
    return n


@pytest.mark.parametrize("suffix", [".asc", ".blf", ".log"])
def test_a_log_of_the_module_at_rest_replays_with_a_calibration(tmp_path, suffix):
    path = tmp_path / f"dive{suffix}"
    other = can.Message(timestamp=1000.0, arbitration_id=0x1ABCDEF, data=b"\x01",
                        is_extended_id=True)
    frames = write_log(path, 5.0, [other])
    log, metrics = replay_log(path, calibrate_s=2.0)
    assert metrics["can_frames"] == frames and metrics["can_frames_skipped"] == 1
    assert metrics["navmodule_samples"] == pytest.approx(frames / 3, abs=2)  # triplets
    assert 95 <= metrics["sample_rate_hz"] <= 105  # the module's boot rate: 100 Hz
    assert "refused" not in metrics["calibration"] and metrics["calibration"]["samples"] > 150
    assert abs(metrics["roll_deg"]["mean"]) < 1.0 and abs(metrics["depth_m"]["mean"]) < 0.2
    assert log["t_s"].size > 40


def test_bad_logs_get_exit_codes(tmp_path, capsys):
    assert main([str(tmp_path / "missing.asc"), "--report", str(tmp_path / "r")]) == 2
    assert "no CAN log" in capsys.readouterr().err
    empty = tmp_path / "other.asc"
    with can.Logger(str(empty)) as writer:
        writer.on_message_received(can.Message(timestamp=1.0, arbitration_id=0x7FF, data=b"x",
                                               is_extended_id=False))
    assert main([str(empty), "--report", str(tmp_path / "r"), "--no-plots"]) == 1
    assert json.loads((tmp_path / "r" / "metrics.json").read_text())["navmodule_samples"] == 0
    assert main([str(empty), "--report", str(tmp_path / "r"), "--calibrate-s", "-1"]) == 2
