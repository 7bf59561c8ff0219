"""pyserial URL handlers of the gateway, found through pyserial's own extension point.

:func:`install` puts this package first in ``serial.protocol_handler_packages``, so
``serial.serial_for_url("socket://HOST:PORT")`` (which python-can's ``slcan`` interface and the
ICB link both call) returns the buffered port of :mod:`.protocol_socket`. Every other URL and
every device path (``/dev/ttyUSB0``, ``COM3``) is pyserial's as before.
"""

from __future__ import annotations

import serial

PACKAGE = __name__


def install() -> None:
    """Make ``socket://`` URLs open the buffered port (idempotent)."""
    if serial.protocol_handler_packages[:1] != [PACKAGE]:
        if PACKAGE in serial.protocol_handler_packages:
            serial.protocol_handler_packages.remove(PACKAGE)
        serial.protocol_handler_packages.insert(0, PACKAGE)
