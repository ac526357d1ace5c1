"""``workbench bench NAME``: run a benchmark and print its table."""

from __future__ import annotations

import importlib

from ..bench import BENCHES


def register(sub) -> None:
    p = sub.add_parser("bench", help="run a benchmark and print its table")
    p.add_argument("name", choices=[*BENCHES, "all"], help="which benchmark")
    p.add_argument("--quick", action="store_true", help="small sizes (CI)")
    p.set_defaults(func=run)


def run(args) -> int:
    names = list(BENCHES) if args.name == "all" else [args.name]
    for name in names:
        table = importlib.import_module(BENCHES[name]).run(args.quick)
        print(f"## bench {name}\n\n{table}\n", flush=True)
    return 0
