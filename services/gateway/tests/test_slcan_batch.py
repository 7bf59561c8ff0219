"""The gateway's batch reader of SLCAN lines against python-can's own slcan parser: the same
messages from the same bytes, every garbled line counted, nothing accepted lost."""

from __future__ import annotations

import can
import pytest
from can.interfaces.slcan import slcanBus

from rovnav_gateway.slcan_bus import MAX_LINE_BYTES, CountingSlcanBus

# every kind of line python-can parses or skips without error, terminators CR and BEL
VALID = (b"t1016000102030405\r" b"t1010\r" b"t7FF8" + b"AB" * 8 + b"\r"
         b"t10360001020304050A0B\r"  # 6 bytes and a timestamp (Z1)
         b"t0203a1b2c3\r"  # lower-case hex
         b"T000001018AABBCCDD00112233\r" b"r1013\r" b"R1ABCDEF02\r" b"z\r" b"\r" b"V1013\r"
         b"t1022BEEF\a" b"F00\r")


def open_pair() -> tuple[slcanBus, CountingSlcanBus]:
    stock = slcanBus("loop://", sleep_after_open=0)
    ours = CountingSlcanBus("loop://", sleep_after_open=0)
    for bus in (stock, ours):
        bus.flush()  # the "O" the bus wrote to open the channel came back on the loop
    return stock, ours


def drain_stock(bus: can.BusABC) -> list[can.Message]:
    out = []
    while (msg := bus.recv(0.05)) is not None:
        out.append(msg)
    return out


def drain_ours(bus: CountingSlcanBus) -> list[can.Message]:
    out: list[can.Message] = []
    while batch := bus.recv_many(0.05):
        out.extend(batch)
    return out


def same(a: list[can.Message], b: list[can.Message]) -> bool:
    return len(a) == len(b) and all(x.equals(y, timestamp_delta=None) for x, y in zip(a, b))


@pytest.mark.parametrize("chunk", [1, 7, 10_000])  # bytes per write: lines split anywhere
def test_batches_hold_the_messages_python_can_parses(chunk):
    stock, ours = open_pair()
    try:
        for bus in (stock, ours):
            for i in range(0, len(VALID), chunk):
                bus.serialPortOrig.write(VALID[i:i + chunk])
        expected, got = drain_stock(stock), drain_ours(ours)
        assert len(expected) == 9  # 7 data frames (one extended), 2 remote
        assert same(expected, got)
        assert ours.lines_garbled == 0
        ours.serialPortOrig.write(VALID)  # recv, one at a time, gives the same
        assert same(expected, drain_stock(ours))
    finally:
        stock.shutdown()
        ours.shutdown()


def test_garbled_lines_are_counted_and_the_frames_between_them_kept():
    garbage = [b"t\r", b"t10\r", b"t101\r", b"t1G30000\r", b"t1036GHIJKLMNOPQR\r", b"t10160001\r",
               b"t1019" + b"00" * 9 + b"\r", b"#junk\r", b"\xff\xfe\x80t1010\r", b"V\x01\r",
               b"t1016000102030405A\r", b"d1018" + b"ZZ" * 8 + b"\r"]  # the last: python-can raises
    frame = b"t1012ABCD\r"
    stream = b"".join(g + frame for g in garbage) + b"X" * (MAX_LINE_BYTES + 1)  # no terminator
    _, ours = open_pair()
    try:
        ours.serialPortOrig.write(stream)
        got = drain_ours(ours)
        assert [(m.arbitration_id, bytes(m.data)) for m in got] == [(0x101, b"\xab\xcd")] * len(garbage)
        assert ours.lines_garbled == len(garbage) + 1
        ours.serialPortOrig.write(frame)  # and reading goes on
        assert [bytes(m.data) for m in drain_ours(ours)] == [b"\xab\xcd"]
    finally:
        ours.shutdown()


def test_flush_discards_what_is_buffered():
    _, ours = open_pair()
    try:
        ours.serialPortOrig.write(b"t1012ABCD\rt1012AB")
        assert len(ours.recv_many(0.05)) == 1
        ours.serialPortOrig.write(b"CD\rt1010\r")
        ours.flush()
        ours.serialPortOrig.write(b"t1020\r")
        assert [m.arbitration_id for m in drain_ours(ours)] == [0x102]
    finally:
        ours.shutdown()
