"""A sympy expression in ``x`` and ``nu`` compiled to a function of Arb balls (β over boxes).

What it proves: :func:`arb_evaluator` returns an :class:`ArbFunction` whose value on two balls
contains every value of the expression for x, ν in the balls, or is ``nan`` (never a finite
number) where that cannot be guaranteed: it runs the exact-end-point interval arithmetic of
:mod:`..arith.arb_interval`, so the only overestimation left is the dependency effect.

What it assumes: Arb's guarantees, and that the expression tree came from the whitelist parser
(:mod:`workbench.plants.expression`): nothing here evaluates text.
"""

from __future__ import annotations

import math

import sympy as sp
from flint import arb

from ...balls import arb_precision
from ..arith.arb_float import exact_arb
from ..arith.arb_interval import (
    iv_abs,
    iv_acos,
    iv_acosh,
    iv_add,
    iv_asin,
    iv_atanh,
    iv_cos,
    iv_cosh,
    iv_dec,
    iv_dirac,
    iv_exp,
    iv_from_ball,
    iv_heaviside,
    iv_inc,
    iv_ipow,
    iv_log,
    iv_max,
    iv_min,
    iv_mul,
    iv_pow_general,
    iv_recip,
    iv_rpow,
    iv_sign,
    iv_sin,
    iv_sqrt,
    iv_tan,
    iv_to_ball,
)


DEFAULT_PREC = 80  # bits of the Arb evaluations of β


def _iv_method(name: str, increasing: bool = True):
    f = (lambda t: getattr(t, name)())
    return (lambda v: iv_inc(f, v)) if increasing else (lambda v: iv_dec(f, v))


_UNARY: dict = {
    sp.exp: iv_exp,
    sp.log: iv_log,
    sp.sin: iv_sin,
    sp.cos: iv_cos,
    sp.tan: iv_tan,
    sp.cot: lambda v: iv_recip(iv_tan(v)),
    sp.sec: lambda v: iv_recip(iv_cos(v)),
    sp.csc: lambda v: iv_recip(iv_sin(v)),
    sp.sinh: _iv_method("sinh"),
    sp.cosh: iv_cosh,
    sp.tanh: _iv_method("tanh"),
    sp.asinh: _iv_method("asinh"),
    sp.acosh: iv_acosh,
    sp.atanh: iv_atanh,
    sp.atan: _iv_method("atan"),
    sp.asin: iv_asin,
    sp.acos: iv_acos,
    sp.Abs: iv_abs,
    sp.sign: iv_sign,
}


# ---------------------------------------------------------------------------
# sympy → Arb compiler
# ---------------------------------------------------------------------------


class ArbFunction:
    """A sympy expression compiled to a straight-line program of interval operations.

    ``f(x, nu)`` takes two arb balls (or floats, taken exactly) and returns a ball
    containing every value of the expression for x, ν in the balls (``nan`` when that
    cannot be guaranteed).  Shared subexpressions are evaluated once per call.
    ``f.interval(x_iv, nu_iv)`` does the same on exact end-point pairs.
    """

    def __init__(self, expr: sp.Expr, tape: list):
        self.expr = expr
        self._tape = tape

    @property
    def n_ops(self) -> int:
        return len(self._tape)

    def interval(self, x, nu):
        vals = [x, nu]
        for fn, args in self._tape:
            vals.append(fn(*[vals[i] for i in args]))
        return vals[-1]

    def __call__(self, x, nu) -> arb:
        x = x if isinstance(x, arb) else exact_arb(x)
        nu = nu if isinstance(nu, arb) else exact_arb(nu)
        return iv_to_ball(self.interval(iv_from_ball(x), iv_from_ball(nu)))

    def __repr__(self) -> str:
        return f"ArbFunction({self.expr}, ops={self.n_ops})"


def _number(node: sp.Basic) -> arb | None:
    """An arb ball for a sympy number node (None if the node is not a plain number)."""
    if node is sp.nan or node is sp.zoo or node is sp.oo or node is sp.S.NegativeInfinity:
        return arb.nan()
    if isinstance(node, sp.Integer):
        return arb(int(node))
    if isinstance(node, sp.Rational):
        return arb(int(node.p)) / int(node.q)
    if isinstance(node, sp.Float):
        if not math.isfinite(float(node)):
            return arb.nan()
        sign, man, exp, _ = node._mpf_
        man = int(man)
        return arb(((-man if sign else man), int(exp)))
    if node is sp.pi:
        return arb.pi()
    if node is sp.E:
        return arb(1).exp()
    if node is sp.EulerGamma:
        return arb.const_euler()
    if node is sp.Catalan:
        return arb.const_catalan()
    if node is sp.GoldenRatio:
        return (1 + arb(5).sqrt()) / 2
    return None


def _pow_slot(node: sp.Pow, visit, emit, const_slot) -> int:
    """The tape slot of base**e (:func:`arb_evaluator`): an integer power, a square root or its
    reciprocal, a constant real exponent (a non-finite one: NaN), or exp(e·log base)."""
    base, e = node.args
    b = visit(base)
    if isinstance(e, sp.Integer) or (isinstance(e, sp.Float) and float(e).is_integer() and abs(float(e)) < 2**31):
        n = int(e)
        return emit(lambda v, n=n: iv_ipow(v, n), [b])
    if e == sp.Rational(1, 2):
        return emit(iv_sqrt, [b])
    if e == sp.Rational(-1, 2):
        return emit(lambda v: iv_recip(iv_sqrt(v)), [b])
    ev = _number(e)
    if ev is not None:
        if not ev.is_finite():
            return const_slot(arb.nan())
        positive = bool(e > 0)
        return emit(lambda v, ev=ev, p=positive: iv_rpow(v, ev, p), [b])
    if not isinstance(e, sp.Expr) or e.is_real is False:
        raise ValueError(f"unsupported exponent in {node}")
    return emit(iv_pow_general, [b, visit(e)])


def arb_evaluator(expr: sp.Expr, prec: int = DEFAULT_PREC, bindings=None) -> ArbFunction:
    """Compile a sympy expression in the symbols ``x`` and ``nu`` into an Arb function.

    Supported: numbers (Integer, Rational, Float exactly, pi, E, EulerGamma, Catalan,
    GoldenRatio), Add, Mul, Pow (integer, rational, real or non-constant exponent), exp,
    log, sin, cos, tan, cot, sec, csc, sinh, cosh, tanh, asinh, acosh, atanh, atan, asin,
    acos, sqrt (a Pow), Abs, sign, Heaviside, DiracDelta, Max, Min.  Symbols are matched
    by name (``x``, ``nu``, whatever their assumptions).  Anything else raises ValueError
    naming the node.  Constants are enclosed at ``prec`` bits; the evaluation runs at the
    caller's ``flint.ctx.prec`` (``rigorous_sup_abs`` sets it).  ``bindings``: other symbols by
    name → an arb ball (a parameter box's parameter), each a constant of the tape, so the
    function's value contains the expression's for every parameter value in its ball.
    """
    bindings = dict(bindings or {})
    for name, ball in bindings.items():
        if name in ("x", "nu") or not isinstance(ball, arb):
            raise ValueError(f"bindings: {name!r} must be a parameter name (not x or nu) bound to an arb ball")
    if not isinstance(expr, sp.Basic):
        raise ValueError(f"expected a sympy expression, got {type(expr).__name__}")
    if not isinstance(expr, sp.Expr):
        raise ValueError(f"expected a scalar sympy expression, got {type(expr).__name__}: {expr}")
    tape: list = []
    index: dict = {}

    def emit(fn, args) -> int:
        tape.append((fn, tuple(args)))
        return 1 + len(tape)  # slots 0, 1 are x, nu; tape entry k lands in slot k + 2

    def visit(node: sp.Basic) -> int:
        if node in index:
            return index[node]
        slot = build(node)
        index[node] = slot
        return slot

    def const_slot(value: arb) -> int:
        v = iv_from_ball(value)
        return emit(lambda: v, ())

    def build(node: sp.Basic) -> int:
        if isinstance(node, sp.Symbol):
            if node.name == "x":
                return 0
            if node.name == "nu":
                return 1
            if node.name in bindings:
                return const_slot(bindings[node.name])
            raise ValueError(f"unsupported symbol {node.name!r}: only x and nu are allowed")
        num = _number(node)
        if num is not None:
            return const_slot(num)
        if isinstance(node, sp.Add):
            return emit(iv_add, [visit(a) for a in node.args])
        if isinstance(node, sp.Mul):
            return emit(iv_mul, [visit(a) for a in node.args])
        if isinstance(node, sp.Pow):
            return _pow_slot(node, visit, emit, const_slot)
        func = getattr(node, "func", None)
        if func in _UNARY:
            if len(node.args) != 1:
                raise ValueError(f"unsupported node {node} ({func.__name__} with {len(node.args)} arguments)")
            return emit(_UNARY[func], [visit(node.args[0])])
        if func is sp.Heaviside:
            return emit(iv_heaviside, [visit(a) for a in node.args])
        if func is sp.DiracDelta:
            return emit(iv_dirac, [visit(node.args[0])])
        if func is sp.Max:
            return emit(iv_max, [visit(a) for a in node.args])
        if func is sp.Min:
            return emit(iv_min, [visit(a) for a in node.args])
        name = getattr(func, "__name__", type(node).__name__)
        raise ValueError(f"unsupported sympy node {name} in {node}")

    with arb_precision(prec):
        out = visit(expr)
        if out < 2 or out != len(tape) + 1:  # the result must be the last slot
            emit(lambda v: v, [out])
    return ArbFunction(expr, tape)
