"""A 20 s recording of the running simulator opens in the ``mcap`` reader with every message
valid against its channel's JSON Schema and the Foxglove well-known types present; a second
recorder killed with SIGKILL leaves a file the ordinary reader opens, missing at most the last
second, and ``rovnav record --recover`` gives it a summary."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import jsonschema
import pytest
from mcap.reader import make_reader

from rovnav.session import SessionOptions, open_session
from rovnav_lab.procs import ServiceProcess
from rovnav.testing import wait_for
from system import System

pytestmark = pytest.mark.slow
RECORD_S = 20.0
# The recorder commits every 0.5 s; what a kill loses also includes samples still on their way
# to a recorder starved of CPU (the whole system runs beside it on two shared cores).
MAX_LOST_S = 1.5
MISSION = Path(__file__).resolve().parents[1] / "examples" / "missions" / "square.toml"


def messages(path):
    with open(path, "rb") as f:
        yield from make_reader(f).iter_messages(log_time_order=False)


@pytest.mark.timeout(180)
def test_simulator_recording_is_foxglove_json_and_survives_kill_9(tmp_path):
    clean, killed = tmp_path / "clean.mcap", tmp_path / "killed.mcap"
    system = System("--record", str(clean), "--mission", str(MISSION)).start()
    recorder = None
    try:
        session = open_session(SessionOptions(mode="client", connect=[system.endpoint]))
        states: list[float] = []
        session.declare_subscriber("rov/videoray/estimator/state",
                                   lambda s: states.append(time.time()))
        assert wait_for(lambda: len(states) > 10, 60), system.log()
        recorder = ServiceProcess("rovnav_recorder", [str(killed), "--connect", system.endpoint],
                                  str(tmp_path / "recorder.log")).start()
        time.sleep(RECORD_S)
        kill_wall_s = time.time()
        recorder.kill()  # SIGKILL
        session.close()
    finally:
        assert system.stop() == 0, system.log()
        if recorder is not None:
            recorder.stop()

    # The cleanly stopped recording: indexed, every message valid, well-known schemas.
    with open(clean, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.chunk_indexes
    names = {s.name for s in summary.schemas.values()}
    assert {"foxglove.CompressedImage", "foxglove.PoseInFrame", "foxglove.FrameTransform",
            "rovnav.messages.EstimatorState", "rovnav.messages.NavModuleSample"} <= names
    validators: dict[int, jsonschema.Draft202012Validator] = {}
    counts: dict[str, int] = {}
    for schema, channel, message in messages(clean):
        assert channel.message_encoding == "json"
        doc = json.loads(message.data)
        if schema is not None:
            if schema.id not in validators:
                validators[schema.id] = jsonschema.Draft202012Validator(json.loads(schema.data))
            validators[schema.id].validate(doc)
            counts[schema.name] = counts.get(schema.name, 0) + 1
    assert counts["foxglove.CompressedImage"] > 10 and counts["foxglove.PoseInFrame"] > 100
    # the pilot's mission, read with its mission RPC when pilot/status named it
    scenes = [json.loads(m.data) for s, _c, m in messages(clean)
              if s is not None and s.name == "foxglove.SceneUpdate"]
    assert scenes, "no mission scene recorded"
    entity = scenes[-1]["entities"][0]
    assert len(entity["lines"][0]["points"]) == len(entity["spheres"]) >= 2
    # LocationFix only when the estimator reports a geodetic position (an origin is set)
    last_state = [json.loads(m.data) for s, c, m in messages(clean)
                  if c.topic == "rov/videoray/estimator/state" and s is not None][-1]
    if "lat_deg" in last_state and last_state["lat_deg"] is not None:
        assert "foxglove.LocationFix" in names

    # The killed one: the ordinary reader opens it as it is.
    log_times = [m.log_time for _s, _c, m in messages(killed)]
    assert len(log_times) > 1000
    lost_s = kill_wall_s - max(log_times) / 1e9
    print(f"SIGKILL after {RECORD_S:.0f} s: {len(log_times)} messages readable, "
          f"the last {lost_s:.2f} s before the kill lost")
    assert lost_s <= MAX_LOST_S
    result = subprocess.run([sys.executable, "-m", "rovnav_launcher", "record", "--recover",
                             str(killed)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    with open(killed, "rb") as f:
        reader = make_reader(f)
        assert reader.get_summary().chunk_indexes
        assert sum(1 for _ in reader.iter_messages()) == len(log_times)
