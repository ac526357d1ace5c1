"""``workbench bench NAME``: run a benchmark and print its table."""

from __future__ import annotations

import importlib

from ..bench import BENCHES


def register(sub) -> None:
    p = sub.add_parser("bench", help="run a benchmark and print its table")
    p.add_argument("name", choices=[*BENCHES, "all"], help="which benchmark")
    p.add_argument("--quick", action="store_true", help="small sizes (CI)")
    p.add_argument("--json", action="store_true", help="print one JSON object (benchmarks with run_json: speedup, startup, report)")
    p.set_defaults(func=run)


def run(args) -> int:
    names = list(BENCHES) if args.name == "all" else [args.name]
    if getattr(args, "json", False):
        from ..errors import InputError
        from .common import print_json

        mods = {n: importlib.import_module(BENCHES[n]) for n in names}
        lacking = [n for n, m in mods.items() if not hasattr(m, "run_json")]
        if lacking:
            raise InputError(f"--json: benchmark(s) {', '.join(lacking)} print tables only (JSON: speedup, startup, report)")
        out = {n: m.run_json(args.quick) for n, m in mods.items()}
        print_json(out[names[0]] if len(names) == 1 else out)
        return 0
    for name in names:
        table = importlib.import_module(BENCHES[name]).run(args.quick)
        print(f"## bench {name}\n\n{table}\n", flush=True)
    return 0
