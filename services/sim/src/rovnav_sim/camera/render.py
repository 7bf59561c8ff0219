"""A synthetic front camera: what a VideoRay Pro 3 sees in murky water, from a true pose.

Pinhole camera on the vehicle, looking forward and tilted down by ``tilt_down_deg``. Frames:
T is x north, y east, z down; BODY is x forward, y starboard, z down; the camera axes are BODY
axes pitched down by the tilt, with image columns along +y and rows along +z. Angles are zyx
Euler (yaw about z, then pitch about y, then roll about x), as in the estimator.

Per pixel, the ray direction in camera axes and its length are computed once. Each frame only
rotates the rays (one 3x3 product), intersects them with the seabed plane ``z = seabed_depth_m``,
looks the hit points up in the seabed texture with ``cv2.remap`` (bilinear, wrapping) and blends
with the water colour by Beer-Lambert transmission ``exp(-c * range)``. The orange target is a
sphere drawn from its projection. Output is a (height, width, 3) uint8 BGR image, deterministic
for a given pose and scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import cv2
import numpy as np

from rovnav.errors import MessageError

from rovnav_sim.camera.scene import Scene, build_texture

POSE_FIELDS = ("x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad")
_MAX_RANGE_M = 60.0  # beyond this the transmission is below 1e-9 for any sensible water


@dataclass(frozen=True)
class CameraModel:
    """Pinhole intrinsics and mounting. Defaults: PAL 720x576 as the TerraTec Grabby gives."""

    width: int = 720
    height: int = 576
    hfov_deg: float = 64.0  # horizontal field of view in water
    tilt_down_deg: float = 15.0  # camera pitched down from BODY x
    offset_body_m: tuple[float, float, float] = (0.15, 0.0, 0.0)  # camera position in BODY

    def __post_init__(self) -> None:
        if not (16 <= self.width <= 4096 and 16 <= self.height <= 4096):
            raise ValueError(f"image size must be 16..4096 px, got {self.width}x{self.height}")
        if not 5.0 <= self.hfov_deg <= 170.0:
            raise ValueError(f"hfov_deg must be in [5, 170], got {self.hfov_deg}")

    @property
    def focal_px(self) -> float:
        return (self.width / 2.0) / math.tan(math.radians(self.hfov_deg) / 2.0)


def rotation_t_from_body(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """R such that v_T = R @ v_BODY (zyx Euler), 3x3 float64."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


def pose_from(pose: Mapping[str, float]) -> tuple[float, ...]:
    """The six pose values (missing ones are 0); MessageError for non-finite or non-numbers."""
    out = []
    for name in POSE_FIELDS:
        value = pose.get(name, 0.0)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise MessageError(f"pose field {name!r} must be a finite number, got {value!r}")
        out.append(float(value))
    return tuple(out)


class CameraRenderer:
    """Renders the front camera image for a true pose. Not thread-safe; one per render thread."""

    def __init__(self, camera: CameraModel | None = None, scene: Scene | None = None):
        self.camera = camera or CameraModel()
        self.scene = scene or Scene()
        cam, sc = self.camera, self.scene
        self._texture = build_texture(sc)
        self._texels = self._texture.shape[0]
        f = cam.focal_px
        u = (np.arange(cam.width, dtype=np.float32) + 0.5 - cam.width / 2.0) / f
        v = (np.arange(cam.height, dtype=np.float32) + 0.5 - cam.height / 2.0) / f
        uu, vv = np.meshgrid(u, v)
        # Camera-axes ray per pixel is [1, u, v] (forward, right, down); (H, W) each.
        self._ray_u, self._ray_v = uu, vv
        self._ray_len = np.sqrt(1.0 + uu * uu + vv * vv)
        tilt = math.radians(cam.tilt_down_deg)
        self._r_body_from_cam = rotation_t_from_body(0.0, -tilt, 0.0)
        self._water = np.array(sc.water_bgr, np.float32)
        # The vehicle's own lights help the seabed a little against the fading daylight.
        self._seabed_gain = 1.3 * math.exp(-sc.daylight_decay_per_m * sc.seabed_depth_m)

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.camera.height, self.camera.width, 3)

    def _camera_frame(self, pose: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """(R_T_from_cam 3x3, camera position in T [3]) for a pose."""
        x, y, z, roll, pitch, yaw = pose_from(pose)
        r_tb = rotation_t_from_body(roll, pitch, yaw)
        position = np.array([x, y, z]) + r_tb @ np.array(self.camera.offset_body_m)
        return r_tb @ self._r_body_from_cam, position

    def project(self, pose: Mapping[str, float], point_ned_m) -> tuple[float, float] | None:
        """Pixel (column, row) of a T-frame point, or None if it is behind the camera."""
        r_tc, position = self._camera_frame(pose)
        c = r_tc.T @ (np.asarray(point_ned_m, float) - position)
        if c[0] <= 1e-6:
            return None
        f = self.camera.focal_px
        return (self.camera.width / 2.0 + f * c[1] / c[0], self.camera.height / 2.0 + f * c[2] / c[0])

    def render(self, pose: Mapping[str, float]) -> np.ndarray:
        """The image for ``pose`` (keys of POSE_FIELDS), (H, W, 3) uint8 BGR."""
        sc = self.scene
        r_tc, position = self._camera_frame(pose)
        depth_m = float(np.clip(position[2], 0.0, sc.seabed_depth_m - 0.05))
        # T-frame ray per pixel: R @ [1, u, v], written out per component because a BLAS
        # product of an (N, 3) array is slower and spawns threads.
        m = [[float(v) for v in row] for row in r_tc]
        u, v = self._ray_u, self._ray_v
        dx = u * m[0][1] + v * m[0][2] + m[0][0]
        dy = u * m[1][1] + v * m[1][2] + m[1][0]
        dz = u * m[2][1] + v * m[2][2] + m[2][0]
        hit = dz > 1e-4
        # Ray-plane intersection: position + s * d reaches z = seabed at s = h / dz. Python
        # floats keep the arithmetic in float32 (a numpy float64 scalar would promote it).
        height_m = float(sc.seabed_depth_m - depth_m)
        s = np.divide(height_m, dz, out=np.zeros_like(dz), where=hit)
        range_m = np.minimum(s * self._ray_len, _MAX_RANGE_M)
        tau = np.exp(range_m * -float(sc.attenuation_per_m))
        tau[~hit] = 0.0
        inv_res = 1.0 / sc.texture_res_m
        half = self._texels / 2.0
        map_col = (s * dy + float(position[1])) * inv_res + half
        map_row = half - (s * dx + float(position[0])) * inv_res
        seabed = cv2.remap(self._texture, map_col, map_row, cv2.INTER_LINEAR,
                           borderMode=cv2.BORDER_WRAP)
        # Water colour: daylight fades with depth; rays looking up see the brighter surface.
        light = math.exp(-sc.daylight_decay_per_m * depth_m)
        up = np.clip(dz / self._ray_len, -1.0, 0.0)[..., None]
        tau = tau[..., None]
        water = (1.0 - tau) * (1.0 - 0.8 * up) * (self._water * light)
        img = seabed * (tau * self._seabed_gain)
        img += water
        out = np.minimum(img, 255.0).astype(np.uint8)
        self._draw_target(out, r_tc, position, light)
        return out

    def _draw_target(self, img: np.ndarray, r_tc: np.ndarray, position: np.ndarray,
                     light: float) -> None:
        sc, cam = self.scene, self.camera
        c = r_tc.T @ (np.asarray(sc.target_ned_m, float) - position)
        if c[0] <= 0.05:
            return
        f = cam.focal_px
        col, row = cam.width / 2.0 + f * c[1] / c[0], cam.height / 2.0 + f * c[2] / c[0]
        radius_px = f * sc.target_radius_m / c[0]
        limit = 4 * max(cam.width, cam.height)
        if abs(col) > limit or abs(row) > limit or radius_px < 0.5:
            return
        # The buoy is fluorescent: it fades through the water more slowly than the sand.
        tau = min(1.0, 2.5 * math.exp(-sc.attenuation_per_m * float(np.linalg.norm(c))))
        target_light = math.exp(-sc.daylight_decay_per_m * max(0.0, sc.target_ned_m[2]))
        water = self._water * light
        body = np.array(sc.target_bgr) * target_light * tau + water * (1.0 - tau)
        glint = np.minimum(body * 1.35 + 25.0 * tau, 255.0)
        centre = (int(round(col)), int(round(row)))
        radius = int(min(limit, max(1, round(radius_px))))
        cv2.circle(img, centre, radius, tuple(float(v) for v in body), -1, cv2.LINE_AA)
        if radius >= 4:  # a highlight up-left so it reads as a ball
            hl = (int(round(col - radius_px * 0.35)), int(round(row - radius_px * 0.35)))
            cv2.circle(img, hl, max(1, radius // 3), tuple(float(v) for v in glint), -1, cv2.LINE_AA)
