"""The tracker service through a real Zenoh router: positions, annotated frames, the RPC, and
the program's own start-up refusal of a bad calibration."""

from __future__ import annotations

import math
import subprocess
import sys
import threading
import time

from rovnav import rpc
from rovnav.errors import LinkError
from rovnav.keys import VehicleKeys
from rovnav.messages import TrackerPosition, VideoFrame, decode
from rovnav.service import ServiceShell
from rovnav.session import SessionOptions
from rovnav_tracker.config import TrackerConfig
from rovnav_tracker.core import PositionTracker
from rovnav_tracker.service import TrackerService

KEYS = VehicleKeys()


class RenderedSource:
    """A camera showing the simulated tank with the vehicle on a square; fails once at start
    to exercise the retry."""

    def __init__(self, renderer, poses):
        self.renderer, self.poses, self.description = renderer, poses, "rendered tank"
        self.shown: list[dict] = []
        self.opens = 0

    def open(self):
        self.opens += 1
        if self.opens == 1:
            raise LinkError("no camera yet")

    def read(self):
        time.sleep(0.02)
        pose = self.poses[len(self.shown) % len(self.poses)]
        self.shown.append(pose)
        return self.renderer.render(pose)

    def close(self):
        pass


def wait_until(pred, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while not pred():
        if time.monotonic() > deadline:
            raise AssertionError("condition not met in time")
        time.sleep(0.02)


def test_positions_frames_and_calibration_rpc(session_factory, renderer, sim_calibration,
                                              square_path):
    poses = square_path(400, rate_hz=10.0)
    source = RenderedSource(renderer, poses)
    shell = ServiceShell("tracker", SessionOptions(), session=session_factory())
    cfg = TrackerConfig(calibration="sim-overhead", backoff_initial_s=0.05, frames_rate_hz=10.0)
    service = TrackerService(shell, cfg, PositionTracker(sim_calibration), source=source).start()
    client = session_factory()
    got: list[TrackerPosition] = []
    frames: list[VideoFrame] = []
    lock = threading.Lock()

    def on_pos(sample):
        with lock:
            got.append(decode(TrackerPosition, sample.payload.to_bytes()))

    subs = [client.declare_subscriber(KEYS.tracker_position, on_pos),
            client.declare_subscriber(KEYS.video_jpeg("overhead"),
                                      lambda s: frames.append(decode(VideoFrame, s.payload.to_bytes())))]
    try:
        wait_until(lambda: len(got) >= 30 and len(frames) >= 2)
        with lock:
            sample = list(got)
        assert [p.seq for p in sample] == sorted(p.seq for p in sample)
        assert all(p.valid and 0.0 < p.sigma_m < 0.05 for p in sample)
        # Each position is of a frame shown: the nearest pose shown is within 5 cm.
        errs = [min(math.hypot(p.x_m - q["x_m"], p.y_m - q["y_m"]) for q in source.shown)
                for p in sample]
        assert max(errs) < 0.05
        assert frames[0].width == 720 and frames[0].height == 576 and frames[0].jpeg[:2] == b"\xff\xd8"
        reply = rpc.call(client, KEYS.rpc("tracker", "calibration"))
        assert reply["ok"] and reply["points"] == 4 and len(reply["pairs"]) == 4
        assert reply["rms_error_m"] < 0.01 and reply["online"] is True
        assert source.opens == 2  # the first open failed and was retried
    finally:
        for s in subs:
            s.undeclare()
        service.stop()
        shell.close()


def test_program_refuses_a_bad_calibration(tmp_path):
    cal = tmp_path / "cal.toml"
    cal.write_text("[calibration]\n" + "".join(
        f"[[calibration.points]]\nu_px = {10 * i}\nv_px = {10 * i}\nx_m = {i}\ny_m = {i}\n"
        for i in range(4)))
    done = subprocess.run([sys.executable, "-m", "rovnav_tracker", "--calibration", str(cal),
                           "--connect", "tcp/127.0.0.1:9"], capture_output=True, text=True,
                          timeout=30)
    assert done.returncode == 2
    assert "collinear" in done.stderr
