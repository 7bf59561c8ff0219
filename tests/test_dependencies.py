"""Each distribution declares exactly what its code imports, and no service loads what it
does not use (no numpy in the gateway, no python-can outside the CAN services, no pyserial in
the simulator)."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
import tomllib
from importlib.metadata import packages_distributions
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PYPROJECTS = sorted([*REPO.glob("services/*/pyproject.toml"), REPO / "libs/rovnav/pyproject.toml",
                     REPO / "lab/pyproject.toml"])
# Declared but never imported, on purpose: what another package loads by name at run time.
RUNTIME_ONLY = {"rovnav-console": {"websockets"},  # uvicorn's WebSocket implementation
                "rovnav-foxglove": {"websockets"}}  # foxglove-websocket's server runs on it
# Modules of the library that need one of its extras.
EXTRA_MODULES = {"rovnav.protocol.navmodule": "can", "rovnav.protocol.frames": "numpy"}


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _requirement(text: str) -> tuple[str, set[str]]:
    """(distribution, extras) of a requirement string such as ``rovnav[can]>=1``."""
    m = re.match(r"\s*([A-Za-z0-9_.-]+)\s*(?:\[([^\]]*)\])?", text)
    assert m, text
    return _norm(m.group(1)), {e.strip() for e in (m.group(2) or "").split(",") if e.strip()}


def _typing_only(tree: ast.AST) -> set[int]:
    """ids of the nodes under ``if TYPE_CHECKING:``: imports for the type checker only."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            out.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    return out


def _imports(src: Path) -> dict[str, set[str]]:
    """Module names imported in ``src`` (absolute imports, not typing-only), with the files."""
    found: dict[str, set[str]] = {}
    for f in src.rglob("*.py"):
        tree = ast.parse(f.read_text(), str(f))
        skip = _typing_only(tree)
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            for name in names:
                found.setdefault(name, set()).add(f.name)
    return found


def _distribution(module: str, owners: dict[str, list[str]]) -> str | None:
    top = module.split(".")[0]
    if top in sys.stdlib_module_names or top == "__future__" or top.startswith("_"):
        return None  # the standard library, or typing-only names (_typeshed)
    if top == "rovnav":
        return "rovnav"
    if top.startswith("rovnav_"):
        return "rovnav-" + top.removeprefix("rovnav_")
    return _norm(owners.get(top, [top])[0])


@pytest.mark.parametrize("pyproject", PYPROJECTS, ids=lambda p: p.parent.name)
def test_declared_dependencies_are_exactly_the_imported_ones(pyproject):
    project = tomllib.loads(pyproject.read_text())["project"]
    own = _norm(project["name"])
    declared = dict(_requirement(r) for r in project.get("dependencies", []))
    if own == "rovnav":  # the library's extras are its own optional imports
        for reqs in project.get("optional-dependencies", {}).values():
            declared.update(_requirement(r) for r in reqs)
    imports = _imports(pyproject.parent / "src")
    owners = packages_distributions()
    used: dict[str, set[str]] = {}
    for module, files in imports.items():
        dist = _distribution(module, owners)
        if dist is not None and dist != own:
            used.setdefault(dist, set()).update(files)
    missing = {d: sorted(f) for d, f in used.items() if d not in declared}
    unused = set(declared) - set(used) - RUNTIME_ONLY.get(own, set())
    assert not missing, f"{own} imports undeclared {missing}"
    assert not unused, f"{own} declares {sorted(unused)} but never imports them"
    if own != "rovnav":
        for module, extra in EXTRA_MODULES.items():
            if any(m == module or m.startswith(module + ".") for m in imports):
                assert extra in declared.get("rovnav", set()) or (extra == "numpy" and "numpy" in declared), \
                    f"{own} imports {module}: it needs rovnav[{extra}]"


@pytest.mark.parametrize("module, absent", [
    ("rovnav_gateway.main", ("numpy", "pymap3d")),
    ("rovnav_sim.main", ("serial", "can", "cantools")),
    ("rovnav_estimator.main", ("can", "cantools", "serial")),
    ("rovnav_pilot.main", ("can", "cantools", "serial")),
    ("rovnav_console.main", ("can", "cantools", "serial")),
    ("rovnav_mavlink.main", ("can", "cantools")),
    ("rovnav_recorder.main", ("numpy", "can", "cantools", "serial")),
    ("rovnav_dvl.main", ("numpy", "can", "cantools", "serial")),
    ("rovnav_usbl.main", ("numpy", "can", "cantools", "serial")),
])
def test_a_service_loads_only_what_it_uses(module, absent):
    code = (f"import sys, {module}\n"
            f"print(','.join(m for m in {absent!r} if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "", f"{module} loaded {done.stdout.strip()}"
