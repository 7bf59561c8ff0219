"""JSON Schemas of the Foxglove well-known message types rovnav writes, in the form Foxglove
publishes them (github.com/foxglove/schemas, ``schemas/jsonschema/*.json``; fields as in the
foxglove-sdk's ``foxglove.messages``). A channel whose schema has one of these names
(``foxglove.CompressedImage``, ...) is drawn by Foxglove's and Lichtblick's Image, 3D and Map
panels.
"""

from __future__ import annotations

import json

COMPRESSED_IMAGE = "foxglove.CompressedImage"
POSE_IN_FRAME = "foxglove.PoseInFrame"
FRAME_TRANSFORM = "foxglove.FrameTransform"
LOCATION_FIX = "foxglove.LocationFix"
SCENE_UPDATE = "foxglove.SceneUpdate"

_TIME = {"type": "object", "title": "time",
         "properties": {"sec": {"type": "integer", "minimum": 0},
                        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}}
_DURATION = {"type": "object", "title": "duration",
             "properties": {"sec": {"type": "integer"},
                            "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}}


def _numbers(title: str, *names: str) -> dict:
    return {"type": "object", "title": title,
            "properties": {n: {"type": "number"} for n in names}}


_VECTOR3 = _numbers("foxglove.Vector3", "x", "y", "z")
_POINT3 = _numbers("foxglove.Point3", "x", "y", "z")
_QUATERNION = _numbers("foxglove.Quaternion", "x", "y", "z", "w")
_COLOR = _numbers("foxglove.Color", "r", "g", "b", "a")
_POSE = {"type": "object", "title": "foxglove.Pose",
         "properties": {"position": _VECTOR3, "orientation": _QUATERNION}}
_KEY_VALUE = {"type": "object", "title": "foxglove.KeyValuePair",
              "properties": {"key": {"type": "string"}, "value": {"type": "string"}}}


def _array(item: dict) -> dict:
    return {"type": "array", "items": item}


def _message(title: str, description: str, props: dict) -> dict:
    return {"title": title, "description": description, "type": "object", "properties": props}


_LINE = {"type": "object", "title": "foxglove.LinePrimitive", "properties": {
    "type": {"oneOf": [{"title": "LINE_STRIP", "const": 0}, {"title": "LINE_LOOP", "const": 1},
                       {"title": "LINE_LIST", "const": 2}]},
    "pose": _POSE, "thickness": {"type": "number"}, "scale_invariant": {"type": "boolean"},
    "points": _array(_POINT3), "color": _COLOR, "colors": _array(_COLOR),
    "indices": _array({"type": "integer", "minimum": 0})}}
_SPHERE = {"type": "object", "title": "foxglove.SpherePrimitive",
           "properties": {"pose": _POSE, "size": _VECTOR3, "color": _COLOR}}
_TEXT = {"type": "object", "title": "foxglove.TextPrimitive", "properties": {
    "pose": _POSE, "billboard": {"type": "boolean"}, "font_size": {"type": "number"},
    "scale_invariant": {"type": "boolean"}, "color": _COLOR, "text": {"type": "string"}}}
_ENTITY = {"type": "object", "title": "foxglove.SceneEntity", "properties": {
    "timestamp": _TIME, "frame_id": {"type": "string"}, "id": {"type": "string"},
    "lifetime": _DURATION, "frame_locked": {"type": "boolean"}, "metadata": _array(_KEY_VALUE),
    "arrows": _array({"type": "object"}), "cubes": _array({"type": "object"}),
    "spheres": _array(_SPHERE), "cylinders": _array({"type": "object"}),
    "lines": _array(_LINE), "triangles": _array({"type": "object"}),
    "texts": _array(_TEXT), "models": _array({"type": "object"})}}
_DELETION = {"type": "object", "title": "foxglove.SceneEntityDeletion", "properties": {
    "timestamp": _TIME,
    "type": {"oneOf": [{"title": "MATCHING_ID", "const": 0}, {"title": "ALL", "const": 1}]},
    "id": {"type": "string"}}}

SCHEMAS: dict[str, dict] = {
    COMPRESSED_IMAGE: _message(COMPRESSED_IMAGE, "A compressed image", {
        "timestamp": _TIME, "frame_id": {"type": "string"},
        "data": {"type": "string", "contentEncoding": "base64"},
        "format": {"type": "string"}}),
    POSE_IN_FRAME: _message(POSE_IN_FRAME, "A timestamped pose for an object in a reference "
                            "frame in 3D space", {
                                "timestamp": _TIME, "frame_id": {"type": "string"},
                                "pose": _POSE}),
    FRAME_TRANSFORM: _message(FRAME_TRANSFORM, "A transform between two reference frames in "
                              "3D space", {
                                  "timestamp": _TIME, "parent_frame_id": {"type": "string"},
                                  "child_frame_id": {"type": "string"},
                                  "translation": _VECTOR3, "rotation": _QUATERNION}),
    LOCATION_FIX: _message(LOCATION_FIX, "A navigation satellite fix for any Global Navigation "
                           "Satellite System", {
                               "timestamp": _TIME, "frame_id": {"type": "string"},
                               "latitude": {"type": "number"}, "longitude": {"type": "number"},
                               "altitude": {"type": "number"},
                               "position_covariance": {**_array({"type": "number"}),
                                                       "minItems": 9, "maxItems": 9},
                               "position_covariance_type": {"oneOf": [
                                   {"title": "UNKNOWN", "const": 0},
                                   {"title": "APPROXIMATED", "const": 1},
                                   {"title": "DIAGONAL_KNOWN", "const": 2},
                                   {"title": "KNOWN", "const": 3}]}}),
    SCENE_UPDATE: _message(SCENE_UPDATE, "An update to the entities displayed in a 3D scene", {
        "deletions": _array(_DELETION), "entities": _array(_ENTITY)}),
}


def schema_bytes(name: str) -> bytes:
    return json.dumps(SCHEMAS[name], sort_keys=True).encode("utf-8")
