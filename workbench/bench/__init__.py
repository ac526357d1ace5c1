"""Benchmarks: commands that print a table (never timed assertions in tests).

A benchmark module exposes ``run(quick: bool) -> str`` returning the table as text, and
optionally ``run_json(quick: bool) -> dict`` for ``workbench bench NAME --json``.
``BENCHES`` maps ``workbench bench NAME`` to its module.
"""

BENCHES: dict[str, str] = {
    "kernels": "workbench.bench.kernels",
    "constants": "workbench.bench.constants",
    "operator": "workbench.bench.operator",
    "simulate": "workbench.bench.simulate",
    "certify": "workbench.bench.certify",
    "speedup": "workbench.bench.speedup",
    "startup": "workbench.bench.startup",
    "sharp": "workbench.bench.sharp",
    "report": "workbench.bench.report",
    "arithmetic": "workbench.bench.arithmetic",
    "budget": "workbench.bench.budget",
}
