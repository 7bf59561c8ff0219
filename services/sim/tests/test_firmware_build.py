"""The simulator builds the firmware's host library on demand: from a fresh clone (no build
directory) and with several processes starting at once (one builds, the others wait)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest

from rovnav_sim.firmware_module import firmware_dir

pytestmark = pytest.mark.skipif(shutil.which("make") is None or shutil.which("cc") is None,
                                reason="make and a host C compiler (cc) are needed")

SCRIPT = """
from rovnav_sim.config import SimConfig
from rovnav_sim.world import World
w = World(SimConfig())
frames = w.step(0.2)
print(len(frames), w.navmodule.mode)
"""


def test_fresh_checkout_concurrent_processes_build_once(tmp_path):
    fw = tmp_path / "firmware"
    fw.mkdir()
    src = firmware_dir()
    shutil.copytree(src / "src", fw / "src")
    for name in ("Makefile", "bootloader.dbc"):
        shutil.copy(src / name, fw / name)
    assert not (fw / "build").exists()
    env = {**os.environ, "ROVNAV_FIRMWARE_DIR": str(fw)}
    procs = [subprocess.Popen([sys.executable, "-c", SCRIPT], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(4)]
    results = [p.communicate(timeout=120) for p in procs]
    for p, (out, err) in zip(procs, results):
        assert p.returncode == 0, err
        assert out.split() == ["61", "application"]  # HELLO + 20 triplets
    built = sorted(q.name for q in (fw / "build" / "host").iterdir())
    assert built == [".build.lock", "libnavmodule.so"]  # no half-written leftovers
