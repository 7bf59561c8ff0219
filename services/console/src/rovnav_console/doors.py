"""What the console lets through, decided without I/O: reads vs commands, Origin, content type,
and per-client login throttling (pure, clock-injected).

- A request is a read only if its RPC is declared ``read`` in :mod:`rovnav.registry` and its body
  is empty; everything else (an empty ``calibrate``, an empty ``sim/reset``, an RPC the registry
  does not know) is a command and needs the operator. A pattern preview (``upload`` false) only
  computes waypoints and is also open.
- A browser sends ``Origin`` on every cross-site POST and WebSocket: a request whose Origin is not
  this console's own (or one given with ``--allow-origin``) is refused, so another page cannot
  use the operator's cookie. Clients that send no Origin (curl, scripts) are not browsers and are
  let through to the token check.
- A body must be declared ``application/json``: a ``text/plain`` POST is what a cross-site form
  can send without a CORS preflight.
- Wrong passwords lock out the address that sent them, not everyone.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from typing import Callable, Iterable
from urllib.parse import urlsplit

from rovnav import registry


def is_anonymous_read(service: str, name: str, body: dict | None) -> bool:
    """True if this RPC request changes nothing, so anyone may send it."""
    if body is None:
        return registry.is_read(service, name)
    return service == registry.PILOT and name == "pattern" and body.get("upload") is False


def needs_operator(service: str, name: str, body: dict | None) -> bool:
    return not is_anonymous_read(service, name, body)


def _origin_of(url: str) -> str | None:
    """``scheme://host[:port]`` of ``url`` in lower case, default ports dropped; None if not a URL."""
    try:
        parts = urlsplit(url.strip())
        port = parts.port
    except ValueError:
        return None
    if parts.scheme not in ("http", "https", "ws", "wss") or not parts.hostname:
        return None
    scheme = {"ws": "http", "wss": "https"}.get(parts.scheme, parts.scheme)
    default = 443 if scheme == "https" else 80
    host = parts.hostname.lower()
    if ":" in host:
        host = f"[{host}]"
    return f"{scheme}://{host}" + ("" if port in (None, default) else f":{port}")


class OriginPolicy:
    """Which ``Origin`` headers may change state: the console's own, plus ``allowed``."""

    def __init__(self, allowed: Iterable[str] = ()):
        self.allowed: set[str] = set()
        for url in allowed:
            origin = _origin_of(url)
            if origin is None:
                raise ValueError(f"not an origin (scheme://host[:port]): {url!r}")
            self.allowed.add(origin)

    def check(self, origin: str | None, host: str | None, scheme: str) -> str | None:
        """None if the request may pass, else why not. ``host`` is the request's Host header,
        ``scheme`` http or https (the scheme this console serves)."""
        if origin is None:
            return None  # not a browser: the token check still applies
        own = _origin_of(f"{scheme}://{host}") if host else None
        given = _origin_of(origin)
        if given is not None and (given == own or given in self.allowed):
            return None
        return f"cross-origin request from {origin!r} refused (this console is {own or '?'})"


def is_json_content_type(value: str | None) -> bool:
    if not value:
        return False
    media = value.split(";", 1)[0].strip().lower()
    return media == "application/json" or (media.startswith("application/") and media.endswith("+json"))


class LoginThrottle:
    """Wrong passwords per client address: ``max_failures`` in a row lock that address out for
    ``lockout_s``. At most ``max_clients`` addresses are remembered (the oldest are forgotten), so
    a flood of addresses costs bounded memory."""

    def __init__(self, clock: Callable[[], float] = time.monotonic, max_failures: int = 5,
                 lockout_s: float = 30.0, max_clients: int = 10000):
        self._clock = clock
        self.max_failures = max_failures
        self.lockout_s = lockout_s
        self.max_clients = max_clients
        self._clients: OrderedDict[str, tuple[int, float]] = OrderedDict()  # failures, locked until

    def locked_for_s(self, client: str) -> float:
        _, until = self._clients.get(client, (0, -1e18))
        return max(0.0, until - self._clock())

    def failed(self, client: str) -> None:
        failures, until = self._clients.pop(client, (0, -1e18))
        failures += 1
        if failures >= self.max_failures:
            failures, until = 0, self._clock() + self.lockout_s
        self._clients[client] = (failures, until)
        while len(self._clients) > self.max_clients:
            self._clients.popitem(last=False)

    def succeeded(self, client: str) -> None:
        self._clients.pop(client, None)
