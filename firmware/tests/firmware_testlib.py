"""Helpers shared by the firmware tests (imported by name: conftest puts this folder on sys.path)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

FIRMWARE = Path(__file__).resolve().parent.parent


def have_avr_toolchain() -> bool:
    return all(shutil.which(t) for t in ("avr-gcc", "avr-objcopy", "avr-size"))


needs_avr = pytest.mark.skipif(not have_avr_toolchain(),
                               reason="avr-gcc/binutils-avr not installed (apt-get install gcc-avr "
                                      "avr-libc binutils-avr; CI installs them)")
needs_simavr = pytest.mark.skipif(shutil.which("simavr") is None,
                                  reason="simavr not installed (apt-get install simavr)")
needs_cc = pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None,
                              reason="no host C compiler (cc)")
