"""Hosts as Linux network namespaces joined by links that can be delayed, made lossy or cut.

The vehicle host is the hub: one link to each other host, each its own subnet. A link is a
veth pair shaped by ``tc netem`` where the kernel has netem; where it does not, it is a pair of
TUN devices joined by ``tunlink.py``, which delays, drops and cuts packets itself. Names carry
the test's process id, so two runs on one machine never share a namespace.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

TUNLINK = Path(__file__).resolve().parent / "tunlink.py"


def _run(*cmd: str) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, timeout=20)


def _ok(*cmd: str) -> None:
    done = _run(*cmd)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: {done.stderr.strip()}")


def unavailable() -> str | None:
    """Why namespaces with shaped links cannot be made here, or None."""
    if os.geteuid() != 0:
        return "network namespaces need root"
    for tool in ("ip", "tc"):
        if shutil.which(tool) is None:
            return f"{tool} (iproute2) is not installed"
    probe = f"rvprobe{os.getpid()}"
    made = _run("ip", "netns", "add", probe)
    if made.returncode != 0:
        return f"ip netns add failed: {made.stderr.strip()}"
    _run("ip", "netns", "del", probe)
    if not has_netem() and not os.path.exists("/dev/net/tun"):
        return f"neither tc netem nor /dev/net/tun on kernel {os.uname().release}"
    return None


def has_netem() -> bool:
    """Whether the kernel has the netem qdisc (tried on a probe namespace's loopback)."""
    probe = f"rvnetem{os.getpid()}"
    if _run("ip", "netns", "add", probe).returncode != 0:
        return False
    try:
        done = _run("ip", "netns", "exec", probe, "tc", "qdisc", "add", "dev", "lo", "root",
                    "netem", "delay", "1ms")
        return done.returncode == 0
    finally:
        _run("ip", "netns", "del", probe)


@dataclass
class Link:
    """``hub_dev``/``hub_ip`` in the hub's namespace, ``dev``/``ip`` in the host's."""

    host: str
    hub_dev: str
    dev: str
    hub_ip: str
    ip: str
    relay: subprocess.Popen | None = None  # tunlink.py, without netem


@dataclass
class Net:
    hub: str
    hosts: tuple[str, ...]
    tag: str = field(default_factory=lambda: str(os.getpid() % 100000))
    links: dict[str, Link] = field(default_factory=dict)
    made: list[str] = field(default_factory=list)
    netem: bool = False

    @property
    def shaping(self) -> str:
        return "tc netem on veth pairs" if self.netem else "tunlink.py between TUN devices"

    def ns(self, host: str) -> str:
        return f"rv{self.tag}{host}"

    def up(self) -> Net:
        self.netem = has_netem()
        for host in (self.hub, *self.hosts):
            _ok("ip", "netns", "add", self.ns(host))
            self.made.append(self.ns(host))
            _ok("ip", "-n", self.ns(host), "link", "set", "lo", "up")
        for i, host in enumerate(self.hosts, start=1):
            link = Link(host, f"to{host[:8]}", "eth0", f"10.77.{i}.1", f"10.77.{i}.2")
            self.links[host] = link
            if self.netem:
                self._veth(link)
            else:
                self._tun(link, seed=i)
        return self

    def _veth(self, link: Link) -> None:
        _ok("ip", "link", "add", link.hub_dev, "netns", self.ns(self.hub), "type", "veth",
            "peer", "name", link.dev, "netns", self.ns(link.host))
        for ns, dev, ip in ((self.ns(self.hub), link.hub_dev, link.hub_ip),
                            (self.ns(link.host), link.dev, link.ip)):
            _ok("ip", "-n", ns, "addr", "add", f"{ip}/24", "dev", dev)
            _ok("ip", "-n", ns, "link", "set", dev, "up")

    def _tun(self, link: Link, seed: int) -> None:
        link.relay = subprocess.Popen(
            [sys.executable, str(TUNLINK), self.ns(self.hub), link.hub_dev, link.hub_ip,
             self.ns(link.host), link.dev, link.ip, "--seed", str(seed)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        if link.relay.stdout is None or link.relay.stdout.readline().strip() != "ready":
            raise RuntimeError(f"tunlink for {link.host} did not start")

    def down(self) -> None:
        for link in self.links.values():
            if link.relay is not None and link.relay.poll() is None:
                link.relay.kill()
                link.relay.wait(5)
        for ns in reversed(self.made):
            _run("ip", "netns", "del", ns)
        self.made.clear()

    def exec_argv(self, host: str, argv: list[str]) -> list[str]:
        return ["ip", "netns", "exec", self.ns(host), *argv]

    def shape(self, host: str, delay_ms: float, loss: float) -> None:
        """Both directions of ``host``'s link: each packet held ``delay_ms``, a fraction
        ``loss`` dropped (1.0 cuts the link)."""
        link = self.links[host]
        if link.relay is not None:
            assert link.relay.stdin is not None and link.relay.stdout is not None
            link.relay.stdin.write(f"{delay_ms} {loss}\n")
            link.relay.stdin.flush()
            if link.relay.stdout.readline().strip() != "ok":
                raise RuntimeError(f"tunlink for {host} did not take the change")
            return
        params = ["loss", "100%"] if loss >= 1.0 else ["delay", f"{delay_ms:g}ms", "loss",
                                                          f"{loss * 100:g}%"]
        for ns, dev in ((self.ns(self.hub), link.hub_dev), (self.ns(host), link.dev)):
            _ok("ip", "netns", "exec", ns, "tc", "qdisc", "replace", "dev", dev, "root", "netem",
                *params)

    def cut(self, host: str) -> None:
        self.shape(host, 0.0, 1.0)

    def clear(self, host: str) -> None:
        self.shape(host, 0.0, 0.0)
