"""IcbLine: the RS-232 line in real time (9600 baud, polling ICB, small FIFO with overrun)."""

from __future__ import annotations

import pytest

from rovnav.protocol import rovcom

from rovnav_sim.icb_device import IcbDevice
from rovnav_sim.icb_line import BYTE_S, IcbLine


def make():
    device = IcbDevice(lambda: (0.0, 0.0))
    line = IcbLine(lambda data: device.receive(0.0, data), on_overrun=device.overrun)
    return device, line


def cmd(port: float) -> bytes:
    """A command for ``port`` of forward force on the port thruster: its direction bit is
    reversed, so the direction-bit input is ``-port`` (``device.command`` is in force terms)."""
    return rovcom.encode_command(rovcom.Command(port=-port))


def test_a_reply_leaves_when_command_and_reply_have_crossed_the_line():
    device, line = make()
    line.arrive(1.0, cmd(0.5))
    assert line.next_due_s() == pytest.approx(1.0 + 8 * BYTE_S)
    assert line.advance(1.0 + 7 * BYTE_S) == [] and device.exchanges == 0  # not all in yet
    assert line.advance(line.next_due_s()) == []  # the 8th byte: applied, reply starts
    assert device.command.port == pytest.approx(0.5, abs=0.005)
    assert line.next_due_s() == pytest.approx(1.0 + 15 * BYTE_S)
    (reply,) = line.advance(1.0 + 15 * BYTE_S)
    assert len(reply) == rovcom.REPLY_LEN and line.next_due_s() is None


def test_a_burst_keeps_only_the_newest_command():
    device, line = make()
    burst = b"".join(cmd(i / 10) for i in range(1, 11))
    line.arrive(2.0, burst)
    assert line.bytes_overrun == 9 * 8
    replies = line.advance(2.1)
    assert len(replies) == 1 and device.exchanges == 1
    assert device.command.port == pytest.approx(1.0)


def test_a_command_written_during_a_reply_waits_for_it_then_supersedes_nothing_older():
    device, line = make()
    line.arrive(0.0, cmd(0.2))
    line.advance(8 * BYTE_S)  # applied; the ICB now answers for 7.3 ms and reads nothing
    line.arrive(9 * BYTE_S, cmd(0.4))
    assert line.advance(15 * BYTE_S) and device.command.port == pytest.approx(0.2, abs=0.005)
    # the second command is received after the reply: 8 byte-times from the reply's end
    assert line.next_due_s() == pytest.approx(23 * BYTE_S)
    line.advance(23 * BYTE_S)
    assert device.command.port == pytest.approx(0.4, abs=0.005) and line.bytes_overrun == 0


def test_a_late_reader_cannot_make_old_bytes_new():
    """Bytes read late (the simulator was descheduled) that the FIFO cannot hold are lost, even
    when each chunk on its own would fit: the ICB is never more than one command behind."""
    device, line = make()
    for i in range(5):
        line.arrive(3.0, cmd(i / 10))
    line.advance(4.0)
    assert device.exchanges == 1 and device.command.port == pytest.approx(0.4, abs=0.005)


def test_a_command_cut_by_an_overrun_is_dropped_not_glued_to_the_next():
    device, line = make()
    a = rovcom.encode_command(rovcom.Command(port=0.9))
    b = rovcom.encode_command(rovcom.Command(port=0.1, starboard=-0.2, vertical=0.3, lights=0.4))
    line.arrive(0.0, a)
    line.advance(3 * BYTE_S)  # the ICB has the head of ``a``
    line.arrive(3.5 * BYTE_S, b)  # then ``b`` lands on ``a``'s tail: 13 bytes for 8 places
    assert line.bytes_overrun == 5
    line.advance(1.0)
    # the head of ``a`` + ``b`` is 8 bytes starting with the header: without the overrun
    # flag it would be applied as a wrong command
    assert device.exchanges == 1 and device.raw_command == b


def test_bytes_the_stalled_icb_never_took_are_overrun_by_newer_ones():
    device, line = make()
    line.arrive(0.0, cmd(0.3))  # then the simulator stops before the ICB runs again
    line.arrive(2.0, cmd(0.7))  # after the stall: the newest command, read first
    line.advance(2.1)
    assert device.exchanges == 1 and device.command.port == pytest.approx(0.7, abs=0.005)
    assert line.bytes_overrun == 8


def test_fifo_size_is_checked():
    with pytest.raises(ValueError):
        IcbLine(lambda d: b"", rx_fifo_bytes=0)
