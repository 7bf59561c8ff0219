"""A point-to-point IP link between two network namespaces through TUN devices, with delay,
random loss and cuts done here, packet by packet: netem for kernels built without it.

    python tunlink.py NS_A DEV_A IP_A NS_B DEV_B IP_B [--seed N]

Prints ``ready`` once both ends are up, then reads commands on stdin, one a line:
``DELAY_MS LOSS`` (``50 0.01``: every packet held 50 ms, 1 % dropped, each way; ``0 1`` cuts
the link). The link lives as long as this process: its TUN devices go with it.
"""

from __future__ import annotations

import argparse
import fcntl
import heapq
import os
import random
import selectors
import struct
import subprocess
import sys
import time

TUNSETIFF = 0x400454CA
IFF_TUN, IFF_NO_PI = 0x0001, 0x1000


def open_tun(name: str) -> int:
    fd = os.open("/dev/net/tun", os.O_RDWR | os.O_NONBLOCK)
    fcntl.ioctl(fd, TUNSETIFF, struct.pack("16sH", name.encode(), IFF_TUN | IFF_NO_PI))
    return fd


def ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True, timeout=10)


def main() -> int:
    parser = argparse.ArgumentParser()
    for end in ("a", "b"):
        parser.add_argument(f"ns_{end}")
        parser.add_argument(f"dev_{end}")
        parser.add_argument(f"ip_{end}")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    ends = [(args.ns_a, args.dev_a, args.ip_a, args.ip_b), (args.ns_b, args.dev_b, args.ip_b, args.ip_a)]
    fds = []
    for i, (ns, dev, mine, peer) in enumerate(ends):
        tmp = f"rvt{os.getpid() % 100000}{i}"  # unique while it is in the root namespace
        fds.append(open_tun(tmp))
        ip("link", "set", "dev", tmp, "netns", ns)
        ip("-n", ns, "link", "set", "dev", tmp, "name", dev)
        ip("-n", ns, "addr", "add", f"{mine}/32", "peer", f"{peer}/32", "dev", dev)
        ip("-n", ns, "link", "set", "dev", dev, "up")
    rng = random.Random(args.seed)
    delay_s, loss = 0.0, 0.0
    queue: list[tuple[float, int, int, bytes]] = []
    seq = 0
    sel = selectors.DefaultSelector()
    sel.register(fds[0], selectors.EVENT_READ, fds[1])
    sel.register(fds[1], selectors.EVENT_READ, fds[0])
    sel.register(sys.stdin, selectors.EVENT_READ, None)
    print("ready", flush=True)
    while True:
        now = time.monotonic()
        while queue and queue[0][0] <= now:
            _, _, out, packet = heapq.heappop(queue)
            try:
                os.write(out, packet)
            except OSError:  # the far end is down for a moment: a lost packet
                pass
        timeout = max(0.0, queue[0][0] - now) if queue else None
        for key, _ in sel.select(timeout):
            if key.data is None:
                line = sys.stdin.readline()
                if not line:
                    return 0
                delay_ms, loss_text = line.split()
                delay_s, loss = float(delay_ms) / 1000.0, float(loss_text)
                print("ok", flush=True)
                continue
            while True:
                try:
                    packet = os.read(key.fd, 65535)
                except BlockingIOError:
                    break
                if rng.random() < loss:
                    continue
                seq += 1
                heapq.heappush(queue, (time.monotonic() + delay_s, seq, key.data, packet))


if __name__ == "__main__":
    raise SystemExit(main())
