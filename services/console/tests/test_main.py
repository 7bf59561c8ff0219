"""The console as a process: flags, URL printed, liveliness, clean exit on SIGTERM."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import time
import urllib.request

import pytest

from rovnav_console.main import main


def test_bad_flags_exit_2(capsys):
    assert main(["--http-port", "0"]) == 2
    assert "--http-port" in capsys.readouterr().err
    assert main(["--operator-password", ""]) == 2


def wait_port(port: int, proc: subprocess.Popen, timeout_s: float = 15.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.stdout.read()
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return
        except OSError:
            time.sleep(0.05)
    pytest.fail("console did not start")


def test_process_serves_announces_itself_and_stops_on_sigterm(zenoh_router, port, session_factory):
    proc = subprocess.Popen([sys.executable, "-m", "rovnav_console", "--connect", zenoh_router,
                             "--http-port", str(port), "--log-level", "WARNING"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        wait_port(port, proc)
        info = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/api/info", timeout=5))
        assert info["ok"] and info["vehicle"] == "videoray" and info["authenticated"] is False
        s = session_factory()
        alive = [str(r.ok.key_expr) for r in s.liveliness().get("rov/*/@alive/*", timeout=2) if r.ok]
        assert "rov/videoray/@alive/console" in alive
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, out
    assert f"http://127.0.0.1:{port}/" in out
    assert "operator password" in out  # none was given, so one was generated and printed


def test_busy_port_is_a_clear_error(zenoh_router):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        taken = busy.getsockname()[1]
        proc = subprocess.run([sys.executable, "-m", "rovnav_console", "--connect", zenoh_router,
                               "--http-port", str(taken), "--operator-password", "x"],
                              capture_output=True, text=True, timeout=20)
    assert proc.returncode == 1
    assert f"could not serve on 127.0.0.1:{taken}" in proc.stderr
