"""docker-compose.yml and docker-compose.hardware.yml agree with the launcher's service table."""

from __future__ import annotations

import copy
import json
from importlib import metadata
from pathlib import Path

import pytest
import yaml

from rovnav_launcher import compose
from rovnav_launcher import services as table

REPO = Path(__file__).resolve().parents[1]
FILES = {False: REPO / "docker-compose.yml", True: REPO / "docker-compose.hardware.yml"}


def load(hardware: bool) -> dict:
    return yaml.safe_load(FILES[hardware].read_text(encoding="utf-8"))


@pytest.mark.parametrize("hardware", [False, True])
def test_compose_files_match_the_table(hardware):
    assert compose.check(load(hardware), hardware=hardware) == []


@pytest.mark.parametrize("hardware", [False, True])
def test_every_launcher_service_runs_the_same_module_and_args(hardware):
    """Independent of the checker: the same command as `rovnav up`, host names aside."""
    services = load(hardware)["services"]
    local = table.Target()
    hosts = {"127.0.0.1": ("sim", "0.0.0.0", compose.GCS_HOST)}
    for spec in table.table(hardware):
        assert spec.name in services, spec.name
        svc = services[spec.name]
        want = table.resolve(spec, local).argv("python")
        have = [str(x) for x in svc["command"]]
        assert have[:3] == want[:3], spec.name  # python -m <module>
        assert len(have) == len(want), spec.name
        for h, w in zip(have[3:], want[3:]):
            assert h == w or any(w.replace(k, v) == h for k, vs in hosts.items() for v in vs) \
                or (hardware and h.startswith("/dev/")) or spec.name == "recorder", (h, w)
        env = svc["environment"]
        assert env["ROVNAV_CONNECT"] == "tls/zenoh:7447"  # explicit endpoint, no multicast, TLS
        # each container its own identity: the certificate named in its zenoh config
        assert env["ROVNAV_ZENOH_CONFIG"] == f"/pki/zenoh/{spec.name}.json5"
        assert "./pki:/pki:ro" in svc["volumes"]
        assert set(env) == {"ROVNAV_CONNECT", "ROVNAV_ZENOH_CONFIG", *(k for k, _ in spec.env)}
        assert "zenoh" in svc["depends_on"]
        assert svc["image"] == compose.IMAGE
    assert ("sim" in services) is not hardware


@pytest.mark.parametrize("hardware", [False, True])
def test_router_is_pinned_and_listens_on_tls_with_its_generated_config(hardware):
    zenoh = load(hardware)["services"]["zenoh"]
    assert zenoh["image"] == f"eclipse/zenoh:{metadata.version('eclipse-zenoh')}"
    assert zenoh["command"] == ["-c", "/pki/zenoh/router.json5"]
    assert zenoh["ports"] == ["7447:7447"]  # TLS with client certificates only
    assert zenoh["volumes"] == ["./pki:/pki:ro"]


def test_compose_configs_make_a_tls_router_with_acl(tmp_path):
    from rovnav_launcher import pki_cli

    assert pki_cli.main(["init", str(tmp_path)]) == 0
    assert pki_cli.main(["compose", "--dir", str(tmp_path)]) == 0
    router = json.loads((tmp_path / "zenoh" / "router.json5").read_text())
    assert router["listen"]["endpoints"] == ["tls/[::]:7447"]
    tls = router["transport"]["link"]["tls"]
    assert tls["enable_mtls"] is True
    assert tls["listen_certificate"] == "/pki/router.crt"
    assert router["access_control"]["enabled"] is True
    assert router["access_control"]["default_permission"] == "deny"
    services = load(False)["services"]
    for name in services:
        if name == "zenoh":
            continue
        client = json.loads((tmp_path / "zenoh" / f"{name}.json5").read_text())
        assert client["connect"]["endpoints"] == ["tls/zenoh:7447"]
        assert client["transport"]["link"]["tls"]["connect_certificate"] == f"/pki/{name}.crt"
        assert (tmp_path / f"{name}.crt").is_file()


def test_published_ports_and_sim_endpoints():
    services = load(False)["services"]
    # plain HTTP: on the Docker host's loopback only, never every interface
    assert services["console"]["ports"] == [f"127.0.0.1:{table.HTTP_PORT}:{table.HTTP_PORT}"]
    assert services["gateway"]["environment"]["CAN_CHANNEL"] == "socket://sim:7600"
    gateway = services["gateway"]["command"]
    assert gateway[gateway.index("--serial") + 1] == "socket://sim:7601"
    assert services["video"]["command"][-1] == "http://sim:7602/front.mjpg"
    assert services["recorder"]["profiles"] == ["recorder"]  # optional, like in `rovnav up`


def test_hardware_variant_passes_the_devices_through():
    gw = load(True)["services"]["gateway"]
    assert "${ROVNAV_SERIAL_DEVICE:-/dev/ttyUSB0}:/dev/ttyUSB0" in gw["devices"]
    assert gw["command"][-2:] == ["--serial", "/dev/ttyUSB0"]
    assert gw["environment"]["CAN_INTERFACE"] == "${CAN_INTERFACE:-slcan}"
    assert "sim" not in gw["depends_on"]


def test_checker_reports_a_drifted_copy():
    doc = copy.deepcopy(load(False))
    doc["services"]["estimator"]["command"][2] = "rovnav_estimator_old"
    doc["services"]["pilot"]["command"].append("--verbose")
    doc["services"]["zenoh"]["image"] = "eclipse/zenoh:1.0.0"
    doc["services"]["console"]["ports"] = ["9090:8080"]
    doc["services"]["gateway"]["environment"]["CAN_BITRATE"] = "500000"
    del doc["services"]["video"]
    doc["services"]["extra"] = {"image": "x"}
    problems = "\n".join(compose.check(doc))
    for text in ("estimator: command", "pilot: command", "zenoh: image", "console: ports",
                 "gateway: environment", "'video' is missing", "'extra' is not in"):
        assert text in problems, text
    assert compose.check({"version": "3"}) == ["no 'services' map"]


def test_generator_output_is_what_is_checked_in():
    for hardware, path in FILES.items():
        assert compose.dump(hardware) == path.read_text(encoding="utf-8")


def test_compose_command_checks_a_file(tmp_path, capsys):
    from rovnav_launcher import cli

    assert cli.main(["compose", "--check", str(FILES[False])]) == 0
    doc = load(False)
    doc["services"]["sim"]["command"][-1] = "7777"
    drifted = tmp_path / "docker-compose.yml"
    drifted.write_text(yaml.safe_dump(doc))
    assert cli.main(["compose", "--check", str(drifted)]) == 1
    assert "sim: command" in capsys.readouterr().out


# The Compose Specification's own JSON schema (compose-spec/compose-spec, schema/compose-spec.json
# at a08f8d51631b7127ddac3d2c65537db429d0f1d0), vendored: what `docker compose config` checks.
COMPOSE_SCHEMA = REPO / "tests" / "data" / "compose-spec.json"


@pytest.mark.parametrize("hardware", [False, True])
def test_compose_files_validate_against_the_compose_specification(hardware):
    import json

    import jsonschema

    schema = json.loads(COMPOSE_SCHEMA.read_text(encoding="utf-8"))
    jsonschema.Draft7Validator.check_schema(schema)
    errors = sorted(jsonschema.Draft7Validator(schema).iter_errors(load(hardware)), key=str)
    assert not errors, "\n".join(f"{list(e.path)}: {e.message}" for e in errors)
    broken = load(hardware)
    broken["services"]["pilot"]["restart"] = ["always"]  # the validator does reject
    assert list(jsonschema.Draft7Validator(schema).iter_errors(broken))


def test_hardware_file_stands_alone_without_a_simulator():
    doc = load(True)
    assert doc["name"] == "rovnav-hardware"  # its own project, not merged onto the sim's
    assert "sim" not in doc["services"]
    for name, svc in doc["services"].items():
        text = yaml.safe_dump(svc)
        assert "sim:" not in text and "socket://" not in text, name
        assert "sim" not in (svc.get("depends_on") or []), name


@pytest.mark.parametrize("hardware", [False, True])
def test_every_service_has_a_healthcheck_and_recordings_a_named_volume(hardware):
    doc = load(hardware)
    for name, svc in doc["services"].items():
        if name == "zenoh":
            continue  # the router image has no shell; its clients' health shows it
        test = svc["healthcheck"]["test"]
        if name == "console":
            assert "/api/info" in test[-1]
        else:
            assert test == ["CMD", "rovnav", "health", name]
    assert "recordings:/data" in doc["services"]["recorder"]["volumes"]
    assert "recordings" in doc["volumes"]


def _dockerfile_stages() -> list[list[str]]:
    """The Dockerfile's instructions (continuation lines joined), one list per stage."""
    text = (REPO / "Dockerfile").read_text(encoding="utf-8")
    joined = [line for line in text.replace("\\\n", " ").splitlines()
              if line.strip() and not line.lstrip().startswith("#")]
    stages: list[list[str]] = []
    for line in joined:
        if line.startswith("FROM "):
            stages.append([])
        stages[-1].append(line)
    return stages


def test_image_is_multi_stage_and_its_runtime_stage_has_no_compiler():
    build, runtime = _dockerfile_stages()
    assert build[0].endswith("AS build") and runtime[0].endswith("AS runtime")
    assert any("gcc" in line for line in build)
    installs = " ".join(line for line in runtime if "apt-get install" in line or "apk add" in line)
    assert "libglib2.0-0" in installs
    for tool in ("gcc", "make", "libc6-dev", "build-essential", "g++", "clang"):
        assert f" {tool} " not in f"{installs} ", tool
    # and the image's own build fails if one slipped in through a base image or a package
    assert any("command -v gcc" in line and "exit 1" in line for line in runtime)
    assert "COPY ./lab" not in " ".join(runtime) and "lab/" not in " ".join(runtime)
    assert any(line.startswith("HEALTHCHECK") and "rovnav\", \"health" in line for line in runtime)
    cmd = next(line for line in runtime if line.startswith("CMD"))
    assert '"rovnav", "up", "--hardware"' in cmd


def test_image_carries_blueos_extension_metadata():
    import json
    import re

    labels = {}
    for line in _dockerfile_stages()[-1]:
        if line.startswith("LABEL "):
            for key, value in re.findall(r"([\w.]+)=('[^']*'|\"[^\"]*\")", line):
                labels[key] = value[1:-1]
    assert re.fullmatch(r"\d+\.\d+\.\d+", labels["version"])
    permissions = json.loads(labels["permissions"])
    assert permissions["HostConfig"]["NetworkMode"] == "host"
    assert {d["PathInContainer"] for d in permissions["HostConfig"]["Devices"]} >= {"/dev/ttyUSB0"}
    assert any(b.endswith(":/data:rw") for b in permissions["HostConfig"]["Binds"])
    for key in ("authors", "company", "tags"):
        json.loads(labels[key])
    assert labels["type"] and labels["requirements"].startswith("core >=")
