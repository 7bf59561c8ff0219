"""The firmware's make targets: AVR build within budget, C unit tests on the host and on an AVR
core under simavr, generated code up to date, master-routine timing within 905 Hz."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from firmware_testlib import needs_avr, needs_cc, needs_simavr

VENV_CANTOOLS = Path(sys.executable).with_name("cantools")


def make(firmware_dir: Path, build_dir: Path, *targets: str) -> subprocess.CompletedProcess:
    cmd = ["make", "-C", str(firmware_dir), f"BUILD={build_dir}", f"PYTHON={sys.executable}",
           f"CANTOOLS={VENV_CANTOOLS}", *targets]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=240)


def _check(proc: subprocess.CompletedProcess) -> str:
    assert proc.returncode == 0, f"make failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
    return proc.stdout


@needs_avr
def test_avr_build_within_budget(firmware_dir, build_dir):
    out = _check(make(firmware_dir, build_dir, "all"))
    app = re.search(r"application\s+flash\s+(\d+) / 28672 B.*static RAM\s+(\d+) / 1536 B", out)
    boot = re.search(r"bootloader\s+flash\s+(\d+) / 4096 B", out)
    assert app and boot, out
    assert int(app.group(1)) <= 28672 and int(app.group(2)) <= 1536
    assert int(boot.group(1)) <= 4096
    for name in ("navmodule.elf", "navmodule.hex", "bootloader.elf", "bootloader.hex"):
        assert (build_dir / "avr" / name).stat().st_size > 0
    # the bootloader is linked into the 4 KiB boot section
    first = (build_dir / "avr" / "bootloader.hex").read_text().splitlines()[:2]
    assert any(line.startswith(":02000002") or line[3:7] == "7000" for line in first), first


@needs_cc
def test_host_unit_tests(firmware_dir, build_dir):
    out = _check(make(firmware_dir, build_dir, "host-test"))
    assert re.search(r"DONE 0 checks \d+", out), out
    assert "FAIL" not in out


@needs_avr
@needs_simavr
def test_unit_tests_on_avr_core_under_simavr(firmware_dir, build_dir):
    out = _check(make(firmware_dir, build_dir, "simavr-test"))
    assert re.search(r"\[simavr atmega128\] DONE 0", out), out
    assert "PASS triplet_frames" in out and "PASS malformed_fields" in out


def test_generated_code_is_current(firmware_dir, build_dir):
    out = _check(make(firmware_dir, build_dir, "check-generated"))
    assert "up to date" in out


def test_stale_generated_code_is_caught(firmware_dir, tmp_path):
    """A DBC change that src/gen does not have must fail the check."""
    dbc = Path(firmware_dir, "..", "libs/rovnav/src/rovnav/protocol/navmodule.dbc").resolve()
    changed = tmp_path / "navmodule.dbc"
    changed.write_text(dbc.read_text().replace('"4-bit sample counter', '"4-bit sample count'))
    proc = subprocess.run([sys.executable, str(firmware_dir / "tools/check_generated.py"),
                           "--cantools", str(VENV_CANTOOLS), str(changed)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    assert "stale" in proc.stdout


@needs_avr
@needs_simavr
def test_budget_reports_worst_case_master_routine(firmware_dir, build_dir):
    out = _check(make(firmware_dir, build_dir, "budget"))
    m = re.search(r"worst-case master routine ([\d.]+) us at 16 MHz, within the 1105 us", out)
    assert m, out
    assert 100 < float(m.group(1)) < 1105
