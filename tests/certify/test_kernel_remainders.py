"""Each remainder of the kernel enclosure, on a case where that remainder dominates (issue 19).

The references are exact (Arb at 200 bits, or Fractions), compared without slack:

* β ≡ B (constant): k = −B e^{Bx}, and Lemma G's majorant is the closed form B^{a+1} e^B;
* β = B + ν: k = −m e^{mx}, m = B + ν, for the ν-Taylor terms and the ν-cell remainder;
* a wide x-cell [0, 1] of β ≡ 1, where the Taylor terms in x (second and third order) are
  within a few per cent of the true range;
* β = a e^{λx} with a Taylor polynomial of degree 8, where β − β_P dominates the point error
  (closed form k = −a e^{(λ+a)x});
* the paper's β with a short polynomial (its tail bound dominates) against a long one;
* the Chebyshev helpers (rounding, truncated tail, abs-sum, Clenshaw) and the β series tail.

Every case is tight enough that halving or dropping the remainder it isolates makes the
enclosure miss the exact value (``make mutate`` checks this mutant by mutant).
"""

from __future__ import annotations

from fractions import Fraction as F

import numpy as np
import pytest
from flint import arb, ctx

from workbench.certify.arith.arb_float import exact_arb
from workbench.certify.arith.floats import U
from workbench.certify.enclose import beta as beta_mod
from workbench.certify.enclose.kernel import _lemma_g, kernel_cells, kernel_points
from workbench.certify.enclose.kernel_beta import (chebyshev_polynomial_beta, exponential_polynomial_beta,
                                                   polynomial_beta)
from workbench.certify.enclose.series import cheb_abs_sum, clenshaw, round_cheb


@pytest.fixture(autouse=True)
def prec200():
    old = ctx.prec
    ctx.prec = 200
    yield
    ctx.prec = old


def inside(lo, hi, exact: arb) -> bool:
    """lo ≤ every point of the exact ball ≤ hi (floats, exact comparison)."""
    return bool(exact_arb(float(lo)) <= exact.lower() and exact.upper() <= exact_arb(float(hi)))


def k_const(m: arb, x: arb, a: int) -> arb:
    """∂_x^a k for β ≡ m: k = −m e^{mx}."""
    return -(m ** (a + 1)) * (m * x).exp()


# ----------------------------------------------------------------------------- Lemma G
@pytest.mark.parametrize("B", [0.5, 1.0, 3.0, 7.5])
def test_lemma_g_is_the_closed_form_for_constant_beta(B):
    """β ≡ B: sup‖∂_x^a k‖ = B^{a+1} e^B exactly (attained at x = 1); Lemma G gives exactly that."""
    n = 4
    S = [arb(B)] + [arb(0)] * (n - 1)  # sup|β^{(j)}|
    Z = [arb(B)] + [arb(0)] * (n - 1)  # |β^{(i)}(0)|
    Ug = _lemma_g(S, S, Z, n)  # k = −β + β∗k: F = S (at 200 bits)
    ctx.prec = 600  # the reference far more precise than the bound's own rounding
    for a in range(n):
        exact = arb(B) ** (a + 1) * arb(B).exp()
        assert Ug[a] >= exact, (a, Ug[a], exact)  # a bound ...
        assert Ug[a] <= exact * (1 + arb(2) ** -150)  # ... and the exact one here


# ----------------------------------------------------------------------------- x-cells
@pytest.mark.parametrize("a", [0, 1])
def test_wide_x_cell_taylor_remainders(a):
    """β ≡ 1 on the x-cell [0, 1] (centre ½, w = ½): the enclosure is k(½) ± (|k'|w + |k''|w²/2 +
    sup|k'''| w³/6); the true value at x = 1 is only ~0.6 % inside its lower end, so halving the
    third-order (or the second-order) term misses it."""
    B = arb(1)
    out = kernel_cells(polynomial_beta([(1.0, 0.0)], 0.1), [0.0, 1.0], [0.0, 0.0], orders=[(a, 0)],
                       max_x_width=1.0)
    lo, hi = (v[0, 0] for v in out[(a, 0)])
    for x in (0, 1, 0.5, 0.25, 0.75):
        assert inside(lo, hi, k_const(B, arb(x), a)), (x, lo, hi)
    # tight: the lower end is within 1 % of the exact minimum −e
    assert exact_arb(float(lo)) >= k_const(B, arb(1), a) * (1 + arb(1) / 100)


def test_split_x_cells_and_nu_points_contain_the_closed_form():
    B = 2.0
    xe = np.linspace(0.0, 1.0, 9)
    out = kernel_cells(polynomial_beta([(B, 0.0)], 0.1), xe, [0.0, 0.0], orders=[(0, 0), (1, 0), (2, 0)],
                       max_x_width=1.0)
    for a in range(3):
        lo, hi = out[(a, 0)]
        for j in range(8):
            for x in (xe[j], xe[j + 1]):
                assert inside(lo[0, j], hi[0, j], k_const(arb(B), exact_arb(x), a))


# ----------------------------------------------------------------------------- ν-cells
def _k_nu(m: arb, b: int) -> arb:
    """∂_ν^b of k(1, ν) = −m e^m for m = B + ν."""
    return -(m + b) * m.exp()


@pytest.mark.parametrize("c1", [1.0, 0.01])
def test_nu_cell_remainder_dominates_at_L1(c1):
    """L = 1, β = B + c1 ν: the enclosure over a ν-cell is k(ν_c) ± h·R with R = min_ρ U_0(ρ)/ρ
    the a-priori (Lemma G) bound of sup|∂_ν k| (~1.2× the true c1 (1 + m) e^m; best ρ = 1/16 for
    c1 = 1, ρ = 8 for c1 = 0.01): halving R, dropping Lemma G's e^{S_0} or a wrong power of ρ
    misses k(1, ν_c ± h)."""
    B, h = 0.01, 0.01
    out = kernel_cells(polynomial_beta([(B, c1)], 0.5), [1.0, 1.0], [-h, h], orders=[(0, 0)], L=1,
                       max_nu_width=1.0, max_x_width=1.0)
    lo, hi = (v[0, 0] for v in out[(0, 0)])
    for nu in (-h, 0.0, h, h / 2):
        m = arb(B) + c1 * exact_arb(nu)
        assert inside(lo, hi, -m * m.exp()), nu


@pytest.mark.parametrize("b", [0, 1])
def test_nu_taylor_terms_at_L3(b):
    """L = 3: value + first- and second-order ν-terms + remainder; each needed (~0.5 % to spare)."""
    B, h = 0.01, 0.05
    L = 3 if b == 0 else 4
    out = kernel_cells(polynomial_beta([(B, 1.0)], 0.5), [1.0, 1.0], [-h, h], orders=[(0, b)], L=L,
                       max_nu_width=1.0, max_x_width=1.0)
    lo, hi = (v[0, 0] for v in out[(0, b)])
    for nu in (-h, h, 0.0):
        assert inside(lo, hi, _k_nu(arb(B) + exact_arb(nu), b)), (nu, lo, hi)


def test_default_cells_on_the_closed_form():
    """The default settings (L = 8, split ν-cells) on β = B + ν over several cells."""
    B = 0.5
    xe, ne = np.linspace(0, 1, 5), np.linspace(-0.1, 0.1, 3)
    out = kernel_cells(polynomial_beta([(B, 1.0)], 0.1), xe, ne, orders=[(0, 0), (0, 1)])
    for b in (0, 1):
        lo, hi = out[(0, b)]
        for i in range(2):
            for nu in (ne[i], ne[i + 1]):
                m = arb(B) + exact_arb(nu)
                val = -(m + b) * m.exp()  # at x = 1 (the last x-cell's right end)
                assert inside(lo[i, -1], hi[i, -1], val)


# ----------------------------------------------------------------------------- β − β_P
A0, A1, L0, L1 = 1.0, 0.5, -1.0, 1.0


def _k_exp(x: arb, nu: arb, order):
    a = A0 + A1 * nu
    lam = L0 + L1 * nu
    g = lam + a
    E = (g * x).exp()
    if order == (0, 0):
        return -a * E
    if order == (1, 0):
        return -a * g * E
    if order == (0, 1):  # ∂_ν: a' = A1, g' = L1 + A1
        return -A1 * E - a * (L1 + A1) * x * E
    raise KeyError(order)


def test_polynomial_beta_error_dominates_the_point_enclosure():
    """β = a e^{λx} replaced by its degree-8 Taylor polynomial (error ~1e-5): the point enclosures
    must carry the β − β_P bound (Step 3), else they miss the closed form."""
    pb = exponential_polynomial_beta(A0, A1, L0, L1, 0.1, J=8)
    xs = np.array([0.0, 0.3, 0.75, 1.0])
    nus = np.array([-0.1, 0.0, 0.1])
    orders = [(0, 0), (1, 0), (0, 1)]
    out = kernel_points(pb, xs, nus, orders)
    missed_by_center = 0
    for o in orders:
        lo, hi = out[o]
        for i, nu in enumerate(nus):
            for j, x in enumerate(xs):
                e = _k_exp(exact_arb(x), exact_arb(nu), o)
                assert inside(lo[i, j], hi[i, j], e), (o, nu, x)
                mid = 0.5 * lo[i, j] + 0.5 * hi[i, j]
                missed_by_center += abs(float((e - mid).mid())) > 1e-12
    assert missed_by_center > 0  # the β_P kernel alone is off: the η term is what covers it


def test_short_chebyshev_beta_tail_against_a_long_one():
    """The paper's β (γ = 3, A = 5) with J = 9: its hypergeometric tail bound must carry the
    truncation, so its enclosures meet the (much narrower) ones of the default J."""
    short = chebyshev_polynomial_beta(3.0, 5.0, 0.1, J=9)
    long = chebyshev_polynomial_beta(3.0, 5.0, 0.1)
    xs = np.array([0.0, 0.5, 0.9, 1.0])
    nus = np.array([-0.1, 0.1])
    orders = [(0, 0), (1, 1)]
    a, b = kernel_points(short, xs, nus, orders), kernel_points(long, xs, nus, orders)
    for o in orders:
        (alo, ahi), (blo, bhi) = a[o], b[o]
        assert np.all(bhi - blo < 1e-6 * (ahi - alo))  # the long one is a point in comparison
        assert np.all(alo <= blo) and np.all(bhi <= ahi), o


# ----------------------------------------------------------------------------- Chebyshev helpers
def test_cheb_abs_sum_is_an_exact_upper_bound():
    two = arb(2)
    c = [arb(1), two ** -60, -(two ** -61), arb(0, 2.0**-70)]
    s = cheb_abs_sum(c)
    exact = F(1) + F(1, 2**60) + F(1, 2**61) + F(1, 2**70)
    assert s.rad() == 0 and s >= arb(exact.numerator) / exact.denominator
    assert float(s.mid()) == 1.0  # a float midpoint would lose all of it


def _arb_of(q: F) -> arb:
    return arb(q.numerator) / q.denominator


def test_round_cheb_bounds_rounding_and_the_dropped_tail():
    """c_0 = 1 + 2^-60 (not a float), c_1 = 1/3 (a ball), then a tail of 2^-83's below the
    threshold: ε must cover |c_0 − ĝ_0| + |c_1 − ĝ_1| + the dropped tail, exactly."""
    two = arb(2)
    tail = [two ** -83] * 12
    c = [arb(1) + two ** -60, arb(1) / 3] + tail
    g, eps = round_cheb(c)
    assert len(g) == 2  # the tail was dropped
    err = (c[0] - exact_arb(g[0])).abs_upper() + (c[1] - exact_arb(g[1])).abs_upper() + 12 * two ** -83
    assert exact_arb(eps) >= err
    # at x = 1 every T*_k = 1: the representation error there is Σ (c_k − ĝ_k)
    assert exact_arb(eps) >= abs(sum(c, arb(0)) - exact_arb(g[0]) - exact_arb(g[1]))
    assert eps < 2.0**-53  # and it is not vacuous (|1/3 − ĝ_1| ≤ 2^-56)


def _cheb_exact(G, x: float) -> F:
    y = 2 * F(x) - 1
    t0, t1 = F(1), y
    s = F(G[0]) * t0 + (F(G[1]) * t1 if len(G) > 1 else 0)
    for k in range(2, len(G)):
        t0, t1 = t1, 2 * y * t1 - t0
        s += F(G[k]) * t1
    return s


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_clenshaw_error_bound_is_exact(seed):
    rng = np.random.default_rng(seed)
    G = rng.standard_normal((3, 25)) * np.array([[1.0], [1e-8], [1e8]])
    G[1, 0] = 1.0  # a huge constant and tiny oscillation: cancellation
    xs = np.concatenate([[0.0, 2.0**-60, 1e-9, 0.1, 0.2499, 0.25, 0.5, 1.0 - 2.0**-53, 1.0], rng.random(20)])
    S, err = clenshaw(G, xs)
    for i in range(3):
        for j, x in enumerate(xs):
            e = _cheb_exact(G[i], float(x))
            assert abs(F(S[i, j]) - e) <= F(err[i, j]), (i, x)


def test_clenshaw_charges_the_argument_error_with_the_given_lipschitz_bound():
    """For x < 1/4, y = 2x − 1 is rounded (δ ≠ 0); the argument error |δ|·lip is part of the
    bound, with the caller's lip (≥ Σ k²|G_k|) or that sum itself."""
    G = np.zeros((1, 21))
    G[0, 20] = 1.0
    xs = [x for x in (2.0**-60, 0.1, 0.2, 0.01, 1.0 / 3.0 - 0.1, 0.123, 0.2345)
          if (2 * F(x) - 1) != F(2.0 * x - 1.0)]
    assert len(xs) >= 3
    for x in xs:
        delta = abs((2 * F(x) - 1) - F(2.0 * x - 1.0))
        _, err = clenshaw(G, np.array([x]), lip=np.array([1e6]))
        assert F(err[0, 0]) >= delta * F(1e6)
        _, err0 = clenshaw(G, np.array([x]))
        assert F(err0[0, 0]) >= delta * 400 + F(U)  # Σ k²|G_k| = 400, plus the rounding term


# ----------------------------------------------------------------------------- β series tail
@pytest.mark.parametrize("kind", ["C2", "S3", "Q3"])
@pytest.mark.parametrize("t", [2.0, -2.0, 1.9, 1.0, 0.5])
def test_beta_series_tail(kind, t):
    """The entire functions (1 − cos t)/t² etc. by 16 Taylor terms + a Leibniz tail (~1e-29 at
    |t| = 2): at 200 bits the tail is what makes the ball contain the exact value."""
    ctx.prec = 256
    tb = exact_arb(t)
    r = beta_mod._series_point(kind, tb)
    s, c = tb.sin(), tb.cos()
    exact = {"C2": (1 - c) / tb**2, "S3": (tb - s) / tb**3, "Q3": (s - tb * c) / tb**3}[kind]
    assert r.lower() <= exact.lower() and exact.upper() <= r.upper(), (kind, t, r, exact)
