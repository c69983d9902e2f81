"""The package's layering: no import circle, no import back up, the engines never import each other."""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

PKG = Path(__file__).parent.parent / "agv_mj"
pytestmark = pytest.mark.xdist_group("architecture")  # one worker parses the modules once (import_graph)

# Each package (or module) stands on the ones with a lower layer number; same-layer packages are peers.
LAYERS = {
    "agv_mj.errors": 0,
    "agv_mj.version": 0,
    "agv_mj.libraries": 0,
    "agv_mj.formats": 1,
    "agv_mj.vehicle": 2,
    "agv_mj.analytic": 3,
    "agv_mj.equations": 3,
    "agv_mj.mujoco": 3,
    "agv_mj.urdf": 3,
    "agv_mj.engines": 4,
    "agv_mj.compare": 5,
    "agv_mj.control": 5,
    "agv_mj.studies": 6,
    "agv_mj.view": 6,
    "agv_mj.rl": 6,
    "agv_mj.bench": 7,
    "agv_mj.api": 8,
    "agv_mj.cli": 9,
    "agv_mj.testing": 10,
    "agv_mj.pytest_plugin": 11,
    "agv_mj.__main__": 12,
    "agv_mj": 12,
}
MAX_LINES = 400


def modules() -> dict[str, Path]:
    out = {}
    for p in PKG.rglob("*.py"):
        rel = p.relative_to(PKG.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def group(name: str) -> str:
    """The layered unit a module belongs to (its top package below agv_mj)."""
    parts = name.split(".")
    return ".".join(parts[:2]) if len(parts) > 1 else name


@functools.cache
def import_graph() -> dict[str, frozenset[str]]:
    """Each module's imports of other agv_mj modules (parsed once: three tests read it)."""
    return {name: frozenset(deps) for name, deps in imports(modules()).items()}


def imports(mods: dict[str, Path]) -> dict[str, set[str]]:
    graph = {}
    for name, path in mods.items():
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                targets = [f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in mods else node.module for a in node.names]
            deps |= {t for t in targets if t in mods and t != name}
        graph[name] = deps
    return graph


def test_every_module_has_a_layer():
    missing = sorted(group(m) for m in modules() if group(m) not in LAYERS)
    assert not missing, f"give these a layer in LAYERS: {missing}"


def test_no_import_goes_up_or_across():
    graph = import_graph()
    bad = []
    for mod, deps in graph.items():
        for dep in deps:
            g, h = group(mod), group(dep)
            if g == h:
                continue
            if dep == "agv_mj" or LAYERS[h] > LAYERS[g] or (LAYERS[h] == LAYERS[g]):
                bad.append(f"{mod} -> {dep}")
    assert not bad, "imports that run up or across a layer:\n" + "\n".join(sorted(bad))


def test_engines_do_not_import_each_other():
    graph = import_graph()
    bad = [f"{m} -> {d}" for m, ds in graph.items() for d in ds if {group(m), group(d)} == {"agv_mj.analytic", "agv_mj.mujoco"}]
    assert not bad, bad


def test_no_import_circle():
    graph = import_graph()
    state: dict[str, int] = {}
    cycles = []

    def visit(n, stack):
        state[n] = 1
        for d in sorted(graph[n]):
            if state.get(d) == 1:
                cycles.append(" -> ".join(stack[stack.index(d) :] + [d]))
            elif d not in state:
                visit(d, stack + [d])
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n, [n])
    assert not cycles, "import circles:\n" + "\n".join(cycles)


def test_no_module_over_400_lines():
    long = {str(p.relative_to(PKG.parent)): n for p in PKG.rglob("*.py") if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, long
