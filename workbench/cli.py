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

# The sub-commands, in the order of ``workbench --help``: name → (module, one-line help).  A
# module is imported only when one of its sub-commands is parsed, so ``workbench --help`` imports
# none of them (nor numpy, torch, sympy, scipy: issue 23).  Each module exposes
# ``register(subparsers)``, which adds its sub-commands (with the same help:
# tests/test_cli_lazy.py checks it) and sets ``func`` to a handler ``handler(args) -> int``.
COMMANDS: dict[str, tuple[str, str]] = {
    "bounds": ("workbench.commands.bounds", "bounds B̆ and Lipschitz constant K of β (Theorems 3 and 5)"),
    "kernel": ("workbench.commands.kernel", "gain kernel k(x, ν) and its derivatives (Lemma 1)"),
    "constants": ("workbench.commands.constants", "exact constants of Theorems 3 and 5 (ε*, R₀, Ω₀, M, ...)"),
    "certify": ("workbench.commands.certify",
                "certify a network against ε*(c) of Theorems 3 and 5 (sound: PASS/FAIL/UNDECIDED)"),
    "train": ("workbench.commands.operator", "train the DeepONet kernel operator (paper settings by default)"),
    "predict": ("workbench.commands.operator", "k̂(x, ν) of a trained model for one plant and ν"),
    "evaluate": ("workbench.commands.operator", "errors of a model against the kernel solver, per term"),
    "import-deepxde": ("workbench.commands.operator",
                       "convert a DeepXDE DeepONetCartesianProd state_dict (no pickle)"),
    "fit": ("workbench.commands.fit",
            "train a certifiable full-kernel DeepONet for one plant (single-plant recipe)"),
    "simulate": ("workbench.commands.simulate",
                 "simulate the closed loop u_t = u_x + β(x,u(0,t))u(0,t), u(1,t) = U(t)"),
    "roa": ("workbench.commands.roa", "stability-boundary amplitudes by bisection, vs the theorems' Ω₀"),
    "report": ("workbench.commands.report",
               "write Markdown + PNG reports (default: all of them) and reports/README.md"),
    "bench": ("workbench.commands.bench", "run a benchmark and print its table"),
}
# The modules, each once, in the same order.
COMMAND_MODULES = list(dict.fromkeys(module for module, _ in COMMANDS.values()))


class _Parser(argparse.ArgumentParser):
    """argparse with the contract's error form: one line naming the problem, exit 3."""

    def error(self, message):  # noqa: D401 - argparse API
        raise InputError(f"{message} (see `{self.prog} --help`)")


class _LazyParser(_Parser):
    """A sub-command's place in ``workbench --help``; its module is imported when it is parsed.

    ``parse_known_args`` imports the module, lets it register its sub-commands (each into the
    stub of its name) and parses with the real parser.  Defaults set on the stub (tests do)
    override the module's.
    """

    _module: str
    _stubs: dict
    _real: argparse.ArgumentParser | None = None

    def _load(self) -> argparse.ArgumentParser:
        if self._real is None:
            importlib.import_module(self._module).register(_Registrar(self._stubs))
            if self._real is None:  # pragma: no cover - a COMMANDS entry its module does not add
                raise RuntimeError(f"{self._module} registered no sub-command {self.prog!r}")
        if self._defaults:
            self._real.set_defaults(**self._defaults)
        return self._real

    def parse_known_args(self, args=None, namespace=None):
        return self._load().parse_known_args(args, namespace)

    def format_help(self):
        return self._load().format_help()

    def format_usage(self):
        return self._load().format_usage()


class _Registrar:
    """What a command module's ``register`` gets: ``add_parser`` builds the real parser of a
    sub-command named in :data:`COMMANDS` and hands it to that name's stub."""

    def __init__(self, stubs: dict):
        self._stubs = stubs

    def add_parser(self, name: str, **kwargs) -> argparse.ArgumentParser:
        stub = self._stubs.get(name)
        if stub is None:
            raise RuntimeError(f"sub-command {name!r} is not in workbench.cli.COMMANDS")
        kwargs.pop("help", None)
        kwargs.setdefault("prog", stub.prog)
        stub._real = _Parser(**kwargs)
        return stub._real


def build_parser() -> argparse.ArgumentParser:
    """The ``workbench`` parser; a sub-command's module is imported only when it is parsed."""
    parser = _Parser(
        prog="workbench",
        description="Verification and analysis workbench for neural-operator gain-scheduled PDE backstepping.",
    )
    parser.add_argument("--debug", action="store_true", help="print the traceback of an internal error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_LazyParser)
    sub.required = True
    stubs_by_module: dict[str, dict] = {}
    for name, (module, help_text) in COMMANDS.items():
        stubs = stubs_by_module.setdefault(module, {})
        stub = sub.add_parser(name, help=help_text, add_help=False)
        stub._module, stub._stubs = module, stubs
        stubs[name] = stub
    return parser


def _parser_of(parser: argparse.ArgumentParser, command: str | None, argv: list[str], extra: list[str]):
    """The parser whose ``--help`` covers the unrecognized arguments ``extra``: the
    sub-command's when the first of them comes after the sub-command's name, else ``parser``."""
    if command is None or command not in argv:
        return parser
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    stub = sub.choices[command]
    after = argv[argv.index(command) + 1:]
    if extra[0] not in after:
        return parser
    return stub._load() if isinstance(stub, _LazyParser) else stub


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
        args, extra = parser.parse_known_args(argv)
        if extra:  # blame the sub-command when they follow it: its --help lists what it takes
            _parser_of(parser, args.command, argv, extra).error(f"unrecognized arguments: {' '.join(extra)}")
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
