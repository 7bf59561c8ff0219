"""The simulated world the front camera looks at: seabed texture, rocks, markers and a target.

The seabed is a flat plane at ``seabed_depth_m`` (T frame, z down). Its appearance is one
texture image covering a square ``tile_m`` on a side, centred on the T-frame origin, with
``texture_res_m`` metres per texel; outside that square it repeats (the renderer wraps), which
is far beyond what the camera sees through murky water. Rocks and markers are painted into the
texture at fixed world positions, so they move through the picture as the vehicle moves.
Everything is seeded: the same :class:`Scene` always gives the same texture.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

# BGR colours (OpenCV order).
SAND_BGR = (120.0, 150.0, 160.0)
ROCK_BGR = (55.0, 60.0, 62.0)
MARKER_BGR = (235.0, 235.0, 235.0)
TAPE_BGR = (40.0, 200.0, 230.0)  # a yellow survey tape along the north axis


@dataclass(frozen=True)
class Scene:
    """World parameters. Positions are T frame (x north, y east, z down), metres."""

    seabed_depth_m: float = 3.0
    attenuation_per_m: float = 0.28  # beam attenuation of murky harbour water; ~3/c = 11 m visibility
    daylight_decay_per_m: float = 0.12  # how fast ambient light fades with depth
    water_bgr: tuple[float, float, float] = (95.0, 110.0, 60.0)  # murky green-blue at the surface
    target_ned_m: tuple[float, float, float] = (5.0, 0.0, 2.4)
    target_radius_m: float = 0.3
    target_bgr: tuple[float, float, float] = (0.0, 120.0, 255.0)  # bright orange buoy
    markers_ned_m: tuple[tuple[float, float], ...] = ((3.0, 0.0), (5.0, 3.0), (5.0, -3.0),
                                                     (10.0, 0.0), (0.0, 5.0), (-5.0, 0.0))
    marker_size_m: float = 0.5
    rocks_n: int = 400
    tile_m: float = 64.0
    texture_res_m: float = 0.03125  # 2048 texels across a 64 m tile
    seed: int = 7


def _noise(rng: np.random.Generator, n: int, cells: int) -> np.ndarray:
    """Smooth value noise in [-1, 1], n x n float32, from a cells x cells random grid."""
    small = rng.uniform(-1.0, 1.0, (cells, cells)).astype(np.float32)
    return cv2.resize(small, (n, n), interpolation=cv2.INTER_CUBIC)


def world_to_texel(scene: Scene, x_m: float, y_m: float) -> tuple[float, float]:
    """(column, row) of the texel under world point (x north, y east); north is up."""
    n = round(scene.tile_m / scene.texture_res_m)
    return (y_m / scene.texture_res_m + n / 2.0, -x_m / scene.texture_res_m + n / 2.0)


def build_texture(scene: Scene) -> np.ndarray:
    """The seabed texture, (n, n, 3) uint8 BGR, n = tile_m / texture_res_m."""
    n = round(scene.tile_m / scene.texture_res_m)
    rng = np.random.default_rng(scene.seed)
    # Sand: a few octaves of value noise modulating the sand colour, plus ripples.
    shade = (0.5 * _noise(rng, n, 16) + 0.3 * _noise(rng, n, 64) + 0.2 * _noise(rng, n, 256))
    rows = np.arange(n, dtype=np.float32)[:, None]
    ripples = 0.05 * np.sin(rows * scene.texture_res_m * 2.0 * np.pi / 0.4 + 3.0 * _noise(rng, n, 8))
    gain = 1.0 + 0.25 * shade + ripples
    tex = np.clip(gain[..., None] * np.array(SAND_BGR, np.float32), 0, 255).astype(np.uint8)

    px_per_m = 1.0 / scene.texture_res_m
    for _ in range(scene.rocks_n):
        x_m, y_m = rng.uniform(-scene.tile_m / 2, scene.tile_m / 2, 2)
        radius_m = rng.uniform(0.08, 0.45)
        col, row = world_to_texel(scene, x_m, y_m)
        tone = rng.uniform(0.6, 1.3)
        color = tuple(float(min(255.0, c * tone)) for c in ROCK_BGR)
        axes = (max(1, int(radius_m * px_per_m)), max(1, int(radius_m * px_per_m * rng.uniform(0.5, 1.0))))
        cv2.ellipse(tex, (int(col), int(row)), axes, float(rng.uniform(0, 180)), 0, 360, color, -1,
                    cv2.LINE_AA)

    # A survey tape along the north axis from the origin: an easy cue for heading.
    c0, r0 = world_to_texel(scene, 0.0, 0.0)
    c1, r1 = world_to_texel(scene, 20.0, 0.0)
    cv2.line(tex, (int(c0), int(r0)), (int(c1), int(r1)), TAPE_BGR, max(1, int(0.05 * px_per_m)))

    # Markers: white squares with a black cross, easy to track.
    half = int(scene.marker_size_m * px_per_m / 2)
    for x_m, y_m in scene.markers_ned_m:
        col, row = (int(v) for v in world_to_texel(scene, x_m, y_m))
        cv2.rectangle(tex, (col - half, row - half), (col + half, row + half), MARKER_BGR, -1)
        thick = max(1, half // 5)
        cv2.line(tex, (col - half, row), (col + half, row), (20, 20, 20), thick)
        cv2.line(tex, (col, row - half), (col, row + half), (20, 20, 20), thick)
    # A light blur: the grabber's composite video is soft, and it tames distant aliasing.
    return cv2.GaussianBlur(tex, (3, 3), 0)
