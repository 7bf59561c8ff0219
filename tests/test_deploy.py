"""deploy/systemd: units a vehicle computer without Docker can use as they are.

The gateway unit restarts at once whatever happened (the ICB keeps the last command) and has a
watchdog its gateway feeds; every unit passes ``systemd-analyze verify`` with the executables of
this checkout's environment in place of /opt/rovnav/venv."""

from __future__ import annotations

import configparser
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from rovnav_launcher import services as table

UNITS = Path(__file__).resolve().parents[1] / "deploy" / "systemd"


def unit(name: str) -> configparser.ConfigParser:
    parser = configparser.ConfigParser(strict=False, interpolation=None)
    parser.optionxform = str  # keys are case-sensitive in systemd
    parser.read(UNITS / name)
    return parser


def test_gateway_unit_restarts_at_once_and_is_watched():
    svc = unit("rovnav-gateway.service")["Service"]
    assert svc["Restart"] == "always" and svc["RestartSec"] == "0"
    assert svc["Type"] == "notify" and svc["NotifyAccess"] == "main"
    assert 0 < float(svc["WatchdogSec"]) <= 5
    assert svc["ExecStart"].split()[0].endswith("/rovnav-gateway")  # neutral first, then the service
    assert unit("rovnav-gateway.service")["Unit"]["StartLimitIntervalSec"] == "0"


def test_the_template_runs_services_of_the_hardware_table():
    start = unit("rovnav@.service")["Service"]["ExecStart"]
    assert "rovnav run --hardware %i" in start
    wanted = unit("rovnav.target")["Unit"]["Wants"].split()
    names = [w.removeprefix("rovnav@").removesuffix(".service") for w in wanted if w.startswith("rovnav@")]
    hardware = {s.name for s in table.table(hardware=True)}
    assert names and set(names) <= hardware and "sim" not in names
    assert "rovnav-gateway.service" in wanted and "rovnav-router.service" in wanted


@pytest.mark.skipif(shutil.which("systemd-analyze") is None, reason="systemd-analyze not installed")
def test_units_pass_systemd_analyze_verify(tmp_path):
    bindir = str(Path(sys.executable).parent)
    for path in UNITS.iterdir():
        text = path.read_text().replace("/opt/rovnav/venv/bin", bindir)
        name = "rovnav@estimator.service" if path.name == "rovnav@.service" else path.name
        (tmp_path / name).write_text(text)
    units = [str(p) for p in sorted(tmp_path.iterdir()) if p.suffix in (".service", ".target")]
    result = subprocess.run(["systemd-analyze", "verify", "--man=no", *units],
                            capture_output=True, text=True, timeout=60)
    problems = [line for line in (result.stdout + result.stderr).splitlines()
                if str(tmp_path) in line or "rovnav" in line]
    assert not problems, "\n".join(problems)
