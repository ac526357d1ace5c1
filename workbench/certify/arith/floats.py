"""Rounding-safe float64 arithmetic: every outward-rounding primitive of the certifier.

What it proves
--------------
Each function returns floats that bound the *exact real* result of the operation it names,
for every member of its interval operands, in spite of floating-point rounding.  Intervals
are pairs ``(lo, hi)`` of float64 arrays (or scalars).

What it assumes (stated here once; every other module of ``certify`` relies on these)
-------------------------------------------------------------------------------------
A1. IEEE-754 binary64, round to nearest, unit roundoff u = 2^-53 (:data:`U`).  Elementwise
    +, −, ×, / (numpy's ufuncs) are correctly rounded, also in the subnormal range and on
    overflow, so the exact result lies between ``nextafter(r, −inf)`` and ``nextafter(r,
    +inf)`` of the computed r: the one-ulp outward widening of :func:`next_down` /
    :func:`next_up` and of :func:`fadd` … :func:`fcube`.
A2. BLAS matrix products compute each entry as a sum of the pairwise products in *some*
    order (with or without FMA): true of OpenBLAS/MKL dgemm; a Strassen-type algorithm
    would break it.  Then |fl(xᵀy) − xᵀy| ≤ γ_k |x|ᵀ|y| + k η with γ_k = k u/(1 − k u)
    (Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., SIAM 2002, §3.1);
    η = :data:`ETA` = 2^-1021 per term covers underflow, flush-to-zero included.
    Used by :func:`gamma_up` and :func:`mm_upper` (and the midpoint–radius products of
    :mod:`.intervals`, Rump, BIT 39 (1999) 534–554).
A3. libm: numpy's float64 ``exp`` and ``tanh`` are accurate to 8 ulp (:data:`LIBM_REL` =
    2^-49 relative plus :data:`LIBM_ABS` = 2^-1000 absolute, :func:`libm_enclosure`); its
    ``sin``, ``cos`` and ``exp`` of arguments below 2^20 in magnitude (:data:`LIBM_MAX_ARG`;
    argument reduction is exact there) are within :data:`LIBM_TRIG_ABS` = 2^-44 absolute
    (sin, cos) and :data:`LIBM_EXP_REL` = 2^-44 relative (exp), i.e. ≥ 256 ulp of 1.  This is
    the one ingredient that rests on an accuracy claim rather than on IEEE-754; it is
    measured against Arb in ``tests/certify/test_network_bounds.py``.
A4. Short computations on non-negative numbers: a chain of n correctly rounded sums and
    products of non-negative floats, computed c, of an exact e ≥ 0 satisfies
    e ≤ c (1 − u)^{−n}.  Two allowances cover it: :func:`up_nonneg` (×(1 + 2^-48), then one
    ulp up, per operation: > the ≤ 2^-53 relative error of each step, used by the branch
    and bound) and :func:`up_sum` (×(1 + 2·10^-10) + 10^-300 for n ≤ 10^6 in all, the
    absolute term covering gradual underflow, used by the kernel series); affine-form
    radii (< 1000 operations) use :func:`affine_radius` (×(1 + 2^-40) + 2^-1000, which
    dominates their own γ_n, Higham Lemma 3.1).
"""

from __future__ import annotations

import numpy as np


U = 2.0**-53  # A1: unit roundoff of binary64
ETA = 2.0**-1021  # A2: absolute error allowance per matrix-product term (underflow, incl. flush-to-zero)
LIBM_REL = 2.0**-49  # A3: exp/tanh, 8 ulp relative
LIBM_ABS = 2.0**-1000  # A3: ... plus an absolute allowance in the subnormal range
LIBM_TRIG_ABS = 2.0**-44  # A3: sin/cos, absolute
LIBM_EXP_REL = 2.0**-44  # A3: exp in the β Taylor forms, relative
LIBM_MAX_ARG = 2.0**20  # A3: arguments of sin/cos/exp kept below this (beyond: the Arb path)
UP_NONNEG = 1.0 + 2.0**-48  # A4: per-operation upward factor for non-negative sums/products
SUM_SLACK = 1.0 + 2e-10  # A4: (1 − u)^(−10^6) ≤ 1 + 1.2e−10
TINY = 1e-300  # A4: ≥ 10^7 operations × 2^-1075 of gradual underflow
AFFINE_FIN = 1.0 + 2.0**-40  # A4: affine-form radius factor
AFFINE_TINY = 2.0**-1000  # A4: ... and its absolute term


# ----------------------------------------------------------------------------- one ulp (A1)
SUCC_PHI = 2.0**-53 + 2.0**-105  # φ = u(1 + 2u) of Rump, Zimmermann, Boldo & Melquiond (BIT 49, 2009)
SUCC_ETA = 2.0**-1074  # η: the smallest subnormal
SUCC_EXACT_BELOW = 2.0**-1022  # the formula is exact outside [2^-1022, 2^-1020) in magnitude ...
SUCC_EXACT_ABOVE = 2.0**-1020  # ... and gives the float after the successor inside it
FAST_ULP_SIZE = 1024  # float64 arrays at least this large take the fast path


def _succ_pred(x, sign):
    """fl(x ± fl(fl(φ|x|) + η)) for a large float64 array, or None where it is not exactly
    ``nextafter(x, ±inf)`` (a NaN, an infinity the sum turns to NaN, or |x| in the narrow band
    [2^-1022, 2^-1020) where it is one float further out: then the caller takes ``nextafter``)."""
    with np.errstate(invalid="ignore", over="ignore"):
        a = np.abs(x)
        if np.any((a >= SUCC_EXACT_BELOW) & (a < SUCC_EXACT_ABOVE)):
            return None
        a *= SUCC_PHI
        a += SUCC_ETA
        if sign > 0:
            a += x
        else:
            np.subtract(x, a, out=a)
    if np.isnan(a).any():
        return None
    return a


def next_up(x):
    """The float above ``x`` (elementwise): ≥ the exact value of a correctly rounded result x.

    Exactly ``nextafter(x, +inf)``, bit for bit.  numpy's ``nextafter`` costs about 10 ns per
    element, so float64 arrays of :data:`FAST_ULP_SIZE` or more elements take Rump, Zimmermann,
    Boldo & Melquiond's successor in rounding to nearest, u = fl(x + e), e = fl(fl(φ|x|) + η),
    φ = 2^-53 + 2^-105, η = 2^-1074 (BIT Numer. Math. 49 (2009) 419–431, Algorithm 2), about
    6× cheaper; an array with an element in the band 2^-1022 ≤ |x| < 2^-1020, a NaN, or an
    infinity that the sum turns into NaN takes ``nextafter``.

    Soundness does not rest on the equality: u ≥ x⁺ := nextafter(x, +inf) for every finite x.
    A subnormal or zero x has gap x⁺ − x = η ≤ e.  A normal x, 2^E ≤ |x| < 2^(E+1), has gap
    g ≤ 2^(E−52), so g/2 ≤ 2^(E−53), and φ|x| ≥ 2^(E−53) + 2^(E−105).  For E ≥ −969 that bound
    is a float, so by monotonicity of rounding e ≥ 2^(E−53) + 2^(E−105) > g/2; for −1020 ≤ E <
    −969, fl(φ|x|) ≥ 2^(E−53) is subnormal and adding η to it is exact, so e ≥ 2^(E−53) + η >
    g/2 (E ≤ −1021 is the band, which takes nextafter).  So x + e lies past the midpoint of x
    and x⁺ and rounds to x⁺ or beyond.  Equality with x⁺ outside the band is the paper's
    result, and ``tests/certify/test_arith_exact.py`` checks it on every binade's edges and on
    random floats of every exponent (``--check`` replays need it).
    """
    if getattr(x, "size", 0) >= FAST_ULP_SIZE and x.dtype == np.float64:
        u = _succ_pred(x, +1)
        if u is not None:
            return u
    return np.nextafter(x, np.inf)


def next_down(x):
    """The float below ``x`` (elementwise): ≤ the exact value of a correctly rounded result x.

    Exactly ``nextafter(x, −inf)``; large float64 arrays take the predecessor
    fl(x − fl(fl(φ|x|) + η)) of the same paper (see :func:`next_up`).
    """
    if getattr(x, "size", 0) >= FAST_ULP_SIZE and x.dtype == np.float64:
        d = _succ_pred(x, -1)
        if d is not None:
            return d
    return np.nextafter(x, -np.inf)


# ----------------------------------------------------------------------------- intervals (A1)
def fadd(a, b):
    """[a] + [b] rounded outward."""
    return next_down(a[0] + b[0]), next_up(a[1] + b[1])


def fsub(a, b):
    """[a] − [b] rounded outward."""
    return next_down(a[0] - b[1]), next_up(a[1] - b[0])


def fmul(a, b):
    """[a]·[b] rounded outward (hull of the four end-point products, each within ½ ulp)."""
    p1 = a[0] * b[0]
    p2 = a[0] * b[1]
    p3 = a[1] * b[0]
    p4 = a[1] * b[1]
    lo = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))
    hi = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
    return next_down(lo), next_up(hi)


def fscale(c: float, a):
    """c·[a] for an exact float c, rounded outward."""
    if c >= 0:
        return next_down(c * a[0]), next_up(c * a[1])
    return next_down(c * a[1]), next_up(c * a[0])


def fsq(a):
    """[a]² (≥ 0; 0 when the interval straddles 0), rounded outward."""
    lo, hi = a
    l2 = lo * lo
    h2 = hi * hi
    straddle = (lo < 0) & (hi > 0)
    low = np.where(straddle, 0.0, np.maximum(next_down(np.minimum(l2, h2)), 0.0))
    return low, next_up(np.maximum(l2, h2))


def fcube(a):
    """[a]³: x³ is increasing; two roundings are covered by three ulps (|err| < 2.0001 u |x³|)."""
    lo, hi = a
    c_lo = lo * lo * lo
    c_hi = hi * hi * hi
    return next_down(next_down(next_down(c_lo))), next_up(next_up(next_up(c_hi)))


def midrad(lo, hi):
    """Any float midpoint and a radius rounded upward so that [lo, hi] ⊂ ⟨mid, rad⟩."""
    mid = 0.5 * lo + 0.5 * hi
    rad = next_up(np.maximum(mid - lo, hi - mid))
    return mid, np.maximum(rad, 0.0)


def outward(mid: np.ndarray, rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """[lo, hi] ⊇ [mid − rad, mid + rad] in floats (one ulp outward after rounding)."""
    lo = next_down(mid - rad)
    hi = next_up(mid + rad)
    return lo, hi


def scale_interval(lo: np.ndarray, hi: np.ndarray, c: float) -> tuple[np.ndarray, np.ndarray]:
    """[lo, hi]·c for a float c > 0, rounded outward."""
    return next_down(lo * c), next_up(hi * c)


def mag(iv) -> np.ndarray:
    """max |·| over the interval (its magnitude; +inf for a NaN end: never a false bound)."""
    lo, hi = iv
    m = np.maximum(np.abs(lo), np.abs(hi))
    return np.where(np.isnan(m), np.inf, m)


def mig(iv) -> np.ndarray:
    """min |·| over the interval (its mignitude; 0 if it contains 0 or has a NaN end)."""
    lo, hi = iv
    m = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))
    return np.where(np.isnan(m), 0.0, m)


# ----------------------------------------------------------------------------- products (A2)
def gamma_up(k: int) -> float:
    """k·2^-52 ≥ γ_k = k u / (1 − k u) (valid for k u ≤ 1/2)."""
    return k * 2.0**-52


def mm_upper(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """An upper bound of the exact product X Y of non-negative float matrices:
    X Y ≤ (fl(X Y) + k η)/(1 − γ_k) ≤ (fl(X Y) + k η)(1 + (k + 1) 2^-51), each step rounded up."""
    k = X.shape[-1]
    P = X @ Y
    P = next_up(P + k * ETA)
    return next_up(P * (1.0 + (k + 1) * 2.0**-51))  # ≥ 1/(1 − γ_k), exactly representable


# ----------------------------------------------------------------------------- libm (A3)
def libm_enclosure(y):
    """Enclosure of the exact value of a libm result y (exp, tanh): 8 ulp + 2^-1000."""
    a = np.abs(y) * LIBM_REL
    return next_down(next_down(y - a) - LIBM_ABS), next_up(next_up(y + a) + LIBM_ABS)


# ----------------------------------------------------------------------------- non-negative chains (A4)
def up_nonneg(x):
    """x·(1 + 2^-48), one ulp up: ≥ the exact result of one correctly rounded step on x ≥ 0."""
    return next_up(np.asarray(x, dtype=float) * UP_NONNEG)


def up_sum(v):
    """Slack for a short computation in floats on non-negative numbers (≤ 10^6 operations).

    Every float operation here is a sum or a product of non-negative numbers, each correctly
    rounded, so the computed value c of an exact quantity e ≥ 0 satisfies
    e ≤ c (1 − u)^{−n} ≤ c · SUM_SLACK (n ≤ 10^6), up to gradual underflow (≤ TINY).
    """
    return np.asarray(v, dtype=float) * SUM_SLACK + TINY


def affine_radius(e):
    """An affine form's error radius e, inflated for its own rounding (A4)."""
    return e * AFFINE_FIN + AFFINE_TINY


def spacing_abs(v):
    """|spacing(v)|: the error bound of the correctly rounded operation that produced v (A1)."""
    return np.abs(np.spacing(v))
