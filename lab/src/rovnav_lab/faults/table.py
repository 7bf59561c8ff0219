"""A row of the fault table and its printout."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class Row:
    fault: str
    goal: str
    measured: str
    passed: bool


def failed(fault: str, goal: str, err: BaseException) -> Row:
    """A row whose harness could not run to a measurement (named, never silently passing)."""
    return Row(fault, goal, f"harness error: {type(err).__name__}: {err}"[:200], False)


def format_table(rows: list[Row]) -> str:
    heads = ("fault", "goal", "measured", "result")
    cells = [(r.fault, r.goal, r.measured, "PASS" if r.passed else "FAIL") for r in rows]
    widths = [max([len(h)] + [len(c[i]) for c in cells]) for i, h in enumerate(heads)]
    widths = [min(w, 70) for w in widths]

    def line(values) -> str:
        return " | ".join(v.ljust(w) if len(v) <= w else v for v, w in zip(values, widths))

    out = [line(heads), "-+-".join("-" * w for w in widths)]
    out += [line(c) for c in cells]
    passed = sum(r.passed for r in rows)
    out.append(f"{passed} passed, {len(rows) - passed} failed")
    return "\n".join(out)
