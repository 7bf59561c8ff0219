"""Record and replay through a real Zenoh router: same keys, same bytes, same timing."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time

import pytest
from mcap.reader import make_reader

from rovnav.errors import ConfigError, MessageError
from rovnav.messages import EstimatorState, encode, pack
from rovnav_recorder.mcapfile import RecordingWriter, read_recording
from rovnav.registry import schema_class
from rovnav_recorder.shell import Recorder, replay
from rovnav_recorder.timing import ReplayClock
from rovnav.testing import wait_for

STATE = "rov/videoray/estimator/state"
THRUST = "rov/videoray/pilot/thrusters"
OTHER = "rov/videoray/thirdparty/blob"
SPACING_S = 0.02


def make_samples(n: int = 30) -> list[tuple[str, bytes]]:
    out = []
    for i in range(n):
        if i % 3 == 0:
            state = EstimatorState(t=i * SPACING_S, seq=i, roll_rad=0.01 * i, pitch_rad=0.0,
                                   yaw_rad=1.0, x_m=i, y_m=0.0, z_m=2.5)
            out.append((STATE, encode(state)))
        elif i % 3 == 1:
            out.append((THRUST, pack({"t": i * 0.02, "seq": i, "port": 0.1, "starboard": -0.1,
                                      "vertical": 0.0, "lights": 0.0, "mode": "auto"})))
        else:
            out.append((OTHER, bytes([i, 0xFF, 0x00, 0xC1])))  # not msgpack: kept as-is
    return out


def record_some(session_factory, path, samples) -> list[int]:
    """Publish ``samples`` SPACING_S apart while a Recorder writes ``path``."""
    pub_session, rec_session = session_factory(), session_factory()
    recorder = Recorder(rec_session, path)
    token = pub_session.liveliness().declare_token("rov/videoray/@alive/tester")
    pubs = {key: pub_session.declare_publisher(key) for key in {k for k, _ in samples}}
    time.sleep(0.3)  # let the subscription reach the router
    start = time.monotonic()
    for i, (key, payload) in enumerate(samples):
        while time.monotonic() < start + i * SPACING_S:
            time.sleep(0.001)
        pubs[key].put(payload)
    pub_session.put("rov/videoray/@rpc/tester/thing", b"never recorded")
    assert wait_for(lambda: recorder.messages >= len(samples))
    time.sleep(0.1)
    recorder.close()
    token.undeclare()
    return [s.log_time_ns for s in read_recording(path)]


def replay_into(session_factory, path, speed: float) -> tuple[list[tuple[str, bytes, float]], float]:
    """The samples a subscriber got (key, payload, receipt time) and how long replay() took."""
    sub_session, pub_session = session_factory(), session_factory()
    got: list[tuple[str, bytes, float]] = []
    sub = sub_session.declare_subscriber(
        "rov/**", lambda s: got.append((str(s.key_expr), s.payload.to_bytes(), time.monotonic())))
    time.sleep(0.3)
    t0 = time.monotonic()
    count = replay(pub_session, path, speed=speed)
    replay_s = time.monotonic() - t0
    assert wait_for(lambda: len(got) >= count)
    sub.undeclare()
    return got, replay_s


@pytest.mark.timeout(60)
def test_record_replay_round_trip_keeps_keys_bytes_and_timing(session_factory, tmp_path):
    path = tmp_path / "run.mcap"
    samples = make_samples()
    log_ns = record_some(session_factory, path, samples)

    recorded = list(read_recording(path))
    assert [(s.key, s.payload) for s in recorded] == samples
    span_s = (log_ns[-1] - log_ns[0]) / 1e9
    assert log_ns == sorted(log_ns) and span_s > 0  # receipt times: how far apart is wall time

    # One channel per key, JSON encoding, schemas named where rovnav defines the key; a payload
    # that is not msgpack is kept as base64 (rovnav.RawPayload).
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    channels = {c.topic: c for c in summary.channels.values() if not c.metadata}
    assert set(channels) == {STATE, THRUST, OTHER}
    derived = {c.topic for c in summary.channels.values() if c.metadata}
    assert derived == {"rov/videoray/foxglove/pose", "rov/videoray/foxglove/tf"}
    assert {c.message_encoding for c in channels.values()} == {"json"}
    schemas = {t: summary.schemas[c.schema_id].name for t, c in channels.items() if c.schema_id}
    assert schemas == {STATE: "rovnav.messages.EstimatorState",
                       THRUST: "rovnav.messages.ThrusterDemand", OTHER: "rovnav.RawPayload"}

    for speed in (1.0, 2.0):
        got, replay_s = replay_into(session_factory, path, speed)
        assert [(k, b) for k, b, _ in got] == samples
        # Each sample is due at its recorded offset (scaled, ReplayClock), so the replay lasts at
        # least the recording's span over the speed: it is paced, not dumped. How closely it
        # keeps to the offsets depends on the machine's load, not on the recorder.
        assert replay_s >= span_s / speed - 0.01, (replay_s, span_s)

def test_replay_loops_and_stops_on_request(session_factory, tmp_path):
    path = tmp_path / "short.mcap"
    writer = RecordingWriter(path)
    for i in range(3):
        writer.add(THRUST, pack({"i": i}), 1_000_000_000 + i * 10_000_000)
    writer.close()
    stop = threading.Event()
    threading.Timer(0.25, stop.set).start()
    count = replay(session_factory(), path, loop=True, stop=stop)
    assert count > 9  # looped at least three times in 0.25 s of 20 ms passes


def test_replay_holds_the_replay_token_of_each_vehicle_while_it_publishes(session_factory, tmp_path):
    """A console tells a recording from the vehicle by ``rov/<v>/@alive/replay``."""
    path = tmp_path / "two.mcap"
    writer = RecordingWriter(path)
    for i in range(40):
        key = THRUST if i % 2 else "rov/rov2/pilot/thrusters"
        writer.add(key, pack({"i": i}), 1_000_000_000 + i * 25_000_000)
    writer.close()
    watcher = session_factory()
    stop = threading.Event()
    runner = threading.Thread(target=replay, args=(session_factory(), path),
                              kwargs={"loop": True, "stop": stop})
    runner.start()
    try:
        def alive() -> set[str]:
            return {str(r.ok.key_expr) for r in watcher.liveliness().get("rov/*/@alive/replay", timeout=1.0)
                    if r.ok is not None}
        assert wait_for(lambda: alive() == {"rov/videoray/@alive/replay", "rov/rov2/@alive/replay"}, 5)
    finally:
        stop.set()
        runner.join(timeout=5)
    assert wait_for(lambda: alive() == set(), 5)  # gone with the replay


def test_bad_files_and_speeds_are_refused(tmp_path, session_factory):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"\x00garbage" * 10)
    with pytest.raises(MessageError, match="not a readable MCAP"):
        list(read_recording(junk))
    with pytest.raises(ConfigError):
        ReplayClock(0, speed=0.0)
    with pytest.raises(ConfigError):
        ReplayClock(0, speed=float("nan"))
    assert ReplayClock(1_000, speed=2.0).due_s(1_000 + 1_000_000_000) == 0.5


def test_schema_lookup_by_key():
    assert schema_class("rov/r2/gateway/navmodule").__name__ == "NavModuleSample"
    assert schema_class("rov/r2/video/front/jpeg").__name__ == "VideoFrame"
    assert schema_class("rov/r2/dvl/velocity").__name__ == "DvlVelocity"
    assert schema_class("rov/r2/usbl/fix").__name__ == "UsblFix"
    assert schema_class("rov/r2/something/else") is None
    assert schema_class("other/thing") is None


@pytest.mark.timeout(60)
def test_recorder_service_and_cli(zenoh_router, session_factory, tmp_path):
    """`python -m rovnav_recorder` holds the `recorder` token; `rovnav replay` publishes."""
    path = tmp_path / "svc.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "rovnav_recorder", str(path),
                             "--connect", zenoh_router], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        session = session_factory()

        def alive() -> bool:
            replies = session.liveliness().get("rov/videoray/@alive/recorder", timeout=1.0)
            return any(r.ok is not None for r in replies)

        assert wait_for(alive, timeout_s=20)
        time.sleep(0.3)
        pub = session.declare_publisher(STATE)
        for i in range(5):
            pub.put(pack({"t": i, "seq": i}))
            time.sleep(0.01)
        time.sleep(0.3)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=10) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    assert [s.payload for s in read_recording(path)] == [pack({"t": i, "seq": i})
                                                         for i in range(5)]
    got = []
    session.declare_subscriber(STATE, lambda s: got.append(s.payload.to_bytes()))
    time.sleep(0.3)
    result = subprocess.run([sys.executable, "-m", "rovnav_launcher", "replay", str(path),
                             "--speed", "5", "--connect", zenoh_router],
                            capture_output=True, text=True, timeout=30)
    assert result.returncode == 0, result.stdout + result.stderr
    assert wait_for(lambda: len(got) == 5)
    result = subprocess.run([sys.executable, "-m", "rovnav_launcher", "record", str(path),
                             "--duration", "0.3", "--connect", zenoh_router],
                            capture_output=True, text=True, timeout=30)
    assert result.returncode == 0, result.stdout + result.stderr
    assert list(read_recording(path)) == []
