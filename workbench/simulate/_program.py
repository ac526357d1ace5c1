"""β's sympy tree lowered to a postfix program for the compiled loop (``BETA_PROGRAM``).

A formula plant's β (``--beta``; :mod:`workbench.plants.expression` builds its sympy tree
node by node from a whitelisted Python AST, never evaluating the text) and the polynomial
family's β are sympy expressions in x and ν.  :func:`lower` walks that tree — only the
node classes listed here, anything else is :class:`Unsupported` — and writes

* a per-step program: (opcode, argument) pairs in postfix order, interpreted by
  ``_compiled.program_eval`` as a stack machine over a row of x at one ν;
* setup programs: every maximal ν-free subtree (``arccos x``, ``x**3``, ``sqrt(2)``) is
  hoisted out of the step program and evaluated once per run by :func:`bind`, into a row
  ``slots[k]`` (it reads x) or a constant (it does not);

so the loop evaluates each β(·, ν) once, and a ν-free β once per run.  No text is evaluated
anywhere: the tree is read node by node, numbers are converted with ``float``.

Lowering, node by node (a, b: the children; the numpy loop's lambdified β computes the same
functions, so both engines agree to rounding):

    Add(a, b, …)        a + b + …                (ν-free terms summed first, as one hoisted term)
    Mul(a, b, …)        (Π numerator) / (Π denominators), a factor b**(-e) with e > 0 a number
                        going to the denominator as b**e (the ν-free factors first, hoisted)
    Pow(b, 1/2)         sqrt(b);   Pow(b, -1/2) = 1 / sqrt(b);   Pow(b, 2) = b·b;
    Pow(b, e)           C pow(b, e)
    f(a)                the function of :data:`FUNCTION_OPS` (exp, log, sqrt, the circular and
                        hyperbolic functions and their inverses, erf): libm, except cos and
                        sin, which use the loop's branch-free polynomial (|error| ≲ 1e-14 for
                        |argument| ≤ 256; libm above)
    x, ν, numbers, π, e leaves

Every function :data:`workbench.plants.expression.FUNCTIONS` accepts has an entry here
(``tests/test_simulate_program.py`` checks it); a node off this list (a plant built by hand
with another sympy function) is :class:`Unsupported`, and the simulator runs that plant on
the numpy loop, or refuses ``engine="numba"`` naming the function.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..errors import InputError
from ..plants.base import NU, X
from . import _compiled as cc

# sympy function class -> opcode (sqrt is Pow(·, 1/2) in sympy: see _power)
FUNCTION_OPS: dict[type, int] = {
    sp.exp: cc.OP_EXP, sp.log: cc.OP_LOG,
    sp.sin: cc.OP_SIN, sp.cos: cc.OP_COS, sp.tan: cc.OP_TAN,
    sp.sinh: cc.OP_SINH, sp.cosh: cc.OP_COSH, sp.tanh: cc.OP_TANH,
    sp.asin: cc.OP_ASIN, sp.acos: cc.OP_ACOS, sp.atan: cc.OP_ATAN,
    sp.asinh: cc.OP_ASINH, sp.acosh: cc.OP_ACOSH, sp.atanh: cc.OP_ATANH,
    sp.erf: cc.OP_ERF,
}
SCALAR, ROW = "scalar", "row"


class Unsupported(InputError):
    """β has a node the compiled interpreter does not implement (the message names it)."""


@dataclass(frozen=True)
class Setup:
    """A ν-free subtree, evaluated once per run: into ``slots[index]`` (kind ``row``, it reads
    x) or ``consts[index]`` (kind ``scalar``)."""

    code: np.ndarray
    kind: str
    index: int


@dataclass(frozen=True)
class BetaProgram:
    """β lowered (module docstring): the per-step ``code`` (int64 (opcode, argument) pairs),
    its constants (hoisted scalars are NaN until :func:`bind`), the setup programs of the
    hoisted subtrees, the number of hoisted rows, and whether β reads ν at all."""

    code: np.ndarray
    consts: np.ndarray
    setup: tuple[Setup, ...]
    n_slots: int
    reads_nu: bool

    @property
    def ops(self) -> frozenset[int]:
        """The opcodes the step and setup programs use."""
        codes = [self.code] + [s.code for s in self.setup]
        return frozenset(int(op) for c in codes for op in c[0::2])


@dataclass(frozen=True)
class BoundProgram:
    """A :class:`BetaProgram` on a grid: the arrays ``_compiled.program_eval`` takes."""

    code: np.ndarray
    consts: np.ndarray
    slots: np.ndarray  # (n_slots, len(x)); one unused row when there is none


class _Lowering:
    def __init__(self):
        self.consts: list[float] = []
        self.setup: list[Setup] = []
        self.n_slots = 0

    def const(self, value: float) -> int:
        self.consts.append(float(value))
        return len(self.consts) - 1

    def program(self, e: sp.Expr, hoist: bool) -> list[tuple[int, int]]:
        out: list[tuple[int, int]] = []
        self.emit(e, out, hoist)
        return out

    def emit(self, e: sp.Expr, out: list, hoist: bool) -> None:
        if hoist and NU not in e.free_symbols and not _is_leaf(e):
            self.hoist(e, out)
        elif e == NU:
            out.append((cc.OP_NU, 0))
        elif e == X:
            out.append((cc.OP_X, 0))
        elif isinstance(e, (sp.Number, sp.NumberSymbol)):
            out.append((cc.OP_CONST, self.const(float(e))))
        elif isinstance(e, sp.Add):
            terms = _grouped(e, hoist)
            self.emit(terms[0], out, hoist)
            for t in terms[1:]:
                self.emit(t, out, hoist)
                out.append((cc.OP_ADD, 0))
        elif isinstance(e, sp.Mul):
            self.product(_grouped(e, hoist), out, hoist)
        elif isinstance(e, sp.Pow):
            self.power(*e.args, out, hoist)
        elif type(e) in FUNCTION_OPS and len(e.args) == 1:
            self.emit(e.args[0], out, hoist)
            out.append((FUNCTION_OPS[type(e)], 0))
        else:
            raise Unsupported(f"the compiled simulator has no operation for {type(e).__name__} "
                              f"(in the term {_clip(e)}); it supports + - * / **, numbers, pi, E and "
                              f"{', '.join(sorted(f.__name__ for f in FUNCTION_OPS))}")

    def hoist(self, e: sp.Expr, out: list) -> None:
        code = _pack(self.program(e, hoist=False))
        if X in e.free_symbols:
            self.setup.append(Setup(code, ROW, self.n_slots))
            out.append((cc.OP_SLOT, self.n_slots))
            self.n_slots += 1
        else:
            k = self.const(np.nan)
            self.setup.append(Setup(code, SCALAR, k))
            out.append((cc.OP_CONST, k))

    def product(self, factors, out: list, hoist: bool) -> None:
        num, den = [], []
        for f in factors:
            if isinstance(f, sp.Pow) and isinstance(f.exp, sp.Number) and f.exp < 0:
                den.append((f.base, -f.exp))
            else:
                num.append(f)
        if num:
            self.emit(num[0], out, hoist)
            for f in num[1:]:
                self.emit(f, out, hoist)
                out.append((cc.OP_MUL, 0))
        else:
            out.append((cc.OP_CONST, self.const(1.0)))
        for j, (base, e) in enumerate(den):
            self.power(base, e, out, hoist)
            if j:
                out.append((cc.OP_MUL, 0))
        if den:
            out.append((cc.OP_DIV, 0))

    def power(self, base: sp.Expr, e: sp.Expr, out: list, hoist: bool) -> None:
        if isinstance(e, sp.Number) and e < 0:  # 1 / base**(-e)
            out.append((cc.OP_CONST, self.const(1.0)))
            self.power(base, -e, out, hoist)
            out.append((cc.OP_DIV, 0))
            return
        self.emit(base, out, hoist)
        if e == sp.Rational(1, 2):
            out.append((cc.OP_SQRT, 0))
        elif e == 2:
            out.append((cc.OP_SQUARE, 0))
        elif e == 1:
            pass
        else:
            self.emit(e, out, hoist)
            out.append((cc.OP_POW, 0))


def _is_leaf(e: sp.Expr) -> bool:
    return e == X or isinstance(e, (sp.Number, sp.NumberSymbol))


def _grouped(e: sp.Expr, hoist: bool) -> list:
    """The arguments of an Add or Mul, the ν-free ones first and (when hoisting) as one term."""
    args = list(e.args)
    if not hoist:
        return args
    free = [a for a in args if NU not in a.free_symbols]
    rest = [a for a in args if NU in a.free_symbols]
    if len(free) > 1:
        free = [e.func(*free)]
    return free + rest


def _pack(pairs) -> np.ndarray:
    return np.array([v for pair in pairs for v in pair], dtype=np.int64)


def _clip(e, limit: int = 60) -> str:
    text = str(e)
    return text if len(text) <= limit else text[:limit] + "…"


@functools.lru_cache(maxsize=64)
def lower(expr: sp.Expr) -> BetaProgram:
    """β (a sympy expression in :data:`X`, :data:`NU`) as a :class:`BetaProgram`
    (:class:`Unsupported` naming the node it cannot lower)."""
    if not isinstance(expr, sp.Expr):
        raise Unsupported(f"beta must be a sympy expression to be compiled, got {type(expr).__name__}")
    extra = sorted(str(s) for s in expr.free_symbols - {X, NU})
    if extra:
        raise Unsupported(f"beta has free symbols {extra} besides x and nu")
    low = _Lowering()
    code = _pack(low.program(expr, hoist=True))
    consts = np.array(low.consts, dtype=float)
    for c in [code] + [s.code for s in low.setup]:
        if cc.program_depth(c, max(len(consts), 1), max(low.n_slots, 1)) < 1:  # a lowering bug, not user input
            raise AssertionError(f"lowering {expr} gave a malformed program {c.tolist()}")
    return BetaProgram(code=code, consts=consts, setup=tuple(low.setup), n_slots=low.n_slots,
                       reads_nu=NU in expr.free_symbols)


def bind(program: BetaProgram, x: np.ndarray) -> BoundProgram:
    """The program on the grid ``x``: its hoisted ν-free subtrees evaluated (once) by the
    interpreter itself, into ``slots`` and ``consts``."""
    x = np.ascontiguousarray(x, dtype=float)
    consts = program.consts.copy() if len(program.consts) else np.zeros(1)
    slots = np.zeros((max(program.n_slots, 1), len(x)))
    for s in program.setup:  # a setup program reads x and literal constants only
        value = _run(s.code, consts, slots, x, 0.0)
        if s.kind == ROW:
            slots[s.index] = value
        else:
            consts[s.index] = value[0]
    return BoundProgram(code=program.code, consts=consts, slots=slots)


def _run(code, consts, slots, x, nu) -> np.ndarray:
    depth = cc.program_depth(code, len(consts), slots.shape[0])
    R, base = cc.program_buffer(slots, x, depth)
    cc.program_eval(code, consts, float(nu), R, base, np.empty(depth), np.zeros(depth, dtype=np.int64))
    return R[base].copy()


def evaluate(program: BetaProgram, x: np.ndarray, nu: float) -> np.ndarray:
    """β(x, ν) by the compiled interpreter (one row; for tests and checks, not the loop)."""
    b = bind(program, x)
    return _run(b.code, b.consts, b.slots, np.ascontiguousarray(x, dtype=float), nu)


def evaluate_point(program: BetaProgram, x: np.ndarray, i: int, nu: float) -> float:
    """β(x_i, ν) by the interpreter's one-node path (``program_point``; for tests)."""
    b = bind(program, x)
    depth = cc.program_depth(b.code, len(b.consts), b.slots.shape[0])
    R, base = cc.program_buffer(b.slots, np.ascontiguousarray(x, dtype=float), depth)
    return float(cc.program_point(b.code, b.consts, float(nu), R, base, int(i), np.empty(depth)))
