"""CAN logs as input, with python-can's own tools: ``can_logger`` captures the simulator's bus
(SLCAN over TCP), ``rovnav replay-can`` reports on the log offline, and ``can_player`` plays it
back into a simulator whose navigation module is muted, so the log drives the gateway."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import can
import pytest

from rovnav.messages import NavModuleSample, decode
from rovnav.testing import free_ports, listening, wait_for
from rovnav_lab.procs import ServiceProcess

pytestmark = pytest.mark.slow
BIN = Path(sys.executable).parent
CAPTURE_S = 8.0


def start_sim(router: str, log_dir: Path, *extra: str) -> tuple[int, int, ServiceProcess]:
    """The simulator on free ports, logging to ``log_dir``/sim.log; (CAN port, ICB port, it)."""
    log_dir.mkdir(exist_ok=True)
    can_port, icb_port, camera_port, overhead_port = free_ports(4)
    sim = ServiceProcess("rovnav_sim", ["--connect", router, "--can-port", str(can_port),
                                        "--icb-port", str(icb_port), "--camera-port",
                                        str(camera_port), "--overhead-port", str(overhead_port),
                                        *extra], str(log_dir / "sim.log")).start()
    assert wait_for(lambda: listening(can_port), 30), (log_dir / "sim.log").read_text()
    return can_port, icb_port, sim


def slcan_args(port: int) -> list[str]:
    # python-can's slcan waits 2 s after opening for a USB adapter; a TCP device needs none
    return ["-i", "slcan", "-c", f"socket://127.0.0.1:{port}", "-b", "250000",
            "--bus-kwargs=sleep_after_open=0"]  # one value: what follows is not a bus kwarg


def capture(port: int, files: list[Path], seconds: float) -> None:
    """``can_logger`` (one per file, side by side on the multi-drop bus) for ``seconds`` from
    when every one of them has started writing (python-can takes a while to start on a busy
    machine)."""
    procs = [subprocess.Popen([str(BIN / "can_logger"), *slcan_args(port), "-f", str(f)],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
             for f in files]
    assert wait_for(lambda: all(f.exists() and f.stat().st_size > 0 for f in files), 60)
    time.sleep(seconds)
    for p in procs:
        p.send_signal(signal.SIGINT)  # can_logger closes its file on Ctrl-C
    for p in procs:
        out, _ = p.communicate(timeout=20)
        assert p.returncode in (0, -signal.SIGINT), out


def replay_can(log: Path, report: Path) -> dict:
    result = subprocess.run([str(BIN / "rovnav"), "replay-can", str(log), "--report", str(report)],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "report written" in result.stdout
    return json.loads((report / "metrics.json").read_text())


@pytest.mark.timeout(300)
def test_can_logger_capture_replays_offline_and_drives_a_muted_simulator(
        tmp_path, zenoh_router, session_factory):
    asc, blf = tmp_path / "dive.asc", tmp_path / "dive.blf"
    can_port, _, sim = start_sim(zenoh_router, tmp_path / "capture")
    try:
        time.sleep(1.0)
        capture(can_port, [asc, blf], CAPTURE_S)
    finally:
        sim.stop()

    metrics = replay_can(asc, tmp_path / "report")
    # every triplet of the log decoded: one per accelerometer frame that starts it (python-can
    # reads the log independently here); the simulator is at rest, level, at the surface
    starts = sum(1 for m in can.LogReader(str(asc)) if m.arbitration_id == 0x101)
    assert starts > 200  # a module running (100 Hz unloaded; the sim drops time when starved)
    assert starts - 2 <= metrics["navmodule_samples"] <= starts
    assert metrics["sample_rate_hz"] <= 110
    assert metrics["estimator_states"] == metrics["navmodule_samples"]
    assert "refused" not in metrics["calibration"] and metrics["calibration"]["samples"] > 50
    assert abs(metrics["roll_deg"]["mean"]) < 2 and abs(metrics["pitch_deg"]["mean"]) < 2
    assert abs(metrics["depth_m"]["mean"]) < 0.3
    assert metrics["counters"]["gateway"]["frames_corrupt"] == 0
    assert sorted(metrics["plots"]) == ["attitude.png", "depth.png", "track.png"]
    assert all((tmp_path / "report" / p).stat().st_size > 1000 for p in metrics["plots"])
    blf_metrics = replay_can(blf, tmp_path / "report-blf")
    assert blf_metrics["navmodule_samples"] > 200

    # Played back into a simulator with its module muted: the gateway decodes the log.
    muted_dir = tmp_path / "muted"
    can_port, icb_port, sim = start_sim(zenoh_router, muted_dir, "--set", "navmodule_muted=true")
    gateway = ServiceProcess("rovnav_gateway", [
        "--connect", zenoh_router, "--can-interface", "slcan", "--can-channel",
        f"socket://127.0.0.1:{can_port}", "--can-bitrate", "250000",
        "--can-option", "sleep_after_open=0", "--serial", f"socket://127.0.0.1:{icb_port}"],
        str(muted_dir / "gateway.log")).start()
    got: list[NavModuleSample] = []
    session = session_factory()
    session.declare_subscriber("rov/videoray/gateway/navmodule",
                               lambda s: got.append(decode(NavModuleSample, s.payload.to_bytes())))
    try:
        # the simulator logs each SLCAN client: the gateway is on the bus
        assert wait_for(lambda: "connected" in (muted_dir / "sim.log").read_text(), 30)
        time.sleep(2.0)
        assert got == []  # muted: the module sends nothing
        result = subprocess.run([str(BIN / "can_player"), *slcan_args(can_port), str(asc)],
                                capture_output=True, text=True, timeout=120)
        assert result.returncode == 0, result.stdout + result.stderr
        assert wait_for(lambda: len(got) >= 0.9 * metrics["navmodule_samples"], 20), len(got)
    finally:
        gateway.stop()
        sim.stop()
    assert len(got) <= metrics["navmodule_samples"]
    assert max(s.triplets_dropped for s in got) <= 0.02 * len(got)

