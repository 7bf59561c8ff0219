"""The driver's shell on loopback: a TCP device sending the manufacturer's lines and line noise,
the driver, and the samples on a real Zenoh router; the device going away and coming back."""

from __future__ import annotations

import socket
import threading
import time

from rovnav.keys import VehicleKeys
from rovnav.messages import DvlVelocity, decode
from rovnav.service import ServiceShell
from rovnav.session import SessionOptions
from rovnav_dvl.driver import DvlDriver
from rovnav_dvl.main import run_link


def wait(pred, timeout_s: float) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.02)
    return pred()


def serve_once(listener: socket.socket, payload: bytes) -> None:
    conn, _ = listener.accept()
    with conn:
        for i in range(0, len(payload), 100):  # arbitrary TCP segmentation
            conn.sendall(payload[i:i + 100])
        time.sleep(0.2)


def test_device_lines_reach_zenoh_and_the_driver_reconnects(zenoh_router, session_factory, spec):
    listener = socket.create_server(("127.0.0.1", 0))
    port = listener.getsockname()[1]
    got: list[DvlVelocity] = []
    session = session_factory()
    sub = session.declare_subscriber(VehicleKeys().dvl_velocity,
                                     lambda s: got.append(decode(DvlVelocity, s.payload.to_bytes())))
    shell = ServiceShell("dvl", SessionOptions(mode="client", connect=[zenoh_router]))
    driver, stop = DvlDriver(), threading.Event()
    pub = shell.publisher(shell.keys.dvl_velocity)
    link = threading.Thread(target=run_link, args=("127.0.0.1", port, driver, pub.put, stop))
    try:
        link.start()
        serve_once(listener, spec.dead_reckoning + b"".join(spec.bad) + spec.velocity * 2
                   + spec.velocity[:50])  # the connection drops mid-line
        serve_once(listener, spec.velocity[50:] + spec.velocity)  # not glued to the old half
        assert wait(lambda: len(got) >= 3, 10.0), (len(got), dict(driver.counts))
        time.sleep(0.2)
        assert len(got) == 3
        assert all(m.vx_m_s == got[0].vx_m_s and m.valid for m in got)
        assert [m.seq for m in got] == [0, 1, 2]
        assert driver.counts["bad_lines"] == len(spec.bad) + 1  # + the orphaned second half
        assert got[-1].bad_lines == len(spec.bad) + 1
    finally:
        stop.set()
        link.join(5.0)
        sub.undeclare()
        shell.close()
        listener.close()
