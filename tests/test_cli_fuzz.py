"""The CLI's error contract under bad arguments, for every sub-command (in-process, fast).

Each argument set must give exit code ≥ 3 (3: bad input; never 0/1/2, which are results),
exactly one line on stderr, nothing on stdout and no traceback.  Every case is refused
before any long computation, so the whole table runs in seconds.
"""

from __future__ import annotations

import os

import pytest
import torch

from workbench.cli import build_parser, main
from workbench.operator import io
from workbench.operator.model import ModelConfig, OperatorModel

MODEL = "@MODEL@"      # replaced by a small valid checkpoint
FILE = "@FILE@"        # replaced by an existing plain file (not a folder)
DIR = "@DIR@"          # replaced by an existing folder
MISSING = "@MISSING@"  # replaced by a path that does not exist
URANDOM = "@URANDOM@"  # replaced by a symlink to /dev/urandom (as a model folder or a file)
ZEROS = "@ZEROS@"      # replaced by a checkpoint folder whose weights file is a symlink to /dev/zero
RESULTS = "@DIR@/roa.jsonl"  # the results file of the roa cases: must never be written
HOSTILE = "__import__('os').system('touch @DIR@/PWNED')+x"

CASES = {
    "bounds": [
        ["--B-nu", "0"], ["--B-nu", "-1"], ["--B-nu", "nan"], ["--B-nu", "inf"], ["--nx", "1"], ["--nx", "x"],
        ["--nnu", "-5"], ["--nx", "100000000"], ["--plant", "nope"], ["--beta", "x*y"], ["--beta", "sign(x)"],
        ["--beta", HOSTILE], ["--beta", "1/(x-x)"], ["--gamma", "nan"], ["--plant", "chebyshev", "--a0", "1"],
        ["--plant", "chebyshev", "--beta", "x"], ["--bogus"], ["--json", "extra"], ["--beta", ""],
        # issue 18: a subnormal B_nu (JSON got NaN: exit 4), a number merged out of double range
        ["--B-nu", "1e-320", "--json"], ["--B-nu", "1e-320"], ["--B-nu", "1e-10", "--json"],
        ["--beta", "1e-200*1e-200*x"], ["--beta", "1e-200*x*1e-200"], ["--beta", "1e200*x*1e200"],
        ["--beta", "(1e-200*x)**2", "--json"], ["--beta", "x*1e-200/1e200"],
        # issue 18: formulas with a pole or a branch point on D (tan(2x) gave B_β = 1.6e9, exit 0)
        ["--beta", "tan(2*x)"], ["--beta", "1/(x-1/3)"], ["--beta", "sqrt(x-0.5)+1"], ["--beta", "1/(nu-0.05)"],
    ],
    "kernel": [
        ["--n", "1"], ["--n", "-3"], ["--n", "1e3"], ["--n", "100000000"], ["--nu", "nan"], ["--nu", "inf"],
        ["--method", "exact"], ["--tol", "1e-3"], ["--method", "reference", "--tol", "-1"], ["--beta", "9**9**9"],
        ["--beta", HOSTILE], ["--out", f"{FILE}/k.npz"], ["--out", f"{MISSING}/k.npz"], ["--out", DIR],
        ["--plot", f"{MISSING}/k.png"], ["--plot", f"{DIR}/k.txt"], ["--nu-range", "0:1"],
        ["--plot", f"{DIR}/k.png", "--nu-range", "1:0"], ["--gamma", "x"],
        # issue 18: a tolerance under the reference mode's rounding floor (was exit 4 after minutes)
        ["--method", "reference", "--tol", "1e-300"], ["--method", "reference", "--tol", "1e-15"],
        ["--method", "reference", "--tol", "5e-324"], ["--beta", "1e-200*1e-200*x"],
        ["--beta", "1/(x-1/3)"], ["--beta", "tan(2*x)", "--nu", "0"],
    ],
    "constants": [
        ["--c", "0"], ["--c", "-1"], ["--c", "nan"], ["--c", "1e-400"], ["--c", "1:2"], ["--c", "1:2:0"],
        ["--approach", "gain-only", "--c", "0.5"], ["--bounds", "1,2,3"], ["--bounds", "1,2,-3,4"],
        ["--bounds", "a,b,c,d"], ["--B-nu", "0"], ["--variant", "sloppy"], ["--epsilon", "1e-3"],
        ["--c-range", "1:2"], ["--optimize", "--c", "1"], ["--optimize", "--epsilon", "-1"],
        ["--optimize", "--c", "2:1"], ["--optimize", "--elasticities"], ["--bounds", "5,7,48,31", "--gamma", "3"],
        ["--bounds", "5,7,48,31", "--plant", "chebyshev"], ["--beta", HOSTILE], ["--beta", "tan(2*x)"],
        # issue 39: the sharp region's own inputs
        ["--eps", "1e-3"], ["--variant", "sharp", "--eps", "nan"], ["--variant", "sharp", "--eps", "-1"],
        ["--variant", "sharp", "--certificate", f"{MISSING}/c.json"], ["--variant", "sharp", "--beta", HOSTILE],
        ["--variant", "sharp", "--B-nu", "0"], ["--variant", "sharp", "--optimize"],
        ["--variant", "sharp", "--eps", "1e-3", "--certificate", FILE],
    ],
    "train": [
        [], ["--out", FILE, "--quick"], ["--out", f"{FILE}/sub", "--quick"], ["--out", f"{DIR}/t", "--quick", "--gamma", "8:3"],
        ["--out", f"{DIR}/t", "--quick", "--branch", "a,b"], ["--out", f"{DIR}/t", "--quick", "--branch", "0,4"],
        ["--out", f"{DIR}/t", "--quick", "--resume"], ["--out", f"{DIR}/t", "--quick", "--epochs", "0"],
        ["--out", f"{DIR}/t", "--quick", "--lr", "-1"], ["--out", f"{DIR}/t", "--quick", "--grid-points", "2"],
        ["--out", f"{DIR}/t", "--quick", "--beta", HOSTILE],
        ["--out", f"{DIR}/t", "--quick", "--plant", "nope"],
        ["--out", f"{DIR}/t", "--quick", "--branch", "100000,100000,100000,64"],
        ["--out", f"{DIR}/t", "--quick", "--loss", "l1"], ["--out", f"{DIR}/t", "--quick", "--n-nu", "0"],
        # issue 18: a sensor grid no checkpoint can hold (was refused after 62 s at 7.3 GB); bad seeds
        ["--out", f"{DIR}/t", "--quick", "--grid-points", "100000000"],
        ["--out", f"{DIR}/t", "--quick", "--grid-points", "10001"],
        ["--out", f"{DIR}/t", "--quick", "--seed", "-1"], ["--out", f"{DIR}/t", "--quick", "--data-seed", "-1"],
        ["--out", f"{DIR}/t", "--quick", "--seed", str(2**64)],
        ["--out", f"{DIR}/t", "--quick", "--beta", "1e-200*1e-200*x"],
    ],
    "predict": [
        [], [MODEL], [MODEL, "--nu", "nan"], [MODEL, "--nu", "x"], [MISSING, "--nu", "0"], [FILE, "--nu", "0"],
        [DIR, "--nu", "0"], [MODEL, "--nu", "0", "--beta", HOSTILE], [MODEL, "--nu", "0", "--beta", "1/(x-x)"],
        [MODEL, "--nu", "0", "--plant", "nope"], [MODEL, "--nu", "0", "--gamma", "nan"],
        [MODEL, "--nu", "0", "--plant", "chebyshev", "--a0", "1"],
        # issue 18: checkpoints that are (or hold) endless devices are refused, never read
        [URANDOM, "--nu", "0"], [ZEROS, "--nu", "0"], [f"{ZEROS}/model.json", "--nu", "0"],
        [MODEL, "--nu", "0", "--beta", "1e-200*1e-200*x"],
    ],
    "evaluate": [
        [], [MISSING], [FILE], [DIR], [MODEL, "--n-gamma", "0"], [MODEL, "--n-nu", "-1"],
        [MODEL, "--n-gamma", "100000", "--n-nu", "100000"], [MODEL, "--gamma-range", "8:3"],
        [MODEL, "--nu-range", "x:y"], [MODEL, "--targets", "oracle"], [MODEL, "--quick", "--n-nu", "3"],
        [MODEL, "--seed", "x"],
        # issue 18: a negative seed (numpy's ValueError was exit 4); endless devices
        [MODEL, "--seed=-1"], [MODEL, "--seed", str(2**64)], [URANDOM], [ZEROS],
    ],
    "import-deepxde": [
        [], [FILE], [FILE, "--out", f"{DIR}/m"], [FILE, "--activation", "relu", "--out", f"{DIR}/m"],
        [MISSING, "--activation", "relu", "--out", f"{DIR}/m"], [DIR, "--activation", "relu", "--out", f"{DIR}/m"],
        [FILE, "--activation", "gelu", "--out", f"{DIR}/m"], [FILE, "--layout", "other", "--activation", "relu", "--out", f"{DIR}/m"],
        [FILE, "--activation", "relu", "--out", FILE], [FILE, "--activation", "relu", "--out", f"{FILE}/sub"],
        [FILE, "--activation", "relu"],
        # issue 18: a state file that is an endless device
        [URANDOM, "--activation", "relu", "--out", f"{DIR}/m"], [f"{ZEROS}/weights.safetensors", "--activation", "relu", "--out", f"{DIR}/m"],
    ],
    "simulate": [
        [], ["--ic", "bogus"], ["--ic", "const:x"], ["--ic", "const:0.1", "--dt", "0"], ["--ic", "const:0.1", "--dt", "-1"],
        ["--ic", "const:0.1", "--T", "nan"], ["--ic", "const:0.1", "--T", "-1"], ["--ic", "const:0.1", "--controller", "pid"],
        ["--ic", "const:0.1", "--scheme", "exact"], ["--ic", "const:0.1", "--converge-fraction", "2"],
        ["--ic", "const:0.1", "--controller", "gs-operator"], ["--ic", "const:0.1", "--beta", HOSTILE],
        ["--ic", f"file:{MISSING}.npy"], ["--ic", "const:0.1", "--plot", f"{MISSING}/u.png"],
        # issue 18: a negative seed of the random shape (exit 4); a model that is an endless device
        ["--ic", "random:-1:0.1"], ["--ic", "random:-7:1"], ["--ic", "const:0.1", "--beta", "1e200*x*1e200"],
        ["--ic", "const:0.1", "--controller", "gs-operator", "--model", URANDOM],
        ["--ic", "const:0.1", "--controller", "gs-operator", "--model", ZEROS],
    ],
    "roa": [
        ["--shapes", "bogus"], ["--controllers", "pid"], ["--gamma", "a,b"], ["--scheme", "exact"],
        ["--controllers", "gs-operator"], ["--horizon", "-1"], ["--fraction", "2"], ["--amp-min", "1", "--amp-max", "0.1"],
        ["--beta", HOSTILE], ["--rtol", "-1"], ["--workers", "0"], ["--bogus"], ["--scheduler", "not an address"],
        ["--beta", "1/(x-1/3)", "--results", RESULTS], ["--beta", "tan(2*x)", "--results", RESULTS],
        # issue 18: each of these was a FAILED row (exit 1) written to the results file, a
        # ZeroDivisionError, or silently another setting; all are refused before any run, and
        # the results file is never written (checked by test_bad_arguments)
        ["--dt", "0", "--results", RESULTS], ["--scheme", "paper", "--dt", "0", "--results", RESULTS],
        ["--table-points", "0", "--results", RESULTS],
        ["--controllers", "gs-table", "--table-points", "0", "--results", RESULTS],
        ["--horizon", "1e308", "--results", RESULTS], ["--amp-min", "1e-320", "--results", RESULTS],
        ["--n", "0", "--results", RESULTS],
        # new: the grid, the time step, the bracket, the bisection, the theory list, devices, memory
        ["--n", "3", "--results", RESULTS], ["--n", "1000000000", "--results", RESULTS],
        ["--scheme", "paper", "--dt", "0.5", "--results", RESULTS], ["--dt", "0.003", "--results", RESULTS],
        ["--dt", "nan", "--results", RESULTS], ["--horizon", "2e6", "--n", "10", "--results", RESULTS],
        ["--amp-max", "1e300", "--results", RESULTS], ["--amp-min", "0", "--results", RESULTS],
        ["--rtol", "1e-300", "--results", RESULTS], ["--scan", "100000000", "--results", RESULTS],
        ["--B-nu-list", "0,-1", "--results", RESULTS], ["--B-nu-list", "nan", "--results", RESULTS],
        ["--shapes", "random:-1", "--results", RESULTS], ["--blowup-l2", "0", "--results", RESULTS],
        ["--scan-width", "0.6", "--scan", "3", "--results", RESULTS],
        ["--controllers", "gs-table", "--table-points", "1000000000", "--results", RESULTS],
        ["--controllers", "gs-operator", "--model", URANDOM, "--results", RESULTS],
        ["--controllers", "gs-operator", "--model", ZEROS, "--results", RESULTS],
        ["--controllers", "gs-operator", "--model", f"{ZEROS}/model.json", "--results", RESULTS],
        ["--results", DIR], ["--beta", "1e-200*1e-200*x", "--results", RESULTS],
    ],
    "certify": [
        [], [MISSING], [FILE], [MODEL, "--c", "0"], [MODEL, "--c", "x"], [MODEL, "--ratio", "0.5"],
        [MODEL, "--max-seconds", "-1"], [MODEL, "--start", "a:b"], [MODEL, "--approach", "neither"],
        [MODEL, "--variant", "sloppy"], [MODEL, "--beta", HOSTILE], [MODEL, "--B-nu", "0"],
        [MODEL, "--check", f"{MISSING}.json"], [MODEL, "--out", f"{MISSING}/cert"],
        [MODEL, "--scheduler", "not an address"], [MODEL, "--scheduler", ""],
        # issue 18: a checkpoint that is (or holds) an endless device is refused, never read
        [URANDOM], [ZEROS],
        # issue 18, certify: caps and --out checked before any work; unreadable certificates
        [MODEL, "--c", "0.5:10:10000000"], [MODEL, "--c", "1:2:1001"], [MODEL, "--start", "4096:4096", "--max-seconds", "1"],
        [MODEL, "--start", "300:300"], [MODEL, "--start", "0:0"], [MODEL, "--start", "-5:8"], [MODEL, "--out", DIR],
        [MODEL, "--out", f"{DIR}/"], [MODEL, "--out", f"{FILE}/cert"], [MODEL, "--max-seconds", "1e9"],
        [MODEL, "--ratio", "inf"], ["--check", DIR], ["--check", FILE], ["--check", URANDOM],
        # issue 39: Lemma S's c range, and one plant only
        [MODEL, "--variant", "sharp", "--c", "300"],
        [MODEL, "--variant", "sharp", "--plant", "chebyshev", "--gamma", "3:4"],
    ],
    "fit": [
        [], [FILE], [f"{DIR}/f", "--B-nu", "0"], [f"{DIR}/f", "--B-nu", "nan"],
        [f"{DIR}/f", "--beta", HOSTILE], [f"{DIR}/f", "--beta", "tan(2*x)"], [f"{DIR}/f", "--beta", "1/(x-1/3)"],
        [f"{DIR}/f", "--p", "0"], [f"{DIR}/f", "--widths", "0", "4"], [f"{DIR}/f", "--seed", "-1"],
        [f"{DIR}/f", "--activation", "relu"], [f"{DIR}/f", "--n-x", "1"], [f"{DIR}/f", "--bogus"],
        [f"{DIR}/f", "--trunk-widths", "4", "0"], [f"{DIR}/f", "--branch-scale", "0"],
        [f"{DIR}/f", "--branch-scale", "nan"], [f"{DIR}/f", "--branch-scale", "-2"],
    ],
    "report": [
        ["nope"], ["--out", FILE], ["--out", f"{FILE}/sub"], ["kernels", "nope"], ["--bogus"], ["--quick", "x"],
        ["--out", f"{FILE}/a/b"], ["constants", "--json", "--bogus"], ["--quick", "--out", FILE], ["nope", "--quick"],
    ],
    "bench": [
        [], ["nope"], ["kernels", "extra"], ["--quick"], ["kernels", "--bogus"], ["all", "--quick", "x"],
        ["nope", "--json"], ["kernels", "--quick", "--quick", "nope"], ["--json"], ["NOPE"],
    ],
}

TOP_LEVEL = [[], ["--bogus"], ["nope"], ["--debug"], ["--debug", "nope"], ["bounds", "--nx"], ["kernel", "--n"],
             ["--help-me"], ["constants", "--approach"], ["Bounds"]]


@pytest.fixture(scope="module")
def places(tmp_path_factory):
    root = tmp_path_factory.mktemp("fuzz")
    torch.manual_seed(0)
    model = OperatorModel(ModelConfig(branch=(101, 8, 4), trunk=(1, 6, 4), activation="tanh"),
                          metadata={"plant_family": "chebyshev"})
    io.save_model(model, root / "model")
    (root / "plain.txt").write_text("not a checkpoint\n")
    (root / "dir").mkdir()
    os.symlink("/dev/urandom", root / "urandom")
    zeros = root / "zeros"
    zeros.mkdir()
    (zeros / io.SIDECAR).write_text((root / "model" / io.SIDECAR).read_text())
    os.symlink("/dev/zero", zeros / io.WEIGHTS)
    return {MODEL: str(root / "model"), FILE: str(root / "plain.txt"), DIR: str(root / "dir"),
            MISSING: str(root / "missing"), URANDOM: str(root / "urandom"), ZEROS: str(zeros)}


def _fill(argv, places):
    out = []
    for a in argv:
        for k, v in places.items():
            a = a.replace(k, v)
        out.append(a)
    return out


def _check(argv, capsys):
    code = main(argv)
    cap = capsys.readouterr()
    lines = [ln for ln in cap.err.splitlines() if ln.strip()]
    assert code >= 3, (argv, code, cap.err)
    assert len(lines) == 1, (argv, cap.err)
    assert "Traceback" not in cap.err and cap.out == "", (argv, cap.err, cap.out)
    return code, lines[0]


def test_every_sub_command_has_ten_bad_argument_sets():
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert set(sub.choices) == set(CASES)
    assert all(len(v) >= 10 for v in CASES.values()), {k: len(v) for k, v in CASES.items()}


# Known gaps in sub-commands owned by another job (commands/roa.py: the simulator's): they run the
# sweep and report a per-point failure (exit 1) instead of refusing up front.  Not strict, so
# the fix there turns them into passes.
KNOWN: dict = {}  # (command, index) → reason, for a bad argument set not yet refused up front


def _params():
    for c, v in CASES.items():
        for i in range(len(v)):
            marks = [pytest.mark.xfail(reason=KNOWN[(c, i)], strict=False)] if (c, i) in KNOWN else []
            yield pytest.param(c, i, marks=marks, id=f"{c}-{i}")


@pytest.mark.timeout(60)  # an endless device must be refused, not read: fail, do not hang
@pytest.mark.parametrize("command, index", list(_params()))
def test_bad_arguments(command, index, places, capsys):
    argv = [command, *_fill(CASES[command][index], places)]
    code, line = _check(argv, capsys)
    assert code == 3, (argv, line)  # bad input, not an internal error
    assert "error" in line
    import pathlib

    assert not (pathlib.Path(places[DIR]) / "PWNED").exists()
    assert not pathlib.Path(_fill([RESULTS], places)[0]).exists()  # nothing written before refusing


@pytest.mark.parametrize("argv", TOP_LEVEL)
def test_bad_top_level(argv, capsys):
    code, line = _check(argv, capsys)
    assert code == 3 and "--help" in line


def test_internal_error_is_exit_4_one_line(monkeypatch, capsys):
    import workbench.commands.bounds as cmd

    def boom(args):
        raise ZeroDivisionError("synthetic")

    parser = build_parser()
    monkeypatch.setattr("workbench.cli.build_parser", lambda: _with(parser, "bounds", boom))
    code, line = _check(["bounds"], capsys)
    assert code == 4 and "internal error" in line and "please report" in line
    del cmd


def _with(parser, name, func):
    sub = next(a for a in parser._actions if a.dest == "command")
    sub.choices[name].set_defaults(func=func)
    return parser
