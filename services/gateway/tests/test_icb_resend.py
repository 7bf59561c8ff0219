"""The link thread's I/O on a port that never answers: after each reply timeout it discards the
port's output and input before writing, and it writes the latest demand, one command at a time.
(A recording stand-in for a pyserial port: the calls and their order are what is tested.)"""

from __future__ import annotations

import threading
import time

from rovnav.messages import ThrusterDemand

from rovnav_gateway.icb_core import REPLY_TIMEOUT_S
from rovnav_gateway.icb_exchange import NEUTRAL_BYTES
from rovnav_gateway.icb_link import IcbLink
from rovnav_gateway.testing import wait_for
from rovnav_gateway.thrust_link import ThrustLink


class SilentPort:
    """Takes writes, never answers; ``calls`` records (name, monotonic_s, data)."""

    def __init__(self, *args, **kwargs):
        self.kwargs = kwargs
        self.calls: list[tuple[str, float, bytes]] = []
        self.lock = threading.Lock()

    def _log(self, name: str, data: bytes = b"") -> None:
        with self.lock:
            self.calls.append((name, time.monotonic(), data))

    def write(self, data: bytes) -> int:
        self._log("write", bytes(data))
        return len(data)

    def read(self, size: int = 1) -> bytes:
        time.sleep(self.kwargs.get("timeout", 0.01))
        return b""

    def reset_output_buffer(self) -> None:
        self._log("reset_output_buffer")

    def reset_input_buffer(self) -> None:
        self._log("reset_input_buffer")

    def flush(self) -> None:
        pass

    def close(self) -> None:
        pass


def test_each_resend_after_a_timeout_follows_a_flush_of_both_buffers_and_is_the_latest():
    ports: list[SilentPort] = []

    def factory(*args, **kwargs):
        ports.append(SilentPort(*args, **kwargs))
        return ports[-1]

    thrust, lock = ThrustLink(), threading.Lock()
    link = IcbLink("socket://unused:1", thrust, lock, lambda s: None, lambda w: None,
                   serial_factory=factory)
    link.start()
    try:
        for i in range(1, 11):  # the demand changes every 20 ms
            with lock:
                thrust.on_demand(ThrusterDemand(t=0.0, seq=0, port=i / 20, starboard=0.0,
                                                vertical=0.0, lights=0.0, armed=True),
                                 time.monotonic())
            time.sleep(0.02)
        assert wait_for(lambda: sum(c[0] == "write" for c in ports[0].calls) >= 4)
    finally:
        link.stop()
    port = ports[0]
    assert port.kwargs["write_timeout"] <= REPLY_TIMEOUT_S  # a slow peer times out an exchange
    writes = [i for i, c in enumerate(port.calls) if c[0] == "write"]
    assert port.calls[writes[0]][2] == NEUTRAL_BYTES  # neutral first after the open
    for prev, i in zip(writes[:-2], writes[1:-1]):  # (the last write is the shutdown neutral)
        assert [c[0] for c in port.calls[prev + 1:i]] == ["reset_output_buffer", "reset_input_buffer"]
        assert port.calls[i][1] - port.calls[prev][1] >= REPLY_TIMEOUT_S * 0.99  # one in flight
    # every resend carries the demand current when it was written (none is older)
    demands = [thrust.thrust_map.force_from_bytes(port.calls[i][2]).port for i in writes[1:-1]]
    assert demands == sorted(demands) and demands[-1] > demands[0]
    assert link.buffer_resets == len(writes) - 2 and link.opens == 1 and link.failures == 0
