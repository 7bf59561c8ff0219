"""Pixel <-> metres through a plane homography from reference points (thesis Appendix C).

The thesis writes the mapping from world (X, Y) in the plane of motion to the image (u, v) as
``s [u v 1]^T = C [X Y 1]^T`` (C.2), solves C from four marker pairs (C.7) and recovers world
coordinates with ``C^-1`` (C.9). Here ``cv2.findHomography`` solves the same C (least squares
over four or more pairs), and a calibration is refused unless it is well posed: at least four
pairs, no three markers (of four) on one line, and an RMS reprojection error in metres below a
threshold. World coordinates are the T frame (x north, y east) of the plane the vehicle moves in.
"""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import cv2
import numpy as np

from rovnav.errors import ConfigError

DEFAULT_MAX_ERROR_M = 0.05
# A triangle of markers thinner than this share of the spread's square is "on one line".
_COLLINEAR_RATIO = 1e-3


class CalibrationError(ConfigError):
    """A calibration that cannot be used; the message says why."""


@dataclass(frozen=True)
class PointPair:
    u_px: float
    v_px: float
    x_m: float
    y_m: float


@dataclass(frozen=True)
class Calibration:
    """A checked homography. ``world_from_pixel`` maps [u, v, 1] to s [x, y, 1]."""

    pairs: tuple[PointPair, ...]
    pixel_from_world: np.ndarray = field(repr=False)  # the thesis's C, C33 = 1
    world_from_pixel: np.ndarray = field(repr=False)
    errors_m: tuple[float, ...]  # per pair: |C^-1 (u, v) - (x, y)|
    errors_px: tuple[float, ...]  # per pair: |C (x, y) - (u, v)|
    image_size: tuple[int, int] = (0, 0)  # (width, height) the points were taken on; 0 unknown

    @property
    def rms_error_m(self) -> float:
        return float(math.sqrt(np.mean(np.square(self.errors_m))))

    @property
    def rms_error_px(self) -> float:
        return float(math.sqrt(np.mean(np.square(self.errors_px))))

    def to_world(self, u_px: float, v_px: float) -> tuple[float, float]:
        """(x_m, y_m) of an image point (C.9)."""
        return _apply(self.world_from_pixel, u_px, v_px)

    def to_pixel(self, x_m: float, y_m: float) -> tuple[float, float]:
        """(u_px, v_px) of a plane point (C.3, C.4)."""
        return _apply(self.pixel_from_world, x_m, y_m)

    def metres_per_pixel(self, u_px: float, v_px: float) -> float:
        """Local scale at an image point: the geometric mean of the Jacobian's singular values,
        so a 1-pixel isotropic error is about this many metres."""
        h = self.world_from_pixel
        w = h[2, 0] * u_px + h[2, 1] * v_px + h[2, 2]
        x, y = self.to_world(u_px, v_px)
        jac = np.array([[h[0, 0] - x * h[2, 0], h[0, 1] - x * h[2, 1]],
                        [h[1, 0] - y * h[2, 0], h[1, 1] - y * h[2, 1]]]) / w
        return float(math.sqrt(abs(np.linalg.det(jac))))

    def summary(self) -> dict[str, Any]:
        return {"points": len(self.pairs), "rms_error_m": round(self.rms_error_m, 5),
                "rms_error_px": round(self.rms_error_px, 3),
                "max_error_m": round(max(self.errors_m), 5),
                "pixel_from_world": [[round(float(v), 6) for v in row] for row in self.pixel_from_world]}


def _apply(h: np.ndarray, a: float, b: float) -> tuple[float, float]:
    p = h @ np.array([a, b, 1.0])
    if abs(p[2]) < 1e-12:
        raise ValueError(f"point ({a}, {b}) maps to infinity (on the horizon line)")
    return float(p[0] / p[2]), float(p[1] / p[2])


def _check_spread(points: np.ndarray, what: str) -> None:
    centred = points - points.mean(axis=0)
    spread2 = float(np.sum(centred ** 2)) / len(points)
    if spread2 < 1e-12:
        raise CalibrationError(f"the {what} points all coincide")
    s = np.linalg.svd(centred, compute_uv=False)
    if s[-1] / s[0] < math.sqrt(_COLLINEAR_RATIO):
        raise CalibrationError(f"the {what} points are collinear: a line gives no homography")
    if len(points) == 4:
        # With exactly four pairs every marker counts: three on a line leave C undetermined.
        for i, j, k in itertools.combinations(range(4), 3):
            a, b, c = points[i], points[j], points[k]
            (ux, uy), (vx, vy) = b - a, c - a
            area = abs(float(ux * vy - uy * vx)) / 2.0
            if area < _COLLINEAR_RATIO * spread2:
                raise CalibrationError(f"{what} points {i + 1}, {j + 1} and {k + 1} are collinear; "
                                       "with four pairs no three may lie on one line")


def calibrate(pairs: Sequence[PointPair], max_error_m: float = DEFAULT_MAX_ERROR_M,
              image_size: tuple[int, int] = (0, 0)) -> Calibration:
    """The homography of ``pairs``; CalibrationError naming the reason if it is refused."""
    if not math.isfinite(max_error_m) or max_error_m <= 0:
        raise CalibrationError(f"max_error_m must be a positive number of metres, got {max_error_m}")
    if len(pairs) < 4:
        raise CalibrationError(f"too few points: {len(pairs)} pairs given, a homography needs at least 4")
    px = np.array([[p.u_px, p.v_px] for p in pairs], np.float64)
    world = np.array([[p.x_m, p.y_m] for p in pairs], np.float64)
    if not (np.all(np.isfinite(px)) and np.all(np.isfinite(world))):
        raise CalibrationError("every point needs finite u_px, v_px, x_m, y_m")
    _check_spread(px, "image")
    _check_spread(world, "world")
    c, _ = cv2.findHomography(world, px, 0)  # all points, least squares: no outlier rejection
    if c is None or not np.all(np.isfinite(c)) or abs(np.linalg.det(c)) < 1e-12:
        raise CalibrationError("the points give no invertible homography")
    c = c / c[2, 2]
    inv = np.linalg.inv(c)
    errors_m, errors_px = [], []
    for p in pairs:
        x, y = _apply(inv, p.u_px, p.v_px)
        u, v = _apply(c, p.x_m, p.y_m)
        errors_m.append(math.hypot(x - p.x_m, y - p.y_m))
        errors_px.append(math.hypot(u - p.u_px, v - p.v_px))
    cal = Calibration(tuple(pairs), c, inv, tuple(errors_m), tuple(errors_px), image_size)
    if cal.rms_error_m > max_error_m:
        worst = int(np.argmax(errors_m))
        raise CalibrationError(f"reprojection error {cal.rms_error_m:.3f} m RMS is above the limit "
                               f"{max_error_m:.3f} m (worst: point {worst + 1}, "
                               f"{errors_m[worst]:.3f} m): check the points")
    return cal


def _number(entry: dict, name: str, where: str) -> float:
    value = entry.get(name)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise CalibrationError(f"{where}: {name} must be a finite number, got {value!r}")
    return float(value)


def from_mapping(data: dict, where: str = "calibration") -> Calibration:
    """A calibration from the ``[calibration]`` table of a TOML file (see the README)."""
    section = data.get("calibration", data)
    if not isinstance(section, dict):
        raise CalibrationError(f"{where}: [calibration] must be a table")
    points = section.get("points")
    if not isinstance(points, list):
        raise CalibrationError(f"{where}: needs [[calibration.points]] entries with u_px, v_px, x_m, y_m")
    pairs = []
    for i, entry in enumerate(points, 1):
        if not isinstance(entry, dict):
            raise CalibrationError(f"{where}: point {i} must be a table")
        pairs.append(PointPair(*(_number(entry, n, f"{where} point {i}")
                                 for n in ("u_px", "v_px", "x_m", "y_m"))))
    max_error_m = section.get("max_error_m", DEFAULT_MAX_ERROR_M)
    if isinstance(max_error_m, bool) or not isinstance(max_error_m, (int, float)):
        raise CalibrationError(f"{where}: max_error_m must be a number of metres")
    size = (int(section.get("image_width", 0)), int(section.get("image_height", 0)))
    return calibrate(pairs, float(max_error_m), size)


PACKAGED = Path(__file__).with_name("calibrations")


def resolve_path(name: str | Path) -> Path:
    """``name`` if it is a file; else a calibration shipped with the package (``sim-overhead``:
    the simulator's overhead camera, written by ``python -m rovnav_sim.camera.overhead``)."""
    path = Path(name)
    if path.is_file() or path.suffix or len(path.parts) != 1:
        return path
    packaged = PACKAGED / f"{name}.toml"
    return packaged if packaged.is_file() else path


def load_calibration(path: str | Path) -> Calibration:
    """Read and check a calibration TOML file (or a packaged one by name, see
    :func:`resolve_path`); CalibrationError (a ConfigError) if unusable."""
    path = resolve_path(path)
    try:
        data = tomllib.loads(Path(path).read_text())
    except OSError as err:
        raise CalibrationError(f"cannot read calibration {path}: {err}") from err
    except tomllib.TOMLDecodeError as err:
        raise CalibrationError(f"calibration {path} is not valid TOML: {err}") from err
    return from_mapping(data, str(path))


def to_toml(pairs: Sequence[PointPair], max_error_m: float = DEFAULT_MAX_ERROR_M,
            image_size: tuple[int, int] = (0, 0), comment: str = "") -> str:
    """The TOML text :func:`load_calibration` reads."""
    lines = [f"# {line}" for line in comment.splitlines()] if comment else []
    lines += ["[calibration]", f"max_error_m = {max_error_m}"]
    if image_size[0] and image_size[1]:
        lines += [f"image_width = {image_size[0]}", f"image_height = {image_size[1]}"]
    for p in pairs:
        lines += ["", "[[calibration.points]]", f"u_px = {p.u_px:.3f}", f"v_px = {p.v_px:.3f}",
                  f"x_m = {p.x_m:.4f}", f"y_m = {p.y_m:.4f}"]
    return "\n".join(lines) + "\n"
