"""What Foxglove draws of a rovnav sample: the well-known messages derived from it (pure).

- ``video/<camera>/jpeg`` is *recorded as* a ``foxglove.CompressedImage`` (no second copy of
  the JPEG): the VideoFrame's other fields ride along in ``_rovnav`` so replay rebuilds the
  payload exactly (:func:`video_payload`).
- ``estimator/state`` adds a ``foxglove.PoseInFrame`` (``rov/<v>/foxglove/pose``) and a
  ``foxglove.FrameTransform`` T -> ``<v>/BODY`` (``rov/<v>/foxglove/tf``); with finite
  ``lat_deg``/``lon_deg`` (an estimator with a geodetic origin) a ``foxglove.LocationFix``
  (``rov/<v>/foxglove/fix``).
- ``sim/truth`` adds a transform T -> ``<v>/BODY_truth`` on the same ``tf`` topic.
- the pilot's mission (its ``mission`` RPC reply) becomes a ``foxglove.SceneUpdate``
  (``rov/<v>/foxglove/mission``): the path as a line strip, each waypoint's acceptance radius as
  a sphere.

Frames: T is the thesis's mission frame (x north, y east, z down, m); BODY is x forward, y
starboard, z down. Rotations are the ZYX (yaw, pitch, roll) Euler angles as quaternions.
"""

from __future__ import annotations

import base64
import math
from dataclasses import dataclass
from typing import Any

from rovnav.errors import MessageError
from rovnav.messages import VideoFrame, from_dict

from rovnav_recorder import foxglove_schemas as fx
from rovnav_recorder.jsonform import NotJson, from_json_value, json_value

WORLD_FRAME = "T"
DERIVED = "foxglove"  # rov/<v>/foxglove/...: derived channels, never published again


@dataclass(frozen=True)
class Derived:
    topic: str
    schema: str  # a foxglove well-known schema name
    doc: dict


def timestamp(t_s: float) -> dict:
    """Foxglove's ``{sec, nsec}`` of ``t_s`` seconds (>= 0)."""
    ns = max(0, int(round(t_s * 1e9)))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def quaternion(roll_rad: float, pitch_rad: float, yaw_rad: float) -> dict:
    """The unit quaternion of ZYX Euler angles (rotation BODY -> T)."""
    cr, sr = math.cos(roll_rad / 2), math.sin(roll_rad / 2)
    cp, sp = math.cos(pitch_rad / 2), math.sin(pitch_rad / 2)
    cy, sy = math.cos(yaw_rad / 2), math.sin(yaw_rad / 2)
    return {"x": sr * cp * cy - cr * sp * sy, "y": cr * sp * cy + sr * cp * sy,
            "z": cr * cp * sy - sr * sp * cy, "w": cr * cp * cy + sr * sp * sy}


def _finite(value: dict, *names: str) -> bool:
    return all(isinstance(value.get(n), (int, float)) and not isinstance(value.get(n), bool)
               and math.isfinite(value[n]) for n in names)


def _stamp(value: dict, log_time_ns: int) -> dict:
    t = value.get("t")
    if isinstance(t, (int, float)) and not isinstance(t, bool) and math.isfinite(t) and t >= 0:
        return timestamp(float(t))
    return timestamp(log_time_ns / 1e9)


def _pose(value: dict) -> dict:
    return {"position": {"x": float(value["x_m"]), "y": float(value["y_m"]),
                         "z": float(value["z_m"])},
            "orientation": quaternion(value["roll_rad"], value["pitch_rad"], value["yaw_rad"])}


def _transform(value: dict, stamp: dict, child: str) -> dict:
    pose = _pose(value)
    return {"timestamp": stamp, "parent_frame_id": WORLD_FRAME, "child_frame_id": child,
            "translation": pose["position"], "rotation": pose["orientation"]}


def _location(value: dict, stamp: dict, vehicle: str) -> dict:
    cov = value.get("position_cov_m2")
    pxx = pxy = pyy = 0.0
    if isinstance(cov, list) and len(cov) == 3 and all(
            isinstance(c, (int, float)) and math.isfinite(c) for c in cov):
        pxx, pxy, pyy = (float(c) for c in cov)
    # ENU row-major; the vertical variance is not estimated here
    covariance = [pyy, pxy, 0.0, pxy, pxx, 0.0, 0.0, 0.0, 0.0]
    return {"timestamp": stamp, "frame_id": f"{vehicle}/BODY",
            "latitude": float(value["lat_deg"]), "longitude": float(value["lon_deg"]),
            "altitude": -float(value["z_m"]) if _finite(value, "z_m") else 0.0,
            "position_covariance": covariance, "position_covariance_type": 1}


_POSE_FIELDS = ("x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad")


def derived(vehicle: str, suffix: str, value: Any, log_time_ns: int) -> list[Derived]:
    """The extra well-known messages of one decoded sample on ``rov/<vehicle>/<suffix>``."""
    if not isinstance(value, dict) or suffix not in ("estimator/state", "sim/truth"):
        return []
    if not _finite(value, *_POSE_FIELDS):
        return []
    base = f"rov/{vehicle}/{DERIVED}"
    stamp = _stamp(value, log_time_ns)
    if suffix == "sim/truth":
        return [Derived(f"{base}/tf", fx.FRAME_TRANSFORM,
                        _transform(value, stamp, f"{vehicle}/BODY_truth"))]
    out = [Derived(f"{base}/pose", fx.POSE_IN_FRAME,
                   {"timestamp": stamp, "frame_id": WORLD_FRAME, "pose": _pose(value)}),
           Derived(f"{base}/tf", fx.FRAME_TRANSFORM,
                   _transform(value, stamp, f"{vehicle}/BODY"))]
    if _finite(value, "lat_deg", "lon_deg"):
        out.append(Derived(f"{base}/fix", fx.LOCATION_FIX, _location(value, stamp, vehicle)))
    return out


def video_image(value: Any) -> dict | None:
    """The CompressedImage of a VideoFrame map, None if it is not a valid VideoFrame."""
    try:
        frame = from_dict(VideoFrame, value)
        rest = json_value({**value, "jpeg": None})
    except (MessageError, NotJson):
        return None
    return {"timestamp": timestamp(frame.t) if math.isfinite(frame.t) else timestamp(0.0),
            "frame_id": frame.camera, "data": base64.b64encode(frame.jpeg).decode("ascii"),
            "format": "jpeg", "_rovnav": rest}


def video_payload(doc: dict) -> dict:
    """The VideoFrame map a recorded CompressedImage stands for."""
    rest = doc.get("_rovnav")
    if not isinstance(rest, dict):
        raise MessageError("a recorded CompressedImage lacks _rovnav (not a rovnav recording)")
    value = from_json_value(rest)
    try:
        value["jpeg"] = base64.b64decode(doc.get("data", ""), validate=True)
    except (ValueError, TypeError) as err:
        raise MessageError(f"CompressedImage data is not base64: {err}") from err
    return value


def _color(r: float, g: float, b: float, a: float = 1.0) -> dict:
    return {"r": r, "g": g, "b": b, "a": a}


def mission_scene(vehicle: str, mission: dict, t_s: float) -> Derived | None:
    """The SceneUpdate of a ``mission`` RPC reply (``name``, ``waypoints``); None if it has
    no usable waypoints."""
    points, spheres = [], []
    for w in mission.get("waypoints") or []:
        if not isinstance(w, dict) or not _finite(w, "x_m", "y_m", "z_m"):
            continue
        p = {"x": float(w["x_m"]), "y": float(w["y_m"]), "z": float(w["z_m"])}
        points.append(p)
        d = 2 * float(w["radius_m"]) if _finite(w, "radius_m") else 0.5
        spheres.append({"pose": {"position": p, "orientation": quaternion(0, 0, 0)},
                        "size": {"x": d, "y": d, "z": d}, "color": _color(1, 0.3, 0.2, 0.3)})
    if not points:
        return None
    stamp = timestamp(t_s)
    entity = {"timestamp": stamp, "frame_id": WORLD_FRAME, "id": "mission",
              "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False,
              "metadata": [{"key": "name", "value": str(mission.get("name", ""))}],
              "arrows": [], "cubes": [], "spheres": spheres, "cylinders": [],
              "lines": [{"type": 0, "pose": {"position": {"x": 0, "y": 0, "z": 0},
                                             "orientation": quaternion(0, 0, 0)},
                         "thickness": 0.05, "scale_invariant": False, "points": points,
                         "color": _color(1, 0.3, 0.2), "colors": [], "indices": []}],
              "triangles": [], "texts": [], "models": []}
    return Derived(f"rov/{vehicle}/{DERIVED}/mission", fx.SCENE_UPDATE,
                   {"deletions": [], "entities": [entity]})
