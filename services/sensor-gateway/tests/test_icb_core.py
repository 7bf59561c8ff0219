"""IcbCore: the 8-out/7-in exchange, resynchronisation on garbage, timeouts and link health."""

from __future__ import annotations

import pytest

from rovnav.protocol import rovcom

from rovnav_gateway.icb_core import IcbCore

CMD = rovcom.encode_command(rovcom.Command(port=0.5))
REPLY = rovcom.encode_reply(rovcom.Reply(orientation_raw=rovcom.heading_to_orientation(45), depth_raw=900))


def test_sends_then_waits_for_the_reply():
    core = IcbCore()
    assert core.step(0.0, b"", CMD) == CMD
    assert core.step(0.01, b"", CMD) is None  # reply due
    assert core.step(0.016, REPLY[:4], CMD) is None  # half a reply
    assert core.step(0.017, REPLY[4:], CMD) == CMD  # complete: next command at once
    s = core.status(0.017, t=123.0)
    assert s.exchanges == 1 and s.link_ok and s.t == 123.0
    assert s.heading_deg == pytest.approx(45.0) and s.depth_raw == 900
    assert s.depth_m == pytest.approx(rovcom.depth_raw_to_m(900))


def test_timeout_resends_and_link_goes_down_after_half_a_second():
    core = IcbCore()
    core.step(0.0, b"", CMD)
    core.step(0.01, REPLY, CMD)
    assert core.link_ok(0.5)
    assert core.step(0.03, b"", CMD) is None
    assert core.step(0.061, b"", CMD) == CMD  # 50 ms without a reply: resend
    assert core.timeouts == 1
    assert not core.link_ok(0.52)


def test_garbage_is_skipped_and_counted():
    core = IcbCore()
    core.step(0.0, b"", CMD)
    out = core.step(0.01, b"\xff\x00\x40\x31" + REPLY, CMD)  # noise, including a false header start
    assert out == CMD
    s = core.status(0.01, 0.0)
    assert s.exchanges == 1 and s.bad_replies >= 1 and s.bytes_discarded == 4


def test_exchange_rate_over_the_last_second():
    core = IcbCore()
    now = 0.0
    core.step(now, b"", CMD)
    for _ in range(64):
        now += 1 / 64
        core.step(now, REPLY, CMD)
    assert core.exchange_rate_hz(now) == pytest.approx(64, abs=1)
    assert core.exchange_rate_hz(now + 2.0) == 0.0


def test_no_reply_yet_status():
    core = IcbCore()
    s = core.status(0.0, 0.0)
    assert not s.link_ok and s.exchanges == 0 and s.depth_raw == 0
