"""Bivariate Taylor jets of a sympy expression in x and ν, in Arb ball arithmetic.

What it proves: :func:`jet_evaluator` compiles a sympy expression (from the whitelist parser
:mod:`workbench.plants.expression`; nothing here evaluates text) into a function that, for two
Arb balls X, N and lengths S, T, returns an S × T table of balls

    J[i][j] ∋ ∂_x^i ∂_ν^j f(x, ν) / (i! j!)      for every x ∈ X, ν ∈ N,

or balls that are not finite where that cannot be guaranteed (a pole, a branch point, a
singular derivative: ``sqrt`` or ``acos`` at the edge of its domain, …).  With point balls the
entries are the Taylor coefficients at that point; with wide balls they bound the derivatives
over the box (the Lagrange remainder of :mod:`.kernel_general`).

Representation: f(x₀ + s, ν₀ + t) = Σ_i s^i F_i(t), each F_i an ``arb_series`` in t of length T
(truncated), i < S.  Ring operations are truncated Cauchy products in s of series in t;
transcendental functions use the classical recurrences of automatic differentiation in s
(from g(F)' = g'(F) F'), with the s⁰ coefficient g(F₀) computed by Arb's own series functions.
Every step is ball arithmetic on truncated power series, so each table entry contains the
exact coefficient for every point of the input balls (inclusion isotonicity).

What it assumes: Arb's guarantees (python-flint ``arb`` / ``arb_series``).
"""

from __future__ import annotations

import math

import sympy as sp
from flint import arb, arb_series, ctx

from .expr import _number


class _Jet:
    """Σ_{i<n} s^i c[i] with c[i] ∈ arb_series (length T); coefficients i ≥ n are zero."""

    __slots__ = ("c", "S", "T")

    def __init__(self, c, S, T):
        self.c = c[:S]
        self.S = S
        self.T = T

    @property
    def n(self):
        return len(self.c)


def _const(v: arb, S, T) -> _Jet:
    return _Jet([arb_series([v], prec=T)], S, T)


def _add(A: _Jet, B: _Jet) -> _Jet:
    n = max(A.n, B.n)
    c = []
    for i in range(n):
        if i < A.n and i < B.n:
            c.append(A.c[i] + B.c[i])
        else:
            c.append(A.c[i] if i < A.n else B.c[i])
    return _Jet(c, A.S, A.T)


def _neg(A: _Jet) -> _Jet:
    return _Jet([-v for v in A.c], A.S, A.T)


def _scale(A: _Jet, k) -> _Jet:
    return _Jet([v * k for v in A.c], A.S, A.T)


def _mul(A: _Jet, B: _Jet) -> _Jet:
    if A.n == 1:
        return _Jet([A.c[0] * v for v in B.c], A.S, A.T)
    if B.n == 1:
        return _Jet([v * B.c[0] for v in A.c], A.S, A.T)
    n = min(A.S, A.n + B.n - 1)
    c = []
    for k in range(n):
        lo, hi = max(0, k - B.n + 1), min(k, A.n - 1)
        acc = A.c[lo] * B.c[k - lo]
        for i in range(lo + 1, hi + 1):
            acc = acc + A.c[i] * B.c[k - i]
        c.append(acc)
    return _Jet(c, A.S, A.T)


def _inv(F: _Jet) -> _Jet:
    g0 = 1 / F.c[0]
    G = [g0]
    for k in range(1, F.S if F.n > 1 else 1):
        acc = None
        for j in range(1, min(k, F.n - 1) + 1):
            term = F.c[j] * G[k - j]
            acc = term if acc is None else acc + term
        G.append(-(g0 * acc))
    return _Jet(G, F.S, F.T)


def _exp(F: _Jet) -> _Jet:
    E = [F.c[0].exp()]
    for k in range(1, F.S if F.n > 1 else 1):
        acc = None
        for j in range(1, min(k, F.n - 1) + 1):
            term = F.c[j] * E[k - j] * j
            acc = term if acc is None else acc + term
        E.append(acc / k)
    return _Jet(E, F.S, F.T)


def _sin_cos(F: _Jet) -> tuple[_Jet, _Jet]:
    s0, c0 = F.c[0].sin_cos()
    Sn, Cn = [s0], [c0]
    for k in range(1, F.S if F.n > 1 else 1):
        a = b = None
        for j in range(1, min(k, F.n - 1) + 1):
            ta = F.c[j] * Cn[k - j] * j
            tb = F.c[j] * Sn[k - j] * j
            a = ta if a is None else a + ta
            b = tb if b is None else b + tb
        Sn.append(a / k)
        Cn.append(-(b / k))
    return _Jet(Sn, F.S, F.T), _Jet(Cn, F.S, F.T)


def _log(F: _Jet) -> _Jet:
    inv0 = 1 / F.c[0]
    G = [F.c[0].log()]
    for k in range(1, F.S if F.n > 1 else 1):
        acc = F.c[k] if k < F.n else None
        s = None
        for j in range(1, k):
            if k - j < F.n:
                term = G[j] * F.c[k - j] * j
                s = term if s is None else s + term
        if s is not None:
            acc = (-(s / k)) if acc is None else acc - s / k
        G.append(acc * inv0 if acc is not None else arb_series([arb(0)], prec=F.T))
    return _Jet(G, F.S, F.T)


def _rpow(F: _Jet, c: arb, g0) -> _Jet:
    """F^c for a real constant c, given g0 = F₀^c (recurrence F G' = c F' G)."""
    inv0 = 1 / F.c[0]
    G = [g0]
    for k in range(1, F.S if F.n > 1 else 1):
        acc = None
        for j in range(1, min(k, F.n - 1) + 1):
            term = F.c[j] * G[k - j] * ((c + 1) * j - k)
            acc = term if acc is None else acc + term
        G.append(acc * inv0 / k)
    return _Jet(G, F.S, F.T)


def _ipow(F: _Jet, n: int) -> _Jet:
    if n == 0:
        return _const(arb(1), F.S, F.T)
    if n < 0:
        return _inv(_ipow(F, -n))
    out, base = None, F
    while n:
        if n & 1:
            out = base if out is None else _mul(out, base)
        n >>= 1
        if n:
            base = _mul(base, base)
    return out


def _deriv(F: _Jet) -> _Jet:
    """d/ds (length S − 1 kept in an S-jet: the top coefficient is unknown and not used)."""
    c = [F.c[k + 1] * (k + 1) for k in range(F.n - 1)]
    if not c:
        c = [arb_series([arb(0)], prec=F.T)]
    return _Jet(c, F.S - 1, F.T)


def _integrate(g0, Q: _Jet, S: int) -> _Jet:
    G = [g0] + [Q.c[k] / (k + 1) for k in range(min(Q.n, S - 1))]
    return _Jet(G, S, Q.T)


def _via_derivative(F: _Jet, g0, dg) -> _Jet:
    """g(F) from g(F₀) = g0 and g'(F) F' (dg maps a jet to g'(jet))."""
    if F.n == 1:
        return _Jet([g0], F.S, F.T)
    Fs = _Jet(F.c[: F.S - 1], F.S - 1, F.T)
    return _integrate(g0, _mul(dg(Fs), _deriv(F)), F.S)


def _one(F):
    return _const(arb(1), F.S, F.T)


def _sq(F):
    return _mul(F, F)


def _sqrt(F: _Jet) -> _Jet:
    return _rpow(F, arb(1) / 2, F.c[0].sqrt())


def _rsqrt(F: _Jet) -> _Jet:
    return _rpow(F, -arb(1) / 2, F.c[0].rsqrt())


def _unary(name: str, F: _Jet) -> _Jet:
    f0 = F.c[0]
    if name == "exp":
        return _exp(F)
    if name == "log":
        return _log(F)
    if name == "sin":
        return _sin_cos(F)[0]
    if name == "cos":
        return _sin_cos(F)[1]
    if name == "tan":
        s, c = _sin_cos(F)
        return _mul(s, _inv(c))
    if name in ("sinh", "cosh", "tanh"):
        e = _exp(F)
        ei = _inv(e)
        sh = _scale(_add(e, _neg(ei)), arb(1) / 2)
        ch = _scale(_add(e, ei), arb(1) / 2)
        return sh if name == "sinh" else ch if name == "cosh" else _mul(sh, _inv(ch))
    if name == "atan":
        return _via_derivative(F, f0.atan(), lambda G: _inv(_add(_one(G), _sq(G))))
    if name == "asin":
        return _via_derivative(F, f0.asin(), lambda G: _rsqrt(_add(_one(G), _neg(_sq(G)))))
    if name == "acos":
        return _via_derivative(F, f0.acos(), lambda G: _neg(_rsqrt(_add(_one(G), _neg(_sq(G))))))
    if name == "asinh":
        return _via_derivative(F, (f0 + (f0 * f0 + 1).sqrt()).log(), lambda G: _rsqrt(_add(_one(G), _sq(G))))
    if name == "acosh":
        return _via_derivative(F, (f0 + (f0 * f0 - 1).sqrt()).log(), lambda G: _rsqrt(_add(_sq(G), _neg(_one(G)))))
    if name == "atanh":
        g0 = ((1 + f0).log() - (1 - f0).log()) / 2
        return _via_derivative(F, g0, lambda G: _inv(_add(_one(G), _neg(_sq(G)))))
    if name == "erf":
        k = 2 / arb.pi().sqrt()
        return _via_derivative(F, f0.erf(), lambda G: _scale(_exp(_neg(_sq(G))), k))
    raise ValueError(f"no Taylor jet for {name}")


_FUNCS = {
    sp.exp: "exp", sp.log: "log", sp.sin: "sin", sp.cos: "cos", sp.tan: "tan", sp.sinh: "sinh",
    sp.cosh: "cosh", sp.tanh: "tanh", sp.asin: "asin", sp.acos: "acos", sp.atan: "atan",
    sp.asinh: "asinh", sp.acosh: "acosh", sp.atanh: "atanh", sp.erf: "erf",
}


class JetFunction:
    """A compiled expression: ``f(X, N, S, T)`` → S × T table of balls (see the module docstring)."""

    def __init__(self, expr: sp.Expr, tape: list):
        self.expr = expr
        self._tape = tape

    @property
    def n_ops(self) -> int:
        return len(self._tape)

    def __call__(self, x, nu, S: int, T: int) -> list[list[arb]]:
        old_cap = ctx.cap
        ctx.cap = max(int(T), 1)  # arb_series truncates at ctx.cap: every series here has length T
        try:
            return self._run(x, nu, int(S), int(T))
        except (ValueError, ZeroDivisionError):
            # flint refuses a series division by an exact zero leading term: no finite enclosure
            return [[arb.nan()] * int(T) for _ in range(int(S))]
        finally:
            ctx.cap = old_cap

    def _run(self, x, nu, S: int, T: int) -> list[list[arb]]:
        x = x if isinstance(x, arb) else arb(x)
        nu = nu if isinstance(nu, arb) else arb(nu)
        vals = [
            _Jet([arb_series([x], prec=T), arb_series([arb(1)], prec=T)], S, T),
            _Jet([arb_series([nu, arb(1)], prec=T)], S, T),
        ]
        for op, args, data in self._tape:
            a = [vals[i] for i in args]
            if op == "const":
                v = _const(data, S, T)
            elif op == "add":
                v = a[0]
                for b in a[1:]:
                    v = _add(v, b)
            elif op == "mul":
                v = a[0]
                for b in a[1:]:
                    v = _mul(v, b)
            elif op == "ipow":
                v = _ipow(a[0], data)
            elif op == "sqrt":
                v = _sqrt(a[0])
            elif op == "rsqrt":
                v = _rsqrt(a[0])
            elif op == "rpow":
                v = _rpow(a[0], data, (a[0].c[0].log() * data).exp())
            elif op == "gpow":
                v = _exp(_mul(a[1], _log(a[0])))
            else:
                v = _unary(op, a[0])
            vals.append(v)
        out = vals[-1]
        table = []
        for i in range(S):
            if i < out.n:
                s = out.c[i]
                table.append([s[j] for j in range(T)])
            else:
                table.append([arb(0)] * T)
        return table


def jet_evaluator(expr: sp.Expr, bindings=None) -> JetFunction:
    """Compile a sympy expression in ``x`` and ``nu`` (whitelist-parser output) to a :class:`JetFunction`.

    Supported: numbers, Add, Mul, Pow (integer, 1/2, −1/2, real constant or non-constant
    exponent) and exp, log, sin, cos, tan, sinh, cosh, tanh, asin, acos, atan, asinh, acosh,
    atanh, erf — the functions :data:`workbench.plants.expression.FUNCTIONS` accepts.  Anything
    else raises ValueError naming the node.  Constants are enclosed at the caller's precision.
    ``bindings``: other symbols by name → an arb ball (a parameter box's parameter), each a
    constant of the tape, so every jet contains the jet of every parameter value in its ball.
    """
    bindings = dict(bindings or {})
    for name, ball in bindings.items():
        if name in ("x", "nu") or not isinstance(ball, arb):
            raise ValueError(f"bindings: {name!r} must be a parameter name (not x or nu) bound to an arb ball")
    if not isinstance(expr, sp.Expr):
        raise ValueError(f"expected a sympy expression, got {type(expr).__name__}")
    tape: list = []
    index: dict = {}

    def emit(op, args, data=None) -> int:
        tape.append((op, tuple(args), data))
        return 1 + len(tape)

    def visit(node) -> int:
        if node not in index:
            index[node] = build(node)
        return index[node]

    def build(node) -> int:
        if isinstance(node, sp.Symbol):
            if node.name == "x":
                return 0
            if node.name == "nu":
                return 1
            if node.name in bindings:
                return emit("const", (), bindings[node.name])
            raise ValueError(f"unsupported symbol {node.name!r}: only x and nu are allowed")
        num = _number(node)
        if num is not None:
            return emit("const", (), num)
        if isinstance(node, sp.Add):
            return emit("add", [visit(a) for a in node.args])
        if isinstance(node, sp.Mul):
            return emit("mul", [visit(a) for a in node.args])
        if isinstance(node, sp.Pow):
            base, e = node.args
            b = visit(base)
            if isinstance(e, sp.Integer):
                return emit("ipow", [b], int(e))
            if isinstance(e, sp.Float) and float(e).is_integer() and abs(float(e)) < 2**31:
                return emit("ipow", [b], int(float(e)))
            if e == sp.Rational(1, 2):
                return emit("sqrt", [b])
            if e == sp.Rational(-1, 2):
                return emit("rsqrt", [b])
            ev = _number(e)
            if ev is not None:
                return emit("rpow", [b], ev)
            return emit("gpow", [b, visit(e)])
        func = getattr(node, "func", None)
        if func in _FUNCS and len(node.args) == 1:
            return emit(_FUNCS[func], [visit(node.args[0])])
        name = getattr(func, "__name__", type(node).__name__)
        raise ValueError(f"unsupported sympy node {name} in {node}")

    out = visit(expr)
    if out < 2 or out != len(tape) + 1:
        emit("add", [out])
    return JetFunction(expr, tape)


def factorial_table(n: int) -> list[int]:
    return [math.factorial(k) for k in range(n + 1)]
