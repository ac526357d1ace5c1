"""Arb balls (python-flint): precision as a context manager, decisions, decimal strings.

Every sound number of the workbench is an Arb ball [mid ± rad] guaranteed to contain the
exact value.  Decisions on balls are three-valued (True / False / None = undecided: a ball
overlapping the threshold is never taken as false).  Numbers leave the program as decimal
strings rounded outward (any exponent; the gain-only constants reach 10^(10^23)) plus a
float log10.  Never set ``flint.ctx.prec`` by hand: use :func:`arb_precision`.
"""

from __future__ import annotations

import contextlib

import flint
from .errors import InputError


@contextlib.contextmanager
def arb_precision(bits: int):
    """Run the block at ``bits`` of Arb working precision, restoring the previous one after."""
    bits = int(bits)
    if bits < 2:
        raise InputError(f"Arb precision must be at least 2 bits, got {bits}")
    old = flint.ctx.prec
    flint.ctx.prec = bits
    try:
        yield bits
    finally:
        flint.ctx.prec = old


def current_precision() -> int:
    return int(flint.ctx.prec)


def decide_less(a, b):
    """Three-valued a < b for Arb balls: True, False, or None (overlap: undecided)."""
    if a < b:
        return True
    if a >= b:
        return False
    return None


def decimal_string(x, digits: int = 17) -> str:
    """The midpoint of ball ``x`` as a decimal string with ``digits`` significant digits."""
    return x.mid().str(digits, radius=False, more=True)


def _nudge(s: str, down: bool, digits: int) -> str:
    """Move the decimal string s one unit in its last (``digits``-th) place outward.

    Pure integer arithmetic on mantissa and exponent, so exponents of any size work.
    """
    text = s.strip().lower()
    neg = text.startswith("-")
    text = text.lstrip("+-")
    mant, _, exp = text.partition("e")
    e10 = int(exp) if exp else 0
    whole, _, frac = mant.partition(".")
    digits_str = (whole + frac).lstrip("0")
    if not digits_str:
        return s
    # value = int(digits_str) * 10^(e10 - len(frac))
    n = int(digits_str)
    scale = e10 - len(frac)
    extra = len(digits_str) - digits
    if extra < 0:  # pad to `digits` significant digits
        n *= 10 ** (-extra)
        scale += extra
        extra = 0
    ulp = 10**extra
    away = (not down) != neg  # move away from zero?
    n = n + ulp if away else n - ulp
    sign = "-" if neg else ""
    if n <= 0:
        return "0"
    d = str(n)
    e_out = scale + len(d) - 1
    return f"{sign}{d[0]}.{d[1:]}e{e_out:+d}"


def enclosure_strings(x, digits: int = 17) -> tuple[str, str]:
    """Decimal strings (lo, hi) with lo ≤ every point of the ball ≤ hi (rounded outward)."""
    lo = x.lower().str(digits, radius=False, more=True)
    hi = x.upper().str(digits, radius=False, more=True)
    return _nudge(lo, True, digits), _nudge(hi, False, digits)


def _log10_ball(x):
    return x.mid().log() / flint.arb(10).log()


def log10_of(x) -> float:
    """log₁₀ of a positive ball's midpoint as a float (±inf where log10 itself leaves double
    range, e.g. a gain-only constant of 10^(-10^308); :func:`log10_json` keeps it then)."""
    return float(_log10_ball(x).mid())


def log10_string(x, digits: int = 17) -> str:
    """log₁₀ of a positive ball's midpoint as a decimal string (any exponent)."""
    return _log10_ball(x).mid().str(digits, radius=False, more=True)


def log10_json(x):
    """log₁₀ for JSON: a float when it fits a double, else its decimal string (never ±inf)."""
    import math

    v = log10_of(x)
    return v if math.isfinite(v) else log10_string(x)


def quantity_json(x) -> dict:
    """A positive ball as the vocabulary's quantity object ``{"value": decimal string, "log10": ...}``
    (docs/vocabulary.md)."""
    return {"value": decimal_string(x), "log10": log10_json(x)}
