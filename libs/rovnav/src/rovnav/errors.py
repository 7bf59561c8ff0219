"""The one small exception tree shared by every rovnav package.

Everything raised on purpose by rovnav code derives from :class:`RovnavError`, and the
subclasses also derive from the built-in exception a caller would naturally catch, so
``except ValueError`` still works around a bad config value.
"""

from __future__ import annotations


class RovnavError(Exception):
    """Base of every error rovnav raises on purpose."""


class ConfigError(RovnavError, ValueError):
    """A configuration value is missing, malformed or out of range (names the key)."""


class MessageError(RovnavError, ValueError):
    """A payload could not be decoded or does not match its schema."""


class ProtocolError(RovnavError, ValueError):
    """Bytes on a wire (CAN frame, RS-232 reply, compass sentence) are malformed."""


class RequestError(RovnavError, ValueError):
    """An RPC request is invalid; the text is sent back to the caller as the error reply.

    ``fields`` are added to the error reply (e.g. ``{"result": "out_of_range"}``)."""

    def __init__(self, message: str, fields: dict | None = None):
        super().__init__(message)
        self.fields = dict(fields or {})


class LinkError(RovnavError, OSError):
    """A transport (CAN adapter, serial port, Zenoh session) failed or timed out."""
