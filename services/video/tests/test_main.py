"""The service as a program: flags, liveliness token, frames, clean shutdown on SIGINT."""

from __future__ import annotations

import os
import signal
import subprocess
import threading

from rovnav.keys import VehicleKeys
from rovnav.messages import VideoFrame, decode
from rovnav_video.main import main

KEYS = VehicleKeys()


def test_bad_flag_value_exits_2(zenoh_router):
    assert main(["--connect", zenoh_router, "--quality", "0", "--source", "x.avi"]) == 2
    assert main(["--connect", zenoh_router, "--set", "colour=red"]) == 2


def test_runs_publishes_and_stops_on_sigint(zenoh_router, session_factory, video_file, python_exe):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [python_exe, "-m", "rovnav_video", "--connect", zenoh_router, "--source", video_file,
         "--rate-hz", "10", "--log-level", "WARNING"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        viewer = session_factory()
        alive = threading.Event()
        token_sub = viewer.liveliness().declare_subscriber(KEYS.alive("video"),
                                                           lambda s: alive.set(), history=True)
        got: list[VideoFrame] = []
        first = threading.Event()

        def on_frame(sample):
            got.append(decode(VideoFrame, sample.payload.to_bytes()))
            first.set()

        frames_sub = viewer.declare_subscriber(KEYS.video_jpeg("front"), on_frame)
        assert alive.wait(10.0), "no liveliness token"
        assert first.wait(10.0), "no frame"
        assert got[0].width == 160
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=10.0) == 0, proc.stderr.read().decode()
        frames_sub.undeclare()
        token_sub.undeclare()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
