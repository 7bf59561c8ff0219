"""IcbCore: the 8-out/7-in exchange, resynchronisation on garbage, timeouts and link health."""

from __future__ import annotations

import pytest

from rovnav.protocol import rovcom

from rovnav_gateway.icb_core import IcbCore, Send

CMD = rovcom.encode_command(rovcom.Command(port=0.5))
REPLY = rovcom.encode_reply(rovcom.Reply(orientation_raw=rovcom.heading_to_orientation(45), depth_raw=900))


def test_sends_then_waits_for_the_reply():
    core = IcbCore()
    assert core.step(0.0, b"", CMD) == Send(CMD)
    assert core.step(0.01, b"", CMD) is None  # reply due
    assert core.step(0.016, REPLY[:4], CMD) is None  # half a reply
    assert core.step(0.017, REPLY[4:], CMD) == Send(CMD)  # complete: next command at once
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
    assert core.step(0.061, b"", CMD) == Send(CMD, discard_pending=True)  # 50 ms: resend, clean
    assert core.timeouts == 1
    assert not core.link_ok(0.52)


def test_garbage_is_skipped_and_counted():
    core = IcbCore()
    core.step(0.0, b"", CMD)
    out = core.step(0.01, b"\xff\x00\x40\x31" + REPLY, CMD)  # noise, including a false header start
    assert out == Send(CMD)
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


OTHER = rovcom.encode_command(rovcom.Command(port=-0.25, vertical=0.5))


def test_one_command_in_flight_and_the_latest_demand_wins():
    core = IcbCore()
    assert core.step(0.0, b"", CMD) == Send(CMD)
    # the demand changes twice while the reply is due: nothing is written, nothing queued
    assert core.step(0.005, b"", OTHER) is None
    assert core.step(0.010, b"", CMD) is None
    # the reply is in: the command written is the one current now, not the ones passed before
    assert core.step(0.016, REPLY, OTHER) == Send(OTHER)
    assert core.commands_sent == 2


def test_timeout_discards_pending_bytes_and_writes_the_current_command():
    core = IcbCore(reply_timeout_s=0.05)
    core.step(0.0, b"", CMD)
    assert core.step(0.02, REPLY[:3], CMD) is None  # a reply starts, then the line goes quiet
    out = core.step(0.05, b"", OTHER)
    assert out == Send(OTHER, discard_pending=True) and core.timeouts == 1
    # the torn reply's tail must not be glued to the next reply: it is dropped, the next counts
    # and after a good exchange the next write discards nothing
    assert core.step(0.06, REPLY[3:] + REPLY, OTHER) == Send(OTHER)
    assert core.exchanges == 1 and core.last_reply.depth_raw == 900
    assert core.framer.bytes_discarded == 4


def test_command_age_is_the_content_age_when_the_reply_arrives():
    core = IcbCore()
    assert core.command_age_s is None and core.status(0.0, 0.0).command_age_s is None
    core.step(1.0, b"", CMD, content_s=0.97)  # a demand received 30 ms before the write
    core.step(1.016, REPLY, CMD, content_s=1.016)
    assert core.command_age_s == pytest.approx(0.046)
    # a late reply: the age grows with the wait, which is what a lagging link must show
    core.step(1.100, REPLY, CMD, content_s=1.05)  # (the command written at 1.016 is acked)
    assert core.command_age_s == pytest.approx(1.100 - 1.016)
    assert core.status(1.1, 0.0).command_age_s == pytest.approx(0.084)
    assert core.counters(1.1)["command_age_s"] == pytest.approx(0.084)


def test_a_second_reply_to_one_command_acknowledges_nothing():
    core = IcbCore()
    core.step(0.0, b"", CMD)
    core.receive(0.016, REPLY + REPLY)
    assert core.exchanges == 1 and core.unexpected_replies == 1
