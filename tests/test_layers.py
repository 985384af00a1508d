"""The layers of DESIGN.md hold: each subpackage imports only from the layers above it, and no
modules import each other in a circle.  Imports are read from the source (every ``import``
statement, also those inside functions), not by importing."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "huygens_sync"

ALLOWED = {
    "system": set(),
    "analysis": {"system"},
    "simulation": {"system"},
    "orbits": {"system", "simulation"},
    "sweep": {"system", "analysis", "simulation", "orbits"},
    "plot": {"system", "analysis", "simulation", "orbits", "sweep"},
    "report": {"system", "analysis", "simulation", "orbits", "sweep", "plot"},
}
"""Subpackage -> the subpackages it may import (top-level private modules are shared by all)."""

DELEGATIONS = {("huygens_sync.simulation.run", "huygens_sync.plot.runs")}
"""Lazy imports inside a result's ``.plot()`` method, which hands the result to the plotting
edge (python-control's pattern): the only arrows allowed to point down."""


def module_name(path: Path) -> str:
    parts = ["huygens_sync", *path.relative_to(PACKAGE).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path: Path, *, top_level_only: bool) -> set[str]:
    """Modules of the package that ``path`` imports (absolute dotted names)."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    nodes = tree.body if top_level_only else ast.walk(tree)
    found = set()
    for node in nodes:
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("huygens_sync"):
                found.add(target)
                found.update(f"{target}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names if alias.name.startswith("huygens_sync"))
    return found


MODULES = {module_name(p): p for p in PACKAGE.rglob("*.py")}


def layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 2 or (len(parts) == 2 and parts[1] in ALLOWED) else None


@pytest.mark.parametrize("module", sorted(m for m in MODULES if layer(m) in ALLOWED))
def test_each_layer_imports_only_from_the_layers_above_it(module):
    own = layer(module)
    for target in imports_of(MODULES[module], top_level_only=False):
        other = layer(target)
        delegated = {to for frm, to in DELEGATIONS if frm == module and (target + ".").startswith(to + ".")}
        if delegated:
            assert not delegated & imports_of(MODULES[module], top_level_only=True), "delegation must be lazy"
            continue
        if other in ALLOWED and other != own:
            assert other in ALLOWED[own], f"{module} imports {target}: {own}/ may not import {other}/"


def test_simulation_does_not_import_analysis():
    offenders = [m for m in MODULES if layer(m) == "simulation"
                 and any(layer(t) == "analysis" for t in imports_of(MODULES[m], top_level_only=False))]
    assert offenders == []


def test_no_import_circles():
    """Module-level imports form no cycle (a lazy import inside a function is not one)."""
    graph = {m: {t for t in imports_of(p, top_level_only=True) if t in MODULES and t != m}
             for m, p in MODULES.items()}
    state: dict[str, int] = {}
    cycle: list[str] = []

    def visit(node: str, path: list[str]) -> bool:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycle.extend(path[path.index(nxt):] + [node, nxt] if nxt in path else [node, nxt])
                return True
            if state.get(nxt) is None and visit(nxt, path + [node]):
                return True
        state[node] = 2
        return False

    for module in sorted(graph):
        if state.get(module) is None and visit(module, []):
            break
    # a package's __init__ importing its own submodules is not a circle
    assert not cycle, " -> ".join(cycle)


def test_the_walker_sees_imports():
    """The walker is not blind: simulation/run.py imports the system layer."""
    assert "huygens_sync.system.assemble" in imports_of(MODULES["huygens_sync.simulation.run"], top_level_only=True)


def test_the_simulator_subpackage_is_not_hidden_by_the_verb():
    """``hs.simulate`` is the function, and the subpackage behind it imports by its own name."""
    import importlib

    import huygens_sync as hs

    start = importlib.import_module("huygens_sync.simulation.start")
    assert callable(hs.simulate) and hs.simulation.start is start
