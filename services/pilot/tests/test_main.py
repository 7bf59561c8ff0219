"""The ``python -m rovnav_pilot`` entry point as a real process on the test router."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

from rovnav import rpc
from rovnav.errors import LinkError
from rovnav.keys import VehicleKeys
from rovnav_pilot.main import main

EXAMPLES = Path(__file__).resolve().parents[3] / "examples" / "missions"
KEYS = VehicleKeys()


def test_bad_mission_file_stops_startup_with_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[mission]\nname="x"\n[[waypoints]]\nx_m=1\ny_m=0\nz_m=1\nradius_m=-1\n')
    assert main(["--connect", "tcp/127.0.0.1:1", "--mission", str(bad)]) == 2
    assert "waypoint 0: radius_m" in capsys.readouterr().err


def test_bad_rate_refused(capsys):
    assert main(["--rate-hz", "0"]) == 2
    assert "--rate-hz" in capsys.readouterr().err


def test_process_preloads_mission_announces_itself_and_stops_on_sigterm(zenoh_router, session_factory):
    proc = subprocess.Popen(
        [sys.executable, "-m", "rovnav_pilot", "--connect", zenoh_router,
         "--mission", str(EXAMPLES / "thesis-square.toml"), "--log-level", "WARNING"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        session = session_factory()
        deadline = time.monotonic() + 10
        alive = False
        while time.monotonic() < deadline and not alive:
            alive = any(r.ok is not None for r in session.liveliness().get(KEYS.alive("pilot"), timeout=0.5))
        assert alive, "no liveliness token rov/videoray/@alive/pilot"
        # ServiceShell declares the token before the service declares its queryables, so the
        # first RPC may find nobody for a moment: retry until the deadline.
        reply = None
        while time.monotonic() < deadline and reply is None:
            try:
                reply = rpc.call(session, KEYS.rpc("pilot", "mission"), timeout_s=0.5)
            except LinkError:
                time.sleep(0.02)
        assert reply["ok"] and reply["name"] == "thesis-square" and len(reply["waypoints"]) == 4
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=5) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
