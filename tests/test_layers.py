"""The package's import graph: data flows one way and nothing imports in a circle.

Layers, lowest first (a module may import its own package and any lower layer, never a
higher one):

    0 errors, timing     1 verdict, balls, scheduler     2 plants     3 bounds, kernels
    4 constants, operator         5 simulate, certify
    6 roa     7 studies     8 report, bench     9 commands, cli

``workbench/__init__.py`` (the user API) sits above everything and is not checked.  Imports
inside functions count too.  A second check: the module-level import graph has no cycle.
"""

from __future__ import annotations

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1] / "workbench"
LAYERS = {
    "errors": 0, "timing": 0,
    "verdict": 1, "balls": 1, "scheduler": 1,
    "plants": 2,
    "bounds": 3, "kernels": 3,
    "constants": 4, "operator": 4,
    "simulate": 5, "certify": 5,
    "roa": 6,
    "studies": 7,
    "report": 8, "bench": 8,
    "commands": 9, "cli": 9,
}


def _modules():
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        yield ".".join(parts), path


def _imports(name: str, path: pathlib.Path, top_level_only: bool = False):
    """Absolute names of the workbench modules that ``name`` imports."""
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    nodes = tree.body if top_level_only else ast.walk(tree)
    for node in nodes:
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("workbench"):
                    yield a.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if not mod.startswith("workbench"):
                continue
            for a in node.names:  # `from pkg import sub` imports the sub-module
                yield f"{mod}.{a.name}" if (ROOT.parent / f"{mod}.{a.name}".replace(".", "/")).exists() or \
                    (ROOT.parent / (f"{mod}.{a.name}".replace(".", "/") + ".py")).exists() else mod


def _top(name: str) -> str | None:
    parts = name.split(".")
    return parts[1] if len(parts) > 1 else None


def test_every_top_level_module_has_a_layer():
    tops = {_top(n) for n, _ in _modules()} - {None}
    assert tops <= set(LAYERS), f"add a layer for {sorted(tops - set(LAYERS))} in tests/test_layers.py"


def test_no_module_imports_a_higher_layer():
    bad = []
    for name, path in _modules():
        top = _top(name)
        if top is None:
            continue
        for target in _imports(name, path):
            t = _top(target)
            if t is None:
                bad.append(f"{name} imports the user API `workbench` (import the module it needs)")
            elif t != top and LAYERS[t] >= LAYERS[top]:
                bad.append(f"{name} (layer {LAYERS[top]}) imports {target} (layer {LAYERS[t]})")
    assert not bad, "\n".join(bad)


def test_no_import_cycle():
    graph = {name: set(_imports(name, path, top_level_only=True)) for name, path in _modules()}
    names = set(graph)
    graph = {n: {t for t in ts if t in names and t != n} for n, ts in graph.items()}
    # a package's __init__ importing its own sub-modules is not a cycle of concern
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for t in graph[n]:
            if t.startswith(n + "."):
                continue
            if state.get(t) == 1:
                cycle = stack[stack.index(t):] + [t]
                if not all(a.startswith(cycle[0].rsplit('.', 1)[0]) for a in cycle) or len(cycle) > 2:
                    pytest.fail("import cycle: " + " -> ".join(cycle))
            elif t not in state:
                visit(t)
        stack.pop()
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n)


def test_checker_catches_a_higher_layer_import(tmp_path):
    """The checker itself can fail: a fake module importing upwards is reported."""
    fake = tmp_path / "workbench" / "plants"
    fake.mkdir(parents=True)
    src = fake / "bad.py"
    src.write_text("from ..report import kernels\n")
    targets = list(_imports("workbench.plants.bad", src))
    assert any(_top(t) == "report" for t in targets)
    assert LAYERS["report"] > LAYERS["plants"]
