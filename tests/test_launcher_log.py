"""`rovnav up`'s log: the children's lines prefixed, its own in the one format, or all JSON."""

from __future__ import annotations

import io
import json
import re

from rovnav_launcher.supervisor import PrefixedLog


def test_text_mode_prefixes_children_and_formats_its_own_lines():
    out = io.StringIO()
    log = PrefixedLog(out)
    log.line("estimator", "2026-12-16 14:11:20,123 rovnav.estimator INFO estimator up\n")
    log.line("rovnav", "started estimator (pid 42)")
    child, own = out.getvalue().splitlines()
    assert child == "[estimator] 2026-12-16 14:11:20,123 rovnav.estimator INFO estimator up"
    assert re.fullmatch(r"\[rovnav\] \d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3} rovnav\.launcher INFO "
                        r"started estimator \(pid 42\)", own)


def test_json_mode_passes_json_through_and_wraps_everything_else():
    out = io.StringIO()
    log = PrefixedLog(out, as_json=True)
    log.line("pilot", json.dumps({"t": 1.0, "logger": "rovnav.pilot", "level": "INFO",
                                  "message": "pilot up"}) + "\n")
    log.line("pilot", "Traceback (most recent call last):\n")
    log.line("rovnav", "pilot exited with code 1; restarting in 0.5 s")
    passed, wrapped, own = (json.loads(line) for line in out.getvalue().splitlines())
    assert passed == {"service": "pilot", "t": 1.0, "logger": "rovnav.pilot", "level": "INFO",
                      "message": "pilot up"}
    assert wrapped["service"] == "pilot" and wrapped["logger"] == "rovnav.pilot"
    assert wrapped["message"] == "Traceback (most recent call last):"
    assert own["logger"] == "rovnav.launcher" and own["message"].startswith("pilot exited")
