"""The package's import graph: data flows one way and nothing imports in a circle.

Layers, lowest first (a module may import its own package and any lower layer, never a
higher one):

    0 errors, timing, _lazy    1 verdict, balls, scheduler, schemas, strict_json, atomic_write
    2 plants     3 bounds, kernels
    4 constants, operator         5 simulate, certify
    6 roa     7 studies     8 report, bench     9 commands, cli

``workbench/__init__.py`` (the user API) sits above everything and is not checked.  Imports
inside functions count too.

Inside a package whose parts are ordered (``SUBLAYERS``: ``certify`` is laid out by what each
part proves, arith → enclose → recipe, sharp → search → certificate), a module may import its own
part and any lower part, never a higher one.  A second check: the graph of imports between
modules (inside functions too) has no cycle at all; the only edges left out are a package's
``__init__`` importing its own sub-modules (re-exports).  Both checkers are shown to fail on
planted bad modules.
"""

from __future__ import annotations

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1] / "workbench"
LAYERS = {
    "errors": 0, "timing": 0, "_lazy": 0,
    "verdict": 1, "balls": 1, "scheduler": 1, "schemas": 1, "strict_json": 1, "atomic_write": 1,
    "plants": 2,
    "bounds": 3, "kernels": 3,
    "constants": 4, "operator": 4,
    "simulate": 5, "certify": 5,
    "roa": 6,
    "studies": 7,
    "report": 8, "bench": 8,
    "commands": 9, "cli": 9,
}
# ordered parts inside a package: workbench.<package>.<part>[...]
SUBLAYERS = {
    "certify": {"arith": 0, "enclose": 1, "recipe": 2, "sharp": 2, "box_store": 2, "search": 3, "float_error": 3,
                "box_lower": 3, "range_bounds": 3, "certificate": 4, "family": 5, "consistency": 6, "check": 7},
}


def _modules(root: pathlib.Path = ROOT):
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        yield ".".join(parts), path


def _imports(name: str, path: pathlib.Path, top_level_only: bool = False, root: pathlib.Path = ROOT):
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
                yield f"{mod}.{a.name}" if (root.parent / f"{mod}.{a.name}".replace(".", "/")).exists() or \
                    (root.parent / (f"{mod}.{a.name}".replace(".", "/") + ".py")).exists() else mod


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


def _part(name: str) -> tuple[str, str] | None:
    """(package, part) for a module inside a package with ordered parts, else None."""
    parts = name.split(".")
    if len(parts) > 2 and parts[1] in SUBLAYERS:
        return parts[1], parts[2]
    return None


def _sublayer_violations(root: pathlib.Path = ROOT) -> list[str]:
    bad = []
    for name, path in _modules(root):
        own = _part(name)
        if own is None:
            continue
        order = SUBLAYERS[own[0]]
        if own[1] not in order:
            bad.append(f"{name}: part {own[1]!r} of {own[0]} has no sub-layer (add it to SUBLAYERS)")
            continue
        for target in _imports(name, path, root=root):
            other = _part(target)
            if other is None or other[0] != own[0] or other[1] == own[1] or other[1] not in order:
                continue
            if order[other[1]] > order[own[1]]:
                bad.append(f"{name} ({own[0]}/{own[1]}, sub-layer {order[own[1]]}) imports {target} "
                           f"(sub-layer {order[other[1]]})")
    return bad


def _cycles(root: pathlib.Path = ROOT) -> list[list[str]]:
    """The import cycles between modules (imports inside functions count; a package's
    ``__init__`` importing its own sub-modules does not), one per strongly connected part."""
    graph = {name: set(_imports(name, path, root=root)) for name, path in _modules(root)}
    names = set(graph)
    graph = {n: sorted(t for t in ts if t in names and t != n and not t.startswith(n + "."))
             for n, ts in graph.items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v):  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for n in sorted(graph):
        if n not in index:
            visit(n)
    return found


def test_no_module_imports_a_higher_sub_layer():
    bad = _sublayer_violations()
    assert not bad, "\n".join(bad)


def test_no_import_cycle():
    cycles = _cycles()
    assert not cycles, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in cycles)


def _plant(tmp_path, files: dict) -> pathlib.Path:
    root = tmp_path / "workbench"
    for rel, text in files.items():
        f = root / rel
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(text)
    return root


def test_checker_catches_a_cycle_between_modules(tmp_path):
    """A two-module cycle inside one package, one edge inside a function, is reported."""
    root = _plant(tmp_path, {
        "__init__.py": "",
        "certify/__init__.py": "",
        "certify/search/__init__.py": "",
        "certify/search/a.py": "from .b import g\n",
        "certify/search/b.py": "def g():\n    from .a import f\n",
    })
    assert _cycles(root) == [["workbench.certify.search.a", "workbench.certify.search.b"]]


def test_checker_catches_a_higher_sub_layer_import(tmp_path):
    """arith importing from search (a higher part of certify) is reported; the reverse is not."""
    root = _plant(tmp_path, {
        "__init__.py": "",
        "certify/__init__.py": "",
        "certify/arith/__init__.py": "",
        "certify/arith/floats.py": "def f():\n    from ..search.cells import TERMS\n",
        "certify/search/__init__.py": "",
        "certify/search/cells.py": "from ..arith.floats import f\n",
    })
    bad = _sublayer_violations(root)
    assert len(bad) == 1 and bad[0].startswith("workbench.certify.arith.floats"), bad


def test_checker_catches_a_higher_layer_import(tmp_path):
    """The checker itself can fail: a fake module importing upwards is reported."""
    fake = tmp_path / "workbench" / "plants"
    fake.mkdir(parents=True)
    src = fake / "bad.py"
    src.write_text("from ..report import kernels\n")
    targets = list(_imports("workbench.plants.bad", src))
    assert any(_top(t) == "report" for t in targets)
    assert LAYERS["report"] > LAYERS["plants"]
