"""Command-line interface: a thin argparse layer over the public functions.

Each job lives in its own module under ``workbench/commands/``; that module exposes
``register(subparsers)`` which adds its sub-command and sets ``func`` to a handler
``handler(args) -> int`` (the exit code).  Contracts (see README, "Contracts"):

* ``--json`` prints exactly one JSON object (or list) on stdout; human text goes to stderr.
* Exit codes: 0 success / PASS, 1 FAIL, 2 UNDECIDED, >= 3 error, with a one-line
  message on stderr naming the bad argument and what was expected.
"""

from __future__ import annotations

import argparse
import importlib
import sys

# Sub-command modules, in the order they appear in ``workbench --help``.
COMMAND_MODULES = [
    "workbench.commands.bounds",
    "workbench.commands.kernel",
    "workbench.commands.constants",
    "workbench.commands.operator",
    "workbench.commands.simulate",
    "workbench.commands.roa",
    "workbench.commands.report",
    "workbench.commands.bench",
]

EXIT_ERROR = 3


class UsageError(ValueError):
    """A bad command-line argument (exit code 3)."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="workbench",
        description="Verification and analysis workbench for neural-operator gain-scheduled PDE backstepping.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad usage; our contract says >= 3
        code = exc.code if isinstance(exc.code, int) else 1
        return 0 if code == 0 else EXIT_ERROR
    try:
        return int(args.func(args) or 0)
    except (ValueError, TypeError, FileNotFoundError, RuntimeError) as exc:
        print(f"workbench {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print(f"workbench {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
