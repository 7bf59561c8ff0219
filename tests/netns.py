"""Hosts as Linux network namespaces joined by veth pairs, with ``tc netem`` on the links.

The vehicle host is the hub: one link to each other host, each its own /24. Names carry the
test's process id, so two runs on one machine never share a namespace.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import dataclass, field

NETEM_GOOD = ("delay", "50ms", "loss", "1%")
NETEM_CUT = ("loss", "100%")
# A token bucket smaller than any packet drops every packet: a cut where the kernel has tbf
# but no netem.
TBF_CUT = ("tbf", "rate", "8bit", "burst", "10", "limit", "10")


def _run(*cmd: str) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, timeout=20)


def unavailable() -> str | None:
    """Why namespaces cannot be used here, or None."""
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
    return None


@dataclass
class Link:
    """One veth pair: ``hub_dev`` in the hub's namespace, ``dev`` in the host's."""

    host: str
    hub_dev: str
    dev: str
    hub_ip: str
    ip: str


@dataclass
class Net:
    hub: str
    hosts: tuple[str, ...]
    tag: str = field(default_factory=lambda: str(os.getpid() % 100000))
    links: dict[str, Link] = field(default_factory=dict)
    made: list[str] = field(default_factory=list)

    def ns(self, host: str) -> str:
        return f"rv{self.tag}{host}"

    def up(self) -> Net:
        for host in (self.hub, *self.hosts):
            self._ok("ip", "netns", "add", self.ns(host))
            self.made.append(self.ns(host))
            self._ok("ip", "-n", self.ns(host), "link", "set", "lo", "up")
        for i, host in enumerate(self.hosts, start=1):
            link = Link(host, f"to{host[:8]}", "eth0", f"10.77.{i}.1", f"10.77.{i}.2")
            self._ok("ip", "link", "add", link.hub_dev, "netns", self.ns(self.hub), "type", "veth",
                     "peer", "name", link.dev, "netns", self.ns(host))
            for ns, dev, ip in ((self.ns(self.hub), link.hub_dev, link.hub_ip),
                                (self.ns(host), link.dev, link.ip)):
                self._ok("ip", "-n", ns, "addr", "add", f"{ip}/24", "dev", dev)
                self._ok("ip", "-n", ns, "link", "set", dev, "up")
            self.links[host] = link
        return self

    def down(self) -> None:
        for ns in reversed(self.made):
            _run("ip", "netns", "del", ns)
        self.made.clear()

    def exec_argv(self, host: str, argv: list[str]) -> list[str]:
        return ["ip", "netns", "exec", self.ns(host), *argv]

    def _ends(self, host: str) -> list[tuple[str, str]]:
        link = self.links[host]
        return [(self.ns(self.hub), link.hub_dev), (self.ns(host), link.dev)]

    def netem(self, host: str, *params: str) -> None:
        """Both directions of ``host``'s link through ``netem params`` (replacing any)."""
        for ns, dev in self._ends(host):
            self._ok("ip", "netns", "exec", ns, "tc", "qdisc", "replace", "dev", dev, "root",
                     "netem", *params)

    def clear_netem(self, host: str) -> None:
        for ns, dev in self._ends(host):
            _run("ip", "netns", "exec", ns, "tc", "qdisc", "del", "dev", dev, "root")

    def cut(self, host: str) -> None:
        """Drop every packet of ``host``'s link, both ways (netem, else tbf)."""
        if self.netem_unavailable() is None:
            self.netem(host, *NETEM_CUT)
            return
        for ns, dev in self._ends(host):
            self._ok("ip", "netns", "exec", ns, "tc", "qdisc", "replace", "dev", dev, "root",
                     *TBF_CUT)

    def _probe(self, *qdisc: str) -> str | None:
        host = self.hosts[0]
        ns, dev = self._ends(host)[1]
        probe = _run("ip", "netns", "exec", ns, "tc", "qdisc", "replace", "dev", dev, "root",
                     *qdisc)
        if probe.returncode != 0:
            return f"tc {qdisc[0]}: {probe.stderr.strip()} (kernel {os.uname().release})"
        self.clear_netem(host)
        return None

    def netem_unavailable(self) -> str | None:
        return self._probe("netem", "delay", "1ms")

    def cut_unavailable(self) -> str | None:
        """Why no link can be cut here, or None (netem or tbf is enough)."""
        if self.netem_unavailable() is None:
            return None
        return self._probe(*TBF_CUT)

    @staticmethod
    def _ok(*cmd: str) -> None:
        done = _run(*cmd)
        if done.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)}: {done.stderr.strip()}")
