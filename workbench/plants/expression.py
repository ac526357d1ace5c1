"""β given as a formula in ``x`` and ``nu``; derivatives by sympy.

The formula is user text (``--beta``, ``train --family expr:…``, the plant spec inside a
checkpoint's ``model.json``), so it is never evaluated: :func:`parse_beta` parses it with
Python's :mod:`ast` (mode ``"eval"``, which only builds a tree) and walks that tree, accepting
numeric literals, the names ``x``, ``nu``, ``pi``, ``E``, the smooth elementary functions of
:data:`FUNCTIONS`, the operators ``+ - * / **`` (``^`` is read as ``**``) and unary ``±``; the
sympy expression is built node by node from sympy's own classes.  ``sympify``,
``parse_expr`` and ``eval`` never see the text.  The input is bounded (:data:`MAX_LENGTH`
characters, :data:`MAX_DEPTH` levels, :data:`MAX_NODES` nodes, numeric exponents of at most
:data:`MAX_EXPONENT` in size, integers of at most :data:`MAX_INT_BITS` bits, every constant
subexpression within double range — tracked in floating point alongside the tree, so sympy never
has to evaluate ``exp(exp(exp(100)))`` — and second derivatives of about
:data:`MAX_DERIVATIVE_SIZE` nodes) so no formula can make the parser or sympy hang.  Non-smooth functions (``sign``, ``Abs``, ``Piecewise``, ``floor``,
``Heaviside``, …) are refused: the analysis needs β ∈ C² (β_x, β_ν, β_xν by differentiation).
"""

from __future__ import annotations

import ast
import cmath
import keyword
import math
import re

import numpy as np
import sympy as sp

from ..errors import InputError
from .base import NU, X, Parameter, Plant, PlantFamily, lambdify

MAX_LENGTH = 2000
MAX_DEPTH = 100
MAX_NODES = 500
MAX_DERIVATIVE_SIZE = 10_000  # estimated nodes of beta_xnu (the second derivative)
MAX_EXPONENT = 100
MAX_INT_BITS = 2000

# name -> (sympy function, number of arguments)
FUNCTIONS: dict[str, tuple[type, int]] = {
    "exp": (sp.exp, 1), "log": (sp.log, 1), "ln": (sp.log, 1), "sqrt": (sp.sqrt, 1),
    "sin": (sp.sin, 1), "cos": (sp.cos, 1), "tan": (sp.tan, 1),
    "sinh": (sp.sinh, 1), "cosh": (sp.cosh, 1), "tanh": (sp.tanh, 1),
    "asin": (sp.asin, 1), "acos": (sp.acos, 1), "atan": (sp.atan, 1),
    "arcsin": (sp.asin, 1), "arccos": (sp.acos, 1), "arctan": (sp.atan, 1),
    "asinh": (sp.asinh, 1), "acosh": (sp.acosh, 1), "atanh": (sp.atanh, 1),
    "erf": (sp.erf, 1),
}
CONSTANTS: dict[str, sp.Expr] = {"x": X, "nu": NU, "pi": sp.pi, "E": sp.E}

# Functions refused with a "not smooth" message rather than "unknown".
NON_SMOOTH = frozenset({
    "sign", "sgn", "Abs", "abs", "fabs", "Piecewise", "piecewise", "floor", "ceiling", "ceil", "Heaviside",
    "heaviside", "DiracDelta", "Max", "Min", "max", "min", "Mod", "mod", "frac", "round", "trunc", "re",
    "im", "arg", "conjugate", "sawtooth", "KroneckerDelta", "Ne", "Eq", "ITE", "clip", "where",
})
# sympy classes that mean the built expression is not smooth (e.g. sqrt(x**2) -> Abs(x)).
_NON_SMOOTH_CLASSES = (sp.Abs, sp.sign, sp.Piecewise, sp.Heaviside, sp.DiracDelta, sp.floor, sp.ceiling,
                       sp.Max, sp.Min, sp.re, sp.im, sp.arg, sp.frac, sp.Mod)

_BINOPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}


def _clip(e, limit: int) -> str:
    text = str(e)
    return text if len(text) <= limit else text[:limit] + "…"


def _short(text: str, limit: int = 60) -> str:
    return repr(text if len(text) <= limit else text[:limit] + "…")


# float / complex counterparts of FUNCTIONS, for the magnitude of constant subexpressions
_APPROX = {
    "exp": cmath.exp, "log": cmath.log, "ln": cmath.log, "sqrt": cmath.sqrt, "sin": cmath.sin, "cos": cmath.cos,
    "tan": cmath.tan, "sinh": cmath.sinh, "cosh": cmath.cosh, "tanh": cmath.tanh, "asin": cmath.asin,
    "acos": cmath.acos, "atan": cmath.atan, "arcsin": cmath.asin, "arccos": cmath.acos, "arctan": cmath.atan,
    "asinh": cmath.asinh, "acosh": cmath.acosh, "atanh": cmath.atanh,
    "erf": lambda z: complex(math.erf(z.real)) if z.imag == 0 else complex("nan"),
}
_GROWTH = {"exp", "sinh", "cosh"}  # |f(z)| ~ e^|Re z|: the argument itself must stay moderate
MAX_MAGNITUDE = 1e300  # every constant subexpression must stay within double range (and above 1e-300 or be 0)
_MAX_LOG = 690.0       # e^690 ~ 1e300


class _Builder:
    """Walks an ``ast`` tree of mode "eval" and builds the sympy expression (or refuses).

    Alongside each sympy node it carries a complex approximation of the node's value when the
    node is constant (no x, nu), so huge or tiny constants (``exp(exp(exp(100)))``,
    ``9**9**9``) are refused before sympy sees them: sympy would otherwise try to evaluate
    them numerically (``evalf``) in its assumption queries, which never ends.
    """

    def __init__(self, text: str, parameters=(), values=None):
        self.text = text
        values = dict(values or {})
        # a declared parameter: a free symbol, or with a value a number node like a literal (so
        # the constant checks below see it: exp(exp(exp(a))) at a = 100 is refused, not built)
        self.parameters = {n: (sp.Symbol(n, real=True), None) if n not in values else
                           (sp.Rational(float(values[n])), complex(float(values[n]))) for n in parameters}
        self.nodes = 0
        self.unknown_names: set[str] = set()
        self.unknown_functions: set[str] = set()

    def fail(self, why: str) -> InputError:
        return InputError(f"cannot parse beta expression {_short(self.text)}: {why}")

    def build(self, node: ast.AST) -> sp.Expr:
        return self._build(node, 0)[0]

    def _build(self, node: ast.AST, depth: int):
        """(sympy expression, complex value or None when the node depends on x or nu)."""
        self.nodes += 1
        if depth > MAX_DEPTH:
            raise self.fail(f"nested deeper than {MAX_DEPTH} levels")
        if self.nodes > MAX_NODES:
            raise self.fail(f"more than {MAX_NODES} terms")
        if isinstance(node, ast.Constant):
            return self.number(node.value)
        if isinstance(node, ast.Name):
            if node.id in CONSTANTS:
                return CONSTANTS[node.id], {"pi": complex(math.pi), "E": complex(math.e)}.get(node.id)
            if node.id in FUNCTIONS or node.id in NON_SMOOTH:
                raise self.fail(f"{node.id} is a function; write {node.id}(...)")
            if node.id in self.parameters:  # a declared parameter (see __init__)
                return self.parameters[node.id]
            self.unknown_names.add(node.id)
            return sp.Dummy("unknown"), None  # reported after the walk, with every unknown name
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, (ast.USub, ast.UAdd)):
                e, v = self._build(node.operand, depth + 1)
                if isinstance(node.op, ast.UAdd):
                    return e, v
                return -e, (None if v is None else -v)
            raise self.fail(f"operator {type(node.op).__name__} is not allowed (only + - * / ** and unary -)")
        if isinstance(node, ast.BinOp):
            op = _BINOPS.get(type(node.op))
            if op is None:
                raise self.fail(f"operator {type(node.op).__name__} is not allowed (only + - * / ** and unary -)")
            a, va = self._build(node.left, depth + 1)
            b, vb = self._build(node.right, depth + 1)
            if op == "**":
                return self.power(a, va, b, vb)
            if op == "/" and (b == 0 or vb == 0):
                raise InputError(f"beta expression {_short(self.text)} divides by zero")
            v = None
            if va is not None and vb is not None:
                v = {"+": lambda: va + vb, "-": lambda: va - vb, "*": lambda: va * vb, "/": lambda: va / vb}[op]()
            e = {"+": lambda: a + b, "-": lambda: a - b, "*": lambda: a * b, "/": lambda: a / b}[op]()
            return self.checked(e, v)
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name):
                raise self.fail("only calls of the named functions "
                                f"{', '.join(sorted(FUNCTIONS))} are allowed")
            name = node.func.id
            if name in NON_SMOOTH:
                raise InputError(
                    f"beta expression {_short(self.text)} uses {name}, which is not smooth: beta must be "
                    "twice continuously differentiable (beta_x, beta_nu, beta_xnu are taken by sympy); "
                    f"use the smooth functions {', '.join(sorted(FUNCTIONS))}")
            if name not in FUNCTIONS:
                self.unknown_functions.add(name)
                return sp.Dummy("unknown"), None  # reported after the walk, with every unknown function
            fn, arity = FUNCTIONS[name]
            if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
                raise self.fail(f"{name}(...) takes plain arguments only")
            if len(node.args) != arity:
                raise self.fail(f"{name} takes {arity} argument{'s' if arity != 1 else ''}, got {len(node.args)}")
            built = [self._build(a, depth + 1) for a in node.args]
            (arg, va), = built
            v = None
            if va is not None:
                if name in _GROWTH and abs(va.real) > _MAX_LOG:
                    raise self.fail(f"{name}({_clip(arg, 30)}) leaves double range")
                try:
                    v = complex(_APPROX[name](va))
                except (ValueError, OverflowError, ZeroDivisionError):
                    v = complex("nan")
            return self.checked(fn(arg), v)
        raise self.fail(f"{type(node).__name__} is not allowed (only numbers, x, nu, pi, E, + - * / **, "
                        f"unary - and the functions {', '.join(sorted(FUNCTIONS))})")

    def number(self, value):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(f"{_short(repr(value), 40)} is not a real number literal")
        if isinstance(value, int):
            if value.bit_length() > MAX_INT_BITS:
                raise self.fail(f"integer literal larger than 2**{MAX_INT_BITS}")
            return self.checked(sp.Integer(value), complex(float(value)) if value.bit_length() < 1000 else complex("inf"))
        if not math.isfinite(value):
            raise self.fail(f"number literal {value!r} is not finite (overflows a double)")
        return self.checked(sp.Float(repr(value)), complex(value))

    def power(self, base, vb, exponent, ve):
        if ve is not None:
            if not cmath.isfinite(ve) or ve.imag != 0:
                raise self.fail(f"exponent {_clip(exponent, 30)} is not a finite real number")
            if abs(ve.real) > MAX_EXPONENT:
                raise self.fail(f"exponent {_clip(exponent, 30)} exceeds {MAX_EXPONENT} in size")
        v = None
        if vb is not None and ve is not None:
            if vb == 0:
                if ve.real < 0:
                    raise InputError(f"beta expression {_short(self.text)} divides by zero")
                v = complex(0.0) if ve.real > 0 else complex(1.0)
            else:
                if abs(ve.real * math.log(abs(vb))) > _MAX_LOG:
                    raise self.fail(f"number {_clip(base, 30)}**{_clip(exponent, 30)} leaves double range")
                try:
                    v = complex(vb ** ve)
                except (OverflowError, ZeroDivisionError, ValueError):
                    v = complex("nan")
        return self.checked(sp.Pow(base, exponent), v)

    def checked(self, value: sp.Expr, approx):
        """Refuse constants outside double range (|v| > 1e300, or 0 < |v| < 1e-300) or not finite."""
        if isinstance(value, sp.Rational) and max(abs(value.p).bit_length(), value.q.bit_length()) > MAX_INT_BITS:
            raise self.fail(f"a number in it exceeds 2**{MAX_INT_BITS}")
        if approx is not None:
            if not cmath.isfinite(approx):
                if value.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
                    return value, approx  # reported as "not finite" after the walk
                raise self.fail(f"the constant {_clip(value, 40)} is not finite in double precision")
            m = abs(approx)
            if abs(approx.imag) > 1e-12 * m:
                raise InputError(f"beta expression {_short(self.text)} is not real: the constant "
                                 f"{_clip(value, 40)} is about {approx:.6g}")
            if m > MAX_MAGNITUDE or (0 < m < 1 / MAX_MAGNITUDE):
                raise self.fail(f"the constant {_clip(value, 40)} leaves double range (about {m:.3g})")
        return value, approx


def _tree_size(e: sp.Expr) -> int:
    return sum(1 for _ in sp.preorder_traversal(e))


MAX_PARAMETERS = 4
_PARAMETER_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,31}")


def check_parameter_names(names) -> tuple[str, ...]:
    """Names of a formula's free parameters (``--beta-param NAME=VALUE``), validated: identifiers
    of at most 32 characters, none of x, nu, pi, E, a function's name or a Python keyword."""
    names = tuple(names)
    if len(names) > MAX_PARAMETERS:
        raise InputError(f"a beta expression takes at most {MAX_PARAMETERS} parameters, got {len(names)}")
    for n in names:
        if not (isinstance(n, str) and _PARAMETER_NAME.fullmatch(n)) or keyword.iskeyword(n):
            raise InputError(f"beta parameter name {n!r}: expected a letter then letters, digits or _ "
                             "(at most 32 characters)")
        if n in CONSTANTS or n in FUNCTIONS or n in NON_SMOOTH:
            raise InputError(f"beta parameter name {n!r} is taken (x, nu, pi, E and the function names are)")
    if len(set(names)) != len(names):
        raise InputError(f"beta parameter names repeat: {sorted(names)}")
    return names


def parse_beta(text: str, parameters=(), values=None) -> sp.Expr:
    """The sympy expression of a β formula in the symbols x and nu (InputError if it is not one).

    Never evaluates the text (see the module docstring for the accepted grammar).  ``parameters``:
    names (:func:`check_parameter_names`) that the formula uses as free real symbols (each must
    occur in it: an unused one is refused);
    ``values`` {name: float}: those that are numbers instead (exact binary rationals), checked
    like literals.
    """
    parameters = check_parameter_names(parameters)
    if not isinstance(text, str) or not text.strip():
        raise InputError("beta expression must be a non-empty string in the symbols x and nu")
    if len(text) > MAX_LENGTH:
        raise InputError(f"beta expression is {len(text)} characters long; at most {MAX_LENGTH} are accepted")
    if any(ord(ch) < 32 and ch not in "\t\n\r" for ch in text):
        raise InputError(f"cannot parse beta expression {_short(text)}: control characters are not allowed")
    source = text.strip().replace("^", "**")
    try:
        tree = ast.parse(source, mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError) as exc:
        msg = getattr(exc, "msg", None) or str(exc) or type(exc).__name__
        raise InputError(f"cannot parse beta expression {_short(text)}: {msg}") from None
    builder = _Builder(text, parameters, values)
    try:
        expr = builder.build(tree.body)
    except RecursionError:
        raise builder.fail("nested too deeply") from None
    if builder.unknown_names:
        raise InputError(
            f"beta expression {_short(text)} uses unknown symbols {sorted(builder.unknown_names)}; "
            "only x and nu (and the constants pi, E) are allowed"
            + (f", and the parameters {', '.join(parameters)}" if parameters else
               " (a free parameter is declared with --beta-param NAME=VALUE)"))
    unused = sorted(set(parameters) - {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)})
    if unused:  # a parameter the formula never reads is a typo or a stale flag, not a plant
        raise InputError(f"--beta-param {', '.join(unused)}: not used by the beta expression {_short(text)} "
                         "(declare only the formula's own free parameters)")
    if builder.unknown_functions:
        raise InputError(
            f"beta expression {_short(text)} uses unknown functions {sorted(builder.unknown_functions)}; "
            f"allowed: {', '.join(sorted(FUNCTIONS))}")
    if expr.has(sp.zoo, sp.oo, -sp.oo, sp.nan):
        raise InputError(f"beta expression {_short(text)} is not finite (it simplifies to {expr}; "
                         "division by zero or log(0)?)")
    if expr.has(sp.I):
        raise InputError(f"beta expression {_short(text)} is not real (it simplifies to {expr})")
    bad = sorted({type(a).__name__ for a in expr.atoms(*_NON_SMOOTH_CLASSES)})
    if bad:
        raise InputError(f"beta expression {_short(text)} is not smooth: sympy reads it as {expr}, "
                         f"which uses {', '.join(bad)}; beta must be twice continuously differentiable")
    _check_numbers(text, expr, MAX_MAGNITUDE, "beta")
    return expr


def _check_numbers(text: str, expr: sp.Expr, limit: float, what: str) -> None:
    """Refuse a number of the built expression outside [1/limit, limit] in size (or not 0).

    sympy merges the numeric factors of a product however the formula spreads them
    (``1e-200*x*1e-200`` is ``1.0e-400*x``), so the per-node check of constant subexpressions
    cannot see such a number; numpy would evaluate it as 0 (or inf), silently.  Every number
    atom of the final expression is checked here, in sympy's exact arithmetic.
    """
    for a in expr.atoms(sp.Number):
        if a == 0 or not a.is_finite:
            continue
        m = abs(a)
        if m > limit or m < sp.Float(1) / limit:
            raise InputError(f"beta expression {_short(text)}: its {what} holds the number {sp.Float(a, 4)}, outside "
                             f"double range (numbers between {1 / limit:g} and {limit:g} in size are accepted); "
                             "it would evaluate as 0 or inf")


def expression(text: str, parameters=None) -> Plant:
    """β given as a formula in ``x`` and ``nu``, e.g. ``"(1+0.5*nu)*exp((-1+nu)*x)"``.

    The text goes through :func:`parse_beta` (never evaluated); the derivatives come from
    sympy (symbolic differentiation), lambdified to numpy.  Any other symbol, or a function
    off the list :data:`FUNCTIONS`, is an error.  ``parameters`` {name: value}: free parameters
    of the formula (e.g. ``"a*cos((3+nu)*x)"`` with {"a": 5}), each replaced by its float value
    exactly (a binary rational); they are the plant's params after ``beta`` (a family range may
    run over one of them: :mod:`workbench.operator.family`).
    """
    parameters = dict(parameters or {})
    values = {}
    for n, v in parameters.items():
        try:
            values[n] = float(v)
        except (TypeError, ValueError):
            raise InputError(f"beta parameter {n}: expected a number, got {v!r}") from None
        if not math.isfinite(values[n]):
            raise InputError(f"beta parameter {n}: expected a finite number, got {v!r}")
    expr = parse_beta(text, tuple(values), values)
    beta_x, beta_nu = sp.diff(expr, X), sp.diff(expr, NU)
    # The mixed derivative grows like (size of a first derivative)^2 / size (a product of m
    # factors: m^3); estimate it before sympy spends minutes on it.
    size = _tree_size(expr)
    first = max(_tree_size(beta_x), _tree_size(beta_nu))
    if first * first / size > MAX_DERIVATIVE_SIZE:
        raise InputError(f"beta expression {_short(text)} is too large to differentiate (its second derivative "
                         f"would have about {first * first // size} terms; at most {MAX_DERIVATIVE_SIZE}): "
                         "simplify or factor it")
    derivs = {"beta": expr, "beta_x": beta_x, "beta_nu": beta_nu, "beta_xnu": sp.diff(beta_x, NU)}
    for name, e in derivs.items():
        if e.has(sp.zoo, sp.oo, -sp.oo, sp.nan) or e.atoms(*_NON_SMOOTH_CLASSES, sp.Subs, sp.Derivative):
            raise InputError(f"beta expression {_short(text)}: {name} = {e} is not a finite smooth expression")
        # derivatives multiply coefficients (x**100 -> 100*x**99): the whole double range is allowed
        _check_numbers(text, e, float(np.finfo(float).max), name)
    fns = {name: lambdify(e) for name, e in derivs.items()}
    return Plant(
        name="expression",
        params=(("beta", text), *sorted(values.items())),
        _beta=fns["beta"],
        _beta_x=fns["beta_x"],
        _beta_nu=fns["beta_nu"],
        _beta_xnu=fns["beta_xnu"],
        sympy_beta=expr,
    )


def _parse_spec(rest: str) -> dict:
    """``EXPRESSION[;NAME=VALUE...]`` (a valid formula never holds ``;``: Python's grammar has no
    ``;`` inside an expression) → {"beta": EXPRESSION} plus {"parameters": {NAME: VALUE}}."""
    text, *pairs = rest.split(";")
    out: dict = {"beta": text}
    if pairs:
        params = {}
        for pair in pairs:
            name, eq, value = pair.partition("=")
            if not eq:
                raise InputError(f"plant spec expr:{_short(rest)}: expected NAME=VALUE after ';', got {pair!r}")
            try:
                params[name.strip()] = float(value)
            except ValueError:
                raise InputError(f"plant spec expr:{_short(rest)}: {name.strip()} = {value!r} is not a number") from None
        out["parameters"] = params
    return out


FAMILY = PlantFamily(
    name="expression",
    summary="any formula in x and nu (derivatives by sympy)",
    parameters=(Parameter("beta", None, 'β as a formula in x and nu, e.g. "(1+0.5*nu)*exp((-1+nu)*x)"', kind="text"),
                Parameter("parameters", {}, "the formula's free parameters {NAME: VALUE} (--beta-param NAME=VALUE)",
                          kind="map")),
    make=lambda beta, parameters=None: expression(beta, parameters),
    parse_spec=lambda rest: _parse_spec(rest),
    format_spec=lambda params: str(params["beta"]) + "".join(f";{k}={float(v)!r}" for k, v in params.items()
                                                                if k != "beta"),
    spec_usage="expr:EXPRESSION[;NAME=VALUE...]",
)
