"""Operator authentication: login, tokens, expiry, lockout, password resolution."""

from __future__ import annotations

import pytest

from rovnav.errors import ConfigError
from rovnav_console.auth import OperatorAuth, resolve_password


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_login_gives_token_only_for_right_password():
    auth = OperatorAuth("s3cret")
    assert auth.login("wrong") is None
    assert auth.login("s3cre") is None
    assert auth.login("") is None
    token = auth.login("s3cret")
    assert token and auth.check(token)
    assert not auth.check(token + "x")
    assert not auth.check(None) and not auth.check("")


def test_tokens_expire_and_logout():
    clock = FakeClock()
    auth = OperatorAuth("pw", clock=clock, token_ttl_s=10.0)
    token = auth.login("pw")
    clock.t = 9.0
    assert auth.check(token)  # use extends its life
    clock.t = 18.0
    assert auth.check(token)
    clock.t = 29.0
    assert not auth.check(token)
    other = auth.login("pw")
    auth.logout(other)
    assert not auth.check(other)


def test_lockout_after_repeated_failures():
    clock = FakeClock()
    auth = OperatorAuth("pw", clock=clock, max_failures=3, lockout_s=30.0)
    for _ in range(3):
        assert auth.login("guess") is None
    assert auth.locked_for_s() == 30.0
    assert auth.login("pw") is None  # even the right one, while locked
    clock.t = 31.0
    assert auth.login("pw") is not None


def test_non_string_password_is_refused():
    auth = OperatorAuth("pw")
    assert auth.login(None) is None  # type: ignore[arg-type]
    assert auth.login(123) is None  # type: ignore[arg-type]


def test_resolve_password():
    assert resolve_password("flag", {"ROVNAV_CONSOLE_PASSWORD": "env"}) == ("flag", False)
    assert resolve_password(None, {"ROVNAV_CONSOLE_PASSWORD": "env"}) == ("env", False)
    pw, generated = resolve_password(None, {})
    assert generated and len(pw) >= 16
    with pytest.raises(ConfigError):
        resolve_password("", {})
    with pytest.raises(ConfigError):
        OperatorAuth("")


def test_lockout_is_per_client_address():
    clock = FakeClock()
    auth = OperatorAuth("pw", clock=clock, max_failures=3, lockout_s=30.0)
    for _ in range(3):
        assert auth.login("guess", "10.0.0.66") is None
    assert auth.locked_for_s("10.0.0.66") == 30.0 and auth.locked_for_s("10.0.0.5") == 0.0
    assert auth.login("pw", "10.0.0.66") is None
    token = auth.login("pw", "10.0.0.5")  # the operator elsewhere is not locked out
    assert token and auth.session_id(token) and auth.session_id("nope") is None


def test_origin_policy_and_content_type():
    from rovnav_console.doors import OriginPolicy, is_json_content_type

    policy = OriginPolicy(["https://proxy.example:8443"])
    assert policy.check(None, "127.0.0.1:8080", "http") is None  # not a browser
    assert policy.check("http://127.0.0.1:8080", "127.0.0.1:8080", "http") is None
    assert policy.check("http://127.0.0.1:80", "127.0.0.1", "http") is None  # default port
    assert policy.check("https://proxy.example:8443", "127.0.0.1:8080", "http") is None
    for bad in ("http://evil.example", "null", "http://127.0.0.1:8081", "https://127.0.0.1:8080"):
        assert policy.check(bad, "127.0.0.1:8080", "http"), bad
    assert policy.check("ws://127.0.0.1:8080", "127.0.0.1:8080", "ws") is None
    with pytest.raises(ValueError):
        OriginPolicy(["not a url"])
    assert is_json_content_type("application/json; charset=utf-8")
    assert is_json_content_type("application/merge-patch+json")
    assert not is_json_content_type("text/plain") and not is_json_content_type(None)


def test_stops_are_never_refused_for_want_of_control():
    from rovnav_console.control import is_stop

    assert is_stop("pilot", "mode", {"mode": "idle"}) and is_stop("pilot", "disarm", {})
    assert is_stop("pilot", "manual", {"surge": 0, "yaw": 0, "heave": 0, "lights": 0.5})
    assert not is_stop("pilot", "manual", {"surge": 0.1, "yaw": 0, "heave": 0})
    assert not is_stop("pilot", "manual", {"surge": False, "yaw": 0, "heave": 0})
    assert not is_stop("pilot", "mode", {"mode": "auto"}) and not is_stop("sim", "reset", None)
