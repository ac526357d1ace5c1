"""Every rounding primitive of :mod:`workbench.certify.arith` against exact references, no slack.

Each case is chosen so that the exact result is *not* the rounded one (sums below an ulp,
products next to a power of two, subnormals and underflow, mixed-sign and very wide
intervals), and the check is an exact comparison: ``Fraction(float)`` against the exact
rational, or exact Arb balls (floats are dyadic).  A primitive that lost its outward
rounding by one ulp fails here (issue 19; ``make mutate`` breaks each one in turn).
"""

from __future__ import annotations

import math
from decimal import Decimal
from fractions import Fraction as F

import numpy as np
import pytest
from flint import arb, ctx

from workbench.certify.arith import floats as fl
from workbench.certify.arith.arb_float import (abs_upper, decimal_down, decimal_up, exact_arb, float_down, float_up,
                                              interval_ball, lower, upper)
from workbench.certify.arith.intervals import Enclosure, matmul

TINY = 5e-324  # the smallest subnormal, 2^-1074
BIG = 1.7e308
E52 = 2.0**-52

# intervals (lo, hi): wide, tiny, subnormal, mixed-sign, negative, near powers of two
INTERVALS = [
    (1.0, 1.0 + E52), (-1.0 - E52, 3.0), (-BIG, BIG), (-1e300, -1e-300), (TINY, 3 * TINY), (-TINY, TINY),
    (-7 * TINY, -2 * TINY), (0.1, 0.3), (-0.3, -0.1), (1.0 - 2.0**-53, 1.0 + E52), (2.0**-60, 1.0),
    (-2.0**-60, 1.0), (0.0, 0.0), (-1.0, -1.0), (1.0 / 3.0, 2.0 / 3.0), (2.0**-1022, 2.0**-1021),
]


def Fs(x):
    return F(float(x))


# ----------------------------------------------------------------------------- one ulp
@pytest.mark.parametrize("x", [0.0, -0.0, TINY, -TINY, 2.0**-1022, 1.0, -1.0, 1.0 - 2.0**-53, 0.1, 1e308, -BIG])
def test_next_up_and_down_are_the_adjacent_floats(x):
    u, d = fl.next_up(np.float64(x)), fl.next_down(np.float64(x))
    assert Fs(d) < F(x) < Fs(u)
    # nothing in between: the float one step back is x again (±0 compare equal)
    assert math.nextafter(float(u), -math.inf) == x and math.nextafter(float(d), math.inf) == x


def _ulp_stress_array(n=4096, seed=0):
    """≥ FAST_ULP_SIZE finite floats over every binade: zeros, subnormals, ± powers of two and
    their neighbours on both sides (the binade edges, where the gap halves), ±max."""
    rng = np.random.default_rng(seed)
    special = [0.0, -0.0, TINY, -TINY, 3 * TINY, 2.0**-1022, -2.0**-1022, 2.0**-1022 - TINY, BIG, -BIG,
               np.finfo(float).max, -np.finfo(float).max, 1.0, -1.0]
    p2 = 2.0 ** rng.integers(-1074, 1024, 600).astype(float)
    edges = np.concatenate([p2, np.nextafter(p2, 0.0), np.nextafter(p2, np.inf)])
    edges = np.concatenate([edges, -edges])
    mant = rng.uniform(-2, 2, n) * 2.0 ** rng.integers(-1074, 1023, n).astype(float)
    x = np.concatenate([np.array(special), edges, mant])
    x = x[np.isfinite(x)]
    assert x.size >= fl.FAST_ULP_SIZE
    return x


@pytest.mark.parametrize("seed", [0, 1])
def test_fast_next_up_and_down_are_nextafter_bit_for_bit(seed):
    """The large-array path (Rump et al.'s successor) equals nextafter on every element, the
    binade edges and the band where the formula alone would step one float too far included;
    and it is strictly outside x in exact rationals."""
    x = _ulp_stress_array(seed=seed)
    x = x[(np.abs(x) < 2.0**-1022) | (np.abs(x) >= 2.0**-1020)]  # the fast path on x alone
    band = np.linspace(2.0**-1022, 2.0**-1020, fl.FAST_ULP_SIZE)  # the formula's exception
    for arr in (x, np.concatenate([x, band]), np.concatenate([-band, x])):
        with np.errstate(over="ignore"):  # nextafter(±max) = ±inf
            u, d = fl.next_up(arr), fl.next_down(arr)
            np.testing.assert_array_equal(u, np.nextafter(arr, np.inf))
            np.testing.assert_array_equal(d, np.nextafter(arr, -np.inf))
    with np.errstate(over="ignore"):
        u, d = fl.next_up(x), fl.next_down(x)
    for i in range(0, x.size, 7):  # strictly outside x, in exact rationals where finite
        assert d[i] < x[i] < u[i]
        if math.isfinite(u[i]) and math.isfinite(d[i]):
            assert Fs(d[i]) < F(float(x[i])) < Fs(u[i])


def test_fast_next_up_and_down_special_values():
    """±inf and NaN in a large array: the same results as nextafter (never NaN from a number)."""
    x = np.linspace(-3.0, 3.0, 2 * fl.FAST_ULP_SIZE)
    for special in (np.inf, -np.inf, np.nan):
        y = x.copy()
        y[5] = special
        with np.errstate(over="ignore"):
            np.testing.assert_array_equal(fl.next_up(y), np.nextafter(y, np.inf))
            np.testing.assert_array_equal(fl.next_down(y), np.nextafter(y, -np.inf))
    # float32 takes nextafter (φ = 2^-53 + 2^-105 is below a float32 ulp)
    z = np.linspace(1.0, 2.0, 2 * fl.FAST_ULP_SIZE, dtype=np.float32)
    np.testing.assert_array_equal(fl.next_up(z), np.nextafter(z, np.float32(np.inf)))


# ----------------------------------------------------------------------------- interval ops
def _pairs():
    for a in INTERVALS:
        for b in INTERVALS[::3]:
            yield a, b


def _ends(a):
    return [F(a[0]), F(a[1])]


def _exact_hull(a, b, op):
    vals = [op(x, y) for x in _ends(a) for y in _ends(b)]
    return min(vals), max(vals)


def _finite(*vs):
    return all(math.isfinite(float(v)) for v in vs)


@pytest.mark.parametrize("name, op", [("fadd", lambda x, y: x + y), ("fsub", lambda x, y: x - y),
                                      ("fmul", lambda x, y: x * y)])
def test_binary_interval_ops_enclose_the_exact_range(name, op):
    f = getattr(fl, name)
    checked = 0
    with np.errstate(over="ignore", invalid="ignore"):
        for a, b in _pairs():
            lo, hi = f(tuple(np.float64(v) for v in a), tuple(np.float64(v) for v in b))
            if not _finite(lo, hi):
                continue  # an overflowed end is ±inf: not a bound to check exactly
            elo, ehi = _exact_hull(a, b, op)
            assert Fs(lo) <= elo and ehi <= Fs(hi), (name, a, b, lo, hi)
            checked += 1
    assert checked > 40


@pytest.mark.parametrize("name, a, b", [
    ("fadd", (1.0, 1.0), (2.0**-60, 2.0**-60)),  # 1 + 2^-60 is not a float: rounds to 1
    ("fadd", (-1.0, -1.0), (-2.0**-60, -2.0**-60)),
    ("fsub", (1.0, 1.0), (2.0**-60, 2.0**-60)),
    ("fsub", (-1.0, -1.0), (2.0**-60, 2.0**-60)),
    ("fmul", (1.0 + E52, 1.0 + E52), (1.0 - 2.0**-53, 1.0 - 2.0**-53)),  # 1 + 2^-53 − 2^-105 → 1
    ("fmul", (1.0 + 3 * E52, 1.0 + 3 * E52), (1.0 + 3 * E52, 1.0 + 3 * E52)),
    ("fmul", (-(1.0 + E52), 1.0 + E52), (1.0 + E52, 1.0 + E52)),
    ("fmul", (2.0**-540, 2.0**-540), (2.0**-540, 2.0**-540)),  # 2^-1080 underflows to 0
    ("fmul", (0.1, 0.1), (3.0, 3.0)),
])
def test_binary_ops_round_outward_where_the_exact_value_is_not_a_float(name, a, b):
    f = getattr(fl, name)
    op = {"fadd": lambda x, y: x + y, "fsub": lambda x, y: x - y, "fmul": lambda x, y: x * y}[name]
    lo, hi = f(a, b)
    elo, ehi = _exact_hull(a, b, op)
    assert Fs(lo) <= elo and ehi <= Fs(hi)
    near = op(a[0], b[0]) if name != "fsub" else a[0] - b[1]
    assert F(near) != op(F(a[0]), F(b[0] if name != "fsub" else b[1])), "the case must need the rounding"


def test_fscale_encloses_both_signs():
    for c in (0.1, -0.1, 3.0, -3.0, 1.0 / 3.0, -TINY, 2.0**-600):
        for a in INTERVALS:
            with np.errstate(over="ignore"):
                lo, hi = fl.fscale(c, (np.float64(a[0]), np.float64(a[1])))
            if not _finite(lo, hi):
                continue
            vals = [F(c) * v for v in _ends(a)]
            assert Fs(lo) <= min(vals) and max(vals) <= Fs(hi), (c, a)
    lo, hi = fl.fscale(0.1, (3.0, 3.0))  # 0.3000...04 vs the exact 3·fl(0.1)
    assert Fs(lo) <= 3 * F(0.1) <= Fs(hi) and F(0.1 * 3.0) != 3 * F(0.1)


def _square_rounds_up():
    """An x whose computed x·x lies above the exact x² (so the low end needs its ulp down)."""
    for k in range(1, 400):
        x = 1.0 + k * 2.0**-30
        if F(x * x) > F(x) ** 2:
            return x
    raise AssertionError("no case found")


def _cube_rounds(direction):
    for k in range(1, 2000):
        x = 1.0 + k * 2.0**-33
        c = x * x * x
        if (F(c) - F(x) ** 3) * direction > 0:
            return x
    raise AssertionError("no case found")


def test_fsq_and_fcube_exact():
    xs = _square_rounds_up()
    cases = INTERVALS + [(xs, xs), (-xs, -xs), (-xs, 1e-300), (-(1.0 + E52), -(1.0 + E52))]
    with np.errstate(over="ignore"):
        for a in cases:
            lo, hi = fl.fsq((np.float64(a[0]), np.float64(a[1])))
            e = _ends(a)
            emax = max(v * v for v in e)
            emin = F(0) if e[0] < 0 < e[1] else min(v * v for v in e)
            if _finite(hi):
                assert emax <= Fs(hi), a
            assert Fs(lo) <= emin and lo >= 0, a
    for x in (_cube_rounds(+1), _cube_rounds(-1)):
        for a in ((x, x), (-x, -x), (-x, x)):
            lo, hi = fl.fcube(a)
            assert Fs(lo) <= F(a[0]) ** 3 and F(a[1]) ** 3 <= Fs(hi), a
    lo, hi = fl.fcube((2.0**-400, 2.0**-300))  # 2^-1200 underflows
    assert Fs(lo) <= F(2) ** -1200 and F(2) ** -900 <= Fs(hi)


@pytest.mark.parametrize("a", INTERVALS + [(-2.0**-60, 1.0), (1.0, 1.0 + E52), (-BIG, -1.0), (TINY, TINY)])
def test_midrad_ball_contains_the_interval(a):
    with np.errstate(over="ignore"):
        mid, rad = fl.midrad(np.float64(a[0]), np.float64(a[1]))
    assert rad >= 0
    if _finite(mid, rad):
        assert Fs(mid) - Fs(rad) <= F(a[0]) and F(a[1]) <= Fs(mid) + Fs(rad), (a, mid, rad)


def test_midrad_radius_is_rounded_up():
    mid, rad = fl.midrad(-2.0**-60, 1.0)  # mid = 0.5, mid − lo = 0.5 + 2^-60 rounds to 0.5
    assert Fs(mid) - Fs(rad) <= F(-2.0**-60)
    assert F(mid) - F(-2.0**-60) > F(float(mid - (-2.0**-60)))


@pytest.mark.parametrize("mid, rad", [(1.0, 2.0**-60), (-1.0, 2.0**-60), (0.0, TINY), (1e300, 1e284), (0.1, 0.2),
                                      (TINY, TINY), (-3.0, 1.0 / 3.0)])
def test_outward_and_from_mid_rad(mid, rad):
    lo, hi = fl.outward(np.float64(mid), np.float64(rad))
    assert Fs(lo) <= F(mid) - F(rad) and F(mid) + F(rad) <= Fs(hi)
    e = Enclosure.from_mid_rad(mid, rad)
    assert Fs(e.lo) <= F(mid) - F(rad) and F(mid) + F(rad) <= Fs(e.hi)


@pytest.mark.parametrize("c", [0.1, 3.0, 1.0 / 3.0, 2.0**-600, 1.0 + E52])
def test_scale_interval_exact(c):
    for a in INTERVALS:
        with np.errstate(over="ignore"):
            lo, hi = fl.scale_interval(np.float64(a[0]), np.float64(a[1]), c)
        if _finite(lo):
            assert Fs(lo) <= F(a[0]) * F(c)
        if _finite(hi):
            assert F(a[1]) * F(c) <= Fs(hi)


@pytest.mark.parametrize("a, mag, mig", [
    ((2.0, 3.0), 3.0, 2.0), ((-3.0, -2.0), 3.0, 2.0), ((-1.0, 2.0), 2.0, 0.0), ((-2.0, 1.0), 2.0, 0.0),
    ((-5.0, -1e-320), 5.0, 1e-320), ((TINY, 1.0), 1.0, TINY), ((0.0, 0.0), 0.0, 0.0), ((-0.0, 4.0), 4.0, 0.0),
    ((-BIG, BIG), BIG, 0.0), ((np.nan, 1.0), math.inf, 0.0), ((1.0, np.nan), math.inf, 0.0),
])
def test_mag_and_mig_exact(a, mag, mig):
    assert fl.mag((np.float64(a[0]), np.float64(a[1]))) == mag
    assert fl.mig((np.float64(a[0]), np.float64(a[1]))) == mig
    if not any(np.isnan(a)):
        e = Enclosure(a[0], a[1])
        assert e.mag() == mag and e.mig() == mig
    arr = fl.mig((np.array([2.0, -3.0, -1.0]), np.array([3.0, -2.0, 2.0])))
    assert list(arr) == [2.0, 2.0, 0.0]


# ----------------------------------------------------------------------------- products (A2)
def test_gamma_up_dominates_gamma_k():
    u = F(1, 2**53)
    for k in list(range(1, 200)) + [1000, 10**6, 2**40]:
        assert F(fl.gamma_up(k)) >= k * u / (1 - k * u)


def _exact_mm(X, Y):
    n, k = X.shape
    m = Y.shape[1]
    return [[sum((F(float(X[i, j])) * F(float(Y[j, l])) for j in range(k)), F(0)) for l in range(m)] for i in range(n)]


def _rounding_heavy(rng, n, k, m):
    """Non-negative matrices whose float product errs by many ulps whatever the summation order."""
    X = 1.0 + rng.integers(1, 2**20, size=(n, k)) * 2.0**-52 + rng.random((n, k)) * 2.0**-30
    Y = 1.0 + rng.integers(1, 2**20, size=(k, m)) * 2.0**-51 + rng.random((k, m)) * 2.0**-31
    return X, Y


def test_mm_upper_bounds_the_exact_product():
    rng = np.random.default_rng(19)
    X, Y = _rounding_heavy(rng, 3, 400, 2)
    P = fl.mm_upper(X, Y)
    ex = _exact_mm(X, Y)
    assert any(F(float(v)) != e for v, e in zip((X @ Y).ravel(), sum(ex, [])))  # the product did round
    assert all(F(float(P[i, j])) >= ex[i][j] for i in range(3) for j in range(2))
    # the float product errs by more than the one ulp of the final next_up: the γ factor is needed
    err = max(abs(F(float(v)) - e) / F(float(np.spacing(v))) for v, e in zip((X @ Y).ravel(), sum(ex, [])))
    assert err > 1


def _absorbing(n, k, m):
    """A first entry 1, then k − 1 entries 0.45 ulp(1): summed from the front each addition
    rounds back down, so the float product is ~100 ulps below the exact one (any BLAS order
    that adds them to a partial sum ≥ 1 loses them)."""
    X = np.full((n, k), 0.9 * 2.0**-53)
    X[:, 0] = 1.0
    return X, np.ones((k, m))


@pytest.mark.parametrize("shape", [(1, 1), (2, 3)])
def test_mm_upper_bounds_an_absorbing_sum(shape):
    X, Y = _absorbing(shape[0], 4000, shape[1])
    ex = 1 + 3999 * F(0.9 * 2.0**-53)
    C = X @ Y
    assert all((ex - F(float(v))) / F(2.0**-52) > 8 for v in C.ravel())  # many ulps: γ_k is needed
    assert all(F(float(v)) >= ex for v in fl.mm_upper(X, Y).ravel())
    for E in (matmul(Enclosure.point(X), Y), matmul(X, Enclosure.point(Y)), Enclosure.point(X) @ Enclosure.point(Y)):
        assert all(F(float(lo)) <= ex <= F(float(hi)) for lo, hi in zip(E.lo.ravel(), E.hi.ravel()))


def test_mm_upper_covers_underflow():
    k = 1000
    X = np.full((1, k), 2.0**-538)
    Y = np.full((k, 1), 2.0**-538)  # each product 2^-1076 rounds to 0; the exact sum is 250·2^-1074
    assert (X @ Y)[0, 0] == 0.0
    assert F(float(fl.mm_upper(X, Y)[0, 0])) >= k * F(2) ** -1076


def _mid_rad_exact_product(Alo, Ahi, Blo, Bhi):
    """For non-negative interval matrices the exact product set is [Alo Blo, Ahi Bhi]."""
    return _exact_mm(Alo, Blo), _exact_mm(Ahi, Bhi)


@pytest.mark.parametrize("kind", ["interval@exact", "exact@interval", "interval@interval", "point@point"])
def test_enclosure_matmul_encloses_the_exact_product(kind):
    rng = np.random.default_rng(7)
    X, Y = _rounding_heavy(rng, 2, 300, 3)
    Xlo, Xhi = X, np.nextafter(X, np.inf)  # one-ulp intervals: the radius terms are ~0, γ must carry it
    Ylo, Yhi = Y, np.nextafter(Y, np.inf)
    if kind == "interval@exact":
        E, elo, ehi = matmul(Enclosure(Xlo, Xhi), Y), _exact_mm(Xlo, Y), _exact_mm(Xhi, Y)
    elif kind == "exact@interval":
        E, elo, ehi = matmul(X, Enclosure(Ylo, Yhi)), _exact_mm(X, Ylo), _exact_mm(X, Yhi)
    elif kind == "interval@interval":
        E = Enclosure(Xlo, Xhi) @ Enclosure(Ylo, Yhi)
        elo, ehi = _mid_rad_exact_product(Xlo, Xhi, Ylo, Yhi)
    else:
        E, elo, ehi = matmul(X, Y), _exact_mm(X, Y), _exact_mm(X, Y)
    for i in range(2):
        for j in range(3):
            assert F(float(E.lo[i, j])) <= elo[i][j] and ehi[i][j] <= F(float(E.hi[i, j])), (kind, i, j)


def test_enclosure_elementwise_ops_exact():
    a = Enclosure(np.array([1.0, -1.0 - E52, TINY]), np.array([1.0 + E52, 3.0, 3 * TINY]))
    b = Enclosure(np.array([2.0**-60, 1.0 - 2.0**-53, -TINY]), np.array([2.0**-59, 1.0 + E52, TINY]))
    for op, f in (("+", lambda x, y: x + y), ("-", lambda x, y: x - y), ("*", lambda x, y: x * y)):
        r = {"+": a + b, "-": a - b, "*": a * b}[op]
        for i in range(3):
            vals = [f(x, y) for x in (F(a.lo[i]), F(a.hi[i])) for y in (F(b.lo[i]), F(b.hi[i]))]
            assert F(r.lo[i]) <= min(vals) and max(vals) <= F(r.hi[i]), (op, i)
    w = Enclosure(np.array([0.0]), np.array([1.0 + E52])).width()
    assert F(w[0]) >= F(1.0 + E52)


# ----------------------------------------------------------------------------- non-negative chains (A4)
def test_up_nonneg_one_step():
    cases = [(1.0 + E52, 1.0 + E52), (1.0 + 3 * E52, 1.0 - 2.0**-53), (2.0**-540, 2.0**-540), (0.1, 3.0),
             (TINY, 0.5), (1e300, 1e8)]
    for x, y in cases:
        with np.errstate(over="ignore"):
            assert F(float(fl.up_nonneg(x * y))) >= F(x) * F(y) or not math.isfinite(x * y)
        assert F(float(fl.up_nonneg(x + y))) >= F(x) + F(y)
    assert fl.up_nonneg(0.0) > 0  # an underflowed product is covered


def test_up_sum_and_affine_radius_cover_underflow():
    # 10^6 products of 2^-540 · 2^-540 each round to 0; their exact sum is 10^6 · 2^-1080
    assert (2.0**-540) * (2.0**-540) == 0.0
    exact = 10**6 * F(2) ** -1080
    assert F(float(fl.up_sum(0.0))) >= exact
    assert F(float(fl.affine_radius(0.0))) >= 1000 * F(2) ** -1080
    # a chain of 10^6 sums of (1 + 2^-52)-ish terms: up_sum covers (1 − u)^-n
    for v in (1.0, 1e-300, 3e5):
        n = 10**6
        assert F(float(fl.up_sum(v))) >= F(v) / (1 - F(1, 2**53)) ** 1000  # (1−u)^-1000 ≤ 1 + 2e-10 as well
        assert F(float(fl.up_sum(v))) >= F(v) * (1 + n * F(1, 2**53))
        assert F(float(fl.affine_radius(v))) >= F(v) * (1 + 1000 * F(1, 2**53) / (1 - 1000 * F(1, 2**53)))


def test_libm_enclosure_exact():
    ctx.prec = 300
    try:
        xs = np.array([-745.0, -744.5, -740.0, -708.4, -1e-8, 0.0, 1e-300, 0.5, 1.0, 20.0, 700.0, 709.7])
        for x in xs:
            lo, hi = fl.libm_enclosure(np.exp(x))
            e = exact_arb(float(x)).exp()
            assert exact_arb(float(lo)) <= e.lower() and e.upper() <= exact_arb(float(hi)), x
        for x in (-30.0, -1.0, -1e-300, TINY, 1e-8, 0.3, 19.0):
            lo, hi = fl.libm_enclosure(np.tanh(x))
            e = exact_arb(float(x)).tanh()
            assert exact_arb(float(lo)) <= e.lower() and e.upper() <= exact_arb(float(hi)), x
    finally:
        ctx.prec = 53


# ----------------------------------------------------------------------------- float ↔ Arb
@pytest.fixture
def prec200():
    old = ctx.prec
    ctx.prec = 200
    yield
    ctx.prec = old


def _balls():
    two = arb(2)
    return [
        arb(1) + two ** -60,  # between 1 and next_up(1): float() rounds it down to 1
        -(arb(1) + two ** -60),
        arb(1) - two ** -60,  # rounds up to 1
        arb(1) / 3,
        arb(1, 2.0**-70),  # a ball, not a point
        two ** -1074 + two ** -1100,  # subnormal, not a float
        two ** -1100,  # below every subnormal
        -(two ** -1100),
        arb(0),
        arb(10) ** 300 / 7,
        arb(2) ** 1030,  # beyond the float range
    ]


def test_float_up_and_down_are_exact_bounds(prec200):
    for x in _balls():
        u, d = float_up(x), float_down(x)
        assert exact_arb(u) >= x.upper() if math.isfinite(u) else u == math.inf
        assert exact_arb(d) <= x.lower() if math.isfinite(d) else d == -math.inf
        if math.isfinite(u):  # tightest-ish: one step down is no longer an upper bound
            assert not exact_arb(math.nextafter(u, -math.inf)) >= x.upper()
        if math.isfinite(d):
            assert not exact_arb(math.nextafter(d, math.inf)) <= x.lower()
    assert float_up(arb(1) + arb(2) ** -60) == math.nextafter(1.0, 2.0)
    assert float_down(arb(1) - arb(2) ** -60) == math.nextafter(1.0, 0.0)


def test_upper_lower_abs_upper_are_exact_bounds(prec200):
    for x in _balls():
        u, lo, au = upper(x), lower(x), abs_upper(x)
        assert exact_arb(u) >= x.upper() if math.isfinite(u) else u == math.inf
        assert exact_arb(lo) <= x.lower() if math.isfinite(lo) else lo == -math.inf
        assert exact_arb(au) >= abs(x).upper() if math.isfinite(au) else au == math.inf
        if math.isfinite(u) and math.isfinite(float_up(x)):
            assert F(u) <= F(float_up(x)) + abs(F(float(np.spacing(float_up(x)))))  # at most one ulp looser


@pytest.mark.parametrize("v", [0.1, -0.1, 1.0 / 3.0, -2.0 / 3.0, TINY, -TINY, 1e308, -BIG, 2.0**-1022, 123456.789, 0.0,
                               1.0 - 2.0**-53])
@pytest.mark.parametrize("digits", [17, 6, 2])
def test_decimal_up_and_down_exact(v, digits):
    up_s, down_s = decimal_up(v, digits), decimal_down(v, digits)
    assert F(Decimal(up_s)) >= F(v) >= F(Decimal(down_s))
    if v != 0:
        assert F(Decimal(up_s)) != F(v) or F(Decimal(down_s)) != F(v) or len(repr(v)) <= digits + 6


@pytest.mark.parametrize("a, b", [(0.0, 0.5), (0.1, 0.3), (-1e-320, TINY), (-1.0, 1.0 + E52), (2.0**-60, 1.0),
                                  (1.0 / 3.0, 1.0 / 3.0), (-1e300, 1e300), (-0.1, -0.1 + 2.0**-56), (1e308, BIG)])
def test_interval_ball_contains_the_interval_exactly(a, b):
    x = interval_ball(a, b)
    assert x.lower() <= exact_arb(a) and exact_arb(b) <= x.upper()
    if (a, b) == (0.0, 0.5):
        assert x.lower() == exact_arb(0.0) and x.upper() == exact_arb(0.5)  # a dyadic box stays exact
