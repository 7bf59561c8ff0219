"""Fixtures of the firmware tests: the firmware folder and a private build directory."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

_HERE = Path(__file__).resolve().parent
# rovnav_flash is a tool module, not a package; firmware_testlib holds the skip markers
for _p in (_HERE.parent / "tools", _HERE):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))


@pytest.fixture(scope="session")
def firmware_dir() -> Path:
    return _HERE.parent


@pytest.fixture(scope="session")
def build_dir(tmp_path_factory) -> Path:
    """A build directory of this test session only: parallel runs never share objects."""
    return tmp_path_factory.mktemp("fw-build")
