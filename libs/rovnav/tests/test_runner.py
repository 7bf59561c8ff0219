"""The service runner: one set of exit codes, and zenoh's own config passed through."""

from __future__ import annotations

import json
import time

import pytest
import zenoh

from rovnav.errors import ConfigError, LinkError
from rovnav.runner import EXIT_FAILURE, EXIT_OK, EXIT_USAGE, Service, run_service
from rovnav.session import SessionOptions, options_from, zenoh_config
from rovnav.testing import free_port


def _service(configure=lambda args: args, run=lambda shell, cfg: None) -> Service:
    def add_arguments(p):
        p.add_argument("--level", type=int, default=1)

    return Service("test-tool", "a test", add_arguments, configure, run)


def _dead_endpoint() -> str:
    return f"tcp/127.0.0.1:{free_port()}"


def test_usage_and_configuration_errors_exit_2(capsys):
    svc = _service()
    assert run_service(svc, ["--no-such-flag"]) == EXIT_USAGE
    assert run_service(svc, ["--level", "high"]) == EXIT_USAGE
    assert run_service(svc, ["--help"]) == EXIT_OK
    assert run_service(svc, ["--log-level", "LOUD"]) == EXIT_USAGE
    assert run_service(svc, ["--connect", "nonsense"]) == EXIT_USAGE
    assert run_service(svc, ["--cfg", "nocolon"]) == EXIT_USAGE
    assert run_service(svc, ["--cfg", "no/such/key:1"]) == EXIT_USAGE
    assert run_service(svc, ["--zenoh-config", "/nonexistent/zenoh.json5"]) == EXIT_USAGE

    def refuse(args):
        raise ConfigError(f"level must be 0..9, got {args.level}")

    assert run_service(_service(configure=refuse), ["--level", "12"]) == EXIT_USAGE
    assert "level must be 0..9, got 12" in capsys.readouterr().err

    def missing_file(args):
        with open("/nonexistent/mission.toml"):
            pass

    assert run_service(_service(configure=missing_file)) == EXIT_USAGE


def test_clean_stop_exits_0_and_failures_exit_1(zenoh_router, capsys):
    ran = []

    def ok(shell, cfg):
        ran.append(shell.name)

    assert run_service(_service(run=ok), ["--connect", zenoh_router]) == EXIT_OK and ran

    def link_fails(shell, cfg):
        raise LinkError("the CAN adapter went away")

    assert run_service(_service(run=link_fails), ["--connect", zenoh_router]) == EXIT_FAILURE
    assert "the CAN adapter went away" in capsys.readouterr().err

    def bug(shell, cfg):
        return {}["missing"]

    assert run_service(_service(run=bug), ["--connect", zenoh_router]) == EXIT_FAILURE

    def late_bad_value(shell, cfg):
        raise ValueError("a value went wrong while running")  # not a configuration error

    assert run_service(_service(run=late_bad_value), ["--connect", zenoh_router]) == EXIT_FAILURE


def _connected_to_router(shell) -> bool:
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        if list(shell.session.info.routers_zid()):
            return True
        time.sleep(0.05)
    return False


def test_cfg_is_applied_last_and_wins(zenoh_router):
    """``--connect`` names a dead port; ``--cfg connect/endpoints`` (applied last) names the
    test router, so the service connects to it. (Peer mode: a session that cannot reach its
    endpoints still opens, so a pass-through that failed shows as no router, not a hang.)"""
    seen = []
    svc = _service(run=lambda shell, cfg: seen.append(_connected_to_router(shell)))
    code = run_service(svc, ["--mode", "peer", "--connect", _dead_endpoint(),
                             "--cfg", f"connect/endpoints:{json.dumps([zenoh_router])}"])
    assert code == EXIT_OK and seen == [True]


def test_zenoh_config_file_is_the_base_and_flags_win(zenoh_router, tmp_path):
    conf = tmp_path / "zenoh.json5"
    conf.write_text('// a zenoh config file, JSON5\n{ mode: "peer", connect: { endpoints: '
                    f'["{zenoh_router}"] }}, transport: {{ unicast: {{ max_links: 2 }} }} }}\n')
    seen = []
    svc = _service(run=lambda shell, cfg: seen.append(_connected_to_router(shell)))
    assert run_service(svc, ["--zenoh-config", str(conf)]) == EXIT_OK and seen == [True]

    opts = options_from(None, env={"ROVNAV_ZENOH_CONFIG": str(conf)})
    z = zenoh_config(opts)
    assert json.loads(z.get_json("connect/endpoints")) == [zenoh_router]  # the file's
    assert json.loads(z.get_json("transport/unicast/max_links")) == 2
    assert json.loads(z.get_json("scouting/multicast/enabled")) is False  # rovnav's, file silent
    flagged = options_from(None, env={"ROVNAV_ZENOH_CONFIG": str(conf),
                                      "ROVNAV_CONNECT": "tcp/10.0.0.9:7447"})
    assert json.loads(zenoh_config(flagged).get_json("connect/endpoints")) == ["tcp/10.0.0.9:7447"]


def test_without_a_file_rovnav_settings_are_the_config():
    z = zenoh_config(SessionOptions(connect=["tcp/127.0.0.1:9"], cfg=["transport/unicast/max_links:3"]))
    assert json.loads(z.get_json("mode")) == "client"
    assert json.loads(z.get_json("connect/endpoints")) == ["tcp/127.0.0.1:9"]
    assert json.loads(z.get_json("transport/unicast/max_links")) == 3
    assert isinstance(z, zenoh.Config)
    with pytest.raises(ConfigError, match="max_links"):
        zenoh_config(SessionOptions(cfg=['transport/unicast/max_links:"many"']))
