"""The tracker follows the simulated vehicle in the overhead tank view within 3 cm RMS
(720x576, 2.5 m square of markers, camera tilted ~50 degrees from the vertical)."""

from __future__ import annotations

import math

import cv2
import numpy as np

from rovnav_sim.camera import CameraServer
from rovnav_tracker import cli
from rovnav_tracker.core import PositionTracker
from rovnav_tracker.offline import read_track
from rovnav_video.capture import OpenCvSource

TARGET_RMS_M = 0.03


def rms(errors: list[float]) -> float:
    return math.sqrt(float(np.mean(np.square(errors))))


def test_camera_is_not_perpendicular_so_the_homography_matters(renderer):
    v = renderer.view
    down = np.array(v.look_at_ned_m) - np.array(v.camera_ned_m)
    tilt_deg = math.degrees(math.acos(down[2] / np.linalg.norm(down)))
    assert tilt_deg > 30.0
    h = renderer.plane_homography(v.plane_z_m)
    assert abs(h[2, 0]) > 0.05  # projective row: an affine map would be wrong


def test_tracker_follows_the_rendered_square_within_target(renderer, sim_calibration, square_path):
    tracker = PositionTracker(sim_calibration)
    errors, lost = [], 0
    for k, pose in enumerate(square_path(160, rate_hz=10.0)):  # the whole square
        image = renderer.render(pose)
        ok, jpeg = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, 80])
        pos = tracker.process(cv2.imdecode(jpeg, cv2.IMREAD_COLOR), k / 25.0)
        assert pos is not None
        lost += not pos.valid
        errors.append(math.hypot(pos.x_m - pose["x_m"], pos.y_m - pose["y_m"]))
    assert lost == 0
    assert rms(errors) < TARGET_RMS_M, f"RMS {rms(errors):.4f} m"
    assert max(errors) < 2 * TARGET_RMS_M
    assert tracker.blobs.acquisitions == 1  # followed all the way, never re-acquired


def test_depth_off_the_calibration_plane_is_a_perspective_error(renderer, sim_calibration):
    """The homography holds in the markers' plane only (thesis 7.1: motion at the surface)."""
    tracker = PositionTracker(sim_calibration)
    pose = {"x_m": 0.8, "y_m": 0.5, "z_m": 0.0}
    at_plane = tracker.process(renderer.render(pose), 0.0)
    deep = PositionTracker(sim_calibration).process(renderer.render({**pose, "z_m": 0.5}), 0.0)
    assert math.hypot(at_plane.x_m - 0.8, at_plane.y_m - 0.5) < 0.01
    assert math.hypot(deep.x_m - 0.8, deep.y_m - 0.5) > 0.1


def test_tracking_through_the_mjpeg_server(renderer, sim_calibration, square_path):
    """Loopback: the sim's server streams the rendered view, the tracker reads it with the
    video service's OpenCV source, positions are compared with the poses shown."""
    path = square_path(2000, rate_hz=25.0)
    shown: list[dict] = []

    def pose() -> dict:  # one path step per rendered frame, whatever the machine's load
        shown.append(path[len(shown) % len(path)])
        return shown[-1]

    server = CameraServer(pose, port=0, fps=25.0, renderer=renderer, name="overhead").start()
    source = OpenCvSource(server.url, timeout_s=5.0)
    try:
        source.open()
        tracker = PositionTracker(sim_calibration)
        errors, matched = [], [0]
        for k in range(40):
            image = source.read()
            n = len(shown)
            pos = tracker.process(image, float(k))
            # The frame read was rendered at or after the previous frame's pose and before this
            # read returned; how many frames the stream buffers depends on the machine's load.
            window = range(matched[-1], n)
            best = min(window, key=lambda i: math.hypot(pos.x_m - shown[i]["x_m"],
                                                        pos.y_m - shown[i]["y_m"]))
            matched.append(best)
            errors.append(math.hypot(pos.x_m - shown[best]["x_m"], pos.y_m - shown[best]["y_m"]))
    finally:
        source.close()
        server.stop()
    assert rms(errors[5:]) < TARGET_RMS_M, f"RMS {rms(errors[5:]):.4f} m"
    # it followed the vehicle along the path, not one spot of it
    assert matched[-1] - matched[5] >= 30


def test_offline_cli_tracks_a_recorded_video(tmp_path, renderer, sim_calibration, capsys, square_path):
    from rovnav_sim.camera.overhead import calibration_toml

    cal_path = tmp_path / "cal.toml"
    cal_path.write_text(calibration_toml())
    assert cli.main(["calibrate", str(cal_path)]) == 0
    assert "4 points, reprojection error" in capsys.readouterr().out
    video = tmp_path / "dive.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (720, 576))
    poses = square_path(60)
    for pose in poses:
        writer.write(renderer.render(pose))
    writer.release()
    out = tmp_path / "track.csv"
    assert cli.main(["track", str(video), "--calibration", str(cal_path), "--out", str(out)]) == 0
    assert "60 frames, 60 positions, 0 lost" in capsys.readouterr().out
    rows = read_track(out)
    assert [r["frame"] for r in rows] == list(range(60))
    assert rows[25]["t"] == 1.0
    errors = [math.hypot(r["x_m"] - p["x_m"], r["y_m"] - p["y_m"]) for r, p in zip(rows, poses)]
    assert rms(errors) < TARGET_RMS_M
    # A bad calibration stops the CLI with the reason, before any video is read.
    cal_path.write_text("[calibration]\n[[calibration.points]]\nu_px=1\nv_px=1\nx_m=0\ny_m=0\n")
    assert cli.main(["track", str(video), "--calibration", str(cal_path), "--out", str(out)]) == 2
    assert "too few points: 1" in capsys.readouterr().err
