"""The README's commands, run as a user types them, so the README cannot rot."""

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
ROVNAV = str(Path(sys.executable).with_name("rovnav"))


def run(*args, timeout=120):
    return subprocess.run([ROVNAV, *args], cwd=REPO, capture_output=True, text=True, timeout=timeout)


def test_mission_run_writes_metrics_and_plots(tmp_path):
    out = tmp_path / "square"
    r = run("mission", "run", "examples/missions/thesis-square.toml", "--report", str(out), "--seed", "1")
    assert r.returncode == 0, r.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["mission_complete"] is True
    assert {p.name for p in out.glob("*.png")} == {"track.png", "attitude.png", "depth.png", "thrusters.png"}


def test_up_check_lists_every_service_of_the_readme():
    r = run("up", "--check")
    assert r.returncode == 0, r.stderr
    for module in ("rovnav_sim", "rovnav_gateway", "rovnav_estimator", "rovnav_pilot",
                   "rovnav_video", "rovnav_console"):
        assert f"-m {module}" in r.stdout
    assert "tcp/127.0.0.1:7447" in r.stdout


def test_checked_in_compose_files_match_the_launcher():
    assert run("compose", "--check", "docker-compose.yml").returncode == 0
    assert run("compose", "--hardware", "--check", "docker-compose.hardware.yml").returncode == 0


def test_help_lists_the_commands():
    r = run("--help")
    assert r.returncode == 0
    for word in ("up", "run", "record", "replay", "replay-can", "mission", "navmodule", "thrusters",
                 "compose"):
        assert word in r.stdout
