"""``rovnav navmodule flash`` against the running simulator: the flasher is a second adapter on
the simulated CAN bus while the gateway keeps its own; the module reboots into the programmed
image; a corrupt image is refused and the module runs on."""

from __future__ import annotations

import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from rovnav import rpc
from rovnav.keys import VehicleKeys
from rovnav.messages import unpack
from rovnav.testing import wait_for
from system import start_sim_and_gateway

KEYS = VehicleKeys()
FIRMWARE = Path(__file__).resolve().parent.parent / "firmware"
HEX = Path("build/avr/navmodule.hex")  # relative to firmware/, as the operator types it


@pytest.fixture(scope="module")
def hexfile() -> Path:
    if not all(shutil.which(t) for t in ("avr-gcc", "avr-objcopy", "avr-size")):
        pytest.skip("avr-gcc/binutils-avr not installed: cannot build build/avr/navmodule.hex "
                    "(apt-get install gcc-avr avr-libc binutils-avr)")
    if not (FIRMWARE / HEX).exists():
        proc = subprocess.run(["make", "-C", str(FIRMWARE)], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stdout + proc.stderr
    return FIRMWARE / HEX


class Recorder:
    def __init__(self, session):
        self.lock = threading.Lock()
        self.triplets: list[float] = []
        self.acks: list[tuple[float, dict]] = []
        self.subs = [session.declare_subscriber(KEYS.navmodule, self._on_sample),
                     session.declare_subscriber(KEYS.navmodule_ack, self._on_ack)]

    def _on_sample(self, sample):
        with self.lock:
            self.triplets.append(time.monotonic())

    def _on_ack(self, sample):
        with self.lock:
            self.acks.append((time.monotonic(), unpack(sample.payload.to_bytes())))

    def triplets_since(self, t: float) -> int:
        with self.lock:
            return sum(1 for x in self.triplets if x > t)

    def hellos_since(self, t: float) -> list[dict]:
        with self.lock:
            return [a for x, a in self.acks if x > t and a.get("command") == "hello"]


@pytest.fixture
def sim_and_gateway(zenoh_router, tmp_path):
    can_port, procs = start_sim_and_gateway(zenoh_router, tmp_path)
    try:
        yield can_port, procs, tmp_path
    finally:
        for p in reversed(procs):
            p.stop()


def logs(tmp_path) -> str:
    return "\n".join(f"--- {p.name}\n{p.read_text()[-3000:]}" for p in sorted(tmp_path.glob("*.log")))


def flash(image: Path, can_port: int) -> subprocess.CompletedProcess:
    """The operator's command line, from the firmware folder."""
    code = "import sys; from rovnav_launcher.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, "navmodule", "flash", str(image),
                           "--interface", "slcan", "--channel", f"socket://127.0.0.1:{can_port}"],
                          cwd=FIRMWARE, capture_output=True, text=True, timeout=60)


def test_flash_command_finds_the_flasher_or_says_where_it_looked(tmp_path, monkeypatch, capsys):
    from rovnav_launcher.cli import main

    monkeypatch.chdir(tmp_path)
    rc = main(["navmodule", "flash", "build/avr/navmodule.hex", "--check"])
    out = capsys.readouterr()
    if (FIRMWARE / HEX).exists():  # relative to firmware/ when not found from here
        assert rc == 0 and f"{FIRMWARE / HEX}: " in out.out and " pages, CRC-32 " in out.out
    else:
        assert rc == 2 and "cannot read" in out.err
    monkeypatch.setenv("ROVNAV_FIRMWARE_DIR", str(tmp_path / "nowhere"))
    assert main(["navmodule", "flash", "x.hex"]) == 2
    err = capsys.readouterr().err
    assert "rovnav_flash.py is not there" in err and "ROVNAV_FIRMWARE_DIR" in err


@pytest.mark.slow
def test_flash_over_the_simulated_bus_and_refuse_a_corrupt_image(hexfile, sim_and_gateway,
                                                                 session_factory, tmp_path):
    can_port, procs, logdir = sim_and_gateway
    client = session_factory()
    rec = Recorder(client)
    assert wait_for(lambda: rec.triplets_since(time.monotonic() - 1.0) > 0, 20), logs(logdir)

    # the gateway's reset RPC replies (its MSG_ACK comes before the bootloader's 3 s)
    t_reset = time.monotonic()
    reply = rpc.call(client, KEYS.rpc("gateway", "navmodule"), {"command": "reset"})
    assert reply["ok"] and reply["result"] == "accepted", reply
    assert not rec.hellos_since(t_reset)  # the ACK came before the module rebooted
    assert wait_for(lambda: rec.hellos_since(t_reset), 6), logs(logdir)
    assert rec.hellos_since(t_reset)[0]["reset_cause"] == 8  # watchdog reset
    assert wait_for(lambda: rec.triplets_since(time.monotonic() - 0.5) > 0, 10)

    # flash: a second adapter on the bus, the gateway stays connected on its own
    t_flash = time.monotonic()
    proc = flash(HEX, can_port)
    assert proc.returncode == 0, proc.stdout + proc.stderr + logs(logdir)
    assert "programmed and verified" in proc.stdout, proc.stdout
    assert wait_for(lambda: rec.hellos_since(t_flash), 3), logs(logdir)
    hellos = rec.hellos_since(t_flash)
    assert hellos[-1]["reset_cause"] == 8 and hellos[-1]["value"] == 100  # 100 Hz by default
    t_after = time.monotonic()
    assert wait_for(lambda: rec.triplets_since(t_after) > 50, 3), logs(logdir)  # triplets resume

    # a corrupt image (one data byte changed, record checksum now wrong): refused, nothing sent
    lines = hexfile.read_text().splitlines()
    rec_line = lines[3]
    flipped = rec_line[:9] + ("0" if rec_line[9] != "0" else "1") + rec_line[10:]
    bad = tmp_path / "corrupt.hex"
    bad.write_text("\n".join(lines[:3] + [flipped] + lines[4:]) + "\n")
    t_bad = time.monotonic()
    proc = flash(bad, can_port)
    assert proc.returncode == 2 and "refusing" in proc.stderr and "checksum" in proc.stderr, proc.stderr
    time.sleep(0.5)
    assert rec.hellos_since(t_bad) == []  # not reset
    assert rec.triplets_since(t_bad) > 40  # still running the old image
    for p in procs:
        assert p.alive(), logs(logdir)
