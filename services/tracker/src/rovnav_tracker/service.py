"""The tracker's shell: capture thread, positions and annotated frames on Zenoh, an RPC.

Every captured frame is tracked and its position published on ``rov/<v>/tracker/position``
(at the camera's rate). Annotated frames go to ``rov/<v>/video/<camera>/jpeg`` at most
``frames_rate_hz`` and only while somebody subscribes. The ``calibration`` RPC answers the
reference points and the reprojection error, for the console.
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Any, Callable

import cv2
import zenoh

from rovnav.errors import LinkError
from rovnav.messages import VideoFrame, encode
from rovnav.service import ServiceShell

from rovnav_video.capture import FrameSource, OpenCvSource

from rovnav_tracker.config import TrackerConfig
from rovnav_tracker.core import PositionTracker
from rovnav_tracker.overlay import annotate

log = logging.getLogger("rovnav.tracker")


class TrackerService:
    """Runs the tracker on an open :class:`ServiceShell` until :meth:`stop`."""

    def __init__(self, shell: ServiceShell, cfg: TrackerConfig, core: PositionTracker,
                 source: FrameSource | None = None, wall: Callable[[], float] = time.time):
        self.shell, self.cfg, self.core = shell, cfg, core
        self.source = source or OpenCvSource(cfg.source, timeout_s=cfg.timeout_s)
        self._wall = wall
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.positions = shell.publisher(shell.keys.tracker_position)
        self.frame_key = shell.keys.video_jpeg(cfg.camera)
        self._frames = shell.session.declare_publisher(
            self.frame_key, congestion_control=zenoh.CongestionControl.DROP)
        self._frame_seq = 0
        self._next_frame_t = 0.0
        self.failures = 0
        self.online = False
        shell.rpc("calibration", self.handle_calibration)

    def handle_calibration(self, request: Any) -> dict:
        """``calibration`` RPC (no request): points, errors and the image size they were taken on."""
        cal = self.core.calibration
        return {**cal.summary(), "image_width": cal.image_size[0], "image_height": cal.image_size[1],
                "source": self.source.description, "camera": self.cfg.camera,
                "pairs": [{"u_px": p.u_px, "v_px": p.v_px, "x_m": p.x_m, "y_m": p.y_m,
                           "error_m": round(e, 5)} for p, e in zip(cal.pairs, cal.errors_m)],
                "frames": self.core.frames, "frames_lost": self.core.frames_lost,
                "online": self.online}

    def start(self) -> TrackerService:
        self._thread = threading.Thread(target=self._loop, name="tracker-capture", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=self.cfg.timeout_s + 2.0)
        self.source.close()
        try:
            self._frames.undeclare()
        except zenoh.ZError:
            pass  # session already closed

    def _loop(self) -> None:
        delay = self.cfg.backoff_initial_s
        while not self._stop.is_set():
            try:
                self.source.open()
                log.info("opened %s", self.source.description)
                self.online = True
                delay = self.cfg.backoff_initial_s
                while not self._stop.is_set():
                    self._step(self.source.read())
            except (LinkError, cv2.error) as err:
                self.failures += 1
                if self.failures <= 2 or self.failures % 20 == 0:
                    log.warning("%s (failure %d, retry in %.2f s)", err, self.failures, delay)
            except Exception:  # noqa: BLE001 - the capture thread must outlive any one failure
                log.exception("tracking step failed")
            self.online = False
            self.source.close()
            self._stop.wait(delay)
            delay = min(self.cfg.backoff_max_s, delay * 2.0)

    def _step(self, frame: Any) -> None:
        t = self._wall()
        pos = self.core.process(frame, t)
        if pos is not None:
            pos.extra["camera"] = self.cfg.camera
            try:
                self.positions.put(pos)
            except zenoh.ZError as err:
                log.warning("cannot publish position: %s", err)
        now = time.monotonic()
        if now >= self._next_frame_t and self._watched():
            self._next_frame_t = now + 1.0 / self.cfg.frames_rate_hz
            self._publish_frame(annotate(frame, self.core.calibration, pos), t)

    def _watched(self) -> bool:
        try:
            status = self._frames.matching_status
        except zenoh.ZError:
            return False
        return bool(getattr(status, "matching", status))

    def _publish_frame(self, image: Any, t: float) -> None:
        ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, self.cfg.quality])
        if not ok:
            return
        h, w = image.shape[:2]
        msg = VideoFrame(t=t, seq=self._frame_seq, camera=self.cfg.camera, width=int(w),
                         height=int(h), jpeg=buf.tobytes(), extra={"annotated": True})
        self._frame_seq += 1
        try:
            self._frames.put(encode(msg))
        except zenoh.ZError as err:
            log.warning("cannot publish frame: %s", err)
