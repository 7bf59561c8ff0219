"""The recorder's ``recording`` RPC: start and stop while the service runs, file name and size."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

from rovnav import rpc
from rovnav.errors import RequestError
from rovnav.messages import pack
from rovnav_recorder.mcapfile import read_recording
from rovnav_recorder.recording import RecordingSwitch
from rovnav.testing import wait_for

STATE = "rov/videoray/estimator/state"
RECORDING = "rov/videoray/@rpc/recorder/recording"


class FakeRecorder:
    def __init__(self, path):
        self.path, self.closed = path, False
        path.write_bytes(b"x" * 10)

    def close(self):
        self.closed = True


def test_switch_starts_new_files_and_refuses_bad_requests(tmp_path):
    made: list[FakeRecorder] = []
    switch = RecordingSwitch(tmp_path / "run.mcap", lambda p: made.append(FakeRecorder(p)) or made[-1],
                             clock=lambda: 0.0)
    assert switch.handle(None) == {"recording": False, "file": "", "size_bytes": 0}
    on = switch.handle({"recording": True})
    assert on == {"recording": True, "file": str(tmp_path / "run.mcap"), "size_bytes": 10}
    assert switch.handle({"recording": True}) == on and len(made) == 1  # already recording
    off = switch.handle({"recording": False})
    assert off["recording"] is False and off["file"] == on["file"] and made[0].closed
    again = switch.handle({"recording": True})
    assert again["file"] == str(tmp_path / "run-19700101-000000.mcap")  # never overwrites
    for bad in ({"recording": "yes"}, {"recording": True, "file": "/etc/passwd"}, {"rec": 1}):
        with pytest.raises(RequestError):
            switch.handle(bad)
    assert switch.recording  # a refused request changed nothing


def test_switch_reports_a_file_it_cannot_write(tmp_path):
    def fail(path):
        raise PermissionError(13, "Permission denied", str(path))

    switch = RecordingSwitch(tmp_path / "run.mcap", fail)
    with pytest.raises(RequestError, match="Permission denied"):
        switch.handle({"recording": True})
    assert switch.handle(None)["recording"] is False


@pytest.mark.timeout(60)
def test_recorder_service_starts_and_stops_on_request(zenoh_router, session_factory, tmp_path):
    path = tmp_path / "svc.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "rovnav_recorder", str(path), "--paused",
                             "--connect", zenoh_router], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        session = session_factory()

        def ask(req=None):
            try:
                return rpc.call(session, RECORDING, req, timeout_s=1.0)
            except Exception:  # noqa: BLE001 - not up yet
                return None

        first = wait_for(ask, timeout_s=20)
        assert first["ok"] and first["recording"] is False and not path.exists()
        pub = session.declare_publisher(STATE)
        pub.put(pack({"t": -1, "seq": -1}))  # while paused: not recorded
        on = ask({"recording": True})
        assert on["recording"] is True and on["file"] == str(path)
        time.sleep(0.5)
        for i in range(5):
            pub.put(pack({"t": i, "seq": i}))
            time.sleep(0.01)
        time.sleep(0.5)
        off = ask({"recording": False})
        assert off["recording"] is False and off["file"] == str(path)
        assert off["size_bytes"] == path.stat().st_size > 0
        assert [s.payload for s in read_recording(path)] == [pack({"t": i, "seq": i}) for i in range(5)]
        refused = ask({"recording": 1})
        assert refused["ok"] is False and "true or false" in refused["error"]
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=10) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
