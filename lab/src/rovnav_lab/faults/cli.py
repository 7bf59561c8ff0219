"""``python -m rovnav_lab.faults`` (``make faults``): run the fault table and print it.

Groups (``--rows``, comma-separated; default all): kill, stop, launcher, router, garbage,
silence, rogue, starve, fuzz, soak. ``--services`` narrows kill/stop to some services.
The exit code is 0 when every row passed, 1 otherwise.
"""

from __future__ import annotations

import argparse
import sys
import time
from functools import partial
from typing import Callable

from rovnav_lab.faults import access, fuzz, kills, links, soak, starve
from rovnav_lab.faults.rig import Up, Watch, start_system
from rovnav_lab.faults.table import Row, failed, format_table

GROUPS = ("kill", "stop", "launcher", "router", "garbage", "silence", "rogue", "starve",
          "fuzz", "soak")


class Systems:
    """One whole system shared by the rows that only need one, started on first use and
    started again when a row left it unhealthy."""

    def __init__(self) -> None:
        self.up: Up | None = None
        self.watch: Watch | None = None

    def get(self) -> tuple[Up, Watch]:
        if self.up is not None and self.watch is not None:
            w = self.watch
            healthy = w.age_s("estimator/state") < 2.0 and w.age_s("sim/truth") < 2.0 \
                and self.up.proc is not None and self.up.proc.poll() is None
            if healthy:
                return self.up, self.watch
            self.close()
        self.up, self.watch = start_system()
        return self.up, self.watch

    def close(self) -> None:
        if self.watch is not None:
            self.watch.close()
        if self.up is not None:
            self.up.stop()
        self.up = self.watch = None


def _service_rows(systems: Systems, service: str, how: str) -> list[Row]:
    return kills.rows(*systems.get(), services=(service,), hows=(how,))


def _garbage_rows(systems: Systems, kind: str) -> list[Row]:
    return [links.garbage_row(*systems.get(), kind)]


def run(groups: list[str], services: list[str], soak_s: float, fuzz_n: int, hog_s: float,
        emit: Callable[[Row], None] = lambda row: None) -> list[Row]:
    systems = Systems()
    out: list[Row] = []

    def add(new: list[Row]) -> None:
        for row in new:
            out.append(row)
            emit(row)

    def guarded(name: str, goal: str, fn: Callable[[], list[Row]]) -> None:
        try:
            add(fn())
        except Exception as err:  # noqa: BLE001 - one broken row must not hide the others
            add([failed(name, goal, err)])
            systems.close()

    try:
        for group in groups:
            if group in ("kill", "stop"):
                for service in services:
                    guarded(f"{group} {service}", "service row",
                            partial(_service_rows, systems, service, group))
            elif group == "launcher":
                guarded("kill -9 launcher", "children gone", lambda: [kills.launcher_row()])
            elif group == "router":
                guarded("router restart", "reconnect", lambda: [access.router_restart_row()])
            elif group == "garbage":
                for kind in ("can", "serial"):
                    guarded(f"{kind} garbage", "counted", partial(_garbage_rows, systems, kind))
            elif group == "silence":
                guarded("ICB silence", "seen, survived", lambda: [links.icb_silence_row()])
            elif group == "rogue":
                guarded("rogue client", "refused", lambda: [access.rogue_client_row()])
            elif group == "starve":
                guarded("CPU starvation", "safe", lambda: [
                    starve.starvation_row(systems.get()[1], hog_s=hog_s)])
            elif group == "fuzz":
                guarded("RPC fuzzing", "no internal error", lambda: fuzz.rows(
                    *systems.get(), n=fuzz_n))
            elif group == "soak":
                systems.close()  # a fresh system: the soak measures growth from its start
                guarded("soak", "steady", lambda: [soak.soak_row(*systems.get(), soak_s)])
    finally:
        systems.close()
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m rovnav_lab.faults", description=__doc__.split("\n")[0])
    p.add_argument("--rows", default=",".join(GROUPS),
                   help=f"groups of rows to run (default all): {','.join(GROUPS)}")
    p.add_argument("--services", default=",".join(kills.SERVICES),
                   help="services for the kill and stop rows")
    p.add_argument("--soak-s", type=float, default=600.0, help="soak length (default 600 s)")
    p.add_argument("--fuzz-n", type=int, default=300, help="payloads per RPC (default 300)")
    p.add_argument("--hog-s", type=float, default=40.0, help="CPU starvation length (s)")
    args = p.parse_args(argv)
    groups = [g for g in args.rows.split(",") if g]
    unknown = [g for g in groups if g not in GROUPS]
    if unknown:
        p.error(f"unknown rows {unknown}; known: {', '.join(GROUPS)}")
    services = [s for s in args.services.split(",") if s]
    t0 = time.monotonic()
    rows = run(groups, services, args.soak_s, args.fuzz_n, args.hog_s,
               emit=lambda r: print(f"[{'PASS' if r.passed else 'FAIL'}] {r.fault}: {r.measured}",
                                    file=sys.stderr, flush=True))
    print(format_table(rows))
    print(f"fault table: {time.monotonic() - t0:.0f} s")
    return 0 if rows and all(r.passed for r in rows) else 1
