"""Rigorous (Arb ball) bounds on the recirculation β(x, ν) and its derivatives on D.

Theorems 3 and 5 of the paper assume B̆ = (B_β, B_βν, B_βx, B_βxν), the sups of |β|,
|β_ν|, |β_x|, |β_xν| over D = [0, 1] × [-B_ν, B_ν], and the Lipschitz constant
K = max_f sup_D |∇f|₂ over f ∈ {β, β_x, β_ν, β_xν}.  ``workbench.bounds`` samples them;
this module *encloses* them: every ``upper`` it returns is a guaranteed upper bound.

Pieces (all self-contained: only ``flint``, ``sympy`` and ``numpy`` are imported):

* :func:`arb_evaluator` compiles a sympy expression in ``x`` and ``nu`` into a function of
  two Arb balls.  Internally it runs interval arithmetic on exact Arb end points with
  directed rounding (exact where the arithmetic is), and applies each elementary function
  with its exact range (monotone pieces at the end points; sin/cos/cosh add their extrema
  when the interval may contain one), so the only overestimation left is the dependency
  effect.  Outside a function's real domain (log of an interval reaching ≤ 0, sqrt of one
  reaching < 0, a division by an interval containing 0, a possible pole of tan, asin
  beyond [-1, 1], ...) the result is the indeterminate ball ``nan``, never a finite
  number; end points exactly on the domain boundary (sqrt(1 - x) at x = 1) are fine.
* :func:`rigorous_sup_abs`: branch and bound for sup_D |f| (upper from box enclosures,
  lower from point enclosures at box centres).
* :func:`chebyshev_beta_arb`, :func:`exponential_beta_arb`, :func:`expression_beta_arb`:
  β and its derivatives as Arb functions.  The Chebyshev forms use θ = arccos x and the
  entire functions sinc, C2, S3, Q3 (below) so the removable singularities at x = 1 never
  appear.
* :func:`rigorous_bounds`: B̆ and K with guaranteed upper ends and decimal strings for the
  constants engine.
* :func:`beta_nu_taylor`: enclosures of ∂_ν^k β(s_j, ν) over ν-intervals (vectorised
  float64 interval arithmetic for the two closed-form families, Arb otherwise).

Chebyshev formulas (A amplitude, m = γ + ν, θ = arccos x ∈ [0, π/2], t = mθ)::

    β      = A cos t                         β_ν    = -A θ sin t
    β_x    = A m² sinc t / sinc θ            β_xν   = A m (sinc t + cos t) / sinc θ
    β_νν   = -A θ² cos t                     β_xνν  = A (2 cos t - t sin t) / sinc θ
    β_xx   = A m² P / sinc³θ,   P = m² Q3(t) - Q3(θ) + m² θ² (S3(t) C2(θ) - C2(t) S3(θ))
    β_xxν  = A m (P + m² sinc θ sinc t - Q3(θ) cos t) / sinc³θ
    ∂_ν^k β    = A θ^k cos^(k)(t)
    ∂_ν^k β_x  = A (m θ^(k-1) sin^(k)(t) + k θ^(k-2) sin^(k-1)(t)) / sinc θ      (k ≥ 2)

with C2(t) = (1 - cos t)/t², S3(t) = (t - sin t)/t³, Q3(t) = (sin t - t cos t)/t³ (all
entire and even).  At x = 1: β_x = A m², β_xν = 2 A m, β_xx = A m²(m² - 1)/3,
β_xxν = A m (4m² - 2)/3.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass
from decimal import ROUND_CEILING, ROUND_FLOOR, Context, Decimal
from fractions import Fraction
from typing import Callable, Mapping, Sequence

import numpy as np
import sympy as sp
from flint import arb

from ..balls import arb_precision  # noqa: F401  (the one precision context; re-exported)

__all__ = [
    "arb_precision",
    "arb_evaluator",
    "ArbFunction",
    "SupBound",
    "rigorous_sup_abs",
    "chebyshev_beta_arb",
    "exponential_beta_arb",
    "expression_beta_arb",
    "family_functions",
    "RigorousBounds",
    "rigorous_bounds",
    "TaylorEnclosure",
    "beta_nu_taylor",
    "interval_ball",
    "float_up",
    "float_down",
    "decimal_up",
]

DEFAULT_PREC = 80
FUNCTIONS = ("beta", "beta_nu", "beta_x", "beta_xnu")  # the order of B̆ in the paper / constants engine
# ∇f = (f_x, f_ν) for each f in FUNCTIONS, by derivative name.
GRADIENTS = {
    "beta": ("beta_x", "beta_nu"),
    "beta_x": ("beta_xx", "beta_xnu"),
    "beta_nu": ("beta_xnu", "beta_nu2"),
    "beta_xnu": ("beta_xxnu", "beta_xnu2"),
}
# derivative name → (order in x, order in ν)
DERIVATIVES = {
    "beta": (0, 0),
    "beta_x": (1, 0),
    "beta_nu": (0, 1),
    "beta_xnu": (1, 1),
    "beta_xx": (2, 0),
    "beta_nu2": (0, 2),
    "beta_xxnu": (2, 1),
    "beta_xnu2": (1, 2),
}

ArbFn = Callable[[arb, arb], arb]


# ---------------------------------------------------------------------------
# Exact conversions float <-> arb
# ---------------------------------------------------------------------------


def _exact(v: float) -> arb:
    """The float ``v`` as an exact arb (mantissa/exponent tuple, no rounding)."""
    n, d = float(v).as_integer_ratio()
    return arb((n, 1 - d.bit_length()))


def _dyadic(q: Fraction) -> tuple[int, int]:
    d = q.denominator
    if d & (d - 1):
        raise AssertionError("not a dyadic rational")  # pragma: no cover - floats are dyadic
    return q.numerator, 1 - d.bit_length()


def interval_ball(a: float, b: float) -> arb:
    """An arb ball containing the real interval [a, b] (floats, a ≤ b).

    Midpoint and radius are passed as exact mantissa/exponent pairs, so for the dyadic
    boxes of the branch and bound (e.g. [0, 1/2]) the ball is exactly [a, b]: it does not
    poke outside the domain, so sqrt(x) or log(1 - x + ...) stay defined on edge boxes.
    (A radius needing more than 30 bits is rounded up by Arb: a superset, still sound.)
    """
    a, b = float(a), float(b)
    if not (math.isfinite(a) and math.isfinite(b)) or a > b:
        raise ValueError(f"need finite a <= b, got [{a}, {b}]")
    if a == b:
        return _exact(a)
    m = 0.5 * (a + b)
    fm = Fraction(m)
    r = max(fm - Fraction(a), Fraction(b) - fm)
    return arb(_dyadic(fm), _dyadic(r))


def float_up(x: arb) -> float:
    """Smallest-ish float ≥ every point of the ball ``x`` (``inf`` if not finite)."""
    if not x.is_finite():
        return math.inf
    u = x.upper()
    f = float(u)
    if not math.isfinite(f):
        return math.inf  # beyond the float range
    while not _exact(f) >= u:  # both exact: the comparison is decisive
        f = math.nextafter(f, math.inf)
        if math.isinf(f):
            return f
    return f


def float_down(x: arb) -> float:
    """Largest-ish float ≤ every point of the ball ``x`` (``-inf`` if not finite)."""
    if not x.is_finite():
        return -math.inf
    lo = x.lower()
    f = float(lo)
    if not math.isfinite(f):
        return -math.inf
    while not _exact(f) <= lo:
        f = math.nextafter(f, -math.inf)
        if math.isinf(f):
            return f
    return f


def decimal_up(v: float, digits: int = 17) -> str:
    """A decimal string ≥ the float ``v`` (``v`` rounded toward +∞ to ``digits`` digits)."""
    if not math.isfinite(v):
        return "inf" if v > 0 else ("-inf" if v < 0 else "nan")
    d = Context(prec=digits, rounding=ROUND_CEILING).plus(Decimal(v))
    return _plain(d)


def _decimal_down(v: float, digits: int = 17) -> str:
    if not math.isfinite(v):
        return "-inf" if v < 0 else "inf"
    return _plain(Context(prec=digits, rounding=ROUND_FLOOR).plus(Decimal(v)))


def _plain(d: Decimal) -> str:
    s = format(d, "f") if -30 < d.adjusted() < 30 else str(d)
    if "." in s and "e" not in s.lower():
        s = s.rstrip("0").rstrip(".") or "0"
    return s


# ---------------------------------------------------------------------------
# Exact-range interval primitives on arb balls
# ---------------------------------------------------------------------------

_ZERO = arb(0)
_ONE = arb(1)
_UNIT = arb(0, (1, 0))  # exactly [-1, 1]


def _nan() -> arb:
    return arb.nan()


def _finite(b: arb) -> bool:
    return b.is_finite()


def _monotone(fn: Callable[[arb], arb], b: arb) -> arb:
    """Range of a monotone fn on the ball: fn at the two exact end points, joined."""
    if b.is_exact():
        return fn(b)
    return fn(b.lower()).union(fn(b.upper()))


def _may_contain(lo: float, hi: float, offset: float, period: float) -> bool:
    """Might [lo, hi] contain offset + j·period for an integer j?  (Errs towards True.)"""
    if not (abs(lo) < 1e12 and abs(hi) < 1e12):
        return True
    a = (lo - offset) / period
    b = (hi - offset) / period
    a -= 1e-9 * (1.0 + abs(a))
    b += 1e-9 * (1.0 + abs(b))
    return math.ceil(a) <= math.floor(b)


_TWO_PI = 2.0 * math.pi


def _periodic(b: arb, f, peak: float) -> arb:
    """Range of f = cos or sin (period 2π, +1 at ``peak``, −1 at ``peak + π``) over the ball b:
    the end-point values, and ±1 wherever a maximum or minimum may lie inside."""
    if not _finite(b):
        return _nan()
    if b.is_exact():
        return f(b)
    lo, hi = b.lower(), b.upper()
    flo, fhi = float(lo), float(hi)
    if fhi - flo >= 6.28:
        return arb(_UNIT)
    r = f(lo).union(f(hi))
    if _may_contain(flo, fhi, peak, _TWO_PI):
        r = r.union(_ONE)
    if _may_contain(flo, fhi, peak - math.pi, _TWO_PI):
        if r.upper() >= 1:
            return arb(_UNIT)  # exactly [-1, 1] (a union would round the radius up)
        r = r.union(-_ONE)
    return r


def _cos(b: arb) -> arb:
    return _periodic(b, arb.cos, 0.0)


def _sin(b: arb) -> arb:
    return _periodic(b, arb.sin, 0.5 * math.pi)


def _recip(b: arb) -> arb:
    if not _finite(b):
        return _nan()
    lo, hi = b.lower(), b.upper()
    if not (lo > 0 or hi < 0):
        return _nan()  # division by a ball containing 0
    return _monotone(lambda t: 1 / t, b)


def _sqrt(b: arb) -> arb:
    if not _finite(b) or not b.lower() >= 0:
        return _nan()
    return _monotone(lambda t: t.sqrt(), b)


def _ipow(b: arb, n: int) -> arb:
    """b**n for an integer n, exact range (even powers are ≥ 0, negative n via 1/b^|n|)."""
    if not _finite(b):
        return _nan()
    if n == 0:
        return arb(1)
    if n < 0:
        return _recip(_ipow(b, -n))
    if n == 1:
        return b
    if b.is_exact():
        return b**n
    lo, hi = b.lower(), b.upper()
    r = (lo**n).union(hi**n)
    if n % 2 == 0:
        if lo < 0 < hi:
            r = r.union(_ZERO)
        r = r.nonnegative_part()  # even powers are ≥ 0: keep the ball's lower end ≥ 0
    return r


def _sq(b: arb) -> arb:
    return _ipow(b, 2)


# ---------------------------------------------------------------------------
# Interval arithmetic with exact Arb end points (used by the sympy compiler)
# ---------------------------------------------------------------------------
#
# An interval is a pair (lo, hi) of *exact* arbs (radius 0) or None (indeterminate).
# Each operation evaluates Arb at the end points and keeps the lower end of the lower
# result and the upper end of the upper one: directed rounding, and no rounding at all
# when the end-point arithmetic is exact.  Unlike a ball (whose 30-bit radius is rounded
# up by every operation), an interval such as 1 - x on x ∈ [1/2, 1] is exactly [0, 1/2],
# so sqrt(1 - x), asin(x) or log(x) stay defined on boxes touching D's edges.



def _dn(z: arb) -> arb:
    return z if z.is_exact() else z.lower()


def _upr(z: arb) -> arb:
    return z if z.is_exact() else z.upper()


def _iv(lo: arb, hi: arb):
    """(lower end of lo, upper end of hi), or None if not finite."""
    if not (lo.is_finite() and hi.is_finite()):
        return None
    return (_dn(lo), _upr(hi))


def iv_from_ball(b: arb):
    if not b.is_finite():
        return None
    return (b.lower(), b.upper())


def iv_to_ball(v) -> arb:
    if v is None:
        return arb.nan()
    lo, hi = v
    return lo if lo == hi else lo.union(hi)


_IV_ZERO = (arb(0), arb(0))
_IV_ONE = (arb(1), arb(1))
_IV_UNIT = (arb(-1), arb(1))


def _iv_inc(f: Callable[[arb], arb], v):
    """Range of an increasing f."""
    if v is None:
        return None
    lo, hi = v
    flo = f(lo)
    return _iv(flo, flo if lo == hi else f(hi))


def _iv_dec(f: Callable[[arb], arb], v):
    if v is None:
        return None
    lo, hi = v
    fhi = f(hi)
    return _iv(fhi, fhi if lo == hi else f(lo))


def _iv_hull(*vs):
    if any(v is None for v in vs):
        return None
    return (min(v[0] for v in vs), max(v[1] for v in vs))


def iv_add(*vs):
    if any(v is None for v in vs):
        return None
    lo, hi = vs[0]
    for a, b in vs[1:]:
        lo = _dn(lo + a)
        hi = _upr(hi + b)
    return (lo, hi) if lo.is_finite() and hi.is_finite() else None


def _iv_mul2(u, v):
    a0, a1 = u
    b0, b1 = v
    if a0 == a1 and b0 == b1:
        p = a0 * b0
        return _iv(p, p)
    if a0 >= 0 and b0 >= 0:
        return _iv(a0 * b0, a1 * b1)
    if a0 == a1:
        p, q = a0 * b0, a0 * b1
    elif b0 == b1:
        p, q = a0 * b0, a1 * b0
    else:
        ps = (a0 * b0, a0 * b1, a1 * b0, a1 * b1)
        if not all(z.is_finite() for z in ps):
            return None
        return (min(_dn(z) for z in ps), max(_upr(z) for z in ps))
    if not (p.is_finite() and q.is_finite()):
        return None
    return (min(_dn(p), _dn(q)), max(_upr(p), _upr(q)))


def iv_mul(*vs):
    if any(v is None for v in vs):
        return None
    r = vs[0]
    for v in vs[1:]:
        r = _iv_mul2(r, v)
        if r is None:
            return None
    return r


def iv_recip(v):
    if v is None:
        return None
    lo, hi = v
    if not (lo > 0 or hi < 0):
        return None  # division by an interval containing 0
    return _iv_dec(lambda t: 1 / t, v)


def iv_ipow(v, n: int):
    """v**n for an integer n (exact range; even powers ≥ 0; n < 0 via the reciprocal)."""
    if v is None:
        return None
    if n == 0:
        return _IV_ONE
    if n < 0:
        return iv_recip(iv_ipow(v, -n))
    if n == 1:
        return v
    lo, hi = v
    if n % 2 == 1 or lo >= 0:
        return _iv_inc(lambda t: t**n, v)
    if hi <= 0:
        return _iv_dec(lambda t: t**n, v)
    a, b = lo**n, hi**n
    if not (a.is_finite() and b.is_finite()):
        return None
    return (arb(0), max(_upr(a), _upr(b)))


def iv_rpow(v, e: arb, positive: bool):
    """v**e, e a constant non-integer: needs v ≥ 0 (v > 0 if e < 0); monotone in v."""
    if v is None or not e.is_finite():
        return None
    lo = v[0]
    if not (lo >= 0 if positive else lo > 0):
        return None

    def f(t: arb) -> arb:
        return arb(0) if t.is_zero() else t**e

    return _iv_inc(f, v) if positive else _iv_dec(f, v)


def iv_log(v):
    if v is None or not v[0] > 0:
        return None
    return _iv_inc(lambda t: t.log(), v)


def iv_sqrt(v):
    if v is None or not v[0] >= 0:
        return None
    return _iv_inc(lambda t: t.sqrt(), v)


def iv_exp(v):
    return _iv_inc(lambda t: t.exp(), v)


def iv_pow_general(b, e):
    """b**e = exp(e log b) for a non-constant exponent: needs b > 0."""
    return iv_exp(iv_mul(e, iv_log(b)))


def _floats(v) -> tuple[float, float]:
    return float(v[0]), float(v[1])


def _iv_periodic(v, f, peak: float):
    """Interval range of f = cos or sin (+1 at ``peak``, −1 at ``peak + π``, period 2π)."""
    if v is None:
        return None
    flo, fhi = _floats(v)
    if fhi - flo >= 6.28:
        return _IV_UNIT
    r = _iv_hull(_iv_inc(f, (v[0], v[0])), _iv_inc(f, (v[1], v[1])))
    if r is None:
        return None
    lo, hi = r
    if _may_contain(flo, fhi, peak, _TWO_PI):
        hi = arb(1)
    if _may_contain(flo, fhi, peak - math.pi, _TWO_PI):
        lo = arb(-1)
    return (lo, hi)


def iv_cos(v):
    return _iv_periodic(v, arb.cos, 0.0)


def iv_sin(v):
    return _iv_periodic(v, arb.sin, 0.5 * math.pi)


def iv_tan(v):
    if v is None:
        return None
    flo, fhi = _floats(v)
    if fhi - flo >= 3.1 or _may_contain(flo, fhi, 0.5 * math.pi, math.pi):
        return None  # may contain a pole
    return _iv_inc(lambda t: t.tan(), v)


def iv_cosh(v):
    if v is None:
        return None
    lo, hi = v
    if lo >= 0:
        return _iv_inc(lambda t: t.cosh(), v)
    if hi <= 0:
        return _iv_dec(lambda t: t.cosh(), v)
    a, b = lo.cosh(), hi.cosh()
    if not (a.is_finite() and b.is_finite()):
        return None
    return (arb(1), max(_upr(a), _upr(b)))


def _in(v, lo_ok: Callable[[arb], bool], hi_ok: Callable[[arb], bool]) -> bool:
    return v is not None and lo_ok(v[0]) and hi_ok(v[1])


def iv_asin(v):
    return _iv_inc(lambda t: t.asin(), v) if _in(v, lambda a: a >= -1, lambda b: b <= 1) else None


def iv_acos(v):
    return _iv_dec(lambda t: t.acos(), v) if _in(v, lambda a: a >= -1, lambda b: b <= 1) else None


def iv_atanh(v):
    return _iv_inc(lambda t: t.atanh(), v) if _in(v, lambda a: a > -1, lambda b: b < 1) else None


def iv_acosh(v):
    return _iv_inc(lambda t: t.acosh(), v) if _in(v, lambda a: a >= 1, lambda b: True) else None


def iv_abs(v):
    if v is None:
        return None
    lo, hi = v
    if lo >= 0:
        return v
    if hi <= 0:
        return (-hi, -lo)
    return (arb(0), max(-lo, hi))


def iv_sign(v):
    if v is None:
        return None
    lo, hi = v
    if lo > 0:
        return _IV_ONE
    if hi < 0:
        return (arb(-1), arb(-1))
    return (arb(0) if lo >= 0 else arb(-1), arb(0) if hi <= 0 else arb(1))


def iv_heaviside(v, h0=None):
    if v is None:
        return None
    lo, hi = v
    if lo > 0:
        return _IV_ONE
    if hi < 0:
        return _IV_ZERO
    r = (arb(0), arb(1))
    return r if h0 is None else _iv_hull(r, h0)


def iv_dirac(v, *order):
    if v is None:
        return None
    if v[0] > 0 or v[1] < 0:
        return _IV_ZERO
    return None


def iv_max(*vs):
    if any(v is None for v in vs):
        return None
    return (max(v[0] for v in vs), max(v[1] for v in vs))


def iv_min(*vs):
    if any(v is None for v in vs):
        return None
    return (min(v[0] for v in vs), min(v[1] for v in vs))


def _iv_method(name: str, increasing: bool = True):
    f = (lambda t: getattr(t, name)())
    return (lambda v: _iv_inc(f, v)) if increasing else (lambda v: _iv_dec(f, v))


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
        x = x if isinstance(x, arb) else _exact(x)
        nu = nu if isinstance(nu, arb) else _exact(nu)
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


def arb_evaluator(expr: sp.Expr, prec: int = DEFAULT_PREC) -> ArbFunction:
    """Compile a sympy expression in the symbols ``x`` and ``nu`` into an Arb function.

    Supported: numbers (Integer, Rational, Float exactly, pi, E, EulerGamma, Catalan,
    GoldenRatio), Add, Mul, Pow (integer, rational, real or non-constant exponent), exp,
    log, sin, cos, tan, cot, sec, csc, sinh, cosh, tanh, asinh, acosh, atanh, atan, asin,
    acos, sqrt (a Pow), Abs, sign, Heaviside, DiracDelta, Max, Min.  Symbols are matched
    by name (``x``, ``nu``, whatever their assumptions).  Anything else raises ValueError
    naming the node.  Constants are enclosed at ``prec`` bits; the evaluation runs at the
    caller's ``flint.ctx.prec`` (``rigorous_sup_abs`` sets it).
    """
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
            raise ValueError(f"unsupported symbol {node.name!r}: only x and nu are allowed")
        num = _number(node)
        if num is not None:
            return const_slot(num)
        if isinstance(node, sp.Add):
            return emit(iv_add, [visit(a) for a in node.args])
        if isinstance(node, sp.Mul):
            return emit(iv_mul, [visit(a) for a in node.args])
        if isinstance(node, sp.Pow):
            base, e = node.args
            b = visit(base)
            if isinstance(e, sp.Integer) or (
                isinstance(e, sp.Float) and float(e).is_integer() and abs(float(e)) < 2**31
            ):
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


# ---------------------------------------------------------------------------
# Branch and bound for sup |f| over D
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class SupBound:
    """Rigorous enclosure lower ≤ sup_D |f| ≤ upper.

    ``upper`` is a float ≥ the Arb upper end (``inf`` when some box's enclosure stayed
    infinite); ``lower`` is a float ≤ |f(argmax)|'s Arb lower end.  ``converged`` means
    upper ≤ (1 + tol_rel)·lower + tol_abs was reached within the box budget.
    """

    lower: float
    upper: float
    argmax: tuple[float, float]
    boxes: int
    converged: bool
    message: str = ""
    elapsed_s: float = 0.0

    @property
    def finite(self) -> bool:
        return math.isfinite(self.upper)

    @property
    def interval(self) -> tuple[float, float]:
        return (self.lower, self.upper)

    @property
    def upper_decimal(self) -> str:
        """Decimal string ≥ ``upper`` (exact input for the constants engine)."""
        return decimal_up(self.upper)

    @property
    def lower_decimal(self) -> str:
        return _decimal_down(self.lower)

    def to_json(self) -> dict:
        return {
            "lower": self.lower,
            "upper": self.upper,
            "upper_decimal": self.upper_decimal,
            "argmax": list(self.argmax),
            "boxes": self.boxes,
            "converged": self.converged,
            "message": self.message,
            "elapsed_s": self.elapsed_s,
        }


def rigorous_sup_abs(
    f_arb: ArbFn,
    B_nu: float,
    tol_rel: float = 1e-3,
    max_boxes: int = 200_000,
    *,
    tol_abs: float = 0.0,
    min_width: float = 2.0**-45,
    inf_min_width: float = 2.0**-24,
    max_infinite_boxes: int = 2048,
    prec: int = DEFAULT_PREC,
    hints: Sequence[tuple[float, float]] = (),
    time_limit_s: float | None = None,
) -> SupBound:
    """Branch and bound for sup |f| over D = [0, 1] × [-B_nu, B_nu].

    ``f_arb(x_ball, nu_ball)`` must return an arb ball containing f on the box.  Upper
    bound: the max over the current partition of the boxes' |f| upper ends (boxes whose
    upper end falls below the lower bound are dropped; their max is remembered).  Lower
    bound: the best Arb lower end of |f| at box centres, D's corners and ``hints``.  The
    box with the largest upper end is bisected along its longer side, widths normalised by
    D's (1 and 2·B_nu), until upper ≤ (1+tol_rel)·lower + tol_abs.  Boxes with an infinite
    enclosure come first, newest first (depth first).

    Stops unconverged when ``max_boxes`` evaluations or ``time_limit_s`` are used up (the
    upper bound is still valid), and with upper = inf when a box with an infinite
    enclosure is narrower than ``inf_min_width`` (normalised) or more than
    ``max_infinite_boxes`` such boxes are alive: f may be singular in D.
    """
    B_nu = float(B_nu)
    if not (math.isfinite(B_nu) and B_nu >= 0):
        raise ValueError(f"B_nu must be finite and >= 0, got {B_nu!r}")
    if not tol_rel >= 0 or not tol_abs >= 0:
        raise ValueError("tolerances must be >= 0")
    t0 = time.perf_counter()
    wnu = 2.0 * B_nu if B_nu > 0 else 1.0

    with arb_precision(prec):
        evals = 0
        best_lo = 0.0
        best_at = (0.0, 0.0)
        have_lower = False

        def point(xv: float, nv: float) -> None:
            nonlocal best_lo, best_at, have_lower
            v = f_arb(_exact(xv), _exact(nv))
            if v.is_finite():
                lo = float_down(v.abs_lower())
                if lo > best_lo or not have_lower:
                    best_lo, best_at, have_lower = max(lo, 0.0), (xv, nv), True

        def box_upper(b: tuple[float, float, float, float]) -> float:
            v = f_arb(interval_ball(b[0], b[1]), interval_ball(b[2], b[3]))
            if not v.is_finite():
                return math.inf
            return float_up(v.abs_upper())

        starts = [(xv, nv) for xv in (0.0, 0.5, 1.0) for nv in (-B_nu, 0.0, B_nu)]
        for xv, nv in [*starts, *hints]:
            if 0.0 <= xv <= 1.0 and -B_nu <= nv <= B_nu:
                point(float(xv), float(nv))
        root = (0.0, 1.0, -B_nu, B_nu)
        heap: list = []
        counter = 0
        u = box_upper(root)
        evals = 1
        heap.append((-u, counter, root))
        dropped_max = -math.inf  # max upper of discarded boxes (all ≤ the lower bound then)
        stuck_max = -math.inf  # boxes too small to split
        n_inf = 1 if math.isinf(u) else 0
        converged = False
        message = ""

        def current_upper() -> float:
            top = -heap[0][0] if heap else -math.inf
            return max(top, dropped_max, stuck_max, best_lo)

        while True:
            U = current_upper()
            if U <= (1.0 + tol_rel) * best_lo + tol_abs:
                converged = True
                break
            if not heap:  # only stuck boxes remain above the target
                message = f"boxes reached the minimum width {min_width:g} before the tolerance"
                break
            if evals >= max_boxes:
                message = f"box budget {max_boxes} used up"
                break
            if time_limit_s is not None and time.perf_counter() - t0 > time_limit_s:
                message = f"time limit {time_limit_s:g} s reached"
                break
            negu, _, b = heapq.heappop(heap)
            ub = -negu
            if ub <= best_lo:
                dropped_max = max(dropped_max, ub)
                continue
            xlo, xhi, nlo, nhi = b
            wx = xhi - xlo
            wn = (nhi - nlo) / wnu
            infinite = math.isinf(ub)
            if infinite:
                n_inf -= 1
            limit = inf_min_width if infinite else min_width
            if max(wx, wn) < limit:
                if infinite:
                    stuck_max = math.inf
                    message = (
                        f"enclosure stays infinite on the box x∈[{xlo:.17g}, {xhi:.17g}], "
                        f"ν∈[{nlo:.17g}, {nhi:.17g}]: f may be singular in D"
                    )
                    break
                stuck_max = max(stuck_max, ub)
                continue
            if wx >= wn:
                c = 0.5 * (xlo + xhi)
                kids = ((xlo, c, nlo, nhi), (c, xhi, nlo, nhi))
            else:
                c = 0.5 * (nlo + nhi)
                kids = ((xlo, xhi, nlo, c), (xlo, xhi, c, nhi))
            for k in kids:
                point(0.5 * (k[0] + k[1]), 0.5 * (k[2] + k[3]))
            for k in kids:
                uk = box_upper(k)
                evals += 1
                if uk <= best_lo:
                    dropped_max = max(dropped_max, uk)
                    continue
                counter += 1
                if math.isinf(uk):
                    # infinite boxes: newest first (depth first), so a genuine singularity
                    # reaches inf_min_width in ~2·log2(1/inf_min_width) splits
                    n_inf += 1
                    heapq.heappush(heap, (-uk, -counter, k))
                else:
                    heapq.heappush(heap, (-uk, counter, k))
            if n_inf > max_infinite_boxes:
                stuck_max = math.inf
                message = f"more than {max_infinite_boxes} boxes with infinite enclosures: f may be singular in D"
                break

        U = current_upper()
    if math.isinf(U):
        converged = False
        if not message:
            message = "infinite enclosure"
    return SupBound(
        lower=best_lo,
        upper=U,
        argmax=best_at,
        boxes=evals,
        converged=converged,
        message=message,
        elapsed_s=time.perf_counter() - t0,
    )


# ---------------------------------------------------------------------------
# Entire even functions sinc, C2, S3, Q3 on balls
# ---------------------------------------------------------------------------

_SERIES_T = 2.0  # |t| ≤ 2 (u = t² ≤ 4): Taylor series, all four functions decrease in |t|
_N_TERMS = 16


def _series_coeffs(kind: str) -> list[Fraction]:
    if kind == "C2":  # (1 - cos t)/t² = Σ (-1)^k t^{2k}/(2k+2)!
        return [Fraction((-1) ** k, math.factorial(2 * k + 2)) for k in range(_N_TERMS + 1)]
    if kind == "S3":  # (t - sin t)/t³ = Σ (-1)^k t^{2k}/(2k+3)!
        return [Fraction((-1) ** k, math.factorial(2 * k + 3)) for k in range(_N_TERMS + 1)]
    if kind == "Q3":  # (sin t - t cos t)/t³ = Σ (-1)^k (2k+2) t^{2k}/(2k+3)!
        return [Fraction((-1) ** k * (2 * k + 2), math.factorial(2 * k + 3)) for k in range(_N_TERMS + 1)]
    raise KeyError(kind)


_COEFFS = {k: _series_coeffs(k) for k in ("C2", "S3", "Q3")}
# Tail after _N_TERMS terms for u = t² ≤ 4: from term N on the terms alternate in sign and
# decrease in magnitude (ratio ≤ u·(2k+4)/((2k+2)(2k+4)(2k+5)) < 1), so by Leibniz the
# tail is at most the first omitted term, |c_N| u^N ≤ |c_N| 4^N.


def _coeff_balls() -> tuple[dict, dict]:
    with arb_precision(160):
        balls = {k: [arb(c.numerator) / c.denominator for c in cs] for k, cs in _COEFFS.items()}
        tails = {}
        for k, cs in _COEFFS.items():
            t = abs(cs[_N_TERMS]) * 4**_N_TERMS
            tails[k] = arb(0, float_up(arb(t.numerator) / t.denominator))
    return balls, tails


# Global bounds valid for all real t: 0 ≤ C2 ≤ 1/2, 0 ≤ S3 ≤ 1/6, |Q3| ≤ 1/3, -0.22 ≤ sinc ≤ 1.
_GLOBAL = {"C2": (0.0, 0.5), "S3": (0.0, 1.0 / 6.0), "Q3": (-1.0 / 3.0, 1.0 / 3.0), "sinc": (-0.22, 1.0)}


_COEFF_BALLS, _TAIL_BALLS = _coeff_balls()


def _series_point(kind: str, t: arb) -> arb:
    u = t * t
    c = _COEFF_BALLS[kind]
    r = c[_N_TERMS - 1]
    for k in range(_N_TERMS - 2, -1, -1):
        r = r * u + c[k]
    return r + _TAIL_BALLS[kind]


def _direct(kind: str, t: arb) -> arb:
    if kind == "sinc":
        return t.sinc()
    s, c = _sin(t), _cos(t)
    if kind == "C2":
        return (1 - c) * _recip(_sq(t))
    if kind == "S3":
        return (t - s) * _recip(_ipow(t, 3))
    if kind == "Q3":
        return (s - t * c) * _recip(_ipow(t, 3))
    raise KeyError(kind)


def _point(kind: str, t: arb) -> arb:
    if kind == "sinc":
        return t.sinc()
    if abs(t) <= _SERIES_T:
        return _series_point(kind, t)
    return _direct(kind, t)


def _even_fn(kind: str, b: arb) -> arb:
    """Range of an even entire function (sinc, C2, S3, Q3) on the ball b.

    On |t| ≤ 2 all four decrease in |t| (alternating-series argument on the derivative),
    so the range there is between the values at the two ends of |t|'s range; beyond
    that a direct ball evaluation intersected with the global bounds is used.
    """
    if not _finite(b):
        return _nan()
    lo, hi = b.lower(), b.upper()
    if lo >= 0:
        a, c = lo, hi
    elif hi <= 0:
        a, c = -hi, -lo
    else:
        a, c = _ZERO, (-lo).max(hi)
    g_lo, g_hi = _GLOBAL[kind]
    glob = _exact(g_lo).union(_exact(g_hi))
    two = arb(2)
    if c <= _SERIES_T:
        return _point(kind, a).union(_point(kind, c))
    if a >= _SERIES_T:
        r = _direct(kind, a.union(c))
        return r.intersection(glob) if r.is_finite() and r.overlaps(glob) else arb(glob)
    near = _point(kind, a).union(_point(kind, two))
    far = _direct(kind, two.union(c))
    far = far.intersection(glob) if far.is_finite() and far.overlaps(glob) else arb(glob)
    return near.union(far)


# ---------------------------------------------------------------------------
# Family: Chebyshev  β = A cos((γ+ν) arccos x)
# ---------------------------------------------------------------------------


def _theta(x: arb) -> arb:
    """θ = arccos x on the ball x ∩ [0, 1] (θ decreases in x: exact end points)."""
    if not _finite(x):
        return _nan()
    lo, hi = x.lower(), x.upper()
    if lo < 0:
        lo = arb(0)
    if hi > 1:
        hi = arb(1)
    if lo > hi:
        raise ValueError("x ball does not meet [0, 1]")
    if x.is_exact() and lo == hi:
        return lo.acos()
    return hi.acos().union(lo.acos())


def _cos_deriv(k: int, t: arb) -> arb:
    """cos^{(k)}(t) with exact range."""
    k %= 4
    return (_cos(t), -_sin(t), -_cos(t), _sin(t))[k]


def _sin_deriv(k: int, t: arb) -> arb:
    k %= 4
    return (_sin(t), _cos(t), -_sin(t), -_cos(t))[k]


class _Cheb:
    """Shared pieces for one (x, ν) box."""

    __slots__ = ("A", "m", "th", "t", "_c")

    def __init__(self, A: arb, gamma: arb, x: arb, nu: arb):
        self.A = A
        self.m = gamma + nu
        self.th = _theta(x)
        self.t = self.m * self.th
        self._c: dict = {}

    def get(self, key: str) -> arb:
        c = self._c
        if key not in c:
            if key == "cos":
                c[key] = _cos(self.t)
            elif key == "sin":
                c[key] = _sin(self.t)
            elif key.endswith("_t"):
                c[key] = _even_fn(key[:-2], self.t)
            elif key.endswith("_th"):
                c[key] = _even_fn(key[:-3], self.th)
            else:  # pragma: no cover
                raise KeyError(key)
        return c[key]


def chebyshev_beta_arb(gamma: float, amplitude: float = 5.0, max_nu_order: int = 3) -> dict[str, ArbFn]:
    """Arb functions (x_ball, nu_ball) → ball for the Chebyshev plant β = A cos((γ+ν) arccos x).

    Keys: ``beta, beta_x, beta_nu, beta_xnu`` (B̆), ``beta_xx, beta_nu2, beta_xxnu,
    beta_xnu2`` (for K), and ``beta_nu{k}`` = ∂_ν^k β, ``beta_xnu{k}`` = ∂_ν^k β_x for
    k ≤ ``max_nu_order`` (``beta_nu1``/``beta_xnu1`` are aliases).  Forms with sinc/C2/S3/Q3
    in θ = arccos x (module docstring): finite and tight at x = 1.  x is intersected
    with [0, 1], the domain of arccos.
    """
    g = float(gamma)
    a = float(amplitude)
    if not (math.isfinite(g) and math.isfinite(a)):
        raise ValueError("gamma and amplitude must be finite")
    G, A = _exact(g), _exact(a)

    def pieces(x, nu) -> _Cheb:
        x = x if isinstance(x, arb) else _exact(x)
        nu = nu if isinstance(nu, arb) else _exact(nu)
        return _Cheb(A, G, x, nu)

    def beta(x, nu):
        p = pieces(x, nu)
        return p.A * p.get("cos")

    def beta_nu(x, nu):
        p = pieces(x, nu)
        return -p.A * p.th * p.get("sin")

    def beta_x(x, nu):
        p = pieces(x, nu)
        return p.A * _sq(p.m) * p.get("sinc_t") * _recip(p.get("sinc_th"))

    def beta_xnu(x, nu):
        p = pieces(x, nu)
        return p.A * p.m * (p.get("sinc_t") + p.get("cos")) * _recip(p.get("sinc_th"))

    def beta_nu2(x, nu):
        p = pieces(x, nu)
        return -p.A * _sq(p.th) * p.get("cos")

    def beta_xnu2(x, nu):
        p = pieces(x, nu)
        return p.A * (2 * p.get("cos") - p.t * p.get("sin")) * _recip(p.get("sinc_th"))

    def _P(p: _Cheb) -> arb:
        m2 = _sq(p.m)
        return (
            m2 * p.get("Q3_t")
            - p.get("Q3_th")
            + m2 * _sq(p.th) * (p.get("S3_t") * p.get("C2_th") - p.get("C2_t") * p.get("S3_th"))
        )

    def beta_xx(x, nu):
        p = pieces(x, nu)
        return p.A * _sq(p.m) * _P(p) * _recip(_ipow(p.get("sinc_th"), 3))

    def beta_xxnu(x, nu):
        p = pieces(x, nu)
        inner = _P(p) + _sq(p.m) * p.get("sinc_th") * p.get("sinc_t") - p.get("Q3_th") * p.get("cos")
        return p.A * p.m * inner * _recip(_ipow(p.get("sinc_th"), 3))

    def nu_k(k: int) -> ArbFn:
        def f(x, nu):
            p = pieces(x, nu)
            return p.A * _ipow(p.th, k) * _cos_deriv(k, p.t)

        return f

    def x_nu_k(k: int) -> ArbFn:
        if k == 0:
            return beta_x
        if k == 1:
            return beta_xnu

        def f(x, nu):
            p = pieces(x, nu)
            num = p.m * _ipow(p.th, k - 1) * _sin_deriv(k, p.t) + k * _ipow(p.th, k - 2) * _sin_deriv(k - 1, p.t)
            return p.A * num * _recip(p.get("sinc_th"))

        return f

    out: dict[str, ArbFn] = {
        "beta": beta,
        "beta_x": beta_x,
        "beta_nu": beta_nu,
        "beta_xnu": beta_xnu,
        "beta_xx": beta_xx,
        "beta_nu2": beta_nu2,
        "beta_xxnu": beta_xxnu,
        "beta_xnu2": beta_xnu2,
    }
    aliases = {0: (beta, beta_x), 1: (beta_nu, beta_xnu), 2: (beta_nu2, beta_xnu2)}
    for k in range(0, max(int(max_nu_order), 2) + 1):
        out[f"beta_nu{k}"], out[f"beta_xnu{k}"] = aliases.get(k) or (nu_k(k), x_nu_k(k))
    return out


# ---------------------------------------------------------------------------
# Families given by sympy: exponential and arbitrary expressions
# ---------------------------------------------------------------------------

X_SYM = sp.Symbol("x", real=True)
NU_SYM = sp.Symbol("nu", real=True)


def _symbols_of(expr: sp.Expr) -> tuple[sp.Symbol, sp.Symbol]:
    """The expression's own x and nu symbols (matched by name), or the module's."""
    xs, ns = X_SYM, NU_SYM
    for s in expr.free_symbols:
        if s.name == "x":
            xs = s
        elif s.name == "nu":
            ns = s
        else:
            raise ValueError(f"unsupported symbol {s.name!r}: only x and nu are allowed")
    return xs, ns


def expression_beta_arb(expr: sp.Expr, max_nu_order: int = 3, prec: int = DEFAULT_PREC) -> dict[str, ArbFn]:
    """Arb functions for β given as a sympy expression: derivatives by ``sp.diff``, then compiled.

    Same keys as :func:`chebyshev_beta_arb`.  Compilation errors (unsupported nodes) are
    raised here, eagerly.
    """
    if not isinstance(expr, sp.Expr):
        raise ValueError(f"expected a sympy expression, got {type(expr).__name__}")
    xs, ns = _symbols_of(expr)
    wanted = dict(DERIVATIVES)
    for k in range(0, int(max_nu_order) + 1):
        wanted[f"beta_nu{k}"] = (0, k)
        wanted[f"beta_xnu{k}"] = (1, k)
    cache: dict[tuple[int, int], ArbFunction] = {}
    out: dict[str, ArbFn] = {}
    for name, (i, j) in wanted.items():
        if (i, j) not in cache:
            e = expr
            if i:
                e = sp.diff(e, xs, i)
            if j:
                e = sp.diff(e, ns, j)
            cache[(i, j)] = arb_evaluator(e, prec=prec)
        out[name] = cache[(i, j)]
    return out


def _exponential_expr(a0: float, a1: float, lam0: float, lam1: float) -> sp.Expr:
    r = [sp.Rational(float(v)) for v in (a0, a1, lam0, lam1)]  # exact binary values
    return (r[0] + r[1] * NU_SYM) * sp.exp((r[2] + r[3] * NU_SYM) * X_SYM)


def exponential_beta_arb(a0: float = 1.0, a1: float = 0.5, lam0: float = -1.0, lam1: float = 1.0,
                         max_nu_order: int = 3, prec: int = DEFAULT_PREC) -> dict[str, ArbFn]:
    """Arb functions for β = (a0 + a1 ν) e^{(lam0 + lam1 ν) x} (closed forms by sympy, exact parameters)."""
    for n, v in (("a0", a0), ("a1", a1), ("lam0", lam0), ("lam1", lam1)):
        if not math.isfinite(float(v)):
            raise ValueError(f"{n} must be finite, got {v!r}")
    return expression_beta_arb(_exponential_expr(a0, a1, lam0, lam1), max_nu_order=max_nu_order, prec=prec)


_EXP_DEFAULTS = {"a0": 1.0, "a1": 0.5, "lam0": -1.0, "lam1": 1.0}


def _normalise(family: str, params) -> tuple[str, dict]:
    if family == "chebyshev":
        p = dict(params or {})
        if "gamma" not in p:
            raise ValueError("chebyshev needs params['gamma']")
        unknown = set(p) - {"gamma", "amplitude"}
        if unknown:
            raise ValueError(f"unknown chebyshev params {sorted(unknown)}")
        return family, {"gamma": float(p["gamma"]), "amplitude": float(p.get("amplitude", 5.0))}
    if family == "exponential":
        p = dict(_EXP_DEFAULTS)
        given = dict(params or {})
        unknown = set(given) - set(p)
        if unknown:
            raise ValueError(f"unknown exponential params {sorted(unknown)}")
        p.update({k: float(v) for k, v in given.items()})
        return family, p
    if family == "expression":
        if isinstance(params, sp.Basic):
            e = params
        elif isinstance(params, Mapping):
            e = params.get("expr", params.get("beta"))
        else:
            e = None
        if not isinstance(e, sp.Expr):
            raise ValueError("expression family needs a sympy Expr (params=expr or params={'expr': expr})")
        return family, {"expr": e}
    raise ValueError(f"unknown family {family!r}; expected chebyshev, exponential or expression")


def family_functions(family: str, params, max_nu_order: int = 3, prec: int = DEFAULT_PREC) -> dict[str, ArbFn]:
    """Dispatch to :func:`chebyshev_beta_arb` / :func:`exponential_beta_arb` / :func:`expression_beta_arb`."""
    family, p = _normalise(family, params)
    if family == "chebyshev":
        return chebyshev_beta_arb(p["gamma"], p["amplitude"], max_nu_order=max_nu_order)
    if family == "exponential":
        return exponential_beta_arb(**p, max_nu_order=max_nu_order, prec=prec)
    return expression_beta_arb(p["expr"], max_nu_order=max_nu_order, prec=prec)


# ---------------------------------------------------------------------------
# B̆ and K
# ---------------------------------------------------------------------------


def _grad_norm(fx: ArbFn, fn: ArbFn) -> ArbFn:
    def g(x, nu):
        s = _sq(fx(x, nu)) + _sq(fn(x, nu))
        return _sqrt(s.nonnegative_part()) if s.is_finite() else _nan()

    return g


@dataclass(frozen=True)
class RigorousBounds:
    """Guaranteed B̆ = (B_β, B_βν, B_βx, B_βxν) and K on [0,1] × [-B_nu, B_nu].

    Each entry of ``sups`` (keys ``beta, beta_nu, beta_x, beta_xnu``) and ``lipschitz``
    (same keys: sup |∇f|₂) is a :class:`SupBound`; ``K`` combines the four Lipschitz
    enclosures (max of lowers, max of uppers).  Use :attr:`upper_strings` as the
    ``bounds`` argument of ``workbench.constants.constants``.
    """

    family: str
    params: tuple
    B_nu: float
    tol_rel: float
    sups: dict
    lipschitz: dict
    K: SupBound | None
    elapsed_s: float = 0.0

    @property
    def pairs(self) -> tuple[tuple[float, float], ...]:
        """((lower, upper) for B_β, B_βν, B_βx, B_βxν)."""
        return tuple(self.sups[n].interval for n in FUNCTIONS)

    @property
    def upper(self) -> tuple[float, float, float, float]:
        return tuple(self.sups[n].upper for n in FUNCTIONS)

    @property
    def upper_strings(self) -> tuple[str, str, str, str]:
        """Decimal strings ≥ the upper ends, in the constants engine's order."""
        return tuple(self.sups[n].upper_decimal for n in FUNCTIONS)

    @property
    def argmax(self) -> dict:
        return {n: self.sups[n].argmax for n in FUNCTIONS}

    @property
    def boxes(self) -> dict:
        out = {n: self.sups[n].boxes for n in FUNCTIONS}
        out.update({f"K_{n}": s.boxes for n, s in self.lipschitz.items()})
        return out

    @property
    def converged(self) -> bool:
        parts = list(self.sups.values()) + list(self.lipschitz.values())
        return all(s.converged for s in parts)

    @property
    def finite(self) -> bool:
        parts = list(self.sups.values()) + ([self.K] if self.K is not None else [])
        return all(s.finite for s in parts)

    @property
    def K_upper(self) -> float:
        return self.K.upper if self.K is not None else math.nan

    def to_json(self) -> dict:
        return {
            "family": self.family,
            "params": {k: (str(v) if isinstance(v, sp.Basic) else v) for k, v in self.params},
            "B_nu": self.B_nu,
            "tol_rel": self.tol_rel,
            "bounds_upper_strings": list(self.upper_strings),
            "sups": {n: s.to_json() for n, s in self.sups.items()},
            "lipschitz": {n: s.to_json() for n, s in self.lipschitz.items()},
            "K": None if self.K is None else self.K.to_json(),
            "converged": self.converged,
            "finite": self.finite,
            "elapsed_s": self.elapsed_s,
        }


def rigorous_bounds(
    family: str,
    params,
    B_nu: float,
    tol_rel: float = 1e-3,
    max_boxes: int = 200_000,
    *,
    lipschitz: bool = True,
    prec: int = DEFAULT_PREC,
    time_limit_s: float | None = None,
) -> RigorousBounds:
    """Rigorous B̆ and K for a plant family on D = [0, 1] × [-B_nu, B_nu].

    ``family``: ``"chebyshev"`` (params {"gamma", "amplitude"=5}), ``"exponential"``
    (params {"a0", "a1", "lam0", "lam1"}, defaults 1, .5, -1, 1) or ``"expression"``
    (params: a sympy Expr in x, nu, or {"expr": Expr}).  K is the max over f ∈
    {β, β_x, β_ν, β_xν} of sup_D sqrt(f_x² + f_ν²), bounded by branch and bound on that
    function directly (``lipschitz=False`` skips it).  ``max_boxes`` and
    ``time_limit_s`` apply to each of the (up to) eight searches.
    """
    t0 = time.perf_counter()
    fam, p = _normalise(family, params)
    fns = family_functions(fam, p, max_nu_order=2, prec=prec)
    kw = dict(tol_rel=tol_rel, max_boxes=max_boxes, prec=prec, time_limit_s=time_limit_s)
    sups = {n: rigorous_sup_abs(fns[n], B_nu, **kw) for n in FUNCTIONS}
    lips: dict = {}
    K = None
    if lipschitz:
        for n in FUNCTIONS:
            gx, gn = GRADIENTS[n]
            lips[n] = rigorous_sup_abs(_grad_norm(fns[gx], fns[gn]), B_nu, **kw)
        worst = max(lips.values(), key=lambda s: s.upper)
        K = SupBound(
            lower=max(s.lower for s in lips.values()),
            upper=max(s.upper for s in lips.values()),
            argmax=max(lips.values(), key=lambda s: s.lower).argmax,
            boxes=sum(s.boxes for s in lips.values()),
            converged=all(s.converged for s in lips.values()),
            message="; ".join(f"{n}: {s.message}" for n, s in lips.items() if s.message) or worst.message,
            elapsed_s=sum(s.elapsed_s for s in lips.values()),
        )
    return RigorousBounds(
        family=fam,
        params=tuple(sorted(p.items())),
        B_nu=float(B_nu),
        tol_rel=float(tol_rel),
        sups=sups,
        lipschitz=lips,
        K=K,
        elapsed_s=time.perf_counter() - t0,
    )


# ---------------------------------------------------------------------------
# ∂_ν^k β at sensor points over ν-intervals
# ---------------------------------------------------------------------------

# Allowance for numpy's float64 transcendental functions (sin, cos, exp): glibc and
# numpy's SIMD kernels are accurate to ≤ 4 ulp; we widen by 2^-44 (≈ 5.7e-14, i.e.
# ≥ 256 ulp of 1) absolute for sin/cos and relative for exp.  Arguments are kept below
# 2^20 in magnitude (beyond, the Arb path is used), where argument reduction is exact.
_LIBM_ABS = 2.0**-44
_LIBM_REL = 2.0**-44
_MAX_ARG = 2.0**20


@dataclass(frozen=True)
class TaylorEnclosure:
    """lo[k, i, j] ≤ ∂_ν^k β(s_j, ν) ≤ hi[k, i, j] for all ν in [nu_lo[i], nu_hi[i]]."""

    lo: np.ndarray
    hi: np.ndarray
    method: str

    def pair(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi), each of shape (n_intervals, n_sensors), for ∂_ν^k β."""
        return self.lo[k], self.hi[k]

    def __getitem__(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        return self.pair(k)

    @property
    def order(self) -> int:
        return self.lo.shape[0] - 1


def _fdown(a: np.ndarray) -> np.ndarray:
    return np.nextafter(a, -np.inf)


def _fup(a: np.ndarray) -> np.ndarray:
    return np.nextafter(a, np.inf)


def _fiv_mul(alo, ahi, blo, bhi):
    """Interval product, outward rounded (each float product is within ½ ulp)."""
    p = np.stack(np.broadcast_arrays(alo * blo, alo * bhi, ahi * blo, ahi * bhi))
    return _fdown(p.min(axis=0)), _fup(p.max(axis=0))


def _fiv_add(alo, ahi, blo, bhi):
    return _fdown(alo + blo), _fup(ahi + bhi)


def _cos_deriv_range(k: int, tlo: np.ndarray, thi: np.ndarray):
    """Range of cos^{(k)}(t) = cos(t + kπ/2) on [tlo, thi], widened for libm error."""
    k %= 4
    if k == 0:
        g = np.cos
        sgn = 1.0
    elif k == 1:
        g, sgn = np.sin, -1.0
    elif k == 2:
        g, sgn = np.cos, -1.0
    else:
        g, sgn = np.sin, 1.0
    v1 = sgn * g(tlo)
    v2 = sgn * g(thi)
    lo = np.minimum(v1, v2)
    hi = np.maximum(v1, v2)
    # extrema of cos(t + kπ/2) at t = jπ - kπ/2 with value (-1)^j
    a = tlo / np.pi + 0.5 * k
    b = thi / np.pi + 0.5 * k
    a = a - 1e-9 * (1.0 + np.abs(a))
    b = b + 1e-9 * (1.0 + np.abs(b))
    jmin = np.ceil(a)
    jmax = np.floor(b)
    has = jmin <= jmax
    two = jmax >= jmin + 1
    even_first = np.mod(jmin, 2.0) == 0.0
    # a single extremum j: value +1 if j even else -1; two or more: both
    hi = np.where(two | (has & even_first), 1.0, hi)
    lo = np.where(two | (has & ~even_first), -1.0, lo)
    return np.maximum(lo - _LIBM_ABS, -1.0), np.minimum(hi + _LIBM_ABS, 1.0)


def _theta_enclosure(s: np.ndarray, prec: int) -> tuple[np.ndarray, np.ndarray]:
    lo = np.empty_like(s)
    hi = np.empty_like(s)
    with arb_precision(prec):
        for j, sj in enumerate(s):
            th = _exact(float(sj)).acos()
            lo[j] = max(float_down(th), 0.0)
            hi[j] = float_up(th)
    return lo, hi


def _taylor_chebyshev_float(p: dict, s, nlo, nhi, order: int, prec: int):
    A = p["amplitude"]
    g = p["gamma"]
    th_lo, th_hi = _theta_enclosure(s, prec)
    th_lo, th_hi = th_lo[None, :], th_hi[None, :]
    mlo = _fdown(g + nlo)[:, None]
    mhi = _fup(g + nhi)[:, None]
    # t = m θ with θ ≥ 0: min at m_lo, max at m_hi (θ at either end)
    tlo = _fdown(np.minimum(mlo * th_lo, mlo * th_hi))
    thi = _fup(np.maximum(mhi * th_lo, mhi * th_hi))
    if np.any(np.abs(tlo) > _MAX_ARG) or np.any(np.abs(thi) > _MAX_ARG):
        return None
    n_int, n_s = nlo.shape[0], s.shape[0]
    LO = np.empty((order + 1, n_int, n_s))
    HI = np.empty((order + 1, n_int, n_s))
    pk_lo = np.ones_like(th_lo)  # θ^k
    pk_hi = np.ones_like(th_hi)
    for k in range(order + 1):
        if k:
            pk_lo, pk_hi = _fdown(pk_lo * th_lo), _fup(pk_hi * th_hi)  # θ ≥ 0: monotone
        clo, chi = _cos_deriv_range(k, tlo, thi)
        alo, ahi = _fiv_mul(A, A, pk_lo, pk_hi)
        LO[k], HI[k] = _fiv_mul(alo, ahi, clo, chi)
    return LO, HI


def _exp_dnu_natural(p: dict, S, NL, NH, k: int):
    """Natural float-interval extension of ∂_ν^k β = e^{λ x}[a (lam1 x)^k + k a1 (lam1 x)^{k-1}]."""
    a0, a1, l0, l1 = p["a0"], p["a1"], p["lam0"], p["lam1"]
    alo, ahi = _fiv_add(a0, a0, *_fiv_mul(a1, a1, NL, NH))
    llo, lhi = _fiv_add(l0, l0, *_fiv_mul(l1, l1, NL, NH))
    elo_arg, ehi_arg = _fiv_mul(llo, lhi, S, S)
    Elo = _fdown(np.exp(elo_arg) * (1.0 - _LIBM_REL))
    Ehi = _fup(np.exp(ehi_arg) * (1.0 + _LIBM_REL))
    ls_lo, ls_hi = _fiv_mul(l1, l1, S, S)
    c_lo, c_hi = np.ones_like(S), np.ones_like(S)  # (lam1 x)^k
    cm_lo, cm_hi = np.zeros_like(S), np.zeros_like(S)  # (lam1 x)^{k-1}
    for _ in range(k):
        cm_lo, cm_hi = c_lo, c_hi
        c_lo, c_hi = _fiv_mul(c_lo, c_hi, ls_lo, ls_hi)
    plo, phi = _fiv_mul(alo, ahi, c_lo, c_hi)
    if k:
        ka_lo, ka_hi = _fdown(np.float64(k * a1)), _fup(np.float64(k * a1))
        plo, phi = _fiv_add(plo, phi, *_fiv_mul(ka_lo, ka_hi, cm_lo, cm_hi))
    return _fiv_mul(plo, phi, Elo, Ehi)


def _taylor_exponential_float(p: dict, s, nlo, nhi, order: int):
    """Exact range (up to rounding): g = ∂_ν^k β = E(ν)·P(ν) with E = e^{λ(ν)x}, P affine,
    has g' = E·(lam1 x)^k·[lam1 x a(ν) + (k+1) a1]: at most one critical point
    ν* = (-(k+1) a1/(lam1 x) - a0)/a1.  The range is the hull of g at the two ends and,
    when ν* may lie inside, of g's natural extension on a tiny interval certainly holding ν*."""
    a0, a1, l0, l1 = p["a0"], p["a1"], p["lam0"], p["lam1"]
    S = s[None, :]
    NL = np.broadcast_to(nlo[:, None], (nlo.shape[0], s.shape[0]))
    NH = np.broadcast_to(nhi[:, None], NL.shape)
    big = np.abs(l0) + np.abs(l1) * np.maximum(np.abs(nlo), np.abs(nhi))
    if np.any(big > 700):
        return None
    LO = np.empty((order + 1,) + NL.shape)
    HI = np.empty((order + 1,) + NL.shape)
    ls = l1 * S
    for k in range(order + 1):
        lo1, hi1 = _exp_dnu_natural(p, S, NL, NL, k)
        lo2, hi2 = _exp_dnu_natural(p, S, NH, NH, k)
        lo, hi = np.minimum(lo1, lo2), np.maximum(hi1, hi2)
        if a1 != 0.0:
            with np.errstate(all="ignore"):
                q = (k + 1) * a1 / ls
                star = (-q - a0) / a1
                # float error of star: a few ulps of the magnitudes involved; take 1e-10
                delta = 1e-10 * (1.0 + (np.abs(q) + abs(a0)) / abs(a1))
            ok = (ls != 0.0) & np.isfinite(star) & np.isfinite(delta)
            clo = np.maximum(NL, np.where(ok, star - delta, np.inf))
            chi = np.minimum(NH, np.where(ok, star + delta, -np.inf))
            inside = ok & (clo <= chi)
            if np.any(inside):
                clo_s = np.where(inside, clo, NL)
                chi_s = np.where(inside, chi, NL)
                lo3, hi3 = _exp_dnu_natural(p, S, clo_s, chi_s, k)
                lo = np.where(inside, np.minimum(lo, lo3), lo)
                hi = np.where(inside, np.maximum(hi, hi3), hi)
        LO[k], HI[k] = lo, hi
    return LO, HI


def _taylor_arb(fns: dict, s, nlo, nhi, order: int, prec: int):
    n_int, n_s = nlo.shape[0], s.shape[0]
    LO = np.empty((order + 1, n_int, n_s))
    HI = np.empty((order + 1, n_int, n_s))
    with arb_precision(prec):
        xs = [_exact(float(v)) for v in s]
        for i in range(n_int):
            N = interval_ball(nlo[i], nhi[i])
            for k in range(order + 1):
                f = fns[f"beta_nu{k}"]
                for j, X in enumerate(xs):
                    v = f(X, N)
                    LO[k, i, j] = float_down(v)
                    HI[k, i, j] = float_up(v)
    return LO, HI


def beta_nu_taylor(
    family: str,
    params,
    s_points,
    nu_lo,
    nu_hi,
    order: int = 3,
    *,
    method: str = "auto",
    prec: int = DEFAULT_PREC,
) -> TaylorEnclosure:
    """Enclosures of ∂_ν^k β(s_j, ν), k = 0..order, for ν in each [nu_lo[i], nu_hi[i]].

    Returns a :class:`TaylorEnclosure` with ``lo``/``hi`` of shape
    (order+1, n_intervals, n_sensors); ``enc[k]`` is the (lo, hi) pair for ∂_ν^k β.

    ``method="auto"`` uses vectorised float64 interval arithmetic for the Chebyshev and
    exponential families: every float operation is rounded outward by one ulp
    (``nextafter``), θ_j = arccos s_j comes from Arb, and libm's sin/cos/exp are widened
    by 2^-44 (absolute for sin/cos, relative for exp), far above their ≤ 4-ulp error.
    For Chebyshev ∂_ν^k β = A θ^k cos^{(k)}(mθ) uses the exact range of cos^{(k)} on the
    interval of t = mθ (extrema detected with a conservative margin), so the enclosure is
    essentially tight.  ``method="arb"`` (and every ``expression``) evaluates the Arb
    functions ball by ball (about 10-30 µs per value).
    """
    fam, p = _normalise(family, params)
    s = np.asarray(s_points, dtype=float).reshape(-1)
    nlo = np.atleast_1d(np.asarray(nu_lo, dtype=float)).reshape(-1)
    nhi = np.atleast_1d(np.asarray(nu_hi, dtype=float)).reshape(-1)
    order = int(order)
    if order < 0:
        raise ValueError("order must be >= 0")
    if nlo.shape != nhi.shape:
        raise ValueError(f"nu_lo and nu_hi must have the same length, got {nlo.shape} and {nhi.shape}")
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(nlo)) and np.all(np.isfinite(nhi))):
        raise ValueError("sensor points and nu intervals must be finite")
    if np.any(s < 0) or np.any(s > 1):
        raise ValueError("sensor points must lie in [0, 1]")
    if np.any(nlo > nhi):
        raise ValueError("need nu_lo <= nu_hi")
    if method not in ("auto", "arb", "float"):
        raise ValueError(f"method must be auto, arb or float, got {method!r}")
    res = None
    if method in ("auto", "float") and fam in ("chebyshev", "exponential"):
        with np.errstate(all="ignore"):
            if fam == "chebyshev":
                res = _taylor_chebyshev_float(p, s, nlo, nhi, order, prec)
            else:
                res = _taylor_exponential_float(p, s, nlo, nhi, order)
        if res is not None and not (np.all(np.isfinite(res[0])) and np.all(np.isfinite(res[1]))):
            res = None
        if res is not None:
            return TaylorEnclosure(lo=res[0], hi=res[1], method="float")
        if method == "float":
            raise ValueError("float path unavailable for these arguments (overflow or huge arguments)")
    elif method == "float":
        raise ValueError(f"no float path for family {fam!r}")
    fns = family_functions(fam, p, max_nu_order=order, prec=prec)
    lo, hi = _taylor_arb(fns, s, nlo, nhi, order, prec)
    return TaylorEnclosure(lo=lo, hi=hi, method="arb")
