"""ICB device (pure): computer-control window, replies, persistence, resync after garbage."""

import pytest

from rovnav.protocol import rovcom

from rovnav_sim import propellers
from rovnav_sim.icb_device import COMPUTER, PANEL, IcbDevice


def make(heading=123.0, depth=2.0):
    return IcbDevice(lambda: (heading, depth))


def cmd(**kw) -> bytes:
    """8 bytes from direction-bit terms (sign = bit); ``dev.command`` is in force terms."""
    return rovcom.encode_command(rovcom.Command(**kw))


def test_reply_carries_heading_and_depth_in_videoray_units():
    dev = make(heading=123.0, depth=2.0)
    reply = rovcom.decode_reply(dev.receive(0.5, cmd(port=0.5)))
    assert reply.heading_deg == 123
    assert reply.depth_m == pytest.approx(2.0, abs=0.1)
    # D4 = 1 pushes the port thruster backward (its propeller is mounted the other way)
    assert dev.mode == COMPUTER and dev.command.port == pytest.approx(-0.5, abs=0.01)


def test_panel_mode_after_5_s_of_silence_ignores_the_pc():
    dev = make()
    assert dev.receive(5.5, cmd(port=1.0)) == b""
    assert dev.mode == PANEL and dev.command == propellers.STOPPED
    assert dev.receive(6.0, cmd(port=1.0)) == b""
    dev.power_on(10.0)
    assert len(dev.receive(14.0, cmd(port=1.0))) == 7


def test_last_command_persists_when_the_pc_stops():
    dev = make()
    dev.receive(1.0, cmd(port=0.3, starboard=-0.4, vertical=0.2))
    dev.update_mode(100.0)
    assert dev.command.starboard == pytest.approx(-0.4, abs=0.01)
    assert dev.command.vertical == pytest.approx(0.2, abs=0.01)


def test_resynchronises_on_the_header_after_garbage():
    dev = make()
    garbage = b"\x00\x23\x99\xff\x23\x31\xff\xff\xff\x00\x00\x00"  # a header with bad values
    out = dev.receive(0.1, garbage + cmd(port=-1.0) + cmd(port=1.0)[:5])
    assert len(out) == 7 and dev.command.port == 1.0
    assert dev.bytes_discarded >= len(garbage) - 1 and dev.bad_commands == 1
    assert len(dev.receive(0.2, cmd(port=1.0)[5:])) == 7 and dev.command.port == -1.0
    assert dev.exchanges == 2


def test_byte_by_byte_is_the_same_as_whole_chunks():
    # the RS-232 line model delivers one byte at a time: the same replies, commands and
    # counters as the stream in one piece, garbage, a lone header byte and a cut command included
    stream = (b"\x23" + cmd(port=0.3) + b"\x00\x23\x23\x31\x07" + cmd(starboard=-0.6, lights=0.5)
              + cmd(vertical=0.2)[:5] + b"\xff" + cmd(port=-0.1))
    whole, single = make(), make()
    replies_whole = whole.receive(0.5, stream)
    replies_single = b"".join(single.receive(0.5, bytes([b])) for b in stream)
    assert replies_single == replies_whole and len(replies_whole) >= 3 * rovcom.REPLY_LEN
    for name in ("command", "raw_command", "exchanges", "bytes_discarded", "bad_commands", "mode"):
        assert getattr(single, name) == getattr(whole, name), name
