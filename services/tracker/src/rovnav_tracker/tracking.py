"""Find and follow the vehicle in an overhead image (thesis 7.1): HSV threshold, CamShift.

Each frame is converted to HSV and thresholded (the thesis thresholded the V channel: the ROV
was much brighter than the water; hue and saturation bounds are there for other tanks). While
lost, the whole mask is searched and the largest blob of at least ``min_area_px`` is acquired:
its hue-saturation histogram is learnt and the search window set on it. While tracking, the
histogram's back-projection, gated by the threshold mask, is followed with ``cv2.CamShift``
(mean-shift with an adaptive window, after Bradski & Kaehler 2008, as the thesis's
``cvMeanShift``). The reported point is the centroid of the gated mask inside the window,
which is sub-pixel. The confidence is how much of the acquired area the window still holds
(the reference area follows slow changes of apparent size); below ``lost_confidence`` for ``lost_frames``
frames the target is declared lost and re-acquired by the full search.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from rovnav.config import param
from rovnav.errors import ConfigError


@dataclass(frozen=True)
class DetectorConfig:
    """Threshold and tracker settings, section ``[tracker]`` of the service's TOML."""

    v_min: int = param(160, min=0, max=255, help="V-channel threshold: pixels at least this bright "
                       "are the vehicle (the thesis's threshold)")
    v_max: int = param(255, min=0, max=255, help="upper V bound")
    s_min: int = param(0, min=0, max=255, help="lowest saturation")
    s_max: int = param(255, min=0, max=255, help="highest saturation")
    h_min: int = param(0, min=0, max=180, help="lowest hue (OpenCV 0..180)")
    h_max: int = param(180, min=0, max=180, help="highest hue (OpenCV 0..180)")
    min_area_px: int = param(60, min=1, max=1_000_000,
                             help="smallest blob acquired as the vehicle (markers are smaller)")
    lost_confidence: float = param(0.3, min=0.0, max=1.0, help="below this the frame counts as lost")
    lost_frames: int = param(3, min=1, max=1000, help="frames below lost_confidence before re-acquiring")
    pixel_sigma_px: float = param(1.0, unit="px", min=0.01, max=100.0,
                                  help="1-sigma noise of the detected point in the image")

    def check(self) -> None:
        for lo, hi in (("v_min", "v_max"), ("s_min", "s_max"), ("h_min", "h_max")):
            if getattr(self, lo) > getattr(self, hi):
                raise ConfigError(f"{lo} must not exceed {hi}")


@dataclass(frozen=True)
class Detection:
    """The target in one frame: centre (px), area (px), window [u, v, w, h], confidence."""

    u_px: float
    v_px: float
    area_px: float
    window: tuple[int, int, int, int]
    confidence: float
    valid: bool
    acquired: bool  # this frame was a fresh acquisition by the full search


_TERM = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 10, 0.5)


class BlobTracker:
    """Pure per-frame tracker: ``step(bgr) -> Detection | None`` (None: never found yet)."""

    def __init__(self, cfg: DetectorConfig | None = None):
        self.cfg = cfg or DetectorConfig()
        self.cfg.check()
        c = self.cfg
        self._lo = np.array([c.h_min, c.s_min, c.v_min], np.uint8)
        self._hi = np.array([c.h_max, c.s_max, c.v_max], np.uint8)
        self._hist: np.ndarray | None = None
        self._window: tuple[int, int, int, int] | None = None
        self._ref_area = 0.0
        self._low_frames = 0
        self._last: Detection | None = None
        self.acquisitions = 0

    @property
    def tracking(self) -> bool:
        return self._window is not None

    def mask(self, hsv: np.ndarray) -> np.ndarray:
        return cv2.inRange(hsv, self._lo, self._hi)

    def step(self, bgr: np.ndarray) -> Detection | None:
        if bgr.ndim != 3 or bgr.shape[2] != 3 or bgr.dtype != np.uint8:
            raise ValueError(f"frame must be (H, W, 3) uint8 BGR, got {bgr.shape} {bgr.dtype}")
        hsv = cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)
        mask = self.mask(hsv)
        if self._window is not None:
            found = self._follow(hsv, mask)
            if found is not None:
                self._last = found
                return found
        acquired = self._acquire(hsv, mask)
        if acquired is not None:
            self._last = acquired
            return acquired
        if self._last is None:
            return None
        last = self._last
        return Detection(last.u_px, last.v_px, 0.0, last.window, 0.0, False, False)

    def _acquire(self, hsv: np.ndarray, mask: np.ndarray) -> Detection | None:
        n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if n <= 1:
            return None
        areas = stats[1:, cv2.CC_STAT_AREA]
        best = int(np.argmax(areas)) + 1
        if stats[best, cv2.CC_STAT_AREA] < self.cfg.min_area_px:
            return None
        x, y, w, h = (int(v) for v in stats[best, :4])
        blob = (labels == best).astype(np.uint8) * 255
        hist = cv2.calcHist([hsv], [0, 1], blob, [30, 32], [0, 180, 0, 256])
        cv2.normalize(hist, hist, 0, 255, cv2.NORM_MINMAX)
        self._hist = hist
        self._window = _grow((x, y, w, h), 0.25, mask.shape)
        self._ref_area = float(stats[best, cv2.CC_STAT_AREA])
        self._low_frames = 0
        self.acquisitions += 1
        u, v, area = _centroid(mask, self._window)
        return Detection(u, v, area, self._window, 1.0, True, True)

    def _follow(self, hsv: np.ndarray, mask: np.ndarray) -> Detection | None:
        start = self._window
        if start is None or self._hist is None:
            return None
        back = cv2.calcBackProject([hsv], [0, 1], self._hist, [0, 180, 0, 256], 1)
        back = cv2.bitwise_and(back, mask)
        _, window = cv2.CamShift(back, start, _TERM)
        window = _grow(tuple(int(v) for v in window), 0.25, mask.shape)  # type: ignore[arg-type]
        if window[2] < 2 or window[3] < 2:
            return self._lose()
        u, v, area = _centroid(mask, window)
        # The share of the acquired area the window still holds: a hull half hidden (a wave, a
        # reflection taking over) or drifting out of the frame loses confidence.
        confidence = float(min(1.0, area / max(1.0, self._ref_area)))
        if area <= 0 or confidence < self.cfg.lost_confidence:
            self._low_frames += 1
            if self._low_frames >= self.cfg.lost_frames or area <= 0:
                return self._lose()
        else:
            self._low_frames = 0
        self._window = window
        if area >= self._ref_area * 0.5:
            # Follow slow changes of apparent size (perspective across the tank).
            self._ref_area = 0.9 * self._ref_area + 0.1 * area
        return Detection(u, v, area, window, confidence, True, False)

    def _lose(self) -> Detection | None:
        self._window = None
        self._hist = None
        return None


def _grow(window: tuple[int, int, int, int], share: float,
          shape: tuple[int, ...]) -> tuple[int, int, int, int]:
    """``window`` enlarged by ``share`` of its size on every side, clipped to the image."""
    x, y, w, h = window
    dx, dy = int(math.ceil(w * share)), int(math.ceil(h * share))
    x0, y0 = max(0, x - dx), max(0, y - dy)
    x1, y1 = min(shape[1], x + w + dx), min(shape[0], y + h + dy)
    return (x0, y0, max(0, x1 - x0), max(0, y1 - y0))


def _centroid(mask: np.ndarray, window: tuple[int, int, int, int]) -> tuple[float, float, float]:
    """(u, v, area) of the mask inside the window; OpenCV's convention: pixel (i, j) is centred
    on column i, row j (the same convention as cv2.warpPerspective and the calibration)."""
    x, y, w, h = window
    m = cv2.moments(mask[y:y + h, x:x + w], binaryImage=True)
    if m["m00"] <= 0:
        return (x + w / 2.0, y + h / 2.0, 0.0)
    return (x + m["m10"] / m["m00"], y + m["m01"] / m["m00"], float(m["m00"]))
