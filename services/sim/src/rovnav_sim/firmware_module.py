"""The real navigation-module firmware, compiled for the host, as a simulated device.

:class:`FirmwareNavModule` is the simulator's navigation module (``World`` always uses it): it
runs the C application and bootloader from ``firmware/src`` through
``firmware/build/host/libnavmodule.so`` (ctypes), so the simulator exercises the code that is
flashed into the AT90CAN32: pipelined SPI reads of the IMU register model, the ``$C`` parser,
the DBC-generated frame packing, every command, the watchdog reset and the CAN bootloader.

As on the real module, after MSG_RESET the module sits
in the bootloader's programming mode (BL_STATUS READY frames, ids 0x7E0..) for 3 s of ticks
before MSG_HELLO; ``rovnav_flash`` can program it then. With ``storage_path`` the bootloader's
flash and EEPROM live in a file (programmed bytes are stored and CRC-checked at every boot; the
code that runs stays the compiled-in application).

The library is built on demand (``make -C firmware host-lib``) when missing or older than the
firmware sources. One lock serialises every call into the library (its HAL selects one module
at a time); callbacks run inside that lock and may call back into a module.
"""

from __future__ import annotations

import contextlib
import ctypes
import fcntl
import logging
import os
import subprocess
import threading
from pathlib import Path
from typing import Callable, Iterator, Protocol

from rovnav.errors import ConfigError, LinkError

log = logging.getLogger(__name__)

RESET_CAUSE_POWER_ON, RESET_CAUSE_WATCHDOG = 1, 8
RATE_MIN_HZ, RATE_MAX_HZ = 1, 905
MODES = {0: "off", 1: "application", 2: "bootloader"}
COUNTERS = ("triplets", "can_tx_dropped", "can_rx_overflow", "master_overruns",
            "compass_good", "compass_bad_checksum", "compass_malformed")
ACK_ID, ACK_BAD_LENGTH = 0x020, 2
FLASH_BYTES = 28672
EEPROM_BYTES = 1024

_SPI = ctypes.CFUNCTYPE(ctypes.c_uint16, ctypes.c_void_p, ctypes.c_uint16)
_ADC = ctypes.CFUNCTYPE(ctypes.c_uint16, ctypes.c_void_p, ctypes.c_uint8)
_CAN = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_uint16, ctypes.POINTER(ctypes.c_uint8),
                        ctypes.c_uint8)
_UART = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint8), ctypes.c_uint8)

_LOCK = threading.RLock()
_LIB: ctypes.CDLL | None = None


class Imu(Protocol):
    """The SPI register model: 16-bit words by (even) register address."""

    def read(self, addr: int) -> int: ...
    def write(self, addr: int, value: int) -> None: ...


def firmware_dir() -> Path:
    """``firmware/`` of this checkout, or ``$ROVNAV_FIRMWARE_DIR``."""
    env = os.environ.get("ROVNAV_FIRMWARE_DIR")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[4] / "firmware"


def library_path() -> Path:
    return firmware_dir() / "build" / "host" / "libnavmodule.so"


def _stale(lib: Path, fw: Path) -> bool:
    if not lib.exists():
        return True
    built = lib.stat().st_mtime
    sources = [p for p in (fw / "src").rglob("*") if p.suffix in (".c", ".h")]
    sources.append(fw / "Makefile")
    return any(p.stat().st_mtime > built for p in sources)


@contextlib.contextmanager
def _build_lock(lib: Path) -> Iterator[None]:
    """Exclusive across processes: parallel test processes and services may start at once;
    one builds, the others wait and reuse what it built."""
    try:
        lib.parent.mkdir(parents=True, exist_ok=True)
        lock = open(lib.parent / ".build.lock", "w")  # noqa: SIM115 - closed by the with below
    except OSError as err:
        # a read-only install (the image builds the library when it is made): nobody builds
        # here, so there is nothing to lock against; a stale library still fails in make
        log.debug("no build lock in %s (%s): using the library as installed", lib.parent, err)
        yield
        return
    with lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def _build_if_stale(fw: Path, lib: Path) -> None:
    if not (fw / "Makefile").exists():
        raise LinkError(f"firmware sources not found at {fw} (set ROVNAV_FIRMWARE_DIR)")
    if _stale(lib, fw):
        try:
            proc = subprocess.run(["make", "-C", str(fw), "host-lib"], capture_output=True, text=True)
        except OSError as err:
            raise LinkError(f"cannot run make to build {lib}: {err}") from err
        if proc.returncode != 0:
            raise LinkError(f"building {lib} failed:\n{proc.stdout}\n{proc.stderr}")


def _load() -> ctypes.CDLL:
    global _LIB
    with _LOCK:
        if _LIB is None:
            fw, path = firmware_dir(), library_path()
            # loaded under the build lock too: no other process replaces it meanwhile
            with _build_lock(path):
                _build_if_stale(fw, path)
                try:
                    lib = ctypes.CDLL(str(path))
                except OSError as err:
                    raise LinkError(f"cannot load {path}: {err}") from err
            lib.nmh_create.restype = ctypes.c_void_p
            lib.nmh_create.argtypes = [_SPI, _ADC, _CAN, _UART, ctypes.c_void_p]
            for name in ("nmh_destroy", "nmh_tick"):
                getattr(lib, name).argtypes = [ctypes.c_void_p]
                getattr(lib, name).restype = None
            lib.nmh_reset.argtypes = [ctypes.c_void_p, ctypes.c_uint8]
            lib.nmh_reset.restype = None
            lib.nmh_attach_storage.argtypes = [ctypes.c_void_p, ctypes.c_char_p]
            lib.nmh_attach_storage.restype = ctypes.c_int
            lib.nmh_set_rate.argtypes = [ctypes.c_void_p, ctypes.c_uint16]
            lib.nmh_set_rate.restype = ctypes.c_int
            lib.nmh_elapsed_ms.argtypes = [ctypes.c_void_p, ctypes.c_uint16]
            lib.nmh_elapsed_ms.restype = None
            lib.nmh_can_frame.argtypes = [ctypes.c_void_p, ctypes.c_uint16, ctypes.c_char_p, ctypes.c_uint8]
            lib.nmh_can_frame.restype = None
            lib.nmh_compass_bytes.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_uint32]
            lib.nmh_compass_bytes.restype = None
            for name, res in (("nmh_mode", ctypes.c_int), ("nmh_rate_hz", ctypes.c_uint16),
                              ("nmh_gyro_range", ctypes.c_uint8)):
                getattr(lib, name).argtypes = [ctypes.c_void_p]
                getattr(lib, name).restype = res
            lib.nmh_counter.argtypes = [ctypes.c_void_p, ctypes.c_int]
            lib.nmh_counter.restype = ctypes.c_uint32
            lib.nmh_read_flash.argtypes = [ctypes.c_void_p, ctypes.c_uint32, ctypes.c_char_p, ctypes.c_uint32]
            lib.nmh_read_flash.restype = ctypes.c_uint32
            lib.nmh_read_eeprom.argtypes = [ctypes.c_void_p, ctypes.c_uint16]
            lib.nmh_read_eeprom.restype = ctypes.c_uint8
            _LIB = lib
        return _LIB


class _SpiBridge:
    """ADIS16354 SPI framing over the register model.

    The answer to a read request comes with the *next* transfer; writes are one byte each,
    low byte (even address) then high byte, and reach the model as one 16-bit write.
    """

    def __init__(self, imu: Imu):
        self._imu = imu
        self._pending: int | None = None
        self._low: dict[int, int] = {}

    def transfer(self, out: int) -> int:
        answer = self._imu.read(self._pending) & 0xFFFF if self._pending is not None else 0
        addr = (out >> 8) & 0x3F
        if out & 0x8000:
            byte = out & 0xFF
            if addr & 1:
                even = addr & ~1
                self._imu.write(even, (byte << 8) | self._low.pop(even, 0))
            else:
                self._low[addr] = byte
            self._pending = None
        else:
            self._pending = addr
        return answer


class FirmwareNavModule:
    """The firmware as a device: ``boot``, ``tick``, ``on_can_frame``, ``on_compass_bytes``,
    ``rate_hz``, plus inspection (``mode``, ``counters``, flash and EEPROM).

    ``imu``: ``read(addr) -> word``, ``write(addr, value)``; ``read_adc() -> counts`` (0..1023);
    ``send_frame(frame_id, data)``; ``send_compass(data)``. ``storage_path``: file for the
    bootloader's flash (28 KiB) and EEPROM (1 KiB), created when missing.
    """

    def __init__(self, imu: Imu, read_adc: Callable[[], int], send_frame: Callable[[int, bytes], None],
                 send_compass: Callable[[bytes], None], storage_path: str | os.PathLike | None = None):
        self._lib = _load()
        self._spi_bridge = _SpiBridge(imu)
        self._transfer = self._spi_bridge.transfer
        self._read_adc = read_adc
        self._send_frame = send_frame
        self._send_compass = send_compass
        self.boots = 0
        self.commands_bad = 0
        self.callback_errors = 0
        # keep the ctypes callback objects alive as long as the C side may call them
        self._callbacks = (_SPI(self._on_spi), _ADC(self._on_adc), _CAN(self._on_can), _UART(self._on_uart))
        with _LOCK:
            self._h = self._lib.nmh_create(*self._callbacks, None)
            if not self._h:
                raise LinkError("nmh_create failed (out of memory)")
            # the handle as its ctypes argument, built once: tick runs hundreds of times a second
            self._h_arg: ctypes.c_void_p | None = ctypes.c_void_p(self._h)
            self._nmh_tick, self._nmh_rate_hz = self._lib.nmh_tick, self._lib.nmh_rate_hz
            if storage_path is not None and self._lib.nmh_attach_storage(
                    self._h, os.fsencode(storage_path)) != 0:
                self.close()
                raise ConfigError(f"storage_path {storage_path!s}: cannot read or create the file")

    # --- callbacks from the C HAL: a Python error must not unwind through C ----------------
    def _on_spi(self, _user, out: int) -> int:
        try:
            return self._transfer(out)
        except Exception:  # noqa: BLE001 - counted and logged; the firmware reads 0
            self.callback_errors += 1
            log.exception("IMU model failed")
            return 0

    def _on_adc(self, _user, _channel: int) -> int:
        try:
            return max(0, min(1023, int(self._read_adc())))
        except Exception:  # noqa: BLE001
            self.callback_errors += 1
            log.exception("ADC model failed")
            return 0

    def _on_can(self, _user, frame_id: int, data, length: int) -> None:
        payload = bytes(data[:length])  # (half the cost of ctypes.string_at, three per tick)
        if frame_id == 0x021:
            self.boots += 1
        elif frame_id == ACK_ID and length >= 3 and payload[2] == ACK_BAD_LENGTH:
            self.commands_bad += 1
        try:
            self._send_frame(frame_id, payload)
        except Exception:  # noqa: BLE001
            self.callback_errors += 1
            log.exception("send_frame failed")

    def _on_uart(self, _user, data, length: int) -> None:
        try:
            self._send_compass(bytes(data[:length]))
        except Exception:  # noqa: BLE001
            self.callback_errors += 1
            log.exception("send_compass failed")

    # --- lifetime ---------------------------------------------------------------------------
    def boot(self, reset_cause: int = RESET_CAUSE_POWER_ON) -> None:
        """Reset (power-on by default) and run the boot flow: application, or bootloader."""
        with _LOCK:
            self._lib.nmh_reset(self._h, reset_cause & 0x1F)

    def close(self) -> None:
        with _LOCK:
            if getattr(self, "_h", None):
                self._lib.nmh_destroy(self._h)
                self._h = None
                self._h_arg = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass

    # --- the device interface -----------------------------------------------------------------
    def tick(self) -> None:
        """One master-routine period (in the bootloader: 1/rate_hz of its timeouts)."""
        with _LOCK:
            self._nmh_tick(self._h_arg)

    def on_can_frame(self, frame_id: int, data: bytes) -> None:
        data = bytes(data)
        if not 0 <= frame_id <= 0x7FF or len(data) > 8:
            self.commands_bad += 1  # not a CAN 2.0A frame: the controller never sees it
            return
        with _LOCK:
            self._lib.nmh_can_frame(self._h, frame_id, data, len(data))

    def on_compass_bytes(self, data: bytes) -> None:
        data = bytes(data)
        with _LOCK:
            self._lib.nmh_compass_bytes(self._h, data, len(data))

    def elapsed_ms(self, ms: int) -> None:
        """Let bootloader time pass without ticks (its READY repeats and idle timeout)."""
        with _LOCK:
            self._lib.nmh_elapsed_ms(self._h, max(0, min(0xFFFF, int(ms))))

    @property
    def rate_hz(self) -> float:
        with _LOCK:
            return float(self._nmh_rate_hz(self._h_arg))

    @rate_hz.setter
    def rate_hz(self, value: float) -> None:
        """The stored sampling rate (as MSG_CONFIG_SAMPLING sets it); integer Hz, 1..905."""
        hz = int(round(value))
        if hz != value or not RATE_MIN_HZ <= hz <= RATE_MAX_HZ:
            raise ConfigError(f"rate_hz must be an integer in {RATE_MIN_HZ}..{RATE_MAX_HZ}, got {value!r}")
        with _LOCK:
            self._lib.nmh_set_rate(self._h, hz)

    # --- inspection -----------------------------------------------------------------------------
    @property
    def mode(self) -> str:
        """'application', 'bootloader' or 'off' (before boot())."""
        with _LOCK:
            return MODES.get(self._lib.nmh_mode(self._h), "off")

    @property
    def gyro_range_code(self) -> int:
        with _LOCK:
            return int(self._lib.nmh_gyro_range(self._h))

    def counters(self) -> dict[str, int]:
        with _LOCK:
            return {name: int(self._lib.nmh_counter(self._h, i)) for i, name in enumerate(COUNTERS)}

    @property
    def compass_bad_sentences(self) -> int:
        c = self.counters()
        return c["compass_bad_checksum"] + c["compass_malformed"]

    def read_flash(self, addr: int = 0, n: int = FLASH_BYTES) -> bytes:
        """Bytes of the bootloader's simulated application section."""
        buf = ctypes.create_string_buffer(n)
        with _LOCK:
            got = self._lib.nmh_read_flash(self._h, addr, buf, n)
        return buf.raw[:got]

    def read_eeprom(self, addr: int, n: int = 1) -> bytes:
        with _LOCK:
            return bytes(self._lib.nmh_read_eeprom(self._h, addr + i) for i in range(n))
