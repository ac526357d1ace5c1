"""The front door is light (issue 23): ``workbench --help`` and ``import workbench`` import no
heavy module, each sub-command's module is imported only when it runs, and the user API's
names resolve lazily to the functions (not the sub-packages they shadow).

The time itself is measured by ``workbench bench startup`` (never asserted here)."""

from __future__ import annotations

import importlib
import pathlib
import subprocess
import sys

import pytest

from workbench.cli import COMMANDS, build_parser, main

# numpy alone costs ~5x `python -c pass` (the target is 3x), so it is on the list too.
HEAVY = ("torch", "sympy", "scipy", "scipy.optimize", "casadi", "numba", "flint", "matplotlib", "numpy")

_REPORT = "import sys\nprint(','.join(m for m in {heavy!r} if m in sys.modules))\n"


def _heavy_after(code: str) -> list[str]:
    r = subprocess.run([sys.executable, "-c", code + _REPORT.format(heavy=HEAVY)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    return [m for m in r.stdout.rstrip("\n").split("\n")[-1].split(",") if m]


def test_import_workbench_imports_no_heavy_module():
    assert _heavy_after("import workbench\n") == []


def test_help_imports_no_heavy_module_nor_any_command():
    code = ("import contextlib, io, sys\n"
            "from workbench.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()) as out:\n"
            "    assert main(['--help']) == 0\n"
            "assert 'constants' in out.getvalue() and 'certify' in out.getvalue()\n"
            "assert not [m for m in sys.modules if m.startswith('workbench.commands.')], sorted(sys.modules)\n")
    assert _heavy_after(code) == []


def test_the_console_script_help_imports_no_heavy_module():
    """The entry point as a user runs it, every import seen by ``-X importtime``."""
    script = pathlib.Path(sys.executable).with_name("workbench")
    argv = [str(script)] if script.exists() else ["-m", "workbench.cli"]
    r = subprocess.run([sys.executable, "-X", "importtime", *argv, "--help"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    imported = {ln.rsplit("|", 1)[1].strip() for ln in r.stderr.splitlines() if ln.startswith("import time:")}
    assert "workbench.cli" in imported
    assert sorted(imported & set(HEAVY)) == []


def test_a_sub_command_imports_only_its_module():
    code = ("import contextlib, io, sys\n"
            "from workbench.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    assert main(['bounds', '--help']) == 0\n"
            "print(','.join(sorted(m for m in sys.modules if m.startswith('workbench.commands.'))))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert set(r.stdout.split()[-1].split(",")) == {"workbench.commands.bounds", "workbench.commands.common"}


class _Recorder:
    def __init__(self):
        self.helps: dict[str, str] = {}

    def add_parser(self, name, **kw):
        self.helps[name] = kw.get("help")
        return importlib.import_module("argparse").ArgumentParser(prog=name)


@pytest.mark.parametrize("module", sorted({m for m, _ in COMMANDS.values()}))
def test_the_table_names_what_each_module_registers_with_its_help(module):
    rec = _Recorder()
    importlib.import_module(module).register(rec)
    table = {name: h for name, (m, h) in COMMANDS.items() if m == module}
    assert rec.helps == table


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_sub_command_parses_with_its_real_parser(name, capsys):
    assert main([name, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: workbench {name}") and "--help" in out


def test_defaults_set_on_a_sub_command_before_it_loads_win():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    sub.choices["kernel"].set_defaults(func="mine")
    assert parser.parse_args(["kernel"]).func == "mine"


def test_an_unknown_argument_after_a_sub_command_points_at_its_help(capsys):
    assert main(["report", "constants", "--bogus"]) == 3
    err = capsys.readouterr().err
    assert "--bogus" in err and "`workbench report --help`" in err
    assert main(["--bogus", "bounds"]) == 3
    assert "`workbench --help`" in capsys.readouterr().err


def test_the_shadowed_names_stay_the_functions_after_their_sub_packages_load():
    code = ("import workbench\n"
            "import workbench.constants.chain, workbench.simulate.run, workbench.certify.certificate\n"
            "from workbench import constants, simulate, certify\n"
            "from workbench.constants import constants as c\n"
            "from workbench.simulate import simulate as s\n"
            "from workbench.certify import certify as f\n"
            "assert (constants, simulate, certify) == (c, s, f), (constants, simulate, certify)\n"
            "assert workbench.constants is c and workbench.simulate is s and workbench.certify is f\n"
            "assert set(workbench.__all__) <= set(dir(workbench))\n"
            "assert all(getattr(workbench, n) is not None for n in workbench.__all__)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr


def test_the_startup_bench_table(monkeypatch):
    from workbench.bench import BENCHES, startup

    assert BENCHES["startup"] == "workbench.bench.startup"
    monkeypatch.setattr(startup, "_cases", lambda: [("python -c pass", [sys.executable, "-c", "pass"], False),
                                                    ("import workbench", [sys.executable, "-c", "import workbench"],
                                                     True)])
    d = startup.run_json(quick=True)
    assert [r["what"] for r in d["rows"]] == ["python -c pass", "import workbench"]
    assert d["rows"][0]["ratio"] == 1.0 and all(r["cpu_s"] > 0 for r in d["rows"])
    assert "| import workbench |" in startup.run(quick=True)
