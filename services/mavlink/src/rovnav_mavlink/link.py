"""MAVLink links: pymavlink connections on udpout/udpin/tcp/tcpin strings, with optional
MAVLink 2 signing. The only module that touches sockets."""

from __future__ import annotations

import hashlib
import logging
import os
from pathlib import Path
from typing import Any

os.environ.setdefault("MAVLINK20", "1")  # pymavlink picks the wire version when mavutil loads

from pymavlink import mavutil  # noqa: E402 - after MAVLINK20 is set

from rovnav.errors import ConfigError, LinkError  # noqa: E402

log = logging.getLogger("rovnav.mavlink")


def load_signing_key(path: str) -> bytes:
    """The 32-byte key in ``path``: 64 hex digits, or else a passphrase hashed with SHA-256
    (MAVProxy's ``signing setup PASSPHRASE`` does the same, so both ends can share a phrase)."""
    try:
        text = Path(path).read_text(encoding="utf-8").strip()
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"signing_key_file {path}: {err}") from err
    if not text:
        raise ConfigError(f"signing_key_file {path} is empty")
    if len(text) == 64:
        try:
            return bytes.fromhex(text)
        except ValueError:
            pass
    return hashlib.sha256(text.encode("utf-8")).digest()


class Link:
    """One pymavlink connection; ``tcp:`` clients reconnect when the peer goes away."""

    def __init__(self, url: str, system_id: int, component_id: int, key: bytes | None = None,
                 allow_unsigned: bool = False):
        self.url = url
        self._ids = (system_id, component_id)
        self._key = key
        self._allow_unsigned = allow_unsigned
        self.conn: Any = None
        self.bad_data = 0
        self.send_errors = 0

    def open(self) -> bool:
        """Open if closed; False (logged) while a tcp: peer is not there."""
        if self.conn is not None:
            return True
        try:
            self.conn = mavutil.mavlink_connection(
                self.url, source_system=self._ids[0], source_component=self._ids[1],
                dialect="ardupilotmega", autoreconnect=True, retries=0)
        except (OSError, ValueError) as err:
            log.debug("cannot open %s: %s", self.url, err)
            return False
        if self._key is not None:
            allow = self._allow_unsigned
            self.conn.setup_signing(self._key, sign_outgoing=True,
                                    allow_unsigned_callback=lambda _mav, _msg_id: allow)
        log.info("MAVLink link %s open%s", self.url, " (signed)" if self._key else "")
        return True

    def receive(self, limit: int = 200) -> list[Any]:
        """Messages waiting on the link (at most ``limit``); bad data counted and dropped."""
        if self.conn is None:
            return []
        out = []
        for _ in range(limit):
            try:
                msg = self.conn.recv_msg()
            except (OSError, ValueError) as err:
                self.bad_data += 1
                log.debug("%s: %s", self.url, err)
                continue
            if msg is None:
                break
            if msg.get_type() == "BAD_DATA":
                self.bad_data += 1
                continue
            out.append(msg)
        return out

    def send(self, msg: Any) -> None:
        if self.conn is None:
            return
        try:
            self.conn.mav.send(msg)
        except (OSError, ValueError, TypeError) as err:
            self.send_errors += 1
            if self.send_errors in (1, 10) or self.send_errors % 1000 == 0:
                log.warning("cannot send on %s (%d failures): %s", self.url, self.send_errors, err)

    def close(self) -> None:
        if self.conn is not None:
            try:
                self.conn.close()
            except OSError:
                pass
            self.conn = None


def open_links(urls: tuple[str, ...], system_id: int, component_id: int, key: bytes | None,
               allow_unsigned: bool) -> list[Link]:
    links = [Link(u, system_id, component_id, key, allow_unsigned) for u in urls]
    for link in links:
        if not link.open() and not link.url.startswith("tcp:"):
            raise LinkError(f"cannot open MAVLink link {link.url}")
    return links
