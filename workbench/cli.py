"""Command-line interface: a thin argparse layer over the public functions.

Each job lives in its own module under ``workbench/commands/``; that module exposes
``register(subparsers)`` which adds its sub-command and sets ``func`` to a handler
``handler(args) -> int`` (the exit code).  Contracts (see README, "Contracts"):

* ``--json`` prints exactly one JSON object (or list) on stdout; human text goes to stderr.
* Exit codes (``workbench.verdict``): 0 success / PASS, 1 FAIL, 2 UNDECIDED, 3 bad input
  (one line on stderr naming the argument and what was expected), 4 internal error.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import traceback

from .errors import InputError
from .verdict import EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_USAGE

# Sub-command modules, in the order they appear in ``workbench --help``.
COMMAND_MODULES = [
    "workbench.commands.bounds",
    "workbench.commands.kernel",
    "workbench.commands.constants",
    "workbench.commands.certify",
    "workbench.commands.operator",
    "workbench.commands.simulate",
    "workbench.commands.roa",
    "workbench.commands.report",
    "workbench.commands.bench",
]



class _Parser(argparse.ArgumentParser):
    """argparse with the contract's error form: one line naming the problem, exit 3."""

    def error(self, message):  # noqa: D401 - argparse API
        raise InputError(f"{message} (see `{self.prog} --help`)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="workbench",
        description="Verification and analysis workbench for neural-operator gain-scheduled PDE backstepping.",
    )
    parser.add_argument("--debug", action="store_true", help="print the traceback of an internal error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one sub-command; map what escapes it to the exit codes of ``workbench.verdict``.

    ``InputError`` (bad argument, value or file) and ``OSError`` (a path that cannot be read
    or written) → one line on stderr, exit 3.  Anything else is a bug of ours → exit 4 with
    "internal error: ... (please report)"; the traceback only with ``--debug``.
    """
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    try:
        args = parser.parse_args(argv)
    except InputError as exc:
        print(f"workbench: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:  # --help / --version exit 0
        code = exc.code if isinstance(exc.code, int) else 1
        return 0 if code == 0 else EXIT_USAGE
    try:
        return int(args.func(args) or 0)
    except (InputError, OSError) as exc:
        print(f"workbench {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"workbench {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # noqa: BLE001 - the contract: internal errors are exit 4
        if debug:
            traceback.print_exc()
        print(f"workbench {args.command}: internal error: {type(exc).__name__}: {exc} (please report; "
              "rerun with --debug for the traceback)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
