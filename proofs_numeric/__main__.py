"""``python -m proofs_numeric [--quick]``: run every claim check and print a table."""

import argparse
import importlib
import sys

from . import MODULES


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m proofs_numeric")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    claims = []
    for name in MODULES:
        claims += importlib.import_module(name).check(args.quick)
    print("| label | claim | status | margin | detail |")
    print("|---|---|---|---|---|")
    for c in claims:
        print(f"| {c.label} | {c.statement} | {c.status} | {c.margin:.3g} | {c.detail} |")
    return 0 if all(c.holds for c in claims) else 1


if __name__ == "__main__":
    sys.exit(main())
