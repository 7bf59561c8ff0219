"""The video service's shell: capture thread, JPEG frames and status on Zenoh, settings RPC.

The decisions (open, grab, publish, retry, idle) come from :class:`CapturePolicy`; this module
only carries them out. Whether anybody watches comes from Zenoh's matching status on the frame
publisher, so with no subscriber the device is released and nothing is captured or encoded.
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Callable

import cv2
import zenoh

from rovnav.errors import LinkError
from rovnav.messages import VideoFrame, VideoStatus, encode
from rovnav.service import ServiceShell

from rovnav_video.capture import FrameSource, OpenCvSource
from rovnav_video.config import RUNTIME_SETTINGS, VideoConfig, apply_settings
from rovnav_video.policy import GRAB, IDLE, OPEN, RELEASE, WAIT, CapturePolicy

log = logging.getLogger("rovnav.video")

_IDLE_POLL_S = 0.5  # re-read the matching status this often even without a notification


class VideoService:
    """Runs one camera on an open :class:`ServiceShell` until :meth:`stop`.

    ``source`` defaults to an :class:`OpenCvSource` on ``cfg.source``. ``clock`` (monotonic s)
    drives the policy; ``wall`` (s since the epoch) stamps ``t`` of the samples.
    """

    def __init__(self, shell: ServiceShell, cfg: VideoConfig, source: FrameSource | None = None,
                 clock: Callable[[], float] = time.monotonic, wall: Callable[[], float] = time.time):
        self.shell = shell
        self.cfg = cfg
        self.source = source or OpenCvSource(cfg.source, width=cfg.width, height=cfg.height,
                                             timeout_s=cfg.timeout_s)
        self.policy = CapturePolicy(cfg.rate_hz, cfg.backoff_initial_s, cfg.backoff_max_s,
                                    stale_s=max(2.0, cfg.timeout_s))
        self.frames_encoded = 0
        self.publish_errors = 0
        self._clock, self._wall = clock, wall
        self._lock = threading.Lock()  # cfg and policy: shared by the RPC and capture threads
        self._status_lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._seq = 0
        self._last_state = ""
        self.key = shell.keys.video_jpeg(cfg.camera)
        self._frame_pub = shell.session.declare_publisher(
            self.key, congestion_control=zenoh.CongestionControl.DROP)
        self._matching = self._poll_matching()
        self._listener = self._frame_pub.declare_matching_listener(self._on_matching)
        self._status_pub = shell.publisher(shell.keys.video_status)
        shell.rpc("settings", self.handle_settings)

    # --- Zenoh callbacks -----------------------------------------------------------------
    def _on_matching(self, status: zenoh.MatchingStatus) -> None:
        self._matching = bool(status.matching)
        self._wake.set()

    def _poll_matching(self) -> bool:
        # zenoh-python 1.10 returns a MatchingStatus here (its stub says bool): read .matching.
        try:
            status = self._frame_pub.matching_status
        except zenoh.ZError:
            return False  # publisher undeclared while stopping
        return bool(getattr(status, "matching", status))

    @property
    def subscribed(self) -> bool:
        return self._matching

    def handle_settings(self, request: dict | None) -> dict:
        """``settings`` RPC: ``{"quality": 1..100, "rate_hz": 0.5..25}``, any subset, or none
        to read. Refused requests raise RequestError and change nothing."""
        with self._lock:
            new = apply_settings(self.cfg, request)
            if new is not self.cfg:
                if new.rate_hz != self.cfg.rate_hz:
                    self.policy.set_rate(new.rate_hz)
                self.cfg = new
                log.info("settings now quality=%d rate_hz=%g", new.quality, new.rate_hz)
            return {name: getattr(self.cfg, name) for name in RUNTIME_SETTINGS}

    # --- lifetime ------------------------------------------------------------------------
    def start(self) -> VideoService:
        self._threads = [threading.Thread(target=self._capture_loop, name="video-capture", daemon=True),
                         threading.Thread(target=self._status_loop, name="video-status", daemon=True)]
        for t in self._threads:
            t.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._wake.set()
        for t in self._threads:
            t.join(timeout=self.cfg.timeout_s + 2.0)
        self._threads = []
        self.source.close()
        for item in (self._listener, self._frame_pub):
            try:
                item.undeclare()
            except zenoh.ZError:
                pass  # session already closed

    # --- capture -------------------------------------------------------------------------
    def _capture_loop(self) -> None:
        while not self._stop.is_set():
            try:
                self._step()
            except Exception:  # noqa: BLE001 - the capture thread must outlive any one failure
                log.exception("capture step failed")
                self.source.close()
                with self._lock:
                    self.policy.on_read_failed(self._clock(), "internal error, see log")
                self._stop.wait(0.5)

    def _step(self) -> None:
        with self._lock:
            action = self.policy.next_action(self._clock(), self._matching)
        if action.kind == IDLE:
            self._wake.wait(_IDLE_POLL_S)
            self._wake.clear()
            if not self._stop.is_set():
                self._matching = self._poll_matching()  # in case a notification was missed
        elif action.kind == WAIT:
            self._wake.wait(min(action.wait_s, _IDLE_POLL_S))
            self._wake.clear()
        elif action.kind == RELEASE:
            self.source.close()
            with self._lock:
                self.policy.on_released()
            log.info("no subscriber: released %s", self.source.description)
            self._status_if_changed()
        elif action.kind == OPEN:
            try:
                self.source.open()
            except (LinkError, cv2.error) as err:
                with self._lock:
                    self.policy.on_open_failed(self._clock(), str(err))
                self._log_failure()
            else:
                with self._lock:
                    self.policy.on_opened(self._clock())
                log.info("opened %s", self.source.description)
            self._status_if_changed()
        elif action.kind == GRAB:
            self._grab()

    def _grab(self) -> None:
        try:
            image = self.source.read()
        except (LinkError, cv2.error) as err:
            self.source.close()
            with self._lock:
                self.policy.on_read_failed(self._clock(), str(err))
            self._log_failure()
            self._status_if_changed()
            return
        t = self._wall()
        with self._lock:
            due = self.policy.on_frame(self._clock())
            quality = self.cfg.quality
        self._status_if_changed()
        if not due:
            return
        ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, quality])
        if not ok:
            self.publish_errors += 1
            return
        self.frames_encoded += 1
        height, width = image.shape[:2]
        frame = VideoFrame(t=t, seq=self._seq, camera=self.cfg.camera, width=int(width),
                           height=int(height), jpeg=buf.tobytes(), quality=quality)
        self._seq += 1
        try:
            self._frame_pub.put(encode(frame))
        except zenoh.ZError as err:
            self.publish_errors += 1
            log.warning("cannot publish frame: %s", err)

    def _log_failure(self) -> None:
        p = self.policy
        if p.failures in (1, 2) or p.failures % 20 == 0:
            log.warning("%s (failure %d, retry in %.2f s)", p.error, p.failures,
                        p.retry_in_s(self._clock()))

    # --- status --------------------------------------------------------------------------
    def status(self) -> VideoStatus:
        now = self._clock()
        with self._lock:
            p, cfg = self.policy, self.cfg
            return VideoStatus(
                t=self._wall(), seq=0, camera=cfg.camera, source=self.source.description,
                online=p.online(now), fps=round(p.fps(now), 2), quality=cfg.quality,
                rate_hz=cfg.rate_hz, subscribers=self._matching, error=p.problem(now),
                state=p.state(now), frames_grabbed=p.frames_grabbed,
                frames_published=p.frames_published, open_attempts=p.open_attempts,
                failures=p.failures, retry_in_s=round(p.retry_in_s(now), 3))

    def publish_status(self) -> None:
        msg = self.status()
        with self._status_lock:
            self._last_state = msg.state
            try:
                self._status_pub.put(msg)
            except zenoh.ZError as err:
                log.warning("cannot publish status: %s", err)

    def _status_if_changed(self) -> None:
        """Announce a change of state (online/offline/idle) at once, not at the next tick."""
        with self._lock:
            state = self.policy.state(self._clock())
        if state != self._last_state:
            self.publish_status()

    def _status_loop(self) -> None:
        while not self._stop.is_set():
            self.publish_status()
            self._stop.wait(self.cfg.status_period_s)
