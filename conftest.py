"""Fixtures shared by every test folder: free loopback ports and a real Zenoh router."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from rovnav.testing import free_port

REPO = Path(__file__).resolve().parent


@pytest.fixture
def port() -> int:
    return free_port()


@pytest.fixture
def zenoh_router():
    """A Zenoh router on a fresh loopback port; yields its endpoint ``tcp/127.0.0.1:PORT``."""
    from rovnav.session import SessionOptions, open_session

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = open_session(SessionOptions(mode="router", connect=[], listen=[endpoint]))
    try:
        yield endpoint
    finally:
        router.close()


@pytest.fixture
def session_factory(zenoh_router):
    """``make()`` opens a client session on the test router; all are closed at teardown."""
    from rovnav.session import SessionOptions, open_session

    sessions = []

    def make(vehicle: str = "videoray"):
        s = open_session(SessionOptions(mode="client", connect=[zenoh_router], vehicle=vehicle))
        sessions.append(s)
        return s

    yield make
    for s in sessions:
        s.close()


@pytest.fixture
def python_exe() -> str:
    return sys.executable
