"""VideoRay Pro III integrated control box, PC side of its RS-232 (thesis Appendix A). Pure.

After power-on the ICB waits up to 5 s for any byte; one arriving enters computer-control mode,
otherwise it stays in panel mode and ignores the PC until the next power cycle. In computer
control it collects 8-byte commands (resynchronising on the 0x23 0x31 header after garbage),
applies each and answers 7 bytes with its own heading and depth. The last command persists if
the PC stops sending, as on the real vehicle. ``command`` is what the propellers do with it
(:mod:`rovnav_sim.propellers`, the simulator's own reading of the bytes and of the mounting).
"""

from __future__ import annotations

from typing import Callable

from rovnav.errors import ProtocolError
from rovnav.protocol import rovcom

from rovnav_sim import propellers

WAITING, COMPUTER, PANEL = "waiting", "computer", "panel"


class IcbDevice:
    """``sense()`` gives the ICB's own (heading_deg, depth_m) for the replies."""

    def __init__(self, sense: Callable[[], tuple[float, float]],
                 control_window_s: float = rovcom.CONTROL_MODE_WINDOW_S):
        self._sense = sense
        self.control_window_s = control_window_s
        self.power_on(0.0)

    def power_on(self, t_s: float) -> None:
        self.power_on_t = t_s
        self.mode = WAITING
        self.command = propellers.STOPPED
        self.raw_command = b""
        self._buf = bytearray()
        self.exchanges = 0
        self.bytes_discarded = 0
        self.bad_commands = 0
        self.bytes_ignored = 0

    def update_mode(self, t_s: float) -> str:
        if self.mode == WAITING and t_s - self.power_on_t > self.control_window_s:
            self.mode = PANEL
        return self.mode

    def receive(self, t_s: float, data: bytes) -> bytes:
        """Bytes from the PC at time ``t_s``; returns the reply bytes (0, 7, 14, ...)."""
        if not data:
            return b""
        # (in computer control, the usual case byte after byte, the mode cannot change)
        if self.mode != COMPUTER and self.update_mode(t_s) == WAITING:
            self.mode = COMPUTER
        if self.mode == PANEL:
            self.bytes_ignored += len(data)
            return b""
        self._buf += data
        if len(self._buf) < rovcom.COMMAND_LEN and rovcom.COMMAND_HEADER.startswith(self._buf[:2]):
            return b""  # a command's head, still collecting (the line delivers byte by byte)
        out = bytearray()
        while True:
            start = self._buf.find(rovcom.COMMAND_HEADER)
            if start < 0:
                keep = 1 if self._buf[-1:] == rovcom.COMMAND_HEADER[:1] else 0
                self.bytes_discarded += len(self._buf) - keep
                del self._buf[:len(self._buf) - keep]
                break
            if start:
                self.bytes_discarded += start
                del self._buf[:start]
            if len(self._buf) < rovcom.COMMAND_LEN:
                break
            raw = bytes(self._buf[:rovcom.COMMAND_LEN])
            try:
                cmd = propellers.from_command_bytes(raw)
            except ProtocolError:
                # a header inside garbage: skip it and look for the next one
                self.bad_commands += 1
                self.bytes_discarded += 1
                del self._buf[:1]
                continue
            del self._buf[:rovcom.COMMAND_LEN]
            self.command, self.raw_command = cmd, raw
            self.exchanges += 1
            heading_deg, depth_m = self._sense()
            out += rovcom.encode_reply(rovcom.Reply(rovcom.heading_to_orientation(heading_deg),
                                                    rovcom.depth_m_to_raw(depth_m)))
        return bytes(out)

    def overrun(self) -> None:
        """The UART flagged an overrun: bytes of the command being collected were lost, so
        it is dropped (the protocol has no checksum to catch a command glued from two)."""
        self.bytes_discarded += len(self._buf)
        self._buf.clear()
