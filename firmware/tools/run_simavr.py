"""Run an AVR test or benchmark ELF under simavr and turn its UART0 report into an exit code.

The programs print lines on UART0 and end with "DONE <failures>"; simavr shows each UART line
(coloured, newline as '.'). For --bench the lines "BENCH <name> <cycles>" are converted to
microseconds at F_CPU and compared with the 905 Hz period.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys

ANSI = re.compile(r"\x1b\[[0-9;]*m")
F_CPU_HZ = 16_000_000
RATE_MAX_HZ = 905


def run(simavr: str, mcu: str, elf: str, timeout_s: float) -> list[str]:
    proc = subprocess.run([simavr, "-m", mcu, "-f", str(F_CPU_HZ), elf], capture_output=True,
                          text=True, timeout=timeout_s)
    text = ANSI.sub("", proc.stdout + "\n" + proc.stderr)
    lines = []
    for raw in text.splitlines():
        line = raw.strip()
        if line.endswith("."):
            line = line[:-1]
        if line:
            lines.append(line)
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--simavr", default="simavr")
    ap.add_argument("--mcu", default="atmega128")
    ap.add_argument("--bench", action="store_true")
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("elf")
    args = ap.parse_args(argv)
    lines = run(args.simavr, args.mcu, args.elf, args.timeout)
    done = [ln for ln in lines if ln.startswith("DONE")]
    for ln in lines:
        if ln.startswith(("FAIL", "PASS", "BENCH", "DONE", "TEST")):
            print(f"[simavr {args.mcu}] {ln}")
    if not done:
        print("simavr run did not report DONE; output was:\n" + "\n".join(lines[-20:]))
        return 1
    failures = int(done[-1].split()[1])
    if args.bench:
        budget_us = 1e6 / RATE_MAX_HZ
        worst_us = 0.0
        for ln in lines:
            parts = ln.split()
            if parts[0] == "BENCH" and len(parts) == 3:
                us = int(parts[2]) / F_CPU_HZ * 1e6
                worst_us = max(worst_us, us) if parts[1].startswith("master") else worst_us
                print(f"  {parts[1]:24s} {int(parts[2]):7d} cycles = {us:7.1f} us")
        verdict = "within" if worst_us <= budget_us else "OVER"
        print(f"worst-case master routine {worst_us:.1f} us at 16 MHz, {verdict} the "
              f"{budget_us:.0f} us period of {RATE_MAX_HZ} Hz ({100 * worst_us / budget_us:.0f} %)")
        if worst_us > budget_us:
            failures += 1
    return 0 if failures == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
