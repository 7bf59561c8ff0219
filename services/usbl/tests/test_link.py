"""The driver's shell on loopback: an HTTP topside answering 500, garbage, then fixes; each new fix
on a real Zenoh router once, repeats not, and an unreachable topside retried."""

from __future__ import annotations

import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

from rovnav.keys import VehicleKeys
from rovnav.messages import UsblFix, decode
from rovnav.service import ServiceShell
from rovnav.session import SessionOptions
from rovnav_usbl.driver import UsblDriver, UsblDriverConfig
from rovnav_usbl.main import PATHS, run_poller


class Topside:
    """Answers the raw acoustic position from a script of (status, body) replies."""

    def __init__(self, replies: list[tuple[int, bytes]]):
        self.replies, self.paths = list(replies), []
        topside = self

        class Handler(BaseHTTPRequestHandler):
            def do_GET(self):
                topside.paths.append(self.path)
                status, body = topside.replies.pop(0) if len(topside.replies) > 1 \
                    else topside.replies[0]
                self.send_response(status)
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)

            def log_message(self, *a):
                pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}"
        threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.05},
                         daemon=True).start()

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


def fix(x: float) -> bytes:
    return json.dumps({"x": x, "y": 2.0, "z": 4.0, "std": 1.1, "temp": 9.0,
                       "position_valid": True}).encode()


def test_new_fixes_reach_zenoh_once_and_errors_are_counted(zenoh_router, session_factory):
    topside = Topside([(500, b"{}"), (200, b"<html>"), (200, fix(1.0)), (200, fix(1.0)),
                       (200, fix(2.0)), (200, b'{"x": NaN}'), (200, fix(3.0))])
    got: list[UsblFix] = []
    session = session_factory()
    sub = session.declare_subscriber(VehicleKeys().usbl_fix,
                                     lambda s: got.append(decode(UsblFix, s.payload.to_bytes())))
    shell = ServiceShell("usbl", SessionOptions(mode="client", connect=[zenoh_router]))
    driver = UsblDriver(UsblDriverConfig(poll_hz=20.0, heading_deg=90.0))
    stop = threading.Event()
    pub = shell.publisher(shell.keys.usbl_fix)
    poller = threading.Thread(target=run_poller, args=(topside.url + PATHS["raw"], driver,
                                                       pub.put, stop))
    try:
        poller.start()
        end = time.monotonic() + 10.0
        while len(got) < 3 and time.monotonic() < end:
            time.sleep(0.02)
        time.sleep(0.3)  # the last fix keeps being served: still published once
        assert [round(f.y_m, 9) for f in got] == [1.0, 2.0, 3.0]  # forward mark east: x -> east
        assert all(round(f.x_m, 9) == -2.0 for f in got)
        assert driver.counts["http_errors"] == 1 and driver.counts["bad_replies"] == 2
        assert driver.counts["repeats"] >= 2
        assert set(topside.paths) == {"/api/v1/position/acoustic/raw"}
    finally:
        stop.set()
        poller.join(5.0)
        topside.close()
        sub.undeclare()
        shell.close()


def test_an_unreachable_topside_is_counted_and_retried(port):  # a free port: nothing listens
    driver, stop = UsblDriver(UsblDriverConfig(poll_hz=20.0)), threading.Event()
    poller = threading.Thread(target=run_poller, args=(f"http://127.0.0.1:{port}/api", driver,
                                                       lambda m: None, stop))
    poller.start()
    time.sleep(0.5)
    stop.set()
    poller.join(5.0)
    assert driver.counts["polls"] >= 3 and driver.counts["http_errors"] == driver.counts["polls"]
