"""Exact float ↔ Arb conversions and directed rounding of Arb balls to floats and decimals.

What it proves: :func:`exact_arb` and :func:`interval_ball` turn floats into Arb balls with no
rounding (floats are dyadic); :func:`float_up` / :func:`float_down` return the tightest-ish
float ≥ / ≤ every point of a ball (an exact comparison loop); :func:`upper` / :func:`lower` /
:func:`abs_upper` return a float at most one ulp looser, without the loop (the kernel series' hot
path); :func:`decimal_up` / :func:`decimal_down` round a float to a decimal string toward ±∞.

What it assumes: only Arb's own guarantee (every ball contains the exact result; ``upper()``
and ``lower()`` of a ball are exact) and IEEE-754 binary64 (``float()`` of an exact Arb
rounds to nearest; ``nextafter`` is exact).  :func:`working_precision` sets Arb's precision
and series length inside a block only.
"""

from __future__ import annotations

import contextlib
import math
from decimal import ROUND_CEILING, ROUND_FLOOR, Context, Decimal
from fractions import Fraction
from typing import Iterator

import numpy as np
from flint import arb, ctx


def exact_arb(v: float) -> arb:
    """The float ``v`` as an exact arb (mantissa/exponent tuple, no rounding)."""
    n, d = float(v).as_integer_ratio()
    return arb((n, 1 - d.bit_length()))


def dyadic(q: Fraction) -> tuple[int, int]:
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
        return exact_arb(a)
    m = 0.5 * a + 0.5 * b  # not 0.5 (a + b): that overflows for a, b near the float maximum
    fm = Fraction(m)
    r = max(fm - Fraction(a), Fraction(b) - fm)
    return arb(dyadic(fm), dyadic(r))


def is_interval_param(v) -> bool:
    """Whether a plant parameter value is an interval ``(lo, hi)`` (a family box's parameter,
    :mod:`workbench.certify.family`) rather than one float."""
    return isinstance(v, tuple) and len(v) == 2


def param_arb(v) -> arb:
    """A plant parameter as an Arb ball: a float exactly, an interval ``(lo, hi)`` as the ball
    :func:`interval_ball` (lo, hi) — which contains every value of the box, so whatever is
    computed from it in ball arithmetic holds for every plant of the box (inclusion)."""
    if is_interval_param(v):
        return interval_ball(float(v[0]), float(v[1]))
    return exact_arb(float(v))


def param_bounds(v) -> tuple[float, float]:
    """(lo, hi) of a plant parameter: (v, v) for a float."""
    return (float(v[0]), float(v[1])) if is_interval_param(v) else (float(v), float(v))


def float_up(x: arb) -> float:
    """Smallest-ish float ≥ every point of the ball ``x`` (``inf`` if not finite)."""
    if not x.is_finite():
        return math.inf
    u = x.upper()
    f = float(u)
    if not math.isfinite(f):
        return math.inf  # beyond the float range
    while not exact_arb(f) >= u:  # both exact: the comparison is decisive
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
    while not exact_arb(f) <= lo:
        f = math.nextafter(f, -math.inf)
        if math.isinf(f):
            return f
    return f


def decimal_up(v: float, digits: int = 17) -> str:
    """A decimal string ≥ the float ``v`` (``v`` rounded toward +∞ to ``digits`` digits)."""
    if not math.isfinite(v):
        return "inf" if v > 0 else ("-inf" if v < 0 else "nan")
    d = Context(prec=digits, rounding=ROUND_CEILING).plus(Decimal(v))
    return plain_decimal(d)


def decimal_down(v: float, digits: int = 17) -> str:
    if not math.isfinite(v):
        return "-inf" if v < 0 else "inf"
    return plain_decimal(Context(prec=digits, rounding=ROUND_FLOOR).plus(Decimal(v)))


def plain_decimal(d: Decimal) -> str:
    s = format(d, "f") if -30 < d.adjusted() < 30 else str(d)
    if "." in s and "e" not in s.lower():
        s = s.rstrip("0").rstrip(".") or "0"
    return s


@contextlib.contextmanager
def working_precision(prec: int, cap: int) -> Iterator[None]:
    """Set ``flint.ctx.prec`` (bits) and ``flint.ctx.cap`` (series length) inside the block only."""
    old_prec, old_cap = ctx.prec, ctx.cap
    try:
        ctx.prec = int(prec)
        ctx.cap = int(cap)
        yield
    finally:
        ctx.prec = old_prec
        ctx.cap = old_cap


def upper(x: arb) -> float:
    """A float ≥ every point of the ball ``x`` (+inf if ``x`` is not finite)."""
    if not x.is_finite():
        return float("inf")
    u = x.upper()  # exact (radius 0)
    f = float(u.mid())  # round to nearest: |f − u| ≤ ulp/2
    if not np.isfinite(f):
        return float("inf")
    return float(np.nextafter(f, np.inf))


def lower(x: arb) -> float:
    """A float ≤ every point of the ball ``x`` (−inf if ``x`` is not finite)."""
    return -upper(-x)


def abs_upper(x: arb) -> float:
    """A float ≥ |y| for every y in the ball ``x``."""
    return upper(x.abs_upper())
