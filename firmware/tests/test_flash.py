"""rovnav_flash against the bootloader of the host-built firmware on python-can's virtual bus."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
import uuid
import zlib

import can
import pytest
from firmware_testlib import needs_avr, needs_cc

import rovnav_flash
from rovnav.protocol import navmodule as nm

pytestmark = needs_cc


def to_intel_hex(image: bytes, base: int = 0, per_line: int = 16) -> str:
    lines = []
    if base >= 0x10000:
        ext = bytes([2, 0, 0, 4]) + (base >> 16).to_bytes(2, "big")
        lines.append(":" + (ext + bytes([-sum(ext) & 0xFF])).hex().upper())
    for off in range(0, len(image), per_line):
        chunk = image[off:off + per_line]
        addr = (base + off) & 0xFFFF
        rec = bytes([len(chunk)]) + addr.to_bytes(2, "big") + b"\x00" + chunk
        lines.append(":" + (rec + bytes([-sum(rec) & 0xFF])).hex().upper())
    lines.append(":00000001FF")
    return "\n".join(lines) + "\n"


class Imu:
    def read(self, addr):
        return 0x8000

    def write(self, addr, value):
        pass


class ModuleOnBus:
    """A simulated module on a virtual CAN channel, ticking in real time on its own thread.
    ``corrupt_data_frame``: flip a bit in the n-th BL_DATA frame it receives (once)."""

    def __init__(self, channel: str, storage_path=None, corrupt_data_frame: int | None = None):
        from rovnav_sim.firmware_module import FirmwareNavModule

        self.bus = can.Bus(interface="virtual", channel=channel)
        self.module = FirmwareNavModule(Imu(), lambda: 100, self._send, lambda d: None,
                                        storage_path=storage_path)
        self.corrupt_at = corrupt_data_frame
        self.data_frames = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _send(self, frame_id: int, data: bytes) -> None:
        self.bus.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))

    def start(self):
        self.module.boot()
        self._thread.start()
        return self

    def _run(self):
        next_tick = time.monotonic()
        while not self._stop.is_set():
            msg = self.bus.recv(timeout=0.002)
            if msg is not None:
                data = bytes(msg.data)
                if msg.arbitration_id == rovnav_flash.BL_DATA:
                    self.data_frames += 1
                    if self.data_frames == self.corrupt_at:
                        data = bytes([data[0] ^ 0x10]) + data[1:]
                self.module.on_can_frame(msg.arbitration_id, data)
            if time.monotonic() >= next_tick:
                self.module.tick()
                next_tick += 1.0 / self.module.rate_hz

    def stop(self):
        self._stop.set()
        self._thread.join(timeout=5)
        self.bus.shutdown()
        self.module.close()


@pytest.fixture
def channel():
    return f"flash-{uuid.uuid4().hex}"


def test_intel_hex_reading():
    image = bytes(range(256)) * 3 + b"\x01\x02\x03"
    assert rovnav_flash.read_intel_hex(to_intel_hex(image)) == image
    gap = to_intel_hex(b"\xaa" * 4).replace(":00000001FF\n", "") + to_intel_hex(b"\xbb", base=8)
    assert rovnav_flash.read_intel_hex(gap) == b"\xaa" * 4 + b"\xff" * 4 + b"\xbb"
    assert len(rovnav_flash.pad_to_pages(image)) == 1024


@pytest.mark.parametrize("mangle, reason", [
    (lambda t: t.replace(":10001000", ":10001001", 1), "checksum"),
    (lambda t: t.replace(":00000001FF\n", ""), "truncated"),
    (lambda t: t.replace(":1000", ":10G0", 1), "hexadecimal"),
    (lambda t: "garbage\n" + t, "not an Intel HEX record"),
])
def test_corrupt_images_refused(mangle, reason):
    text = mangle(to_intel_hex(bytes(range(64))))
    with pytest.raises(rovnav_flash.ImageError, match=reason):
        rovnav_flash.read_intel_hex(text)


def test_oversized_image_refused(tmp_path, channel):
    big = tmp_path / "big.hex"
    big.write_text(to_intel_hex(b"\x00" * (28672 + 2)))
    with pytest.raises(rovnav_flash.ImageError, match="oversized"):
        rovnav_flash.read_intel_hex(big.read_text())
    # main() refuses before it touches the bus
    assert rovnav_flash.main([str(big), "--interface", "virtual", "--channel", channel]) == 2
    exact = tmp_path / "exact.hex"
    exact.write_text(to_intel_hex(b"\x00" * 28672))
    assert rovnav_flash.main([str(exact), "--check"]) == 0


def test_flash_with_main_over_virtual_bus(tmp_path, channel):
    image = bytes((i * 13 + 5) & 0xFF for i in range(3000))
    hexfile = tmp_path / "app.hex"
    hexfile.write_text(to_intel_hex(image))
    dev = ModuleOnBus(channel).start()
    try:
        rc = rovnav_flash.main([str(hexfile), "--interface", "virtual", "--channel", channel])
        assert rc == 0
        padded = rovnav_flash.pad_to_pages(image)
        assert dev.module.read_flash(0, len(padded)) == padded
        assert dev.module.mode == "application"
        # EEPROM record: size and CRC-32 of the padded image
        record = dev.module.read_eeprom(1, 8)
        assert int.from_bytes(record[:4], "little") == len(padded)
        assert int.from_bytes(record[4:], "little") == zlib.crc32(padded)
    finally:
        dev.stop()


def test_corrupted_frame_in_transit_is_resent(channel):
    image = bytes(range(256)) * 4
    dev = ModuleOnBus(channel, corrupt_data_frame=40).start()  # a frame of page 1
    bus = can.Bus(interface="virtual", channel=channel)
    try:
        flasher = rovnav_flash.Flasher(bus)
        flasher.enter_bootloader()
        assert flasher.program(image) == zlib.crc32(image)
        assert flasher.pages_resent == 1
        assert flasher.wait_hello() is not None
        assert dev.module.read_flash(0, len(image)) == image
    finally:
        bus.shutdown()
        dev.stop()


def test_bootloader_refuses_oversized_start(channel):
    dev = ModuleOnBus(channel).start()
    bus = can.Bus(interface="virtual", channel=channel)
    try:
        flasher = rovnav_flash.Flasher(bus)
        flasher.enter_bootloader()
        flasher._send(rovnav_flash.BL_START, (28673).to_bytes(4, "little") + b"\x00" * 4)
        reply = flasher._status(0)
        assert reply is not None and reply.name == "TOO_LARGE" and reply.value == 28672
        with pytest.raises(rovnav_flash.ImageError):
            flasher.program(b"\x00" * 28673)
    finally:
        bus.shutdown()
        dev.stop()


def test_storage_file_survives_and_a_corrupt_flash_stays_in_the_bootloader(tmp_path, channel):
    storage = tmp_path / "navmodule.flash"
    image = bytes(range(200)) * 5
    dev = ModuleOnBus(channel, storage_path=storage).start()
    bus = can.Bus(interface="virtual", channel=channel)
    try:
        rovnav_flash.flash_image(bus, image)
    finally:
        bus.shutdown()
        dev.stop()
    assert storage.stat().st_size == 28672 + 1024

    from rovnav_sim.firmware_module import FirmwareNavModule

    frames = []
    again = FirmwareNavModule(Imu(), lambda: 0, lambda i, d: frames.append(i), lambda d: None,
                              storage_path=storage)
    again.boot()
    assert again.mode == "application" and frames == [nm.MSG_HELLO]
    again.close()
    raw = bytearray(storage.read_bytes())
    raw[10] ^= 0xFF
    storage.write_bytes(bytes(raw))
    frames.clear()
    broken = FirmwareNavModule(Imu(), lambda: 0, lambda i, d: frames.append(i), lambda d: None,
                               storage_path=storage)
    broken.boot()  # even after power-on: the CRC check keeps a bad image from running
    assert broken.mode == "bootloader" and frames == [rovnav_flash.BL_STATUS]
    broken.elapsed_ms(10_000)
    assert broken.mode == "bootloader"
    broken.close()


@needs_avr
def test_flash_the_real_application_hex(firmware_dir, build_dir, channel):
    proc = subprocess.run(["make", "-C", str(firmware_dir), f"BUILD={build_dir}", "avr"],
                          capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr
    text = (build_dir / "avr" / "navmodule.hex").read_text()
    image = rovnav_flash.read_intel_hex(text)
    assert 1000 < len(image) <= 28672
    dev = ModuleOnBus(channel).start()
    bus = can.Bus(interface="virtual", channel=channel)
    try:
        crc = rovnav_flash.flash_image(bus, image)
        assert crc == zlib.crc32(rovnav_flash.pad_to_pages(image))
    finally:
        bus.shutdown()
        dev.stop()


def test_cli_entry_point_runs(tmp_path):
    hexfile = tmp_path / "a.hex"
    hexfile.write_text(to_intel_hex(b"\x0c\x94" * 50))
    proc = subprocess.run([sys.executable, rovnav_flash.__file__, str(hexfile), "--check"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and "1 pages" in proc.stdout


def test_flash_through_the_simulators_slcan_device(tmp_path, port):
    """The path `rovnav navmodule flash` takes against `rovnav up`: python-can slcan over TCP."""
    slcan_server = pytest.importorskip("rovnav_sim.slcan_server")
    from rovnav_sim.firmware_module import FirmwareNavModule

    holder = {}
    server = slcan_server.SlcanServer("127.0.0.1", port,
                                      lambda i, d: holder["module"].on_can_frame(i, d))
    module = FirmwareNavModule(Imu(), lambda: 0, server.send_frame, lambda d: None)
    holder["module"] = module
    server.start()
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            module.tick()
            time.sleep(0.01)

    module.boot()
    thread = threading.Thread(target=ticker, daemon=True)
    thread.start()
    image = bytes((3 * i) & 0xFF for i in range(1500))
    hexfile = tmp_path / "app.hex"
    hexfile.write_text(to_intel_hex(image))
    try:
        rc = rovnav_flash.main([str(hexfile), "--interface", "slcan",
                                "--channel", f"socket://127.0.0.1:{port}"])
        assert rc == 0
        assert module.read_flash(0, len(image)) == image
        assert module.mode == "application"
    finally:
        stop.set()
        thread.join(timeout=5)
        server.stop()
        module.close()
