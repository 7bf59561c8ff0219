"""The simulated grabber: the rendered front camera as an MJPEG stream over HTTP.

``GET /front.mjpg`` streams ``multipart/x-mixed-replace`` JPEG parts at ``fps``; ``GET
/front.jpg`` answers one JPEG. One render thread serves every client and renders only while at
least one client is connected, so an unwatched simulator spends no time on pictures. Stopping
the server closes every open connection, so a viewer sees the stream end (as when a grabber is
unplugged) rather than hang.
"""

from __future__ import annotations

import logging
import socket
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any, Callable, Mapping, Protocol

import cv2
import numpy as np

from rovnav.errors import LinkError

from rovnav_sim.camera.render import POSE_FIELDS, CameraModel, CameraRenderer
from rovnav_sim.camera.scene import Scene

log = logging.getLogger("rovnav.sim.camera")

BOUNDARY = "rovnavframe"
STREAM_PATH = "/front.mjpg"
SNAPSHOT_PATH = "/front.jpg"


class Renderer(Protocol):
    """What the server needs from a camera model: a BGR image for a true pose."""

    def render(self, pose: Mapping[str, float]) -> np.ndarray: ...


class _FrameHub:
    """Latest encoded frame plus the client count, shared by the render thread and handlers."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.clients = 0
        self.seq = -1
        self.jpeg = b""
        self.stopped = False


class CameraServer:
    """Serve the simulated front camera on ``http://host:port/front.mjpg`` (and ``/front.jpg``).

    ``get_pose()`` returns the true pose as a map with ``x_m, y_m, z_m, roll_rad, pitch_rad,
    yaw_rad`` (T frame), or any object with those attributes (a ``SimTruth``); it is called from
    the render thread once per frame. If it raises, the last good pose is shown. ``port=0`` picks a
    free port (read it back from :attr:`port`). A renderer may be passed in to share its
    precomputed texture between servers.
    """

    def __init__(self, get_pose: Callable[[], dict], host: str = "127.0.0.1", port: int = 7602,
                 fps: float = 25.0, *, quality: int = 90, camera: CameraModel | None = None,
                 scene: Scene | None = None, renderer: Renderer | None = None,
                 name: str = "front"):
        if not 0.1 <= fps <= 100.0:
            raise ValueError(f"fps must be in [0.1, 100], got {fps}")
        if not 1 <= quality <= 100:
            raise ValueError(f"quality must be in [1, 100], got {quality}")
        self.get_pose = get_pose
        self.host = host
        self.port = port
        self.fps = float(fps)
        self.quality = int(quality)
        self.renderer: Renderer = renderer or CameraRenderer(camera, scene)
        self.stream_path, self.snapshot_path = f"/{name}.mjpg", f"/{name}.jpg"
        self.frames_rendered = 0
        self.pose_errors = 0
        self._hub = _FrameHub()
        self._httpd: ThreadingHTTPServer | None = None
        self._threads: list[threading.Thread] = []
        self._connections: set[socket.socket] = set()
        self._conn_lock = threading.Lock()
        self._last_pose: dict = {}

    # --- lifetime ------------------------------------------------------------------------
    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}{self.stream_path}"

    @property
    def clients(self) -> int:
        return self._hub.clients

    def start(self) -> CameraServer:
        """Bind and start serving (returns at once); LinkError if the port cannot be bound."""
        if self._httpd is not None:
            return self
        handler = _make_handler(self)
        try:
            httpd = ThreadingHTTPServer((self.host, self.port), handler)
        except OSError as err:
            raise LinkError(f"camera server cannot listen on {self.host}:{self.port}: {err}") from err
        httpd.daemon_threads = True
        self._httpd = httpd
        self.port = httpd.server_address[1]
        self._hub = _FrameHub()
        self._threads = [
            threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.1},
                             name="camera-http", daemon=True),
            threading.Thread(target=self._render_loop, name="camera-render", daemon=True),
        ]
        for t in self._threads:
            t.start()
        log.info("camera stream on %s", self.url)
        return self

    def stop(self) -> None:
        """Stop serving and close every client connection."""
        httpd, self._httpd = self._httpd, None
        if httpd is None:
            return
        with self._hub.cond:
            self._hub.stopped = True
            self._hub.cond.notify_all()
        httpd.shutdown()
        httpd.server_close()
        with self._conn_lock:
            conns = list(self._connections)
        for conn in conns:
            try:
                conn.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass  # already closed by the client
        for t in self._threads:
            t.join(timeout=2.0)
        self._threads = []

    def __enter__(self) -> CameraServer:
        return self.start()

    def __exit__(self, *exc: Any) -> None:
        self.stop()

    # --- rendering -----------------------------------------------------------------------
    def _pose(self) -> dict:
        try:
            pose = self.get_pose()
            if isinstance(pose, Mapping):
                pose = dict(pose)
            else:  # e.g. a SimTruth or another object with the pose attributes
                pose = {name: getattr(pose, name) for name in POSE_FIELDS}
            self._last_pose = pose
        except Exception as err:  # noqa: BLE001 - a bad pose getter must not stop the camera
            self.pose_errors += 1
            if self.pose_errors == 1 or self.pose_errors % 100 == 0:
                log.warning("pose getter failed (%d so far): %s", self.pose_errors, err)
        return self._last_pose

    def render_jpeg(self) -> bytes:
        """Render and encode one frame for the current pose (also used by the render loop)."""
        try:
            image = self.renderer.render(self._pose())
        except ValueError as err:  # a non-finite pose: keep the camera up, show the last pose
            self.pose_errors += 1
            log.warning("cannot render pose: %s", err)
            self._last_pose = {}
            image = self.renderer.render({})
        ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, self.quality])
        if not ok:
            raise LinkError("JPEG encoding failed")
        self.frames_rendered += 1
        return buf.tobytes()

    def _render_loop(self) -> None:
        hub = self._hub
        period_s = 1.0 / self.fps
        next_t = time.monotonic()
        while True:
            with hub.cond:
                while hub.clients == 0 and not hub.stopped:
                    hub.cond.wait()
                if hub.stopped:
                    return
            now = time.monotonic()
            if next_t > now:
                time.sleep(next_t - now)
            # Deadline pacing; after a stall restart the schedule instead of bursting.
            next_t = max(next_t + period_s, time.monotonic() - period_s)
            jpeg = self.render_jpeg()
            with hub.cond:
                hub.jpeg = jpeg
                hub.seq += 1
                hub.cond.notify_all()

    # --- used by the request handler ------------------------------------------------------
    def _track(self, conn: socket.socket, add: bool) -> None:
        with self._conn_lock:
            (self._connections.add if add else self._connections.discard)(conn)

    def _join(self, delta: int) -> None:
        with self._hub.cond:
            self._hub.clients += delta
            self._hub.cond.notify_all()

    def _next_frame(self, after_seq: int, timeout_s: float) -> tuple[int, bytes] | None:
        """The first frame newer than ``after_seq``, or None on timeout or stop."""
        hub = self._hub
        deadline = time.monotonic() + timeout_s
        with hub.cond:
            while hub.seq <= after_seq and not hub.stopped:
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                hub.cond.wait(left)
            if hub.stopped:
                return None
            return hub.seq, hub.jpeg


def _make_handler(server: CameraServer) -> type[BaseHTTPRequestHandler]:
    class Handler(BaseHTTPRequestHandler):
        server_version = "rovnav-sim-camera/0.1"

        def log_message(self, fmt: str, *args: Any) -> None:
            log.debug("%s " + fmt, self.address_string(), *args)

        def do_GET(self) -> None:  # noqa: N802 - http.server's naming
            path = self.path.split("?", 1)[0]
            if path not in (server.stream_path, server.snapshot_path):
                self.send_error(404, f"only {server.stream_path} and {server.snapshot_path}")
                return
            server._track(self.connection, True)
            server._join(+1)
            try:
                if path == server.snapshot_path:
                    self._snapshot()
                else:
                    self._stream()
            except OSError:
                pass  # the viewer went away
            finally:
                server._join(-1)
                server._track(self.connection, False)

        def _snapshot(self) -> None:
            frame = server._next_frame(server._hub.seq, timeout_s=5.0)
            if frame is None:
                self.send_error(503, "camera stopped")
                return
            self.send_response(200)
            self.send_header("Content-Type", "image/jpeg")
            self.send_header("Content-Length", str(len(frame[1])))
            self.send_header("Cache-Control", "no-cache")
            self.end_headers()
            self.wfile.write(frame[1])

        def _stream(self) -> None:
            self.send_response(200)
            self.send_header("Content-Type", f"multipart/x-mixed-replace; boundary={BOUNDARY}")
            self.send_header("Cache-Control", "no-cache")
            self.send_header("Connection", "close")
            self.end_headers()
            seq = server._hub.seq
            while True:
                frame = server._next_frame(seq, timeout_s=5.0)
                if frame is None:
                    return
                seq, jpeg = frame
                self.wfile.write(
                    f"--{BOUNDARY}\r\nContent-Type: image/jpeg\r\nContent-Length: {len(jpeg)}\r\n\r\n"
                    .encode("ascii") + jpeg + b"\r\n")
                self.wfile.flush()

    return Handler
