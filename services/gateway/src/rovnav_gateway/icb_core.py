"""The 8-out/7-in exchange with the VideoRay ICB (thesis Appendix A), clock-injected, no I/O.

The ICB answers every 8-byte command with a 7-byte reply and the surface sends the next
command as soon as the reply is in, so the exchange runs at the link's own rate (at most
64/s at 9600 baud). Never more than one command is in flight: nothing is written until the
reply is in or :data:`REPLY_TIMEOUT_S` has passed, and what is written is the command the caller
passes *now* (the latest demand), never a queued one. A missing reply is a timeout: the shell
first discards what its port still holds in both directions (:attr:`Send.discard_pending`: a
command not yet on the wire is out of date, and a late reply would be taken for the next
command's), then writes the current command, so a lost byte cannot stall the link and a slow
peer cannot make a queue.

``command_age_s`` is the age, when its reply arrived, of the content of the last acknowledged
command: since the demand it carries was received (``content_s``), so a link that lags shows
here even while every written command says ``demand``.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from rovnav.messages import IcbStatus
from rovnav.protocol import rovcom

REPLY_TIMEOUT_S = 0.05  # 3x the 15.6 ms exchange time
LINK_OK_WITHIN_S = 0.5
RATE_WINDOW_S = 1.0


@dataclass(frozen=True)
class Send:
    """Write ``command`` now; with ``discard_pending`` reset the port's output and input buffers
    first (``reset_output_buffer``, ``reset_input_buffer``)."""

    command: bytes
    discard_pending: bool = False


class IcbCore:
    """Call :meth:`step` with the bytes read since the last call; do what it returns."""

    def __init__(self, reply_timeout_s: float = REPLY_TIMEOUT_S, link_ok_within_s: float = LINK_OK_WITHIN_S):
        self.reply_timeout_s = reply_timeout_s
        self.link_ok_within_s = link_ok_within_s
        self.framer = rovcom.ReplyFramer()
        self.exchanges = 0  # valid replies
        self.commands_sent = 0
        self.timeouts = 0
        self.unexpected_replies = 0  # replies while no command was in flight
        self.last_reply: rovcom.Reply | None = None
        self.command_age_s: float | None = None  # None until a reply acknowledged a command
        self._awaiting = False
        self._sent_s = 0.0
        self._content_s = 0.0  # when the in-flight command's content was decided
        self._last_reply_s: float | None = None
        self._reply_times: deque[float] = deque()

    def step(self, now_s: float, rx: bytes, command: bytes, content_s: float | None = None) -> Send | None:
        """Feed ``rx`` (bytes read, may be empty or garbage) at monotonic ``now_s``; returns what
        to write now (``command``, the current one) or None while a reply is due.
        ``content_s`` is when ``command``'s content was decided (the demand's receipt; default
        ``now_s``): it dates :attr:`command_age_s` once the reply is in."""
        self.receive(now_s, rx)
        content_s = now_s if content_s is None else content_s
        if not self._awaiting:
            return self._send(now_s, command, content_s, discard=False)
        if now_s - self._sent_s >= self.reply_timeout_s:
            self.timeouts += 1
            # A partial reply left in the framer would be glued to the next one: start clean.
            self.framer.reset()
            return self._send(now_s, command, content_s, discard=True)
        return None

    def receive(self, now_s: float, rx: bytes) -> None:
        """Feed bytes read at ``now_s`` without considering a write (e.g. after the last one)."""
        if rx:
            for reply in self.framer.feed(rx):
                self._on_reply(reply, now_s)

    def reconnected(self) -> None:
        """The port was reopened: forget any exchange in flight."""
        self._awaiting = False
        self.framer.reset()

    def _send(self, now_s: float, command: bytes, content_s: float, discard: bool) -> Send:
        self._awaiting = True
        self._sent_s = now_s
        self._content_s = content_s
        self.commands_sent += 1
        return Send(command, discard_pending=discard)

    def _on_reply(self, reply: rovcom.Reply, now_s: float) -> None:
        if not self._awaiting:
            # A second reply to one command (e.g. to a command resent after its timeout, when
            # the first answer was late): it acknowledges nothing new, so it dates nothing.
            self.unexpected_replies += 1
            self.last_reply = reply
            return
        self.exchanges += 1
        self.command_age_s = max(0.0, now_s - self._content_s)
        self.last_reply = reply
        self._last_reply_s = now_s
        self._awaiting = False
        self._reply_times.append(now_s)

    def link_ok(self, now_s: float) -> bool:
        return self._last_reply_s is not None and now_s - self._last_reply_s <= self.link_ok_within_s

    def exchange_rate_hz(self, now_s: float) -> float:
        """Valid replies per second over the last second."""
        times = self._reply_times
        while times and times[0] < now_s - RATE_WINDOW_S:
            times.popleft()
        return len(times) / RATE_WINDOW_S

    def status(self, now_s: float, t: float) -> IcbStatus:
        """Link health at monotonic ``now_s``, stamped with ``t`` (wall time)."""
        r = self.last_reply
        return IcbStatus(
            t=t, seq=0,
            heading_deg=float(r.heading_deg) if r else 0.0,
            depth_raw=r.depth_raw if r else 0,
            depth_m=float(r.depth_m) if r else 0.0,
            link_ok=self.link_ok(now_s), exchanges=self.exchanges,
            exchange_rate_hz=self.exchange_rate_hz(now_s), bad_replies=self.framer.bad_replies,
            timeouts=self.timeouts, bytes_discarded=self.framer.bytes_discarded,
            command_age_s=self.command_age_s,
        )

    def counters(self, now_s: float) -> dict:
        s = self.status(now_s, 0.0)
        return {"link_ok": s.link_ok, "exchanges": s.exchanges, "exchange_rate_hz": s.exchange_rate_hz,
                "commands_sent": self.commands_sent, "bad_replies": s.bad_replies,
                "timeouts": s.timeouts, "bytes_discarded": s.bytes_discarded,
                "unexpected_replies": self.unexpected_replies, "command_age_s": s.command_age_s}
