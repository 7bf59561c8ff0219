"""Transports on loopback: python-can ``slcan`` over ``socket://`` and pyserial ``socket://``
against the live shell (real time, ports chosen free by the OS)."""

import socket
import time

import can
import pytest
import serial

from rovnav.protocol import navmodule as nm
from rovnav.protocol import rovcom
from rovnav.testing import wait_for


def open_bus(sim) -> can.BusABC:
    return can.Bus(interface="slcan", channel=f"socket://127.0.0.1:{sim.can.port}",
                   bitrate=250000, sleep_after_open=0)


def recv_until(bus, pred, timeout_s=2.0):
    end = time.monotonic() + timeout_s
    seen = []
    while time.monotonic() < end:
        msg = bus.recv(0.05)
        if msg is None:
            continue
        seen.append(msg)
        if pred(msg):
            return msg, seen
    raise AssertionError(f"no matching frame in {timeout_s} s ({len(seen)} others)")


def test_python_can_receives_triplets_and_commands_reach_the_module(live):
    bus = open_bus(live)
    try:
        asm = nm.TripletAssembler()
        end = time.monotonic() + 10.0
        got = []
        while len(got) < 50 and time.monotonic() < end:
            msg = bus.recv(0.05)
            if msg is not None:
                assert not msg.is_extended_id
                tr = asm.feed(msg.arbitration_id, bytes(msg.data), msg.timestamp)
                if tr is not None:
                    got.append(tr)
        # every triplet, in order (the 100 Hz rate is the world's, tested in lockstep)
        assert len(got) == 50
        assert [tr.seq for tr in got] == [(got[0].seq + i) % nm.SEQ_MODULO for i in range(50)]
        assert asm.frames_corrupt == 0
        assert nm.scale_triplet(got[-1], nm.Scaling())["accel_body_m_s2"][2] == pytest.approx(-9.81, abs=0.1)

        frame_id, data = nm.encode_config_sampling(42, 200)
        bus.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
        msg, _ = recv_until(bus, lambda m: m.arbitration_id == nm.MSG_ACK)
        ack = nm.decode_ack(bytes(msg.data))
        assert ack.accepted and ack.token == 42 and ack.value == 200
        assert live.world.navmodule.rate_hz == 200
    finally:
        bus.shutdown()


def test_garbage_on_the_slcan_socket_is_survived(live):
    with socket.create_connection(("127.0.0.1", live.can.port), timeout=2.0) as raw:
        raw.sendall(b"\xff\xfe\x00garbage\rQQ\r" + b"x" * 200 + b"\r")
        time.sleep(0.2)
        replies = raw.recv(4096)
        assert replies.count(b"\a") >= 3
        raw.sendall(b"O\r")
        frame_id, data = nm.encode_config_sampling(5, 0)  # out of range: refused
        raw.sendall(b"t%03X%d%s\r" % (frame_id, len(data), data.hex().upper().encode()))
        buf = b""
        end = time.monotonic() + 2.0
        while b"t0205" not in buf and time.monotonic() < end:
            buf += raw.recv(4096)
        line = buf[buf.index(b"t0205"):].split(b"\r")[0]
        ack = nm.decode_ack(bytes.fromhex(line[5:15].decode()))
        assert ack.result == "out_of_range" and ack.token == 5
    # the raw client is gone; python-can connects afterwards and works
    bus = open_bus(live)
    try:
        recv_until(bus, lambda m: m.arbitration_id == nm.NAV_AUX)
    finally:
        bus.shutdown()


def test_the_can_bus_is_multi_drop(live):
    """Two python-can adapters at once: both hear the module, each hears the other's frames
    (not its own), the module obeys either, and one leaving affects nobody else."""
    a, b = open_bus(live), open_bus(live)
    try:
        recv_until(a, lambda m: m.arbitration_id == nm.NAV_ACCEL)
        recv_until(b, lambda m: m.arbitration_id == nm.NAV_ACCEL)
        assert live.can.counters()["clients"] == 2
        frame_id, data = nm.encode_config_sampling(61, 50)
        a.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
        relayed, seen_b = recv_until(b, lambda m: m.arbitration_id == frame_id)
        assert bytes(relayed.data) == data
        ack_b, _ = recv_until(b, lambda m: m.arbitration_id == nm.MSG_ACK)
        ack_a, seen_a = recv_until(a, lambda m: m.arbitration_id == nm.MSG_ACK)
        assert nm.decode_ack(bytes(ack_a.data)).token == nm.decode_ack(bytes(ack_b.data)).token == 61
        assert frame_id not in [m.arbitration_id for m in seen_a]  # no echo of its own frame
        assert live.world.navmodule.rate_hz == 50
        b.shutdown()
        b = None
        assert wait_for(lambda: live.can.counters()["clients"] == 1)
        _, seen = recv_until(a, lambda m: m.arbitration_id == nm.NAV_AUX)
        asm = nm.TripletAssembler()
        end = time.monotonic() + 10.0
        while asm.completed < 20 and time.monotonic() < end:
            msg = a.recv(0.05)
            if msg is not None:
                asm.feed(msg.arbitration_id, bytes(msg.data), msg.timestamp)
        assert asm.completed >= 20 and asm.frames_corrupt == 0  # still streaming, undisturbed
    finally:
        a.shutdown()
        if b is not None:
            b.shutdown()


def test_each_adapter_has_its_own_state(live):
    bus = open_bus(live)
    try:
        with socket.create_connection(("127.0.0.1", live.can.port), timeout=2.0) as raw:
            raw.settimeout(0.3)
            raw.sendall(b"S8\r")  # its own bitrate, accepted while the other adapter is open
            assert raw.recv(100) == b"\r"
            recv_until(bus, lambda m: m.arbitration_id == nm.NAV_GYRO)
            time.sleep(0.1)
            with pytest.raises(socket.timeout):  # closed: hears no bus traffic
                raw.recv(100)
            assert wait_for(lambda: len(live.can.adapters()) == 2)
            states = sorted((s["open"], s["bitrate_code"]) for s in live.can.adapters().values())
            assert states == [(False, "8"), (True, "5")]
            raw.sendall(b"Z1\rO\r")
            buf = b""
            end = time.monotonic() + 2.0
            while buf.count(b"\r") < 6 and time.monotonic() < end:
                buf += raw.recv(4096)
            line = next(ln for ln in buf.split(b"\r") if ln.startswith(b"t101"))
            assert len(line) == 5 + 12 + 4  # this adapter asked for timestamps
        recv_until(bus, lambda m: m.arbitration_id == nm.NAV_AUX)  # unaffected by it leaving
    finally:
        bus.shutdown()


def exchange(port: serial.Serial, command: bytes) -> bytes:
    port.write(command)
    return port.read(7)


def test_pyserial_exchange_control_mode_and_persistence(live):
    with serial.serial_for_url(f"socket://127.0.0.1:{live.icb.port}", timeout=1.0) as port:
        # the thesis's surge in direction-bit terms: u_starboard = +K, u_port = -K
        reply = exchange(port, rovcom.encode_command(rovcom.Command(port=-0.5, starboard=0.5)))
        r = rovcom.decode_reply(reply)
        assert r.depth_raw == rovcom.DEPTH_RAW_SURFACE
        assert live.world.icb.mode == "computer"
        time.sleep(0.5)  # the PC goes quiet: the last command persists
        truth = live.world.truth()
        assert truth["thrusters"]["port"] == pytest.approx(0.5, abs=0.01)
        assert truth["u_m_s"] > 0.1
        # garbage, then a good command: resynchronised
        port.write(b"\x00\x23\xff\x99\x99")
        assert rovcom.decode_reply(exchange(port, rovcom.encode_command(rovcom.NEUTRAL))).depth_raw > 0
        assert live.world.truth()["thrusters"]["port"] == 0.0


def test_icb_exchange_rate_is_at_most_64_per_second(live):
    with serial.serial_for_url(f"socket://127.0.0.1:{live.icb.port}", timeout=1.0) as port:
        command = rovcom.encode_command(rovcom.Command(vertical=0.2))
        start = time.monotonic()
        n = 0
        while time.monotonic() - start < 1.0:
            assert len(exchange(port, command)) == 7
            n += 1
        rate = n / (time.monotonic() - start)
        # paced at 9600 baud: never faster than 64/s (slower on a loaded machine: no lower bound)
        assert n >= 1 and rate <= 64.5


def test_icb_acts_on_the_latest_command_of_a_burst_and_holds_no_backlog(live):
    with serial.serial_for_url(f"socket://127.0.0.1:{live.icb.port}", timeout=0.3) as port:
        assert len(exchange(port, rovcom.encode_command(rovcom.NEUTRAL))) == 7
        overrun0 = live.icb.counters()["bytes_overrun"]
        # 32 commands at once, faster than any 9600-baud line: only the newest gets through
        burst = b"".join(rovcom.encode_command(rovcom.Command(port=i / 40)) for i in range(1, 33))
        port.write(burst)
        got = b""
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            got += port.read(64)
        assert len(got) == 7  # one reply: the ICB is never more than one command behind
        # (D4 = 1 pushes the port thruster backward: the propellers' force is negative)
        assert live.world.icb.command.port == pytest.approx(-32 / 40, abs=0.005)
        assert live.icb.counters()["bytes_overrun"] - overrun0 == 31 * 8


def test_icb_ignores_a_pc_that_comes_too_late(live):
    live.world.icb.control_window_s = 0.2
    with serial.serial_for_url(f"socket://127.0.0.1:{live.icb.port}", timeout=0.3) as port:
        time.sleep(0.4)  # connected (power-on) but silent past the window: panel mode
        port.write(rovcom.encode_command(rovcom.Command(port=1.0)))
        assert port.read(7) == b""
        assert live.world.icb.mode == "panel"
