"""Whether the console still reaches the Zenoh network (pure core of the bridge's router watch).

Without its router a client session sees no sample, no liveliness token and no RPC reply, so the
page would show every service "absent" and every command "is the X service running?". The
bridge polls ``session.info.routers_zid()`` / ``peers_zid()`` and feeds the counts here; the
browsers get :meth:`RouterLink.snapshot` in every ``hello``/``alive`` message and name the
state as what it is: the router is lost, not each service.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class RouterLink:
    """Connected while the session has a router or a peer. ``since_t`` is the wall time of the
    last change (None before the first poll)."""

    connected: bool | None = None
    since_t: float | None = None
    routers: int = 0
    peers: int = 0

    def update(self, routers: int, peers: int, now_t: float) -> bool:
        """One poll: ``routers``/``peers`` zids seen at wall time ``now_t``; True if the state
        changed (the browsers must be told)."""
        if routers < 0 or peers < 0:
            raise ValueError(f"router/peer counts must be >= 0, got {routers}, {peers}")
        self.routers, self.peers = routers, peers
        connected = routers > 0 or peers > 0
        if connected == self.connected:
            return False
        self.connected, self.since_t = connected, now_t
        return True

    def snapshot(self) -> dict:
        return {"connected": self.connected, "since_t": self.since_t, "routers": self.routers,
                "peers": self.peers}

    def unreachable_hint(self, service: str) -> str:
        """What to say when ``service`` did not answer an RPC."""
        if self.connected is False:
            return "the console has lost its Zenoh router: no service can answer"
        return f"is the {service} service running?"
