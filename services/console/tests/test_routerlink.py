"""The console's view of its own link to the Zenoh network."""

from __future__ import annotations

import pytest

from rovnav_console.routerlink import RouterLink


def test_changes_are_reported_once_with_their_time():
    link = RouterLink()
    assert link.snapshot()["connected"] is None
    assert link.update(1, 0, 10.0) is True and link.connected is True and link.since_t == 10.0
    assert link.update(1, 0, 11.0) is False and link.since_t == 10.0
    assert link.update(0, 0, 12.0) is True and link.snapshot() == {
        "connected": False, "since_t": 12.0, "routers": 0, "peers": 0}
    assert link.update(0, 2, 13.0) is True and link.connected is True  # peer mode counts too


def test_the_hint_names_the_router_when_it_is_lost_and_the_service_otherwise():
    link = RouterLink()
    assert link.unreachable_hint("gateway") == "is the gateway service running?"
    link.update(0, 0, 1.0)
    assert "lost its Zenoh router" in link.unreachable_hint("gateway")
    with pytest.raises(ValueError):
        link.update(-1, 0, 2.0)
