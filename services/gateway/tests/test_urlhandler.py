"""The buffered ``socket://`` port: pyserial's read semantics, python-can's slcan over it, and
one ``recv()`` per burst rather than per byte."""

from __future__ import annotations

import socket
import threading
import time

import can
import pytest
import serial
from serial.urlhandler import protocol_loop
from serial.urlhandler import protocol_socket as stock

from rovnav_gateway import urlhandler
from rovnav_gateway.testing import FakeSlcan, LoopbackDevice, wait_for
from rovnav_gateway.urlhandler import protocol_socket as buffered


class Peer(LoopbackDevice):
    """One accepted TCP connection that the test writes to (the far end of the port)."""

    def __init__(self):
        super().__init__()
        self.url = f"socket://127.0.0.1:{self.port}"
        self.conn: socket.socket | None = None
        self._thread.start()

    def _session(self, conn: socket.socket) -> None:
        self.conn = conn  # the test drives it; held open until close()
        self._stop.wait()
        conn.close()


@pytest.fixture
def peer():
    p = Peer()
    yield p
    p.close()


@pytest.fixture
def port(peer):
    urlhandler.install()
    s = serial.serial_for_url(peer.url, timeout=0.05)
    assert wait_for(lambda: peer.conn is not None)
    yield s
    s.close()


def test_install_takes_socket_urls_only():
    urlhandler.install()
    urlhandler.install()  # idempotent
    assert serial.protocol_handler_packages.count(urlhandler.PACKAGE) == 1
    assert serial.protocol_handler_packages[0] == urlhandler.PACKAGE
    loop = serial.serial_for_url("loop://")
    try:
        assert isinstance(loop, protocol_loop.Serial)  # other URLs stay pyserial's
    finally:
        loop.close()


def test_reads_like_pyserial(peer, port):
    assert isinstance(port, buffered.Serial) and isinstance(port, stock.Serial)
    assert port.in_waiting == 0
    assert port.read(4) == b""  # timeout with nothing there

    peer.conn.sendall(b"hello world")
    assert wait_for(lambda: port.in_waiting > 0)
    assert port.read(5) == b"hello"
    assert port.in_waiting == 6  # the rest, from the buffer
    t0 = time.monotonic()
    assert port.read(100) == b" world"  # what there is, after the timeout
    assert time.monotonic() - t0 >= 0.04

    # a read spanning several arrivals gathers them
    def later():
        for part in (b"ab", b"cd", b"ef"):
            time.sleep(0.005)
            peer.conn.sendall(part)
    threading.Thread(target=later).start()
    port.timeout = 2.0
    assert port.read(6) == b"abcdef"

    port.write(b"\x01\x02")
    peer.conn.settimeout(1.0)
    assert peer.conn.recv(16) == b"\x01\x02"

    peer.conn.sendall(b"stale")
    assert wait_for(lambda: port.in_waiting > 0)
    time.sleep(0.02)
    port.reset_input_buffer()  # drops the buffer and whatever the socket still holds
    assert port.in_waiting == 0
    port.timeout = 0
    assert port.read(1) == b""  # non-blocking: nothing


def test_peer_hang_up_is_an_error(peer, port):
    peer.conn.sendall(b"xy")
    peer.conn.close()
    assert port.read(2) == b"xy"  # what arrived before is not lost
    with pytest.raises(serial.SerialException, match="disconnected"):
        port.read(1)


def test_python_can_slcan_reads_a_burst_in_a_few_recvs(monkeypatch):
    recvs = []
    real_fill = buffered.Serial._fill

    def counting_fill(self, timeout_s):
        got = real_fill(self, timeout_s)
        recvs.append(got)
        return got

    monkeypatch.setattr(buffered.Serial, "_fill", counting_fill)
    urlhandler.install()
    device = FakeSlcan()
    bus = can.Bus(interface="slcan", channel=device.channel, bitrate=250000, sleep_after_open=0)
    try:
        assert wait_for(lambda: device.is_open)
        assert isinstance(bus.serialPortOrig, buffered.Serial)
        frames = [(0x100 + i % 3, bytes([i & 0xFF, 1, 2, 3, 4, 5])) for i in range(300)]
        recvs.clear()
        device.send_frames(frames)  # one burst of 300 frames (5 700 bytes)
        got = []
        while len(got) < len(frames):
            msg = bus.recv(timeout=2.0)
            assert msg is not None, f"only {len(got)} of {len(frames)} frames arrived"
            got.append((msg.arbitration_id, bytes(msg.data)))
        assert got == frames
        # pyserial's stock port needs a recv per byte (5 700 here)
        assert sum(recvs) <= 50, f"{sum(recvs)} recv() calls for one burst"
    finally:
        bus.shutdown()
        device.close()


def test_a_write_times_out_only_while_bytes_remain_unsent(peer):
    urlhandler.install()
    s = serial.serial_for_url(peer.url, timeout=0.05, write_timeout=0.05)
    try:
        assert wait_for(lambda: peer.conn is not None)
        s.reset_output_buffer()  # nothing of its own to discard; must not fail
        chunk = b"x" * 65536
        sent = 0
        with pytest.raises(serial.SerialTimeoutException):
            for _ in range(2000):  # the peer reads nothing: the socket fills, then times out
                sent += s.write(chunk)
        assert sent > 0
        # the peer takes a little: room for a command, though far from the socket's low-water
        # mark; pyserial's own write would send it, then time out waiting for writability
        peer.conn.settimeout(1.0)
        taken = 0
        while taken < 8192:
            taken += len(peer.conn.recv(8192 - taken))
        time.sleep(0.05)
        assert s.write(b"\x23\x31" + bytes(6)) == 8
    finally:
        s.close()
