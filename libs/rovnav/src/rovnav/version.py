"""Versions of the installed rovnav distributions, for every program's ``--version``."""

from __future__ import annotations

from importlib import metadata


def of(distribution: str) -> str:
    """The installed version of ``distribution`` (``rovnav``, ``rovnav-estimator``), or
    ``unknown`` when it is not installed as a distribution (run from a bare source tree)."""
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return "unknown"


def line(prog: str, distribution: str | None = None) -> str:
    """``rovnav-estimator 0.1.0 (rovnav 0.1.0)``: the program's own distribution and the
    contracts library it speaks."""
    own, lib = of(distribution or prog), of("rovnav")
    if own == "unknown":  # a sub-command (``rovnav record``): the library's version is its own
        return f"{prog} {lib}"
    return f"{prog} {own} (rovnav {lib})"
