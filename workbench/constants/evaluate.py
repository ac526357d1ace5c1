"""Evaluate a constant chain exactly: Arb ball arithmetic (python-flint) and mpmath.

Arb: every constant comes out as a ball [mid ± rad] that is guaranteed to contain the
exact value of the formula for the given inputs (decimal inputs are themselves
enclosed).  The working precision starts at 128 bits and is doubled (up to 2048) until
every constant has ≥ 53 correct bits and every sign decision is settled.  Decisions on
balls are three-valued (``True``, ``False``, ``None`` = undecided): a ball that overlaps
the threshold is never taken as false, and no intermediate is ever converted to float.

mpmath (60 significant digits) runs the same chain as an independent cross-check.

Preconditions: each step's ``requires`` and the radicand of every fractional power
must be > 0 and every constant must come out > 0; a violated or undecidable one stops
the chain at that step and is reported as a ``Failure`` (step, inequality, value);
nothing is ever turned into NaN, 0 or inf.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import flint
import mpmath
import sympy as sp

from ..balls import arb_precision
from ..verdict import Verdict
from .chain import Chain

MIN_CORRECT_BITS = 53
START_PREC = 128
MAX_PREC = 2048
MPMATH_DPS = 60


@dataclass(frozen=True)
class Failure:
    """A precondition that does not hold (``status=Verdict.FAIL``) or cannot be decided
    at the maximum precision (``status=Verdict.UNDECIDED``) at step ``step``."""

    step: str
    eq: str
    inequality: str
    status: Verdict
    value: str

    def message(self) -> str:
        verdict = "fails" if self.status is Verdict.FAIL else "cannot be decided"
        return f"step {self.step} ({self.eq}): {self.inequality} {verdict} (value {self.value})"

    def to_json(self) -> dict:
        return {"step": self.step, "eq": self.eq, "inequality": self.inequality,
                "status": str(self.status), "value": self.value, "message": self.message()}


class _Stop(Exception):
    def __init__(self, inequality: str, status: str, value: str):
        super().__init__(inequality)
        self.inequality, self.status, self.value = inequality, status, value


# ----------------------------------------------------------------------------- backends
class _Arb:
    name = "arb"

    @staticmethod
    def const(q: sp.Rational):
        return flint.arb(int(q.p)) / flint.arb(int(q.q)) if q.q != 1 else flint.arb(int(q.p))

    @staticmethod
    def sign(x):
        """True if certainly > 0, False if certainly ≤ 0, None if undecided."""
        if x > 0:
            return True
        if x <= 0:
            return False
        return None

    exp = staticmethod(lambda x: x.exp())
    sqrt = staticmethod(lambda x: x.sqrt())
    rsqrt = staticmethod(lambda x: x.rsqrt())
    log = staticmethod(lambda x: x.log())

    @staticmethod
    def min(xs):
        out = xs[0]
        for x in xs[1:]:
            out = out.min(x)
        return out

    @staticmethod
    def max(xs):
        out = xs[0]
        for x in xs[1:]:
            out = out.max(x)
        return out

    @staticmethod
    def fmt(x) -> str:
        return x.str(6)


class _Mp:
    name = "mpmath"

    @staticmethod
    def const(q: sp.Rational):
        return mpmath.mpf(int(q.p)) / int(q.q)

    @staticmethod
    def sign(x):
        return bool(x > 0)

    exp = staticmethod(mpmath.exp)
    sqrt = staticmethod(mpmath.sqrt)
    rsqrt = staticmethod(lambda x: 1 / mpmath.sqrt(x))
    log = staticmethod(mpmath.log)
    min = staticmethod(lambda xs: min(xs))
    max = staticmethod(lambda xs: max(xs))

    @staticmethod
    def fmt(x) -> str:
        return mpmath.nstr(x, 6)


BACKENDS = {"arb": _Arb, "mpmath": _Mp}


# ----------------------------------------------------------------------------- compiler
def _compile(expr: sp.Expr, B, radicand_checks: bool = True):
    """Turn a sympy expression into a closure env -> value for backend ``B``.

    Every fractional power checks its radicand is > 0 first (three-valued for Arb).
    """
    if isinstance(expr, sp.Symbol):
        key = expr.name
        return lambda env: env[key]
    if isinstance(expr, sp.Rational):
        v = B.const(expr)
        return lambda env: v
    if expr in (sp.E,):
        v = B.exp(B.const(sp.Integer(1)))
        return lambda env: v
    if isinstance(expr, sp.Add):
        fs = [_compile(a, B) for a in expr.args]

        def f_add(env):
            s = fs[0](env)
            for g in fs[1:]:
                s = s + g(env)
            return s
        return f_add
    if isinstance(expr, sp.Mul):
        fs = [_compile(a, B) for a in expr.args]

        def f_mul(env):
            s = fs[0](env)
            for g in fs[1:]:
                s = s * g(env)
            return s
        return f_mul
    if isinstance(expr, sp.Pow):
        base, ex = expr.args
        fb = _compile(base, B)
        if not isinstance(ex, sp.Rational):
            raise NotImplementedError(f"symbolic exponent in {expr}")
        if ex.q == 1:
            n = int(ex.p)
            if n >= 0:
                return lambda env: fb(env) ** n
            return lambda env: 1 / (fb(env) ** (-n))
        text = f"{sp.sstr(base)} > 0 (radicand)"

        def checked(env):
            b = fb(env)
            s = B.sign(b)
            if s is not True:
                raise _Stop(text, Verdict.FAIL if s is False else Verdict.UNDECIDED, B.fmt(b))
            return b
        if ex == sp.Rational(1, 2):
            return lambda env: B.sqrt(checked(env))
        if ex == sp.Rational(-1, 2):
            return lambda env: B.rsqrt(checked(env))
        e = B.const(ex)
        return lambda env: B.exp(e * B.log(checked(env)))
    if isinstance(expr, sp.exp):
        fa = _compile(expr.args[0], B)
        return lambda env: B.exp(fa(env))
    if isinstance(expr, (sp.Min, sp.Max)):
        fs = [_compile(a, B) for a in expr.args]
        op = B.min if isinstance(expr, sp.Min) else B.max
        return lambda env: op([g(env) for g in fs])
    raise NotImplementedError(f"cannot evaluate {type(expr).__name__}: {expr}")


@dataclass(frozen=True)
class _CompiledStep:
    name: str
    eq: str
    kind: str
    f: object
    requires: tuple
    bracket: tuple | None
    var: str | None
    sym: str


@lru_cache(maxsize=None)
def compiled(chain: Chain, backend: str) -> tuple[_CompiledStep, ...]:
    B = BACKENDS[backend]
    out = []
    for s in chain.steps:
        req = tuple((_compile(e, B), text) for e, text in s.requires)
        br = None if s.bracket is None else (_compile(s.bracket[0], B), _compile(s.bracket[1], B))
        out.append(_CompiledStep(s.name, s.eq, s.kind, _compile(s.expr, B), req, br,
                                 None if s.var is None else s.var.name, s.symbol.name))
    return tuple(out)


def _fixed_point_arb(cs: _CompiledStep, env: dict):
    lo, hi = cs.bracket[0](env), cs.bracket[1](env)
    y = lo.union(hi)
    for _ in range(4 * MAX_PREC):
        env[cs.var] = y
        z = cs.f(env).intersection(y)
        if not z.rad() < y.rad() * flint.arb("0.999"):
            y = z
            break
        y = z
    env.pop(cs.var, None)
    return y


def _fixed_point_mp(cs: _CompiledStep, env: dict):
    y = cs.bracket[1](env)
    for _ in range(10_000):
        env[cs.var] = y
        z = cs.f(env)
        if abs(z - y) <= abs(z) * mpmath.mpf(10) ** (-(MPMATH_DPS + 2)):
            y = z
            break
        y = z
    env.pop(cs.var, None)
    return y


def run(chain: Chain, inputs: dict, backend: str) -> tuple[dict, Failure | None]:
    """Evaluate ``chain`` on ``inputs`` (name → backend number) with the current precision.

    Returns (values, failure): ``values`` holds every constant computed before a failure.
    """
    B = BACKENDS[backend]
    env = dict(inputs)
    values: dict = {}
    for cs in compiled(chain, backend):
        try:
            for g, text in cs.requires:
                v = g(env)
                s = B.sign(v)
                if s is not True:
                    raise _Stop(text, Verdict.FAIL if s is False else Verdict.UNDECIDED, B.fmt(v))
            if cs.kind == "fixed_point":
                val = (_fixed_point_arb if backend == "arb" else _fixed_point_mp)(cs, env)
            else:
                val = cs.f(env)
            s = B.sign(val)
            if s is not True:
                raise _Stop(f"{cs.name} > 0", Verdict.FAIL if s is False else Verdict.UNDECIDED, B.fmt(val))
        except _Stop as stop:
            return values, Failure(cs.name, cs.eq, stop.inequality, stop.status, stop.value)
        except ZeroDivisionError:
            return values, Failure(cs.name, cs.eq, "denominator ≠ 0", Verdict.FAIL, "0")
        env[cs.sym] = val
        values[cs.name] = val
    return values, None


def arb_inputs(chain: Chain, numbers: dict) -> dict:
    """Map input names (c, B_beta, ..., sup_k, ...) to Arb balls keyed by symbol name."""
    syms = chain.input_symbols
    return {syms[k].name: _to_arb(v) for k, v in numbers.items() if k in syms}


def mp_inputs(chain: Chain, numbers: dict) -> dict:
    syms = chain.input_symbols
    return {syms[k].name: mpmath.mpf(v) if isinstance(v, str) else mpmath.mpf(float(v))
            for k, v in numbers.items() if k in syms}


def _to_arb(v):
    if isinstance(v, flint.arb):
        return v
    if isinstance(v, str):
        return flint.arb(v)
    return flint.arb(float(v))


def run_arb(chain: Chain, numbers: dict) -> tuple[dict, Failure | None, int]:
    """Arb evaluation with precision escalation; returns (values, failure, bits used)."""
    prec = START_PREC
    while True:
        with arb_precision(prec):
            values, failure = run(chain, arb_inputs(chain, numbers), "arb")
            settled = failure is None or failure.status is Verdict.FAIL
            accurate = all(v.rel_accuracy_bits() >= MIN_CORRECT_BITS for v in values.values())
        if (settled and accurate) or prec >= MAX_PREC:
            return values, failure, prec
        prec *= 2


def run_mpmath(chain: Chain, numbers: dict) -> tuple[dict, Failure | None]:
    with mpmath.workdps(MPMATH_DPS):
        return run(chain, mp_inputs(chain, numbers), "mpmath")


# Ball helpers live in workbench.balls (one owner); re-exported for the chain code.
