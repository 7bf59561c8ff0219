"""A synthetic overhead camera over a test tank, as in the thesis's tank tests (7.1, Fig. 7.1).

The thesis's webcam "was not mounted directly above the test area, but at an angle, facing
along the length of the water tank", so perspective skews the picture and a homography from
four markers (Appendix C) recovers plane coordinates. Here a pinhole camera (OpenCV axes: x
right, y down, z forward; pixel (i, j) centred on column i, row j) stands on a mast behind the
tank's south wall and looks down along the tank. The tank floor is drawn by warping a top-down
texture through the floor plane's homography; four red markers sit on the walls at the water
line (the calibration plane); the vehicle is its yellow hull outline, projected from the true
pose at its true depth. Everything is deterministic for a given pose and frame number.

The camera's true geometry is known, so :func:`calibration_points` gives the markers' pixels
and :func:`calibration_toml` a calibration file for ``rovnav tracker`` (the format of
``services/tracker/README.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import cv2
import numpy as np

from rovnav_sim.camera.render import pose_from

FLOOR_BGR = (70.0, 80.0, 45.0)  # tank floor through the water: dark green-blue (V ~ 80)
GRID_BGR = (55.0, 62.0, 35.0)
WALL_BGR = (90.0, 90.0, 80.0)  # the rim seen from above
MARKER_BGR = (30.0, 30.0, 150.0)  # red discs; dimmer than the hull, below the V threshold
HULL_BGR = (20.0, 200.0, 245.0)  # VideoRay yellow: the brightest thing in the tank (7.1)
OUTLINE_BGR = (20.0, 20.0, 20.0)
_SHIFT = 4  # sub-pixel bits for cv2 drawing
_TEX_RES_M = 0.005


@dataclass(frozen=True)
class TankView:
    """The tank and the camera. Positions are T frame (x north, y east, z down), metres."""

    width: int = 720
    height: int = 576
    hfov_deg: float = 70.0
    camera_ned_m: tuple[float, float, float] = (-2.4, 0.0, -3.0)  # on a mast, 3 m above the water
    look_at_ned_m: tuple[float, float, float] = (0.25, 0.0, 0.0)
    tank_centre_ned_m: tuple[float, float] = (0.0, 0.0)
    marker_side_m: float = 2.5  # the thesis's square of markers: ~2.5 m a side
    plane_z_m: float = 0.0  # the markers' plane (the water line): the calibration plane
    floor_z_m: float = 1.0  # the thesis's tank was about 1 m deep
    wall_margin_m: float = 0.15  # tank walls stand this far outside the markers
    marker_radius_m: float = 0.035
    hull_length_m: float = 0.37  # VideoRay Pro 3 footprint
    hull_width_m: float = 0.29
    noise_sigma: float = 2.0  # sensor noise, grey levels
    seed: int = 11

    def __post_init__(self) -> None:
        if not (16 <= self.width <= 4096 and 16 <= self.height <= 4096):
            raise ValueError(f"image size must be 16..4096 px, got {self.width}x{self.height}")
        if not 10.0 <= self.hfov_deg <= 150.0:
            raise ValueError(f"hfov_deg must be in [10, 150], got {self.hfov_deg}")
        if self.marker_side_m <= 0 or self.floor_z_m <= self.plane_z_m:
            raise ValueError("marker_side_m must be positive and the floor below the plane")

    @property
    def focal_px(self) -> float:
        return (self.width / 2.0) / math.tan(math.radians(self.hfov_deg) / 2.0)

    def markers_ned_m(self) -> list[tuple[float, float]]:
        """The four markers (x, y) in the plane, numbered as the thesis's: from the lower left
        (south-west, nearest the camera) along y, then the far side back."""
        cx, cy = self.tank_centre_ned_m
        h = self.marker_side_m / 2.0
        return [(cx - h, cy - h), (cx - h, cy + h), (cx + h, cy + h), (cx + h, cy - h)]


class OverheadRenderer:
    """Renders the overhead view for a true pose (``render(pose)``), like CameraRenderer."""

    def __init__(self, view: TankView | None = None):
        self.view = view or TankView()
        v = self.view
        c = np.array(v.camera_ned_m, float)
        forward = np.array(v.look_at_ned_m, float) - c
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, [0.0, 0.0, -1.0])
        if np.linalg.norm(right) < 1e-6:
            raise ValueError("the camera must not look straight down: give it a tilt")
        right /= np.linalg.norm(right)
        down = np.cross(forward, right)
        self._r_cam_from_t = np.vstack([right, down, forward])
        self._centre = c
        f = v.focal_px
        self._k = np.array([[f, 0.0, (v.width - 1) / 2.0], [0.0, f, (v.height - 1) / 2.0],
                            [0.0, 0.0, 1.0]])
        self._floor = self._floor_image()
        self._rng = np.random.default_rng(v.seed)
        self._noise = np.empty(self.shape, np.int16)
        self.frames = 0

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.view.height, self.view.width, 3)

    def project(self, x_m: float, y_m: float, z_m: float) -> tuple[float, float]:
        """Pixel (u, v) of a T-frame point; ValueError if it is behind the camera."""
        p = self._r_cam_from_t @ (np.array([x_m, y_m, z_m]) - self._centre)
        if p[2] <= 1e-6:
            raise ValueError(f"point ({x_m}, {y_m}, {z_m}) is behind the camera")
        q = self._k @ (p / p[2])
        return float(q[0]), float(q[1])

    def plane_homography(self, z_m: float) -> np.ndarray:
        """3x3 H with s [u v 1] = H [x y 1] for points of the plane z = ``z_m``."""
        # P = [x, y, z]: p_cam = R (P - c) = x r1 + y r2 + (z r3 - R c)
        r = self._r_cam_from_t
        t = r @ (np.array([0.0, 0.0, z_m]) - self._centre)
        h = self._k @ np.column_stack([r[:, 0], r[:, 1], t])
        return h / h[2, 2]

    def _floor_image(self) -> np.ndarray:
        """The floor and walls as seen, warped once (the camera does not move)."""
        v = self.view
        half = v.marker_side_m / 2.0 + v.wall_margin_m
        n = int(round(2 * half / _TEX_RES_M))
        tex = np.empty((n, n, 3), np.uint8)
        tex[:] = FLOOR_BGR
        step = int(round(0.25 / _TEX_RES_M))  # floor tiles, 25 cm
        for i in range(0, n, step):
            cv2.line(tex, (i, 0), (i, n - 1), GRID_BGR, 1)
            cv2.line(tex, (0, i), (n - 1, i), GRID_BGR, 1)
        cx, cy = v.tank_centre_ned_m
        # texel (col, row) -> floor (x, y): col along +y, row along -x (north up)
        tex_to_floor = np.array([[0.0, -_TEX_RES_M, cx + half], [_TEX_RES_M, 0.0, cy - half],
                                 [0.0, 0.0, 1.0]])
        warp = self.plane_homography(v.floor_z_m) @ tex_to_floor
        img = cv2.warpPerspective(tex, warp, (v.width, v.height), flags=cv2.INTER_LINEAR,
                                  borderMode=cv2.BORDER_CONSTANT, borderValue=(25, 25, 20))
        # The walls' top edges at the water line, then the markers on them.
        corners = [(cx - half, cy - half), (cx - half, cy + half), (cx + half, cy + half),
                   (cx + half, cy - half)]
        rim = np.array([self.project(x, y, v.plane_z_m) for x, y in corners])
        cv2.polylines(img, [np.round(rim * (1 << _SHIFT)).astype(np.int32)], True, WALL_BGR, 5,
                      cv2.LINE_AA, _SHIFT)
        for x, y in v.markers_ned_m():
            u, w = self.project(x, y, v.plane_z_m)
            du, _ = self.project(x, y + v.marker_radius_m, v.plane_z_m)
            radius = max(2.0, abs(du - u))
            cv2.circle(img, (int(round(u * (1 << _SHIFT))), int(round(w * (1 << _SHIFT)))),
                       int(round(radius * (1 << _SHIFT))), MARKER_BGR, -1, cv2.LINE_AA, _SHIFT)
        return img

    def hull_outline(self, pose: Mapping[str, float], points: int = 24) -> np.ndarray:
        """The hull's outline (rounded rectangle) in pixels, (points, 2) float."""
        x, y, z, _roll, _pitch, yaw = pose_from(pose)
        v = self.view
        a, b = v.hull_length_m / 2.0, v.hull_width_m / 2.0
        # A superellipse: the Pro 3's boxy hull with rounded corners, symmetric about its centre.
        th = np.linspace(0.0, 2 * math.pi, points, endpoint=False)
        ex = a * np.sign(np.cos(th)) * np.abs(np.cos(th)) ** 0.5
        ey = b * np.sign(np.sin(th)) * np.abs(np.sin(th)) ** 0.5
        cy_, sy_ = math.cos(yaw), math.sin(yaw)
        xs, ys = x + cy_ * ex - sy_ * ey, y + sy_ * ex + cy_ * ey
        return np.array([self.project(float(px), float(py), z) for px, py in zip(xs, ys)])

    def render(self, pose: Mapping[str, float]) -> np.ndarray:
        """The image for ``pose`` (T frame), (H, W, 3) uint8 BGR."""
        img = self._floor.copy()
        outline = np.round(self.hull_outline(pose) * (1 << _SHIFT)).astype(np.int32)
        cv2.fillPoly(img, [outline], HULL_BGR, cv2.LINE_AA, _SHIFT)
        cv2.polylines(img, [outline], True, OUTLINE_BGR, 1, cv2.LINE_AA, _SHIFT)
        if self.view.noise_sigma > 0:
            # cv2.randn is an order of magnitude faster than numpy's normal on a whole frame;
            # seeded from the renderer's own generator so frames stay reproducible.
            cv2.setRNGSeed(int(self._rng.integers(0, 2**31 - 1)))
            cv2.randn(self._noise, np.zeros(3), np.full(3, self.view.noise_sigma))
            img = cv2.add(img, self._noise, dtype=cv2.CV_8U)
        self.frames += 1
        return img


def calibration_points(view: TankView | None = None, round_px: bool = True
                       ) -> list[tuple[float, float, float, float]]:
    """(u_px, v_px, x_m, y_m) of the four markers, as an operator clicking them would give
    (whole pixels when ``round_px``, as the thesis's (35, 322) ...)."""
    renderer = OverheadRenderer(view)
    out = []
    for x, y in renderer.view.markers_ned_m():
        u, v = renderer.project(x, y, renderer.view.plane_z_m)
        if round_px:
            u, v = float(round(u)), float(round(v))
        out.append((u, v, x, y))
    return out


def calibration_toml(view: TankView | None = None, max_error_m: float = 0.05) -> str:
    """A calibration file for ``rovnav tracker`` from the simulated camera's true geometry."""
    view = view or TankView()
    lines = ["# The simulator's overhead camera: its four tank markers (rovnav_sim.camera.overhead)",
             "[calibration]", f"max_error_m = {max_error_m}", f"image_width = {view.width}",
             f"image_height = {view.height}"]
    for u, v, x, y in calibration_points(view):
        lines += ["", "[[calibration.points]]", f"u_px = {u:.1f}", f"v_px = {v:.1f}",
                  f"x_m = {x:.4f}", f"y_m = {y:.4f}"]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """``python -m rovnav_sim.camera.overhead [FILE]``: write (or print) the calibration file."""
    import sys

    args = sys.argv[1:] if argv is None else argv
    text = calibration_toml()
    if args:
        with open(args[0], "w") as fh:
            fh.write(text)
        print(f"wrote {args[0]}")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
