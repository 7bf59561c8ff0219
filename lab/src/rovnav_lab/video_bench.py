"""End-to-end video frame rate through Zenoh: capture, encode, publish, receive.

``measure_fps(source, seconds)`` starts a private Zenoh router on a free loopback port, the
video service on it and a subscriber in a separate session, and counts the frames received
during ``seconds`` (after the first frame arrived). ``source="sim"`` serves the simulator's
rendered camera (:class:`rovnav_sim.camera.CameraServer`, turning slowly) on a free port.
Run ``python -m rovnav_lab.video_bench --source sim --seconds 5``.
"""

from __future__ import annotations

import argparse
import json
import math
import threading
import time
from typing import Any

from rovnav.messages import VideoFrame, decode
from rovnav.service import ServiceShell
from rovnav.session import SessionOptions, open_session
from rovnav.testing import free_port

from rovnav_sim.camera import CameraServer
from rovnav_video.config import VideoConfig
from rovnav_video.service import VideoService


def _sim_camera() -> Any:
    t0 = time.monotonic()

    def pose() -> dict:
        t = time.monotonic() - t0
        return {"x_m": 0.5 * t, "y_m": 0.0, "z_m": 1.5, "yaw_rad": 0.4 * math.sin(0.5 * t)}

    return CameraServer(pose, host="127.0.0.1", port=free_port(), fps=25.0).start()


def measure_fps(source: str, seconds: float = 5.0, *, rate_hz: float = 25.0,
                quality: int = 80) -> dict:
    """Frames per second received through Zenoh from ``source`` (``"sim"``, file, URL, index).

    Returns ``{"fps", "frames", "seconds", "mean_jpeg_bytes", "latency_ms_mean",
    "latency_ms_max", "width", "height", "seq_gaps", "source"}``; latency is receive time minus
    the frame's capture ``t`` (same host clock).
    """
    camera = _sim_camera() if source == "sim" else None
    src = camera.url if camera is not None else source
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = open_session(SessionOptions(mode="router", connect=[], listen=[endpoint]))
    client = SessionOptions(mode="client", connect=[endpoint])
    frames: list[tuple[float, VideoFrame]] = []
    first = threading.Event()
    lock = threading.Lock()

    def on_frame(sample: Any) -> None:
        now = time.time()
        msg = decode(VideoFrame, sample.payload.to_bytes())
        with lock:
            frames.append((now, msg))
        first.set()

    try:
        with ServiceShell("video", client) as shell:
            service = VideoService(shell, VideoConfig(source=src, rate_hz=rate_hz, quality=quality))
            service.start()
            viewer = open_session(client)
            try:
                sub = viewer.declare_subscriber(shell.keys.video_jpeg("front"), on_frame)
                if not first.wait(15.0):
                    raise TimeoutError(f"no frame from {src} within 15 s: {service.policy.error}")
                with lock:
                    frames.clear()
                time.sleep(seconds)
                with lock:
                    got = list(frames)
                sub.undeclare()
            finally:
                viewer.close()
                service.stop()
    finally:
        router.close()
        if camera is not None:
            camera.stop()
    latencies = [1000.0 * (rx - f.t) for rx, f in got]
    seqs = [f.seq for _, f in got]
    gaps = sum(1 for a, b in zip(seqs, seqs[1:]) if b != a + 1)
    return {
        "source": source,
        "seconds": seconds,
        "frames": len(got),
        "fps": round(len(got) / seconds, 2),
        "mean_jpeg_bytes": round(sum(len(f.jpeg) for _, f in got) / max(1, len(got))),
        "latency_ms_mean": round(sum(latencies) / max(1, len(latencies)), 2),
        "latency_ms_max": round(max(latencies, default=0.0), 2),
        "width": got[-1][1].width if got else 0,
        "height": got[-1][1].height if got else 0,
        "seq_gaps": gaps,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="video frames per second through Zenoh")
    parser.add_argument("--source", default="sim", help="'sim', a video file, URL or device index")
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--rate-hz", type=float, default=25.0, dest="rate_hz")
    args = parser.parse_args(argv)
    print(json.dumps(measure_fps(args.source, args.seconds, rate_hz=args.rate_hz)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
