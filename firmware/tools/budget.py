"""Print flash and static RAM use of the AVR builds against the budget; exit 1 when over.

Flash = .text + .data (initialisers live in flash); static RAM = .data + .bss.
"""

from __future__ import annotations

import argparse
import subprocess
import sys


def sections(size_tool: str, elf: str) -> dict[str, int]:
    out = subprocess.run([size_tool, "-A", elf], check=True, capture_output=True, text=True).stdout
    result: dict[str, int] = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith(".") and parts[1].isdigit():
            result[parts[0]] = int(parts[1])
    return result


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--size", default="avr-size")
    ap.add_argument("--app", required=True)
    ap.add_argument("--boot", required=True)
    ap.add_argument("--app-flash", type=int, required=True)
    ap.add_argument("--app-ram", type=int, required=True)
    ap.add_argument("--boot-flash", type=int, required=True)
    args = ap.parse_args(argv)
    ok = True
    for name, elf, flash_budget, ram_budget in (
        ("application", args.app, args.app_flash, args.app_ram),
        ("bootloader", args.boot, args.boot_flash, None),
    ):
        s = sections(args.size, elf)
        flash = s.get(".text", 0) + s.get(".data", 0)
        ram = s.get(".data", 0) + s.get(".bss", 0)
        line = f"{name:12s} flash {flash:6d} / {flash_budget} B ({100 * flash / flash_budget:5.1f} %)"
        over = flash > flash_budget
        if ram_budget is not None:
            line += f"   static RAM {ram:5d} / {ram_budget} B ({100 * ram / ram_budget:5.1f} %)"
            over = over or ram > ram_budget
        else:
            line += f"   static RAM {ram:5d} B"
        print(line + ("   OVER BUDGET" if over else ""))
        ok = ok and not over
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
