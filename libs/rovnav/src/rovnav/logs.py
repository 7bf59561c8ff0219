"""The one log format of every rovnav program, as text or as one JSON object per line.

Text (the default): ``2026-12-16 14:11:20,123 rovnav.estimator INFO estimator up ...``.
JSON (``--log-json`` or ``ROVNAV_LOG_JSON=1``, for journald/Loki/Docker log drivers): one object
per line with ``t`` (Unix s), ``time`` (ISO 8601 UTC), ``logger``, ``level``, ``message`` and,
for an exception, ``exc`` (the traceback text). Logs go to stderr, like every error message.
"""

from __future__ import annotations

import datetime as _dt
import json
import logging
import os
import sys

TEXT_FORMAT = "%(asctime)s %(name)s %(levelname)s %(message)s"
JSON_ENV = "ROVNAV_LOG_JSON"
_TRUE = ("1", "true", "yes", "on")


class JsonFormatter(logging.Formatter):
    """One JSON object per record (ASCII-safe, never NaN: messages are strings)."""

    def format(self, record: logging.LogRecord) -> str:
        out = {"t": round(record.created, 6),
               "time": _dt.datetime.fromtimestamp(record.created, _dt.UTC).isoformat(),
               "logger": record.name, "level": record.levelname, "message": record.getMessage()}
        if record.exc_info:
            out["exc"] = self.formatException(record.exc_info)
        return json.dumps(out, ensure_ascii=True)


def json_wanted(flag: bool = False, env: dict[str, str] | None = None) -> bool:
    """JSON logs when the flag is given or ``ROVNAV_LOG_JSON`` is true."""
    env = dict(os.environ) if env is None else env
    return flag or env.get(JSON_ENV, "").strip().lower() in _TRUE


def configure(level: str | int = "INFO", as_json: bool = False) -> None:
    """Set the root logger's one stderr handler (replacing any), in text or JSON."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(JsonFormatter() if as_json else logging.Formatter(TEXT_FORMAT))
    root = logging.getLogger()
    for old in list(root.handlers):
        root.removeHandler(old)
    root.addHandler(handler)
    root.setLevel(level)
