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
import contextlib
import importlib
import sys
import traceback
import warnings

from .errors import InputError
from .verdict import EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_USAGE

# Sub-command modules, in the order they appear in ``workbench --help``.
COMMAND_MODULES = [
    "workbench.commands.bounds",
    "workbench.commands.kernel",
    "workbench.commands.constants",
    "workbench.commands.certify",
    "workbench.commands.operator",
    "workbench.commands.fit",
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


def _os_message(exc: OSError) -> str:
    """``OSError`` as one line naming the path: "cannot use PATH: REASON"."""
    reason = exc.strerror or str(exc) or type(exc).__name__
    paths = [str(p) for p in (exc.filename, exc.filename2) if p is not None]
    if paths:
        return f"cannot use {' -> '.join(repr(p) for p in paths)}: {reason}"
    return str(exc) or reason


def _one_line(text: str, limit: int = 1000) -> str:
    line = " ".join(str(text).split())
    return line if len(line) <= limit else line[:limit] + " …"


@contextlib.contextmanager
def _one_line_warnings(prog: str):
    """Python warnings as "PROG: warning: MESSAGE" (one line, no source line), each once."""
    old = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        print(f"{prog}: warning: {_one_line(message)}", file=sys.stderr if file is None else file)

    with warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.showwarning = show
        try:
            yield
        finally:
            warnings.showwarning = old


def main(argv: list[str] | None = None) -> int:
    """Run one sub-command; map what escapes it to the exit codes of ``workbench.verdict``.

    ``InputError`` (bad argument, value or file), ``OSError`` (a path that cannot be read
    or written) and ``MemoryError`` (sizes too large for this machine) → one line on stderr,
    exit 3.  Anything else is a bug of ours → exit 4 with "internal error: ... (please
    report)"; the traceback only with ``--debug``.  Warnings print as one line each.
    """
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    try:
        args = parser.parse_args(argv)
    except InputError as exc:
        print(f"workbench: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:  # --help / --version exit 0
        code = exc.code if isinstance(exc.code, int) else 1
        return 0 if code == 0 else EXIT_USAGE
    prog = f"workbench {args.command}"
    with _one_line_warnings(prog):
        try:
            return int(args.func(args) or 0)
        except InputError as exc:
            print(f"{prog}: error: {_one_line(exc)}", file=sys.stderr)
            return EXIT_USAGE
        except OSError as exc:
            if debug:
                traceback.print_exc()
            print(f"{prog}: error: {_one_line(_os_message(exc))}", file=sys.stderr)
            return EXIT_USAGE
        except MemoryError as exc:
            print(f"{prog}: error: not enough memory for the requested sizes ({_one_line(exc) or 'MemoryError'}); "
                  "reduce them", file=sys.stderr)
            return EXIT_USAGE
        except KeyboardInterrupt:
            print(f"{prog}: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        except Exception as exc:  # noqa: BLE001 - the contract: internal errors are exit 4
            if debug:
                traceback.print_exc()
            print(f"{prog}: internal error: {type(exc).__name__}: {_one_line(exc)} (please report; "
                  "rerun with --debug for the traceback)", file=sys.stderr)
            return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
