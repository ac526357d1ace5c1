"""Exact-range arithmetic on Arb balls and on intervals with exact Arb end points.

What it proves: each ``ball_*`` function returns a ball containing f(t) for every t in its
argument ball (monotone pieces at the exact end points; cos/sin add ±1 where an extremum may
lie inside); each ``iv_*`` function maps an interval (lo, hi) of exact Arbs to one containing
every value of the operation over it, with directed rounding (no rounding at all where the
end-point arithmetic is exact).  Outside a function's real domain (log of an interval reaching
≤ 0, a division by one containing 0, a possible pole of tan, asin beyond [−1, 1], …) the result
is the indeterminate ball ``nan`` / ``None``, never a number.

What it assumes: Arb's own guarantee (python-flint: every operation returns a ball containing
the exact result; ``lower()`` / ``upper()`` are exact) and the monotonicity and periodicity of
the elementary functions on the stated pieces.
"""

from __future__ import annotations

import math
from typing import Callable

from flint import arb


ARB_ZERO = arb(0)
ARB_ONE = arb(1)
ARB_UNIT = arb(0, (1, 0))  # exactly [-1, 1]


def ball_nan() -> arb:
    return arb.nan()


def ball_finite(b: arb) -> bool:
    return b.is_finite()


def ball_monotone(fn: Callable[[arb], arb], b: arb) -> arb:
    """Range of a monotone fn on the ball: fn at the two exact end points, joined."""
    if b.is_exact():
        return fn(b)
    return fn(b.lower()).union(fn(b.upper()))


def may_contain_period(lo: float, hi: float, offset: float, period: float) -> bool:
    """Might [lo, hi] contain offset + j·period for an integer j?  (Errs towards True.)"""
    if not (abs(lo) < 1e12 and abs(hi) < 1e12):
        return True
    a = (lo - offset) / period
    b = (hi - offset) / period
    a -= 1e-9 * (1.0 + abs(a))
    b += 1e-9 * (1.0 + abs(b))
    return math.ceil(a) <= math.floor(b)


_TWO_PI = 2.0 * math.pi


def ball_periodic(b: arb, f, peak: float) -> arb:
    """Range of f = cos or sin (period 2π, +1 at ``peak``, −1 at ``peak + π``) over the ball b:
    the end-point values, and ±1 wherever a maximum or minimum may lie inside."""
    if not ball_finite(b):
        return ball_nan()
    if b.is_exact():
        return f(b)
    lo, hi = b.lower(), b.upper()
    flo, fhi = float(lo), float(hi)
    if fhi - flo >= 6.28:
        return arb(ARB_UNIT)
    r = f(lo).union(f(hi))
    if may_contain_period(flo, fhi, peak, _TWO_PI):
        r = r.union(ARB_ONE)
    if may_contain_period(flo, fhi, peak - math.pi, _TWO_PI):
        if r.upper() >= 1:
            return arb(ARB_UNIT)  # exactly [-1, 1] (a union would round the radius up)
        r = r.union(-ARB_ONE)
    return r


def ball_cos(b: arb) -> arb:
    return ball_periodic(b, arb.cos, 0.0)


def ball_sin(b: arb) -> arb:
    return ball_periodic(b, arb.sin, 0.5 * math.pi)


def ball_recip(b: arb) -> arb:
    if not ball_finite(b):
        return ball_nan()
    lo, hi = b.lower(), b.upper()
    if not (lo > 0 or hi < 0):
        return ball_nan()  # division by a ball containing 0
    return ball_monotone(lambda t: 1 / t, b)


def ball_sqrt(b: arb) -> arb:
    if not ball_finite(b) or not b.lower() >= 0:
        return ball_nan()
    return ball_monotone(lambda t: t.sqrt(), b)


def ball_ipow(b: arb, n: int) -> arb:
    """b**n for an integer n, exact range (even powers are ≥ 0, negative n via 1/b^|n|)."""
    if not ball_finite(b):
        return ball_nan()
    if n == 0:
        return arb(1)
    if n < 0:
        return ball_recip(ball_ipow(b, -n))
    if n == 1:
        return b
    if b.is_exact():
        return b**n
    lo, hi = b.lower(), b.upper()
    r = (lo**n).union(hi**n)
    if n % 2 == 0:
        if lo < 0 < hi:
            r = r.union(ARB_ZERO)
        r = r.nonnegative_part()  # even powers are ≥ 0: keep the ball's lower end ≥ 0
    return r


def ball_sq(b: arb) -> arb:
    return ball_ipow(b, 2)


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


def iv_inc(f: Callable[[arb], arb], v):
    """Range of an increasing f."""
    if v is None:
        return None
    lo, hi = v
    flo = f(lo)
    return _iv(flo, flo if lo == hi else f(hi))


def iv_dec(f: Callable[[arb], arb], v):
    if v is None:
        return None
    lo, hi = v
    fhi = f(hi)
    return _iv(fhi, fhi if lo == hi else f(lo))


def iv_hull(*vs):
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
    return iv_dec(lambda t: 1 / t, v)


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
        return iv_inc(lambda t: t**n, v)
    if hi <= 0:
        return iv_dec(lambda t: t**n, v)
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

    return iv_inc(f, v) if positive else iv_dec(f, v)


def iv_log(v):
    if v is None or not v[0] > 0:
        return None
    return iv_inc(lambda t: t.log(), v)


def iv_sqrt(v):
    if v is None or not v[0] >= 0:
        return None
    return iv_inc(lambda t: t.sqrt(), v)


def iv_exp(v):
    return iv_inc(lambda t: t.exp(), v)


def iv_pow_general(b, e):
    """b**e = exp(e log b) for a non-constant exponent: needs b > 0."""
    return iv_exp(iv_mul(e, iv_log(b)))


def _floats(v) -> tuple[float, float]:
    return float(v[0]), float(v[1])


def iv_periodic(v, f, peak: float):
    """Interval range of f = cos or sin (+1 at ``peak``, −1 at ``peak + π``, period 2π)."""
    if v is None:
        return None
    flo, fhi = _floats(v)
    if fhi - flo >= 6.28:
        return _IV_UNIT
    r = iv_hull(iv_inc(f, (v[0], v[0])), iv_inc(f, (v[1], v[1])))
    if r is None:
        return None
    lo, hi = r
    if may_contain_period(flo, fhi, peak, _TWO_PI):
        hi = arb(1)
    if may_contain_period(flo, fhi, peak - math.pi, _TWO_PI):
        lo = arb(-1)
    return (lo, hi)


def iv_cos(v):
    return iv_periodic(v, arb.cos, 0.0)


def iv_sin(v):
    return iv_periodic(v, arb.sin, 0.5 * math.pi)


def iv_tan(v):
    if v is None:
        return None
    flo, fhi = _floats(v)
    if fhi - flo >= 3.1 or may_contain_period(flo, fhi, 0.5 * math.pi, math.pi):
        return None  # may contain a pole
    return iv_inc(lambda t: t.tan(), v)


def iv_cosh(v):
    if v is None:
        return None
    lo, hi = v
    if lo >= 0:
        return iv_inc(lambda t: t.cosh(), v)
    if hi <= 0:
        return iv_dec(lambda t: t.cosh(), v)
    a, b = lo.cosh(), hi.cosh()
    if not (a.is_finite() and b.is_finite()):
        return None
    return (arb(1), max(_upr(a), _upr(b)))


def _in(v, lo_ok: Callable[[arb], bool], hi_ok: Callable[[arb], bool]) -> bool:
    return v is not None and lo_ok(v[0]) and hi_ok(v[1])


def iv_asin(v):
    return iv_inc(lambda t: t.asin(), v) if _in(v, lambda a: a >= -1, lambda b: b <= 1) else None


def iv_acos(v):
    return iv_dec(lambda t: t.acos(), v) if _in(v, lambda a: a >= -1, lambda b: b <= 1) else None


def iv_atanh(v):
    return iv_inc(lambda t: t.atanh(), v) if _in(v, lambda a: a > -1, lambda b: b < 1) else None


def iv_acosh(v):
    return iv_inc(lambda t: t.acosh(), v) if _in(v, lambda a: a >= 1, lambda b: True) else None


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
    return r if h0 is None else iv_hull(r, h0)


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

