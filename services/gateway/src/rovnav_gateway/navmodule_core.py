"""Navigation-module CAN frames in, :class:`NavModuleSample` / :class:`NavModuleAck` out.

Pure and clock-injected: the caller passes the receipt time ``t`` (seconds) of every frame.
Runs up to 905 triplets/s, so the per-frame path avoids anything but the assembler's own
decode and one scaling call per completed triplet.
"""

from __future__ import annotations

from rovnav.errors import ProtocolError
from rovnav.messages import NavModuleAck, NavModuleSample
from rovnav.protocol import navmodule as nm

_ACK_LEN = 5
_HELLO_LEN = 4


class NavModuleDecoder:
    """Feeds CAN frames to a :class:`TripletAssembler` and scales each completed triplet.

    Pressure goes out as counts and pascals; depth is not computed here (the estimator owns
    the surface pressure and depth).
    """

    def __init__(self, scaling: nm.Scaling | None = None):
        self.scaling = scaling if scaling is not None else nm.Scaling()
        self.assembler = nm.TripletAssembler()
        self.acks = 0
        self.hellos = 0
        self.frames_bad_ack = 0  # MSG_ACK / MSG_HELLO frames with a wrong length or content
        self.frames_unknown = 0  # ids that are neither triplet, ack nor hello
        self.frames_garbled = 0  # lines the CAN adapter's driver could not parse at all

    def feed(self, frame_id: int, data: bytes | bytearray, t: float) -> NavModuleSample | NavModuleAck | None:
        """One CAN frame; returns a sample when it completes a triplet, an ack for MSG_ACK or
        MSG_HELLO, else None. Never raises for bad frames: they are counted."""
        if frame_id in nm.TRIPLET_IDS:
            raw = self.assembler.feed(frame_id, data, t)
            if raw is None:
                return None
            return self._sample(raw, t)
        if frame_id == nm.MSG_ACK:
            return self._ack(data, t)
        if frame_id == nm.MSG_HELLO:
            return self._hello(data, t)
        self.frames_unknown += 1
        return None

    def count_garbled(self, n: int = 1) -> None:
        """``n`` frames the adapter's driver could not parse (counted among ``frames_corrupt``)."""
        self.frames_garbled += n

    def _sample(self, raw: nm.RawTriplet, t: float) -> NavModuleSample | None:
        try:
            fields = nm.scale_triplet(raw, self.scaling)
        except ProtocolError:  # e.g. gyro range code 3, which no firmware should send
            self.assembler.frames_corrupt += 3
            return None
        a = self.assembler
        return NavModuleSample(t=t, seq=0, triplets_dropped=a.triplets_dropped,
                               frames_corrupt=a.frames_corrupt + self.frames_bad_ack
                               + self.frames_garbled,
                               frames_orphaned=a.frames_orphaned, **fields)

    def _ack(self, data: bytes | bytearray, t: float) -> NavModuleAck | None:
        if len(data) != _ACK_LEN:
            self.frames_bad_ack += 1
            return None
        try:
            ack = nm.decode_ack(bytes(data))
        except ProtocolError:
            self.frames_bad_ack += 1
            return None
        self.acks += 1
        return NavModuleAck(t=t, seq=0, command=ack.command, token=ack.token,
                            accepted=ack.accepted, result=ack.result, value=ack.value)

    def _hello(self, data: bytes | bytearray, t: float) -> NavModuleAck | None:
        if len(data) != _HELLO_LEN:
            self.frames_bad_ack += 1
            return None
        try:
            sig = nm.decode(nm.MSG_HELLO, data)
        except ProtocolError:
            self.frames_bad_ack += 1
            return None
        self.hellos += 1
        return NavModuleAck(t=t, seq=0, command="hello", token=0, accepted=True, result="accepted",
                            value=int(sig["RATE_HZ_DIV4"]) * 4,
                            fw_major=int(sig["FW_MAJOR"]), fw_minor=int(sig["FW_MINOR"]),
                            reset_cause=int(sig["RESET_CAUSE"]))

    def counters(self) -> dict:
        """Cumulative counters for the ``status`` RPC."""
        c = self.assembler.counters()
        c["frames_corrupt"] += self.frames_bad_ack + self.frames_garbled
        c.update(acks=self.acks, hellos=self.hellos, frames_unknown=self.frames_unknown)
        return c
