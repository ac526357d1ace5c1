"""``workbench report [NAME ...]``: write the reports (default: all) into ``reports/``."""

from __future__ import annotations

import importlib
import json
import pathlib
import sys
import time

from ..errors import InputError
from ..report import REPORTS


def register(sub) -> None:
    p = sub.add_parser("report", help="write Markdown + PNG reports (default: all of them)")
    p.add_argument("names", nargs="*", metavar="NAME", help=f"which reports: {', '.join(REPORTS)} (default: all)")
    p.add_argument("--out", default="reports", help="output folder (default: reports/)")
    p.add_argument("--quick", action="store_true", help="small sizes, for CI and a first look")
    p.add_argument("--json", action="store_true", help="print the list of written files as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    names = args.names or list(REPORTS)
    unknown = [n for n in names if n not in REPORTS]
    if unknown:
        raise InputError(f"unknown report {unknown[0]!r}; expected one of {', '.join(REPORTS)}")
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, list[str]] = {}
    for name in names:
        t0 = time.perf_counter()
        print(f"[report] {name} ...", file=sys.stderr, flush=True)
        files = importlib.import_module(REPORTS[name]).write(out, args.quick)
        written[name] = [str(f) for f in files]
        print(f"[report] {name}: {len(files)} files in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    _write_index(out, written)
    if args.json:
        print(json.dumps(written))
    return 0


def _write_index(out: pathlib.Path, written: dict[str, list[str]]) -> None:
    """reports/README.md linking every report that exists in the folder."""
    lines = ["# Workbench reports", "", "Regenerate with `workbench report` (or `make report`).", ""]
    for name in REPORTS:
        md = out / f"{name}.md"
        if md.exists():
            lines.append(f"- [{name}]({name}.md)")
    (out / "README.md").write_text("\n".join(lines) + "\n")
