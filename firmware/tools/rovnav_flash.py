"""Surface flasher: program the navigation module's application over CAN.

Reads an Intel HEX image (``firmware/build/avr/navmodule.hex``), refuses a corrupt one (bad
record checksum or syntax) or an oversized one (beyond the 28 KiB application section), resets
the module into its bootloader with MSG_RESET (MAGIC 0xA5), and runs the protocol of
``firmware/bootloader.dbc``: BL_START (size, CRC-32), per 256-byte page up to 32 BL_DATA
frames and a BL_COMMIT answered by BL_STATUS (a failed page is sent again), then BL_VERIFY
(CRC-32 over the flash). The module then resets into the new application and says MSG_HELLO.

The bus is python-can's, chosen by its own configuration (``--interface``/``--channel`` or
CAN_INTERFACE/CAN_CHANNEL/CAN_BITRATE): the module on the tether through a PCAN/Kvaser/socketcan
adapter, the simulator with ``--interface slcan --channel socket://127.0.0.1:7600``, or a test
with ``--interface virtual``.
"""

from __future__ import annotations

import argparse
import functools
import logging
import sys
import time
import zlib
from dataclasses import dataclass
from pathlib import Path

import can
import cantools

from rovnav.errors import LinkError, ProtocolError, RovnavError

log = logging.getLogger("rovnav_flash")

BOOT_DBC = Path(__file__).resolve().parent.parent / "bootloader.dbc"
APP_MAX_BYTES = 28672
PAGE_BYTES = 256
DATA_BYTES_PER_FRAME = 8
MSG_RESET, MSG_ACK, MSG_HELLO = 0x010, 0x020, 0x021
RESET_MAGIC = 0xA5
BL_START, BL_STATUS, BL_DATA, BL_COMMIT, BL_VERIFY, BL_EXIT = range(0x7E0, 0x7E6)
STATUS_NAMES = {0: "OK", 1: "READY", 2: "TOO_LARGE", 3: "BAD_STATE", 4: "BAD_LENGTH",
                5: "PAGE_CRC", 6: "BAD_PAGE", 7: "OVERFLOW", 8: "PROGRAM_FAILED",
                9: "VERIFY_FAILED", 10: "NO_APP"}
OK, READY, BAD_PAGE = 0, 1, 6
READY_COMMAND = 15


class ImageError(ProtocolError):
    """The image file is corrupt, oversized or empty."""


# --- Intel HEX ---------------------------------------------------------------------------------
def read_intel_hex(text: str, max_bytes: int = APP_MAX_BYTES) -> bytes:
    """The image from address 0 (gaps 0xFF). ImageError on any bad record or an address at or
    beyond ``max_bytes``."""
    memory: dict[int, int] = {}
    base = 0
    ended = False
    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line:
            continue
        if ended:
            raise ImageError(f"line {number}: data after the end-of-file record")
        if not line.startswith(":") or len(line) < 11 or len(line) % 2 == 0:
            raise ImageError(f"line {number}: not an Intel HEX record")
        try:
            record = bytes.fromhex(line[1:])
        except ValueError as err:
            raise ImageError(f"line {number}: not hexadecimal") from err
        count, addr, kind = record[0], int.from_bytes(record[1:3], "big"), record[3]
        if len(record) != count + 5:
            raise ImageError(f"line {number}: length byte says {count}, record has {len(record) - 5}")
        if sum(record) & 0xFF:
            raise ImageError(f"line {number}: checksum mismatch (corrupt image)")
        data = record[4:4 + count]
        if kind == 0x00:
            for i, b in enumerate(data):
                a = base + addr + i
                if a >= max_bytes:
                    raise ImageError(f"image reaches address 0x{a:05x}, beyond the {max_bytes}-byte "
                                     "application section (oversized image)")
                memory[a] = b
        elif kind == 0x01:
            ended = True
        elif kind == 0x02:
            base = int.from_bytes(data, "big") << 4
        elif kind == 0x04:
            base = int.from_bytes(data, "big") << 16
        elif kind in (0x03, 0x05):
            continue  # start address: the AVR always starts at 0
        else:
            raise ImageError(f"line {number}: unknown record type {kind:#04x}")
    if not ended:
        raise ImageError("no end-of-file record (truncated image)")
    if not memory:
        raise ImageError("the image holds no data")
    size = max(memory) + 1
    image = bytearray(b"\xff" * size)
    for a, b in memory.items():
        image[a] = b
    return bytes(image)


def pad_to_pages(image: bytes) -> bytes:
    """Whole pages: the bootloader programs pages, and the CRC then covers what is written."""
    short = -len(image) % PAGE_BYTES
    return image + b"\xff" * short


# --- protocol ------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=1)
def _db() -> cantools.database.can.Database:
    return cantools.database.load_file(str(BOOT_DBC))


def _encode(frame_id: int, signals: dict) -> bytes:
    return bytes(_db().get_message_by_frame_id(frame_id).encode(signals, strict=True))


@dataclass(frozen=True)
class Status:
    status: int
    command: int
    value: int

    @property
    def name(self) -> str:
        return STATUS_NAMES.get(self.status, f"code_{self.status}")


class Flasher:
    """Drives the bootloader protocol on a python-can bus."""

    def __init__(self, bus: can.BusABC, reply_timeout_s: float = 1.0, retries: int = 3):
        self.bus = bus
        self.reply_timeout_s = reply_timeout_s
        self.retries = retries
        self.pages_resent = 0

    def _send(self, frame_id: int, data: bytes = b"") -> None:
        msg = can.Message(arbitration_id=frame_id, data=data, is_extended_id=False)
        for attempt in range(50):
            try:
                self.bus.send(msg, timeout=0.1)
                return
            except can.CanError as err:  # adapter queue full: let it drain
                if attempt == 49:
                    raise LinkError(f"cannot send frame 0x{frame_id:03x}: {err}") from err
                time.sleep(0.002)

    def _wait(self, want, timeout_s: float):
        deadline = time.monotonic() + timeout_s
        while (left := deadline - time.monotonic()) > 0:
            msg = self.bus.recv(timeout=left)
            if msg is None:
                break
            result = want(msg)
            if result is not None:
                return result
        return None

    def _status(self, command: int, timeout_s: float | None = None) -> Status | None:
        def match(msg: can.Message):
            if msg.arbitration_id != BL_STATUS or len(msg.data) != 6:
                return None
            s = Status(msg.data[0], msg.data[1], int.from_bytes(msg.data[2:6], "little"))
            return s if s.command == command else None
        return self._wait(match, self.reply_timeout_s if timeout_s is None else timeout_s)

    def enter_bootloader(self, reset: bool = True, timeout_s: float = 6.0) -> None:
        """Reset the module into programming mode and wait for BL_STATUS READY."""
        if reset:
            self._send(MSG_RESET, bytes([0x5B, RESET_MAGIC]))
        if self._status(READY_COMMAND, timeout_s) is None:
            raise LinkError(f"no BL_STATUS READY from the bootloader within {timeout_s:.0f} s "
                            "(is the module powered and on this bus?)")

    def program(self, image: bytes) -> int:
        """Send ``image`` (padded to pages), verify it; returns its CRC-32. RovnavError on failure."""
        image = pad_to_pages(image)
        if not 0 < len(image) <= APP_MAX_BYTES:
            raise ImageError(f"image of {len(image)} bytes does not fit 1..{APP_MAX_BYTES}")
        crc = zlib.crc32(image)
        pages = len(image) // PAGE_BYTES
        self._send(BL_START, _encode(BL_START, {"IMAGE_SIZE": len(image), "IMAGE_CRC": crc}))
        reply = self._status(BL_START - BL_START)
        if reply is None or reply.status != OK:
            raise ProtocolError(f"BL_START refused: {reply.name if reply else 'no answer'}")
        page, failures = 0, 0
        while page < pages:
            chunk = image[page * PAGE_BYTES:(page + 1) * PAGE_BYTES]
            for off in range(0, PAGE_BYTES, DATA_BYTES_PER_FRAME):
                self._send(BL_DATA, chunk[off:off + DATA_BYTES_PER_FRAME])
            self._send(BL_COMMIT, _encode(BL_COMMIT, {"PAGE": page, "PAGE_CRC": zlib.crc32(chunk)}))
            reply = self._status(BL_COMMIT - BL_START)
            if reply is not None and reply.status == OK and reply.value == page:
                page, failures = page + 1, 0
                continue
            if reply is not None and reply.status == BAD_PAGE and reply.value == page + 1:
                page, failures = page + 1, 0  # our earlier commit landed; its answer was lost
                continue
            failures += 1
            self.pages_resent += 1
            log.warning("page %d: %s, sending it again", page, reply.name if reply else "no answer")
            if failures > self.retries:
                raise ProtocolError(f"page {page} failed {failures} times "
                                    f"({reply.name if reply else 'no answer'})")
        self._send(BL_VERIFY)
        reply = self._status(BL_VERIFY - BL_START, timeout_s=max(2.0, self.reply_timeout_s))
        if reply is None or reply.status != OK or reply.value != crc:
            raise ProtocolError(f"BL_VERIFY failed: {reply.name if reply else 'no answer'}"
                                + (f", flash CRC {reply.value:08x} != {crc:08x}" if reply else ""))
        return crc

    def wait_hello(self, timeout_s: float = 6.0) -> bytes | None:
        """The MSG_HELLO of the new application, or None."""
        return self._wait(lambda m: bytes(m.data) if m.arbitration_id == MSG_HELLO else None, timeout_s)


def flash_image(bus: can.BusABC, image: bytes, reset: bool = True, wait_hello: bool = True,
                reply_timeout_s: float = 1.0) -> int:
    """Reset into the bootloader, program and verify ``image``; returns its CRC-32."""
    flasher = Flasher(bus, reply_timeout_s=reply_timeout_s)
    flasher.enter_bootloader(reset=reset)
    crc = flasher.program(image)
    if wait_hello and flasher.wait_hello() is None:
        raise LinkError("image verified, but no MSG_HELLO from the new application")
    return crc


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="rovnav_flash", description=__doc__.split("\n\n")[0])
    ap.add_argument("image", help="Intel HEX file (build/avr/navmodule.hex)")
    ap.add_argument("--interface", help="python-can interface (default: python-can's config)")
    ap.add_argument("--channel", help="python-can channel, e.g. socket://127.0.0.1:7600 for slcan")
    ap.add_argument("--bitrate", type=int, default=250000, help="CAN bit rate (default 250000)")
    ap.add_argument("--no-reset", action="store_true",
                    help="the module already waits in its bootloader: do not send MSG_RESET")
    ap.add_argument("--no-wait-hello", action="store_true", help="do not wait for MSG_HELLO")
    ap.add_argument("--timeout", type=float, default=1.0, help="seconds to wait for each answer")
    ap.add_argument("--check", action="store_true", help="only read and check the image")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        image = read_intel_hex(Path(args.image).read_text(encoding="ascii", errors="replace"))
    except OSError as err:
        print(f"rovnav_flash: cannot read {args.image}: {err}", file=sys.stderr)
        return 2
    except ImageError as err:
        print(f"rovnav_flash: refusing {args.image}: {err}", file=sys.stderr)
        return 2
    padded = pad_to_pages(image)
    print(f"{args.image}: {len(image)} bytes, {len(padded) // PAGE_BYTES} pages, "
          f"CRC-32 {zlib.crc32(padded):08x}")
    if args.check:
        return 0
    config = {k: v for k, v in (("interface", args.interface), ("channel", args.channel)) if v}
    try:
        bus = can.Bus(bitrate=args.bitrate, **config)
    except (can.CanError, OSError, ValueError, ImportError) as err:
        print(f"rovnav_flash: cannot open the CAN bus {config or '(python-can config)'}: {err}",
              file=sys.stderr)
        return 1
    try:
        t0 = time.monotonic()
        crc = flash_image(bus, image, reset=not args.no_reset, wait_hello=not args.no_wait_hello,
                          reply_timeout_s=args.timeout)
        print(f"programmed and verified {len(padded)} bytes (CRC-32 {crc:08x}) in "
              f"{time.monotonic() - t0:.1f} s")
        return 0
    except RovnavError as err:
        print(f"rovnav_flash: {err}", file=sys.stderr)
        return 1
    finally:
        bus.shutdown()


if __name__ == "__main__":
    sys.exit(main())
