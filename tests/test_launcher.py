"""`rovnav up`, `rovnav run` and the service table, with small stand-in services.

The stand-ins are packages named like the real services (rovnav_sim, rovnav_gateway, ...) in a
temporary folder put first on PYTHONPATH: each holds its liveliness token, prints its command
line, and (when told) crashes once, so the supervisor's behaviour is tested without the real
services.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from rovnav.errors import ConfigError
from rovnav.session import SessionOptions, open_session
from rovnav_launcher import cli
from rovnav_launcher import services as table
from rovnav_launcher.backoff import Backoff
from rovnav.testing import free_port

STANDIN = textwrap.dedent('''
    import argparse, os, socket, sys, time
    from rovnav.service import ServiceShell
    from rovnav.session import add_session_args, options_from
    from rovnav.signals import die_with_parent

    NAME = {name!r}

    def main():
        die_with_parent()  # as every service's runner does
        p = argparse.ArgumentParser()
        add_session_args(p)
        for flag in ("--can-port", "--icb-port", "--camera-port"):
            p.add_argument(flag, type=int)
        args, _rest = p.parse_known_args()
        print(f"standin {{NAME}} argv={{sys.argv[1:]}} can={{os.environ.get('CAN_CHANNEL')}}")
        marker = os.path.join(os.environ["STANDIN_DIR"], NAME + ".crashed")
        if NAME in os.environ.get("STANDIN_CRASH", "").split(",") and not os.path.exists(marker):
            open(marker, "w").close()
            time.sleep(0.2)
            print(f"standin {{NAME}} crashing")
            return 3
        listeners = []
        for port in (args.can_port, args.icb_port, args.camera_port):
            if port:
                s = socket.socket()
                s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                s.bind(("127.0.0.1", port))
                s.listen()
                listeners.append(s)
        with ServiceShell(NAME, options_from(args)) as shell:
            print(f"standin {{NAME}} up")
            shell.run_until_stopped()
        print(f"standin {{NAME}} stopped")
        return 0

    raise SystemExit(main())
''')

MODULES = {"rovnav_sim": "sim", "rovnav_gateway": "gateway",
           "rovnav_estimator": "estimator", "rovnav_pilot": "pilot", "rovnav_video": "video",
           "rovnav_console": "console"}


@pytest.fixture
def standins(tmp_path: Path) -> dict[str, str]:
    """Environment that makes `python -m rovnav_<x>` run a stand-in."""
    root = tmp_path / "standins"
    for module, name in MODULES.items():
        pkg = root / module
        pkg.mkdir(parents=True)
        (pkg / "__init__.py").write_text("")
        (pkg / "__main__.py").write_text(STANDIN.format(name=name))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(root), env.get("PYTHONPATH", "")])
    env["STANDIN_DIR"] = str(tmp_path)
    env.pop("CAN_CHANNEL", None)
    return env


class Output:
    """Collects a child's stdout lines on a thread; ``wait_for`` polls them."""

    def __init__(self, proc: subprocess.Popen):
        self.lines: list[str] = []
        self._thread = threading.Thread(target=self._read, args=(proc,), daemon=True)
        self._thread.start()

    def _read(self, proc: subprocess.Popen) -> None:
        for line in proc.stdout:
            self.lines.append(line.rstrip("\n"))

    def wait_for(self, text: str, timeout_s: float = 20.0) -> str:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            for line in list(self.lines):
                if text in line:
                    return line
            time.sleep(0.05)
        raise AssertionError(f"{text!r} not seen; output:\n" + "\n".join(self.lines))


def alive_services(endpoint: str, session=None) -> set[str]:
    s = session or open_session(SessionOptions(connect=[endpoint]))
    try:
        replies = s.liveliness().get("rov/videoray/@alive/*", timeout=2.0)
        return {str(r.ok.key_expr).rsplit("/", 1)[1] for r in replies if r.ok is not None}
    finally:
        if session is None:
            s.close()


def wait_alive(session, endpoint: str, names: set[str], timeout_s: float = 30.0) -> set[str]:
    deadline = time.monotonic() + timeout_s
    seen: set[str] = set()
    while time.monotonic() < deadline:
        seen = alive_services(endpoint, session)
        if names <= seen:
            return seen
        time.sleep(0.2)
    raise AssertionError(f"alive: {sorted(seen)}, expected {sorted(names)}")


def launch(argv: list[str], env: dict[str, str]) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "rovnav_launcher", *argv], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)


def kill_group(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait(5)


def up_ports() -> list[str]:
    return ["--can-port", str(free_port()), "--icb-port", str(free_port()),
            "--camera-port", str(free_port()), "--http-port", str(free_port())]


# --- the whole `rovnav up` ----------------------------------------------------------------------
@pytest.mark.timeout(90)
def test_up_starts_all_restarts_a_crash_and_stops_on_sigint(standins):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    env = dict(standins, STANDIN_CRASH="estimator")
    proc = launch(["up", "--listen", endpoint, "--stop-timeout", "3", *up_ports()], env)
    out = Output(proc)
    try:
        out.wait_for(f"router listening on {endpoint}")
        session = open_session(SessionOptions(connect=[endpoint]))
        try:
            wait_alive(session, endpoint, set(MODULES.values()))
        finally:
            session.close()
        # The crash was seen and the estimator came back after its backoff.
        out.wait_for("rovnav.launcher INFO estimator exited with code 3; restarting in 0.5 s")
        out.wait_for("[estimator] standin estimator crashing")
        assert sum("[estimator] standin estimator up" in line for line in out.lines) == 1
        out.wait_for("rovnav.launcher INFO console: http://127.0.0.1:")
        # Logs are prefixed and the children got the router endpoint and the table's args.
        gw = out.wait_for("[gateway] standin gateway argv=")
        assert f"'--connect', '{endpoint}'" in gw and "can=socket://127.0.0.1:" in gw
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=30) == 0
        out._thread.join(2)
        # every child stopped on the SIGINT: none needed the SIGTERM that follows after 5 s
        assert not any("still running after SIGINT" in line for line in out.lines), out.lines
        for name in MODULES.values():
            assert any(line == f"[{name}] standin {name} stopped" for line in out.lines), name
        last = out.lines[-1]
        assert last.startswith("[rovnav] ") and last.endswith(" rovnav.launcher INFO stopped")
    finally:
        kill_group(proc)


@pytest.mark.timeout(60)
def test_up_only_subset_and_sigterm(standins):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    proc = launch(["up", "--listen", endpoint, "--only", "estimator,pilot", *up_ports()],
                  standins)
    out = Output(proc)
    try:
        session = open_session(SessionOptions(connect=[endpoint]))
        try:
            seen = wait_alive(session, endpoint, {"estimator", "pilot"})
        finally:
            session.close()
        assert seen == {"estimator", "pilot"}
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0
        assert not any(line.startswith("[sim]") for line in out.lines)
    finally:
        kill_group(proc)


def children_of(pid: int) -> list[int]:
    """PIDs whose parent is ``pid`` (from /proc)."""
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry))
    return out


def running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.timeout(90)
def test_kill_9_of_up_takes_every_child_with_it_within_2_s(standins):
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    proc = launch(["up", "--listen", endpoint, "--only", "sim,gateway,estimator,pilot",
                   *up_ports()], standins)
    try:
        out = Output(proc)
        for name in ("sim", "gateway", "estimator", "pilot"):
            out.wait_for(f"standin {name} up", 30)
        kids = children_of(proc.pid)
        assert len(kids) == 4, kids
        os.kill(proc.pid, signal.SIGKILL)  # the launcher alone, not its process group
        killed_at = time.monotonic()
        proc.wait(5)
        while any(running(k) for k in kids) and time.monotonic() - killed_at < 10:
            time.sleep(0.02)
        gone_after_s = time.monotonic() - killed_at
        print(f"kill -9 of rovnav up -> all {len(kids)} children gone after {gone_after_s:.2f} s")
        assert not any(running(k) for k in kids)
        assert gone_after_s < 2.0
    finally:
        kill_group(proc)


@pytest.mark.timeout(90)
def test_a_second_up_for_a_vehicle_with_live_services_refuses_naming_them(standins):
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    first = launch(["up", "--listen", endpoint, "--only", "sim,pilot", *up_ports()], standins)
    try:
        out = Output(first)
        out.wait_for("standin sim up", 30)
        out.wait_for("standin pilot up", 30)
        second = subprocess.run([sys.executable, "-m", "rovnav_launcher", "up", "--listen",
                                 endpoint, "--only", "sim,pilot", *up_ports()], env=standins,
                                capture_output=True, text=True, timeout=60)
        assert second.returncode == 1, second.stdout + second.stderr
        assert "already has services alive" in second.stderr
        assert "pilot" in second.stderr and "sim" in second.stderr
        assert "standin" not in second.stdout  # it started nothing
        # another vehicle id is another system: not refused by the check (its router port is
        # taken, so it stops there)
        other = subprocess.run([sys.executable, "-m", "rovnav_launcher", "up", "--listen",
                                endpoint, "--vehicle", "br2", "--only", "sim", *up_ports()],
                               env=standins, capture_output=True, text=True, timeout=60)
        assert other.returncode == 1 and "already has services" not in other.stderr
        assert first.poll() is None  # the first system runs on
    finally:
        kill_group(first)


def test_health_is_liveliness(standins, zenoh_router):
    run = lambda *names: subprocess.run(  # noqa: E731
        [sys.executable, "-m", "rovnav_launcher", "health", *names, "--connect", zenoh_router],
        env=standins, capture_output=True, text=True, timeout=60)
    r = run("pilot")
    assert r.returncode == 1 and "not alive on videoray: pilot" in r.stderr
    proc = launch(["run", "pilot", "--connect", zenoh_router], standins)
    try:
        assert wait_for_rc(lambda: run("pilot"), 0, 30).returncode == 0
        r = run("pilot", "gateway")
        assert r.returncode == 1 and "gateway" in r.stderr and "alive: pilot" in r.stderr
    finally:
        kill_group(proc)
    r = subprocess.run([sys.executable, "-m", "rovnav_launcher", "health", "pilot", "--connect",
                        f"tcp/127.0.0.1:{free_port()}", "--timeout", "0.5"], env=standins,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "no router" in r.stderr


def wait_for_rc(run, rc, timeout_s):
    deadline = time.monotonic() + timeout_s
    while True:
        result = run()
        if result.returncode == rc or time.monotonic() > deadline:
            return result
        time.sleep(0.3)


def test_up_fails_clearly_when_the_router_port_is_taken(standins):
    import socket

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        result = subprocess.run([sys.executable, "-m", "rovnav_launcher", "up", "--listen",
                                 f"tcp/127.0.0.1:{port}", *up_ports()], env=standins,
                                capture_output=True, text=True, timeout=30)
    assert result.returncode == 1
    assert "cannot start the router" in result.stderr


# --- `rovnav up --check` -------------------------------------------------------------------------
def test_up_check_prints_the_plan(capsys):
    assert cli.main(["up", "--check", "--seed", "7", "--speed", "2", "--mission", "m.json",
                     "--without", "video", "--record", "out.mcap"]) == 0
    plan = capsys.readouterr().out.splitlines()
    by_name = {line.split(":", 1)[0]: line for line in plan}
    assert set(by_name) == {"router", "sim", "gateway", "estimator", "pilot",
                            "console", "mavlink", "recorder"}
    assert "tcp/127.0.0.1:7447" in by_name["router"]
    assert (
        "python -m rovnav_sim --host 127.0.0.1 --can-port 7600 --icb-port 7601 "
        "--camera-port 7602 --dvl-port 7603 --ugps-port 7604 --overhead-port 7605 --seed 7 "
        "--speed 2.0 "
        "--connect tcp/127.0.0.1:7447") in by_name["sim"]
    assert ("CAN_INTERFACE=slcan CAN_CHANNEL=socket://127.0.0.1:7600 CAN_BITRATE=250000 "
            "python -m rovnav_gateway --serial socket://127.0.0.1:7601 "
            "--can-option sleep_after_open=0") in by_name["gateway"]
    assert "python -m rovnav_pilot --mission m.json" in by_name["pilot"]
    assert "--http-host 127.0.0.1 --http-port 8080" in by_name["console"]
    assert "python -m rovnav_mavlink --endpoints udpout:127.0.0.1:14550" in by_name["mavlink"]
    assert "python -m rovnav_recorder out.mcap" in by_name["recorder"]


def test_up_check_with_aiding_enables_the_sim_devices_and_starts_their_drivers(capsys):
    assert cli.main(["up", "--check", "--aiding"]) == 0
    by_name = {line.split(":", 1)[0]: line for line in capsys.readouterr().out.splitlines()}
    assert "--set dvl_enabled=true --set usbl_enabled=true" in by_name["sim"]
    assert "python -m rovnav_dvl --host 127.0.0.1 --port 7603" in by_name["dvl"]
    assert "python -m rovnav_usbl --url http://127.0.0.1:7604" in by_name["usbl"]


def test_up_check_hardware_and_remote_listen(capsys, monkeypatch):
    monkeypatch.setenv("CAN_INTERFACE", "pcan")
    monkeypatch.setenv("CAN_CHANNEL", "PCAN_USBBUS1")
    # a plain endpoint beyond loopback needs --insecure (or --pki: docs/security.md)
    assert cli.main(["up", "--check", "--hardware", "--listen", "tcp/0.0.0.0:7447", "--insecure",
                     "--serial", "/dev/ttyS1", "--vehicle", "rov2"]) == 0
    text = capsys.readouterr().out
    assert "sim:" not in text and "recorder:" not in text
    assert ("CAN_INTERFACE=pcan CAN_CHANNEL=PCAN_USBBUS1 CAN_BITRATE=250000 python -m "
            "rovnav_gateway --serial /dev/ttyS1 --connect tcp/127.0.0.1:7447 --vehicle rov2"
            ) in text


def test_up_rejects_unknown_services(capsys):
    assert cli.main(["up", "--check", "--only", "nosuch"]) == 2
    assert "unknown service 'nosuch'" in capsys.readouterr().err


# --- `rovnav run` ------------------------------------------------------------------------------
@pytest.mark.timeout(60)
def test_run_one_service_against_a_router(standins, zenoh_router, session_factory):
    proc = launch(["run", "gateway", "--connect", zenoh_router], standins)
    out = Output(proc)
    try:
        wait_alive(session_factory(), zenoh_router, {"gateway"})
        line = out.wait_for("standin gateway argv=")
        assert (f"['--serial', 'socket://127.0.0.1:7601', '--can-option', 'sleep_after_open=0', "
                f"'--connect', '{zenoh_router}']") in line
        assert "can=socket://127.0.0.1:7600" in line
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=10) == 0
    finally:
        kill_group(proc)


def test_run_unknown_service_and_print(capsys):
    assert cli.main(["run", "nosuch"]) == 2
    assert "unknown service 'nosuch'" in capsys.readouterr().err
    assert cli.main(["run", "--print", "video", "--source", "x.mp4"]) == 0
    assert capsys.readouterr().out.strip().endswith(
        "-m rovnav_video --source http://127.0.0.1:7602/front.mjpg --source x.mp4")


# --- dispatch and help ---------------------------------------------------------------------------
def test_help_lists_every_command(capsys):
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    text = capsys.readouterr().out
    for command in ("up", "run", "record", "replay", "mission", "navmodule", "compose", "health"):
        assert f"    {command}" in text


def test_delegation_imports_lazily_and_explains_a_missing_package(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(cli.DELEGATED, "mission", ("no_such_rovnav_pkg.mission", "main",
                                                   "rovnav-lab"))
    assert cli.main(["mission", "run", "x"]) == 2
    assert "needs the rovnav-lab package" in capsys.readouterr().err
    (tmp_path / "fake_navmodule_cli.py").write_text(
        "def main(argv):\n    print('got', argv)\n    return 5\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(cli.DELEGATED, "navmodule", ("fake_navmodule_cli", "main", "x"))
    assert cli.main(["navmodule", "reset", "--token", "3"]) == 5
    assert "got ['reset', '--token', '3']" in capsys.readouterr().out


# --- the pure parts -------------------------------------------------------------------------------
def test_backoff_restarts_at_once_first_then_doubles():
    b = Backoff(base_s=0.5, max_s=4.0, stable_s=10.0, at_once=2)
    assert [b.next_delay_s(1.0) for _ in range(5)] == [0.0, 0.0, 0.5, 1.0, 2.0]
    assert b.next_delay_s(60.0) == 0.0  # a stable run forgives, at once again
    gateway = table.lookup("gateway")
    assert gateway.restart_at_once >= 3 and table.lookup("gateway", hardware=True).restart_at_once >= 3
    assert table.lookup("estimator").restart_at_once == 0


def test_backoff_doubles_caps_and_forgives_a_stable_run():
    b = Backoff(base_s=0.5, max_s=4.0, stable_s=10.0)
    assert [b.next_delay_s(1.0) for _ in range(5)] == [0.5, 1.0, 2.0, 4.0, 4.0]
    assert b.next_delay_s(60.0) == 0.5


def test_table_order_dependencies_and_selection():
    names = [s.name for s in table.table()]
    assert names[:2] == ["sim", "gateway"]  # sim before the gateway it serves
    for spec in table.table():
        for dep in spec.depends_on:
            assert names.index(dep) < names.index(spec.name)
    assert "sim" not in [s.name for s in table.table(hardware=True)]
    optional = {"recorder", "dvl", "usbl", "tracker", "foxglove"}
    assert [s.name for s in table.select(table.table())] == [n for n in names if n not in optional]
    assert [s.name for s in table.select(table.table(), aiding=True)] == [
        n for n in names if n not in ("recorder", "tracker", "foxglove")]
    assert [s.name for s in table.select(table.table(), only=["dvl"])] == ["dvl"]
    assert [s.name for s in table.select(table.table(), only=["foxglove"])] == ["foxglove"]
    assert [s.name for s in table.select(table.table(), without=["video", "gateway"])] == [
        "sim", "estimator", "pilot", "console", "mavlink"]
    with pytest.raises(ConfigError):
        table.lookup("nosuch")
    with pytest.raises(ConfigError, match="unknown placeholder"):
        table.Target().fill("{nope}")



def test_plan_marks_services_that_are_not_installed(capsys, monkeypatch):
    from rovnav_launcher import up

    assert up.installed("json") and not up.installed("no_such_rovnav_module")
    monkeypatch.setattr(up, "installed", lambda module: module != "rovnav_pilot")
    assert cli.main(["up", "--check", "--only", "pilot,estimator"]) == 0
    text = capsys.readouterr().out
    assert "pilot: python -m rovnav_pilot --connect tcp/127.0.0.1:7447  # rovnav_pilot is not " \
        "installed" in text
    assert "estimator: python -m rovnav_estimator --connect tcp/127.0.0.1:7447\n" in text
