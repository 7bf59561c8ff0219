"""The MAVLink mission protocol, both ways, as QGroundControl speaks it to ArduPilot.

Upload: MISSION_COUNT -> (MISSION_REQUEST_INT -> MISSION_ITEM_INT) x count -> MISSION_ACK.
Download: MISSION_REQUEST_LIST -> MISSION_COUNT -> (MISSION_REQUEST_INT -> ITEM_INT) x count
-> the GCS's MISSION_ACK. Item 0 is home (ArduPilot's convention): ignored on upload, the origin
on download. The waypoints go to the pilot's ``mission`` RPC; its refusal is a MISSION_ACK error
plus a STATUSTEXT with the pilot's words. Pure: clock passed in, the pilot reached through
``call`` (``call(rpc_name, request) -> reply map``).
"""

from __future__ import annotations

import logging
import zlib
from dataclasses import dataclass, field
from typing import Any, Callable

from pymavlink.dialects.v20 import ardupilotmega as mav

from rovnav_mavlink.geodetic import Origin
from rovnav_mavlink.items import Item, ItemError, from_waypoint, home_item, to_waypoint

log = logging.getLogger("rovnav.mavlink")

PilotCall = Callable[[str, "dict | None"], dict]
Out = list[Any]  # MAVLink messages to send back on the link the request came from

MISSION_NAME = "mavlink"
MAX_ITEMS = 1001  # home + the pilot's 1000 waypoints
REQUEST_RETRY_S = 1.0
REQUEST_RETRIES = 5


STATUSTEXT_CHUNKS = 4  # at most 200 characters of one text


def statustext(text: str, severity: int = mav.MAV_SEVERITY_WARNING) -> list[Any]:
    """STATUSTEXT carries 50 bytes: a longer text goes in chunks with one nonzero ``id`` and
    ``chunk_seq`` 0, 1, ... (MAVLink 2; QGC joins them), the last chunk shorter than 50 or the
    text ends with its own NUL."""
    data = text.encode("utf-8", "replace")[:50 * STATUSTEXT_CHUNKS]
    if len(data) <= 50:
        return [mav.MAVLink_statustext_message(severity, data, 0, 0)]
    if len(data) % 50 == 0:
        data += b"\0"
    ident = zlib.crc32(data) & 0xFFFF or 1  # the same text keeps its id: harmless to a GCS
    return [mav.MAVLink_statustext_message(severity, data[i:i + 50], ident, n)
            for n, i in enumerate(range(0, len(data), 50))]


@dataclass
class _Upload:
    count: int
    src: tuple[int, int]  # the GCS's system and component ids
    link: str
    items: list[Item] = field(default_factory=list)
    waypoints: list[dict] = field(default_factory=list)
    requested_t: float = 0.0
    retries: int = 0


class MissionProtocol:
    def __init__(self, origin: Origin, call: PilotCall, default_radius_m: float):
        self.origin = origin
        self.call = call
        self.default_radius_m = default_radius_m
        self._upload: _Upload | None = None
        # what the bridge last loaded, so a download gives back the items as they were sent
        self._loaded: tuple[list[dict], list[Item]] | None = None
        self._download: list[Item] = []
        self.uploads_accepted = 0
        self.uploads_refused = 0

    # --- upload --------------------------------------------------------------------------
    def on_count(self, msg: Any, link: str, now_s: float) -> Out:
        mtype = int(getattr(msg, "mission_type", 0))
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if mtype != mav.MAV_MISSION_TYPE_MISSION:
            # no geofence or rally points in rovnav; an empty one is trivially stored
            result = mav.MAV_MISSION_ACCEPTED if msg.count == 0 else mav.MAV_MISSION_UNSUPPORTED
            return [self._ack(src, result, mtype)]
        if msg.count < 2 or msg.count > MAX_ITEMS:
            self.uploads_refused += 1
            return [*statustext(f"mission needs home + 1..{MAX_ITEMS - 1} waypoints"),
                    self._ack(src, mav.MAV_MISSION_NO_SPACE if msg.count > MAX_ITEMS
                              else mav.MAV_MISSION_DENIED)]
        self._upload = _Upload(count=int(msg.count), src=src, link=link)
        return [self._request(now_s)]

    def on_item(self, msg: Any, link: str, now_s: float) -> Out:
        up = self._upload
        if int(getattr(msg, "mission_type", 0)) != mav.MAV_MISSION_TYPE_MISSION:
            return []
        if up is None or link != up.link:
            return []  # not part of an upload under way: ArduPilot ignores these too
        expected = len(up.items)
        if msg.seq != expected:
            return [self._request(now_s)] if msg.seq > expected else []  # re-ask; drop repeats
        item = Item.from_message(msg)
        if item.seq > 0:  # item 0 is home; the origin is the bridge's configuration
            try:
                up.waypoints.append(to_waypoint(item, self.origin, self.default_radius_m))
            except ItemError as err:
                return self._refuse(err.result, str(err))
        up.items.append(item)
        if len(up.items) < up.count:
            up.retries = 0
            return [self._request(now_s)]
        return self._finish(up)

    def _finish(self, up: _Upload) -> Out:
        request = {"name": MISSION_NAME, "waypoints": up.waypoints}
        reply = self._call("mission", request)
        if not reply.get("ok"):
            return self._refuse(mav.MAV_MISSION_INVALID, f"pilot: {reply.get('error', 'refused')}")
        self._upload = None
        self._loaded = ([dict(w) for w in up.waypoints], [home_item(self.origin), *up.items[1:]])
        self.uploads_accepted += 1
        log.info("mission of %d waypoints loaded", len(up.waypoints))
        return [self._ack(up.src, mav.MAV_MISSION_ACCEPTED),
                *statustext(f"mission: {len(up.waypoints)} waypoints loaded", mav.MAV_SEVERITY_INFO)]

    def _refuse(self, result: int, text: str) -> Out:
        up = self._upload
        self._upload = None
        self.uploads_refused += 1
        log.warning("mission upload refused: %s", text)
        src = up.src if up is not None else (0, 0)
        return [*statustext(text), self._ack(src, result)]

    def _request(self, now_s: float) -> Any:
        up = self._upload
        if up is None:
            raise RuntimeError("no upload under way")
        up.requested_t = now_s
        return mav.MAVLink_mission_request_int_message(up.src[0], up.src[1], len(up.items),
                                                       mav.MAV_MISSION_TYPE_MISSION)

    def tick(self, now_s: float) -> tuple[str, Out]:
        """Re-ask for a lost item; give the upload up after REQUEST_RETRIES. Returns the link."""
        up = self._upload
        if up is None or now_s - up.requested_t < REQUEST_RETRY_S:
            return "", []
        if up.retries >= REQUEST_RETRIES:
            self._upload = None
            self.uploads_refused += 1
            return up.link, [*statustext("mission upload timed out"),
                             self._ack(up.src, mav.MAV_MISSION_OPERATION_CANCELLED)]
        up.retries += 1
        return up.link, [self._request(now_s)]

    # --- download ------------------------------------------------------------------------
    def on_request_list(self, msg: Any) -> Out:
        mtype = int(getattr(msg, "mission_type", 0))
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if mtype != mav.MAV_MISSION_TYPE_MISSION:
            return [mav.MAVLink_mission_count_message(src[0], src[1], 0, mtype)]
        reply = self._call("mission", None)
        if not reply.get("ok"):
            return [*statustext(f"pilot: {reply.get('error', 'no mission')}"),
                    self._ack(src, mav.MAV_MISSION_ERROR)]
        self._download = self._items_of(list(reply.get("waypoints") or []))
        return [mav.MAVLink_mission_count_message(src[0], src[1], len(self._download),
                                                  mav.MAV_MISSION_TYPE_MISSION)]

    def on_request(self, msg: Any) -> Out:
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if int(getattr(msg, "mission_type", 0)) != mav.MAV_MISSION_TYPE_MISSION:
            return []
        if not self._download:  # a request without a list first: take the current mission
            reply = self._call("mission", None)
            self._download = self._items_of(list(reply.get("waypoints") or []))
        if not 0 <= msg.seq < len(self._download):
            return [self._ack(src, mav.MAV_MISSION_INVALID_SEQUENCE)]
        as_int = msg.get_type() == "MISSION_REQUEST_INT"
        return [self._download[msg.seq].message(src[0], src[1], as_int)]

    def on_ack(self, msg: Any) -> Out:
        self._download = []  # the GCS has the whole list
        return []

    def _items_of(self, waypoints: list[dict]) -> list[Item]:
        if not waypoints:
            return [home_item(self.origin)]
        if self._loaded is not None and _same(self._loaded[0], waypoints):
            return list(self._loaded[1])
        return [home_item(self.origin),
                *(from_waypoint(i + 1, w, self.origin) for i, w in enumerate(waypoints))]

    # --- helpers -------------------------------------------------------------------------
    def _call(self, name: str, request: dict | None) -> dict:
        try:
            return self.call(name, request)
        except OSError as err:  # LinkError: the pilot did not answer
            log.warning("pilot %s: %s", name, err)
            return {"ok": False, "error": f"{name} did not answer"}

    @staticmethod
    def _ack(src: tuple[int, int], result: int, mtype: int = mav.MAV_MISSION_TYPE_MISSION) -> Any:
        return mav.MAVLink_mission_ack_message(src[0], src[1], result, mtype)


def _same(a: list[dict], b: list[dict]) -> bool:
    keys = ("x_m", "y_m", "z_m", "radius_m")
    return len(a) == len(b) and all(
        abs(float(wa[k]) - float(wb[k])) < 1e-6 for wa, wb in zip(a, b) for k in keys)
