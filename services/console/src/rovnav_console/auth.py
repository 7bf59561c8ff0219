"""Operator authentication: one password exchanged for session tokens (pure, clock-injected).

Anyone may watch; commanding the vehicle needs a token from :meth:`OperatorAuth.login`. The
password and the tokens are compared in constant time (``hmac.compare_digest``) so response time
does not leak how much of a guess was right. Repeated wrong passwords lock login for a while to
make guessing slow: per client address (:class:`~rovnav_console.doors.LoginThrottle`), so a
stranger's guesses do not lock the real operator out. Tokens expire after ``token_ttl_s`` without
use. Each token has a public session id (never the token itself) naming who holds control.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
import time
from typing import Callable, Mapping

from rovnav.errors import ConfigError

from rovnav_console.doors import LoginThrottle

PASSWORD_ENV = "ROVNAV_CONSOLE_PASSWORD"
COOKIE_NAME = "rovnav_operator"


def generate_password() -> str:
    """A random password that is easy to type from a terminal (about 60 bits)."""
    return "-".join(secrets.token_hex(2) for _ in range(4))


def resolve_password(flag: str | None, env: Mapping[str, str] | None = None) -> tuple[str, bool]:
    """The operator password from the flag, else the environment, else a new one.

    Returns ``(password, generated)``; ConfigError for an empty password.
    """
    env = os.environ if env is None else env
    value = flag if flag is not None else env.get(PASSWORD_ENV)
    if value is None:
        return generate_password(), True
    if not value:
        raise ConfigError(f"the operator password (--operator-password / {PASSWORD_ENV}) is empty")
    return value, False


def _digest(text: str) -> bytes:
    # Hash both sides first so compare_digest sees equal lengths whatever was typed.
    return hashlib.sha256(text.encode("utf-8")).digest()


class OperatorAuth:
    def __init__(self, password: str, clock: Callable[[], float] = time.monotonic,
                 token_ttl_s: float = 12 * 3600.0, max_failures: int = 5, lockout_s: float = 30.0):
        if not password:
            raise ConfigError("operator password must not be empty")
        self._password = _digest(password)
        self._clock = clock
        self.token_ttl_s = token_ttl_s
        self.throttle = LoginThrottle(clock, max_failures, lockout_s)
        self._tokens: dict[bytes, float] = {}  # sha256(token) -> expiry (clock s)
        self._sessions: dict[bytes, str] = {}  # sha256(token) -> public session id

    def locked_for_s(self, client: str = "") -> float:
        """Seconds until ``client`` may log in again after too many wrong passwords (0: open)."""
        return self.throttle.locked_for_s(client)

    def login(self, password: str, client: str = "") -> str | None:
        """A new token for the right password, None otherwise (also while ``client`` is locked
        out)."""
        if not isinstance(password, str) or self.locked_for_s(client) > 0:
            return None
        if not hmac.compare_digest(_digest(password), self._password):
            self.throttle.failed(client)
            return None
        self.throttle.succeeded(client)
        token = secrets.token_urlsafe(32)
        self._tokens[_digest(token)] = self._clock() + self.token_ttl_s
        self._sessions[_digest(token)] = secrets.token_hex(6)
        return token

    def session_id(self, token: str | None) -> str | None:
        """The public id of a live token's session, None for no or a dead token."""
        if not self.check(token):
            return None
        return self._sessions.get(_digest(token or ""))

    def check(self, token: str | None) -> bool:
        """True if ``token`` is a live session token; using it extends its life."""
        if not token or not isinstance(token, str):
            return False
        now = self._clock()
        key = _digest(token)
        # Tokens are looked up by their SHA-256, so lookup timing says nothing about the token.
        for stored, stored_expiry in list(self._tokens.items()):
            if stored_expiry < now:
                del self._tokens[stored]
                self._sessions.pop(stored, None)
        expiry = self._tokens.get(key)
        if expiry is None:
            return False
        self._tokens[key] = now + self.token_ttl_s
        return True

    def logout(self, token: str | None) -> None:
        if token:
            self._tokens.pop(_digest(token), None)
            self._sessions.pop(_digest(token), None)
