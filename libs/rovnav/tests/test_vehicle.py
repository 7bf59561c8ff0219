"""The vehicle file: the default is found in a checkout and in the Docker image's layout, its
numbers are the thesis's, and a bad file is refused with the key named."""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from rovnav.errors import ConfigError
from rovnav.protocol import frames
from rovnav.vehicle import (DEFAULT_VEHICLE, ENV_DIR, ENV_FILE, load_vehicle, resolve_vehicle_path,
                            vehicle_from_dict)

REPO = Path(__file__).resolve().parents[3]
DEFAULT_FILE = REPO / "vehicles" / f"{DEFAULT_VEHICLE}.toml"


def good() -> dict:
    return tomllib.loads(DEFAULT_FILE.read_text())


def test_default_is_the_checkouts_file_with_the_thesis_numbers():
    v = load_vehicle(env={})
    assert Path(v.path) == DEFAULT_FILE
    assert v.thrust_max == 220 and v.lights_max == 200  # Appendix A
    port, stbd, vert = (v.thrusters[n] for n in ("port", "starboard", "vertical"))
    # thesis 5.5: u_starboard = +Kpx, u_port = -Kpx for surge: port is reversed
    assert port.reversed and not stbd.reversed and not vert.reversed
    assert (port.slot, stbd.slot, vert.slot) == (2, 3, 4)
    assert (port.direction_mask, stbd.direction_mask, vert.direction_mask) == (0x10, 0x20, 0x40)
    assert port.reverse_ratio == pytest.approx(0.0001389 / 0.0003, abs=1e-3)  # models.md, LABUST
    assert port.thrust_n(-1.0) == pytest.approx(-0.463 * port.thrust_n(1.0))
    # both at full forward give the thesis's 1.29 m/s against Wang & Clark's surge damping
    u = 1.29
    assert 2 * port.forward_max_n == pytest.approx(0.95 * u + 6.04 * u * u, rel=0.01)


def test_imu_mounting_is_the_one_the_decoder_uses():
    v = load_vehicle(env={})
    rpy = tuple(math.radians(d) for d in v.imu_mounting_rpy_deg)
    assert np.allclose(frames.r_body_from_sensor(rpy), frames.r_body_from_sensor())
    assert v.compass_heading_offset_deg == 0.0


def test_choice_then_env_file_then_env_dir(tmp_path):
    other = tmp_path / "other.toml"
    other.write_text(DEFAULT_FILE.read_text().replace('name = "videoray-pro3"', 'name = "other"'))
    assert load_vehicle(str(other), env={}).name == "other"
    assert load_vehicle(env={ENV_FILE: str(other)}).name == "other"
    assert load_vehicle(str(DEFAULT_FILE), env={ENV_FILE: str(other)}).name == "videoray-pro3"
    assert load_vehicle("other", env={ENV_DIR: str(tmp_path)}).name == "other"
    with pytest.raises(ConfigError, match="--vehicle-file: no vehicle file"):
        load_vehicle(str(tmp_path / "missing.toml"), env={})
    with pytest.raises(ConfigError, match=f"{ENV_FILE}: vehicle 'nosuch' not found"):
        load_vehicle(env={ENV_FILE: "nosuch"})


def _installed_copy(tmp_path: Path) -> Path:
    """The rovnav package alone, as a non-editable install puts it in site-packages."""
    site = tmp_path / "site-packages"
    shutil.copytree(REPO / "libs" / "rovnav" / "src" / "rovnav", site / "rovnav",
                    ignore=shutil.ignore_patterns("__pycache__"))
    return site


def test_an_installed_copy_finds_the_default_where_the_dockerfile_puts_it(tmp_path):
    dockerfile = (REPO / "Dockerfile").read_text()
    env_dir = re.search(rf"^ENV {ENV_DIR}=(\S+)$", dockerfile, re.M)
    assert env_dir, f"the Dockerfile must set {ENV_DIR}"
    workdir = re.search(r"^WORKDIR (\S+)$", dockerfile, re.M).group(1)
    assert re.search(r"^COPY vehicles/ vehicles/$", dockerfile, re.M)
    assert env_dir.group(1) == f"{workdir}/vehicles"
    ignored = (REPO / ".dockerignore").read_text().split()
    assert not any(p.strip("/*") == "vehicles" for p in ignored)
    # the image's layout, rebuilt here: the package away from the checkout, vehicles/ copied
    site = _installed_copy(tmp_path)
    image_dir = tmp_path / "opt" / "vehicles"
    shutil.copytree(REPO / "vehicles", image_dir)
    code = "from rovnav.vehicle import load_vehicle; print(load_vehicle().path)"
    base = {k: v for k, v in os.environ.items() if k not in (ENV_DIR, ENV_FILE)}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                         env={**base, "PYTHONPATH": str(site), ENV_DIR: str(image_dir)})
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == str(image_dir / f"{DEFAULT_VEHICLE}.toml")
    # without it there is nothing to find, and the error says what to set
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                         env={**base, "PYTHONPATH": str(site)})
    assert run.returncode != 0 and ENV_DIR in run.stderr and "--vehicle-file" in run.stderr


def _with(path: str, value) -> dict:
    data = good()
    *parents, key = path.split(".")
    node = data
    for p in parents:
        node = node[p]
    if value is _DELETE:
        del node[key]
    else:
        node[key] = value
    return data


_DELETE = object()


@pytest.mark.parametrize("path, value, message", [
    ("thrusters.port.reversed", "yes", "thrusters.port.reversed: must be true or false"),
    ("thrusters.port.max_magnitude", 221, "thrusters.port.max_magnitude: must be in [1, 220]"),
    ("thrusters.starboard.slot", 5, "thrusters.starboard.slot: must be in [2, 4]"),
    ("thrusters.starboard.direction_bit", 4, "thrusters.starboard.direction_bit: Appendix A pairs slot 3"),
    ("thrusters.vertical.slot", 2, "thrusters.vertical.direction_bit: Appendix A pairs slot 2"),
    ("thrusters.vertical.reverse_ratio", 0.0, "thrusters.vertical.reverse_ratio: must be in"),
    ("thrusters.port.forward_max_n", float("nan"), "thrusters.port.forward_max_n: must be a number"),
    ("thrusters.port.thrust_n", 3, "thrusters.port.thrust_n: unknown key"),
    ("thrusters.vertical", _DELETE, "thrusters.vertical: missing table"),
    ("limits.thrust_max", 300, "limits.thrust_max: must be in [1, 220]"),
    ("lights.max_magnitude", 201, "lights.max_magnitude: must be in [1, 200]"),
    ("lights.slot", 6, "lights.slot: must be in [5, 5]"),
    ("sensors.imu.mounting_rpy_deg", [0, 180], "sensors.imu.mounting_rpy_deg: must be [roll, pitch, yaw]"),
    ("sensors.compass.heading_offset_deg", 200.0, "sensors.compass.heading_offset_deg: must be in"),
    ("name", "", "name: must be a non-empty string"),
    ("colour", "yellow", "colour: unknown key"),
])
def test_bad_values_name_the_key(path, value, message):
    with pytest.raises(ConfigError) as err:
        vehicle_from_dict(_with(path, value))
    assert message in str(err.value)


def test_two_thrusters_in_one_slot_are_refused():
    data = _with("thrusters.starboard.slot", 2)
    data["thrusters"]["starboard"]["direction_bit"] = 4
    with pytest.raises(ConfigError, match="two thrusters share a byte"):
        vehicle_from_dict(data)


def test_a_file_that_is_not_toml_names_the_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [unclosed\n")
    with pytest.raises(ConfigError, match=r"bad\.toml: not valid TOML"):
        load_vehicle(str(bad), env={})
    assert resolve_vehicle_path(str(DEFAULT_FILE), env={}) == DEFAULT_FILE
