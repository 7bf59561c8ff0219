"""Fixtures of the bridge's tests; helpers in ``mavtest`` (this folder is put on sys.path)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from mavtest import PilotBackend  # noqa: E402


@pytest.fixture
def pilot() -> PilotBackend:
    return PilotBackend()
