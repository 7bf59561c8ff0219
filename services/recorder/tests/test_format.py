"""The recording format: JSON Foxglove reads, exact replay payloads, old msgpack files, commits."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import jsonschema
import pytest
from mcap.reader import make_reader

from rovnav.messages import EstimatorState, PilotStatus, VideoFrame, decode, encode, pack
from rovnav_recorder import foxglove_schemas as fx
from rovnav_recorder.foxglove_view import quaternion
from rovnav_recorder.jsonform import from_json, to_json
from rovnav_recorder.mcapfile import RecordingWriter, read_recording
from rovnav_recorder.recover import recover

DATA = Path(__file__).parent / "data"
STATE = "rov/videoray/estimator/state"


def sample_set() -> list[tuple[str, bytes]]:
    state = EstimatorState(t=12.5, seq=3, roll_rad=0.1, pitch_rad=-0.05, yaw_rad=7.0, x_m=1.5,
                           y_m=-2.0, z_m=3.0, covariance_diag=[1.0, math.nan, 0.0, 0, 0, 0],
                           lat_deg=59.9, lon_deg=10.7)
    status = PilotStatus(t=12.5, seq=1, mode="idle", mission_name="", waypoint_index=0,
                         waypoints_total=0, mission_complete=False)  # state_age_s = inf
    frame = VideoFrame(t=12.5, seq=9, camera="front", width=4, height=2, jpeg=b"\xff\xd8\x00j")
    return [(STATE, encode(state)), ("rov/videoray/pilot/status", encode(status)),
            ("rov/videoray/video/front/jpeg", encode(frame)),
            ("rov/videoray/thirdparty/blob", bytes([1, 0xFF, 0x00, 0xC1])),  # not msgpack
            ("rov/videoray/thirdparty/intkeys", pack({1: "a"})),  # no JSON form
            ("rov/videoray/thirdparty/map", pack({"b": b"\x00", "x": [-math.inf]})),
            (STATE, pack({"t": 1.0, "seq": 0}))]  # not a whole EstimatorState


def write(path: Path, samples, **kw) -> None:
    writer = RecordingWriter(path, **kw)
    for i, (key, payload) in enumerate(samples):
        writer.add(key, payload, 1_000_000_000 + i * 1_000_000)
    writer.add_mission("videoray", {"name": "box", "waypoints": [
        {"x_m": 0.0, "y_m": 0.0, "z_m": 1.0, "radius_m": 0.5},
        {"x_m": 5.0, "y_m": 0.0, "z_m": 1.0, "radius_m": 0.5}]}, 2_000_000_000)
    writer.close()


def test_json_form_round_trips_bytes_and_non_finite_floats():
    payload = pack({"a": math.inf, "b": [1.0, math.nan, {"c/d": -math.inf}], "raw": b"\x00\xff"})
    text = to_json(payload)
    doc = json.loads(text)  # strict JSON: no Infinity/NaN tokens
    assert doc["a"] is None and doc["b"][1] is None and doc["raw"] == "AP8="
    assert doc["_restore"] == {"nonfinite": {"/a": "inf", "/b/1": "nan", "/b/2/c~1d": "-inf"},
                               "bytes": ["/raw"]}
    back = from_json(text)
    assert back["a"] == math.inf and math.isnan(back["b"][1]) and back["b"][2]["c/d"] == -math.inf
    assert back["raw"] == b"\x00\xff"
    assert to_json(pack({1: 2})) is None and to_json(b"\xc1") is None and to_json(pack([1])) is None


def test_every_message_validates_and_replays_the_published_bytes(tmp_path):
    path = tmp_path / "rec.mcap"
    samples = sample_set()
    write(path, samples)
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.chunk_indexes
        names = {s.name for s in summary.schemas.values()}
        count = 0
        for schema, channel, message in reader.iter_messages():
            assert channel.message_encoding == "json"
            doc = json.loads(message.data)
            if schema is not None:
                assert schema.encoding == "jsonschema"
                jsonschema.validate(doc, json.loads(schema.data))
            count += 1
    assert {fx.COMPRESSED_IMAGE, fx.POSE_IN_FRAME, fx.FRAME_TRANSFORM, fx.LOCATION_FIX,
            fx.SCENE_UPDATE, "rovnav.messages.EstimatorState",
            "rovnav.messages.PilotStatus"} <= names
    assert "rovnav.messages.VideoFrame" not in names  # video is the CompressedImage
    assert count == len(samples) + 3 + 1  # pose, tf, fix of the state; the mission scene
    replayed = [(s.key, s.payload) for s in read_recording(path)]
    assert replayed == samples  # derived channels are not published again
    assert decode(PilotStatus, replayed[1][1]).state_age_s == math.inf


def test_a_bad_schema_shape_is_caught(tmp_path):
    """The validation above can fail: a JSON number where the schema wants an integer."""
    schema = json.loads(json.dumps(fx.SCHEMAS[fx.COMPRESSED_IMAGE]))
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"timestamp": {"sec": 1.5, "nsec": 0}}, schema)


def test_old_msgpack_recordings_still_replay():
    """A file written by the msgpack-layout recorder (one msgpack channel per key)."""
    path = DATA / "msgpack-layout-v1.mcap"
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert {c.message_encoding for c in summary.channels.values()} == {"msgpack"}
    samples = list(read_recording(path))
    states = [decode(EstimatorState, s.payload) for s in samples if s.key == STATE]
    assert [s.x_m for s in states] == [float(i) for i in range(10)]
    assert samples[-1].payload == bytes([1, 0xFF, 0, 0xC1])


def test_quaternion_matches_scipy():
    from scipy.spatial.transform import Rotation

    for r, p, y in ((0.1, -0.2, 2.5), (0.0, 0.0, -3.0), (1.0, 0.4, 0.3)):
        q = quaternion(r, p, y)
        ref = Rotation.from_euler("ZYX", [y, p, r]).as_quat()  # x, y, z, w
        assert [q["x"], q["y"], q["z"], q["w"]] == pytest.approx(list(ref), abs=1e-12) or \
            [q["x"], q["y"], q["z"], q["w"]] == pytest.approx(list(-ref), abs=1e-12)


def test_well_known_schemas_have_the_fields_of_the_foxglove_sdk():
    """Field names checked against the foxglove-sdk's own message definitions."""
    messages = pytest.importorskip("foxglove.messages")
    descriptor_pb2 = pytest.importorskip("google.protobuf.descriptor_pb2")
    for name, doc in fx.SCHEMAS.items():
        short = name.split(".")[1]
        files = descriptor_pb2.FileDescriptorSet.FromString(
            getattr(messages, short).get_schema().data)
        fields = {f.name for file in files.file for m in file.message_type if m.name == short
                  for f in m.field}
        assert set(doc["properties"]) <= fields, (name, set(doc["properties"]) - fields)


def test_each_commit_leaves_a_readable_file(tmp_path):
    path, copy = tmp_path / "live.mcap", tmp_path / "copy.mcap"
    writer = RecordingWriter(path, flush_period_s=0)  # commits only when asked
    shutil.copy(path, copy)
    assert list(read_recording(copy)) == []  # a valid empty file from the start
    for i in range(5):
        writer.add(STATE, pack({"t": i, "seq": i}), 1_000 + i)
    writer.flush()
    writer.add(STATE, pack({"t": 9, "seq": 9}), 2_000)  # not committed yet
    shutil.copy(path, copy)  # what a SIGKILL now would leave
    with open(copy, "rb") as f:
        got = [m.log_time for _s, _c, m in make_reader(f).iter_messages()]
    assert got == [1_000 + i for i in range(5)]
    writer.close()
    assert len(list(read_recording(path))) == 6


def test_recover_rewrites_a_torn_file_with_a_summary(tmp_path):
    path = tmp_path / "rec.mcap"
    writer = RecordingWriter(path, flush_period_s=0)
    for i in range(40):
        writer.add(STATE, pack({"t": i, "seq": i, "pad": "x" * 200}), 1_000 + i)
        if i % 10 == 9:
            writer.flush()
    writer.close()
    data = path.read_bytes()
    torn = tmp_path / "torn.mcap"
    torn.write_bytes(data[: len(data) * 3 // 5])  # cut inside the data section
    with pytest.raises(Exception), open(torn, "rb") as f:  # noqa: B017 - unreadable as it is
        list(make_reader(f).iter_messages())
    result = recover(torn)
    assert not result.complete and 0 < result.messages < 40
    with open(torn, "rb") as f:
        reader = make_reader(f)
        assert reader.get_summary().chunk_indexes
        assert [m.log_time for _s, _c, m in reader.iter_messages()] == \
            [1_000 + i for i in range(result.messages)]
    assert recover(torn).complete


WRITER_SCRIPT = """
import sys, time
from rovnav.messages import pack
from rovnav_recorder.mcapfile import RecordingWriter
writer = RecordingWriter(sys.argv[1])
print("ready", flush=True)
i = 0
while True:
    writer.add("rov/videoray/estimator/state", pack({"t": time.time(), "seq": i}), time.time_ns())
    i += 1
    time.sleep(0.005)
"""


def test_a_writer_killed_with_sigkill_loses_at_most_the_last_second(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    path = tmp_path / "killed.mcap"
    proc = subprocess.Popen([sys.executable, "-c", WRITER_SCRIPT, str(path)],
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(3.0)
        killed_ns = time.time_ns()
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
    with open(path, "rb") as f:  # the ordinary reader, on the file as the kill left it
        log_times = [m.log_time for _s, _c, m in make_reader(f).iter_messages()]
    lost_s = (killed_ns - max(log_times)) / 1e9
    assert len(log_times) > 100 and lost_s <= 1.0, lost_s


def test_recover_command_exit_codes(tmp_path, capsys):
    from rovnav_recorder.main import record_main

    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"\x00not mcap" * 50)
    assert record_main(["--recover", str(junk)]) == 1
    assert "junk.mcap" in capsys.readouterr().err
    good = tmp_path / "good.mcap"
    write(good, sample_set()[:2])
    out = tmp_path / "out.mcap"
    assert record_main(["--recover", str(good), "--out", str(out)]) == 0
    assert "the input was complete" in capsys.readouterr().out
    assert [s.payload for s in read_recording(out)] == [p for _k, p in sample_set()[:2]]
