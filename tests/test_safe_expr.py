"""The β-formula parser never runs user text: hostile strings are refused (exit 3, nothing runs).

Every hostile string is tried through :func:`workbench.plants.parse_beta` and through the
CLI in-process (``kernel --beta`` and ``bounds --beta``); the ones that would create a marker
file if evaluated name a file under ``tmp_path``, which must not exist afterwards.
"""

from __future__ import annotations

import json

import pytest
import sympy as sp

from workbench import plants
from workbench.cli import main
from workbench.plants.base import NU, X
from workbench.plants.expression import MAX_DEPTH, MAX_LENGTH, parse_beta


def _hostile(marker: str) -> list[str]:
    m = marker
    return [
        f"__import__('os').system('touch {m}')+x",
        f"__import__('os').system('touch {m}')",
        f"x + __import__('subprocess').call(['touch', '{m}'])",
        f"exec(\"open('{m}','w')\")",
        f"eval(\"open('{m}','w')\")",
        f"open('{m}', 'w')",
        f"x.__class__.__bases__[0].__subclasses__()",
        "x.__class__",
        "().__class__.__base__",
        "(lambda: 1)()",
        "lambda x: x",
        "[x for x in (1, 2)]",
        "{x: 1 for x in (1,)}",
        "(y for y in (1,))",
        "globals()",
        "getattr(x, 'func')",
        "Symbol('y')",
        "sympify('x')",
        "Function('f')(x)",
        "x if nu else 1",
        "(z := 1)",
        "x[0]",
        "f'{x}'",
        "'abc'",
        "b'x'",
        "9**9**9",
        "10**10**10",
        "x**(10**50)",
        "2**100000",
        "(" * 150 + "x" + ")" * 150 + "+ (" * 120 + "x" + ")" * 120,
        "-" * (MAX_DEPTH + 5) + "x",
        "sin(" * (MAX_DEPTH + 5) + "x" + ")" * (MAX_DEPTH + 5),
        "x" + "+x" * MAX_LENGTH,
        "1e400*x",
        "1j*x",
        "True*x",
        "None",
        "x, nu",
        "*x",
        "x; import os",
        "import os",
        "x\x00",
        "x % 2", "x // 2", "x @ nu", "x << 1", "~x", "x < 1", "x and nu", "not x",
        "exp(x, nu)", "sin(*[x])", "sin(x=1)",
        "x**exp(exp(exp(100)))", "exp(-exp(exp(100)))*x", "sqrt(exp(exp(exp(9))))", "E**E**E**E",
        "exp(600)*exp(600)*x", "1e200*1e200*x", "1e-320*x", "(-1)**(1/3)*x", "x**1000",
    ]


NON_SMOOTH = ["sign(x-0.5)*nu", "Abs(x-0.5)", "abs(x)", "Piecewise((x, x < 0.5), (1, True))", "floor(3*x)",
              "ceiling(x)", "Heaviside(x-0.5)", "DiracDelta(x)", "Max(x, nu)", "Min(x, 0.5)", "sqrt(x**2)"]
NOT_FINITE = ["1/(x-x)", "1/0", "log(0)*x", "0**-1", "sqrt(-1)*x", "atanh(1)*x", "tan(pi/2)*x", "log(-1)*x"]


def test_at_least_twenty_hostile_strings(tmp_path):
    assert len(_hostile(str(tmp_path / "m"))) >= 20


# a hang guard (pytest-timeout), not a speed assertion: a refusal that evaluated the text could hang
@pytest.mark.timeout(60)
@pytest.mark.parametrize("index", range(len(_hostile("M"))))
def test_hostile_refused_by_parser(index, tmp_path):
    marker = tmp_path / "PWNED"
    text = _hostile(str(marker))[index]
    with pytest.raises(ValueError) as info:
        plants.expression(text)
    assert "\n" not in str(info.value)
    assert not marker.exists()


@pytest.mark.parametrize("index", range(len(_hostile("M"))))
@pytest.mark.parametrize("command", [["kernel", "--n", "20", "--json"], ["bounds", "--nx", "20", "--nnu", "5"]])
def test_hostile_refused_by_cli(index, command, tmp_path, capsys):
    marker = tmp_path / "PWNED"
    text = _hostile(str(marker))[index]
    code = main([command[0], f"--beta={text}", *command[1:]])
    cap = capsys.readouterr()
    assert code == 3, cap.err
    assert cap.out == ""
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in cap.err, cap.err
    assert "beta" in lines[0] and "error" in lines[0]
    assert not marker.exists()


@pytest.mark.parametrize("text", NON_SMOOTH)
def test_non_smooth_refused(text, capsys):
    with pytest.raises(ValueError, match="not smooth"):
        parse_beta(text)
    assert main(["bounds", f"--beta={text}"]) == 3
    err = capsys.readouterr().err
    assert "not smooth" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("text", NOT_FINITE)
def test_not_finite_refused(text, capsys):
    with pytest.raises(ValueError, match="divides by zero|not finite|not real"):
        parse_beta(text)
    assert main(["kernel", f"--beta={text}", "--n", "20"]) == 3
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


@pytest.mark.timeout(60)  # evaluating 9**9**9 would not end: the refusal must come before
def test_huge_power_is_refused_before_it_is_evaluated():
    for text in ("9**9**9", "(10**100)**100", "((2**99)**99)**99", "1e300**100*x"):
        with pytest.raises(ValueError):
            parse_beta(text)


# Numbers sympy merges out of double range, whatever the tree: numpy would make them 0 or inf
# (issue 18: "1e-200*1e-200*x" gave bounds 0, 0, 0, 0)
MERGED_OUT_OF_RANGE = ["1e-200*1e-200*x", "1e-200*x*1e-200", "x*1e-200/1e200", "1e200*x*1e200",
                       "(1e-200*x)**2", "nu*(1e-160*x)*1e-160", "(1e150*x)**3"]


@pytest.mark.parametrize("text", MERGED_OUT_OF_RANGE)
def test_numbers_merged_out_of_double_range_are_refused(text, capsys):
    with pytest.raises(ValueError, match="outside double range"):
        plants.expression(text)
    assert main(["bounds", f"--beta={text}", "--json"]) == 3
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_numbers_inside_double_range_are_kept():
    p = plants.expression("x**100*1e-290 + 1e-300*nu")  # and their derivatives' 100e-290 etc.
    assert p.beta(1.0, 1.0) == pytest.approx(1e-290)


@pytest.mark.timeout(60)  # differentiating the product out would take far longer
def test_derivative_blow_up_refused_before_differentiating():
    text = "*".join(f"(x+nu+{i})" for i in range(1, 41))
    with pytest.raises(ValueError, match="too large to differentiate"):
        plants.expression(text)


# Every formula the README, the tests and the reports use, and what it must equal.
GOOD = {
    "(1+0.5*nu)*exp((-1+nu)*x)": (1 + sp.Rational(1, 2) * NU) * sp.exp((NU - 1) * X),
    "x*nu + 1": X * NU + 1,
    "sin(3*x)*cos(nu) + x**2*nu": sp.sin(3 * X) * sp.cos(NU) + X**2 * NU,
    "2": sp.Integer(2),
    "0*x + 0*nu": sp.Integer(0),
    "x*nu": X * NU,
    "exp(-((x-0.5037)**2)/1e-4)*(1+nu)": sp.exp(-(X - sp.Float("0.5037")) ** 2 / sp.Float("1e-4")) * (1 + NU),
    "sin(2*x+nu)+x*nu": sp.sin(2 * X + NU) + X * NU,
    "1/x": 1 / X,
    "1/(x-0.5)": 1 / (X - sp.Float("0.5")),
    "5*cos((3+nu)*acos(x))": 5 * sp.cos((3 + NU) * sp.acos(X)),
    "x^2*nu": X**2 * NU,
    "2*x^2": 2 * X**2,
    "-x**-2": -X**-2,
    "E**x*pi": sp.pi * sp.exp(X),
    "tanh(x) + sqrt(1+nu**2) - log(2+x) + atan(nu)": sp.tanh(X) + sp.sqrt(1 + NU**2) - sp.log(2 + X) + sp.atan(NU),
    "+x - -nu": X + NU,
    "1/2*x": X / 2,
}


@pytest.mark.parametrize("text", sorted(GOOD))
def test_good_expressions_parse_to_the_same_tree(text):
    got = parse_beta(text)
    assert sp.simplify(got - GOOD[text]) == 0


def test_readme_expression_through_cli(capsys):
    assert main(["kernel", "--beta", "(1+0.5*nu)*exp((-1+nu)*x)", "--nu", "0.3", "--n", "100", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["sup"]["k"] > 0


def test_spec_through_safe_parser(tmp_path):
    marker = tmp_path / "X"
    with pytest.raises(ValueError):
        plants.from_spec(f"expr:__import__('os').system('touch {marker}')+x")
    assert not marker.exists()
    p = plants.from_spec("expr:x*nu + 1")
    assert plants.from_spec(plants.to_spec(p)).beta(0.5, 2.0) == pytest.approx(2.0)


def test_messages_are_one_line_and_short():
    text = "__import__('os')" + "+x" * 500
    with pytest.raises(ValueError) as info:
        parse_beta(text)
    msg = str(info.value)
    assert "\n" not in msg and len(msg) < 600
