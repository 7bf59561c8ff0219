"""Every program: --version, one log format (text or JSON), errors on stderr, stdout clean."""

from __future__ import annotations

import io
import json
import logging
import subprocess
import sys

import pytest

from rovnav import logs, version
from rovnav.errors import ConfigError
from rovnav.runner import EXIT_OK, EXIT_USAGE, Service, run_service

SERVICES = ("sim", "gateway", "estimator", "pilot", "video", "console", "dvl", "usbl", "mavlink",
            "tracker")


def _service(configure=lambda args: args) -> Service:
    return Service("test-tool", "a test", lambda p: None, configure, lambda shell, cfg: None,
                   distribution="rovnav")


def test_version_names_the_program_and_the_library(capsys):
    assert run_service(_service(), ["--version"]) == EXIT_OK
    lib = version.of("rovnav")
    assert capsys.readouterr().out.strip() == f"rovnav-test-tool {lib} (rovnav {lib})"
    assert version.of("no-such-distribution-here") == "unknown"
    assert version.line("rovnav replay", "no-such-distribution-here") == f"rovnav replay {lib}"


@pytest.mark.parametrize("name", SERVICES)
def test_every_service_console_script_has_version(name):
    done = subprocess.run([f"{sys.prefix}/bin/rovnav-{name}", "--version"], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f"rovnav-{name} 0.") and "(rovnav 0." in done.stdout


def test_rovnav_version_lists_the_distributions():
    done = subprocess.run([f"{sys.prefix}/bin/rovnav", "--version"], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0 and done.stdout.startswith("rovnav 0.")
    assert "rovnav-estimator 0." in done.stdout and "rovnav-mavlink 0." in done.stdout


def test_errors_go_to_stderr_with_exit_2_and_stdout_stays_empty(capsys):
    def refuse(args):
        raise ConfigError("level must be 0..9")

    assert run_service(_service(refuse), ["--log-json"]) == EXIT_USAGE
    out = capsys.readouterr()
    assert out.out == "" and out.err.strip() == "rovnav-test-tool: level must be 0..9"


def test_json_log_lines():
    stream = io.StringIO()
    handler = logging.StreamHandler(stream)
    handler.setFormatter(logs.JsonFormatter())
    log = logging.getLogger("rovnav.test-json")
    log.addHandler(handler)
    log.propagate = False
    try:
        log.warning("depth %.1f m", 2.5)
        try:
            raise ValueError("boom")
        except ValueError:
            log.exception("failed")
    finally:
        log.removeHandler(handler)
    first, second = (json.loads(line) for line in stream.getvalue().splitlines())
    assert first["logger"] == "rovnav.test-json" and first["level"] == "WARNING"
    assert first["message"] == "depth 2.5 m" and first["time"].endswith("+00:00")
    assert isinstance(first["t"], float) and "exc" not in first
    assert second["level"] == "ERROR" and "ValueError: boom" in second["exc"]


def test_json_wanted_by_flag_or_environment():
    assert logs.json_wanted(True, env={})
    assert logs.json_wanted(False, env={"ROVNAV_LOG_JSON": "1"})
    assert not logs.json_wanted(False, env={"ROVNAV_LOG_JSON": "0"})
    assert not logs.json_wanted(False, env={})


def test_a_service_logs_json_from_the_environment():
    code = ("from rovnav.runner import Service, run_service\n"
            "import logging\n"
            "def run(shell, cfg): pass\n"
            "def configure(args):\n"
            "    logging.getLogger('rovnav.probe').info('configured')\n"
            "    raise SystemExit(0)\n"
            "run_service(Service('probe', 'p', lambda p: None, configure, run))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                          env={"ROVNAV_LOG_JSON": "1", "PATH": "/usr/bin:/bin"})
    (line,) = [ln for ln in done.stderr.splitlines() if ln.strip()]
    assert json.loads(line)["message"] == "configured" and done.stdout == ""
