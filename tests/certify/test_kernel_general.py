"""The general kernel enclosure (any smooth β the parser accepts) against independent methods.

References, none made by the code under test:
* ``workbench.kernels.solve_kernel(method="reference")`` (Romberg-extrapolated trapezoid
  Volterra solver, ~1e-12): kernel and derivatives at points, for plants with no closed form;
* the exponential family's closed form k = −a e^{(λ+a)x} (sympy derivatives, Arb);
* at a fixed ν₀, the exact polynomial path with the ν-Taylor polynomial of β at ν₀ (a plant
  polynomial in x): k, k_ν, k_νν at ν₀ depend only on ∂_ν^b β(·, ν₀), b ≤ order;
* the jets (β's Taylor coefficients) against sympy's own derivatives.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from flint import arb

from workbench import plants
from workbench.certify.enclose import kernel as ke
from workbench.certify.enclose import kernel_beta as kb
from workbench.certify.enclose import kernel_general as kg
from workbench.certify.arith.arb_float import working_precision
from workbench.certify.enclose.jet2 import jet_evaluator
from workbench.certify.enclose.kernel_provider import kernel_provider
from workbench.certify.enclose.sympy_provider import SympyProvider
from workbench.errors import InputError
from workbench.kernels import solve_kernel
from workbench.plants.expression import expression, parse_beta

B_NU = 0.1
PLANTS = [
    "3+2*x*cos(nu)",  # the README's own plant
    "exp(sin(3*x))*(1+nu**2)/(2+x)",  # no closed-form kernel
    "sqrt(2+x*nu)*log(2+x)",
    "cosh(x-nu)*atan(1+x*nu)",
    "(2+nu)/(1.5+x**2)-tanh(x*nu)",
]
ORDERS = {(0, 0): "k", (0, 1): "k_nu", (1, 0): "k_x", (1, 1): "k_xnu"}
REF_TOL = 1e-9  # the Romberg reference is asked for 1e-12; allow its error


@pytest.fixture(scope="module", params=PLANTS)
def case(request):
    plant = expression(request.param)
    pb = kg.general_polynomial_beta(plant.sympy_beta, B_NU, text=request.param)
    return request.param, plant, pb


def test_points_contain_the_reference_solver(case):
    text, plant, pb = case
    nus = np.array([-B_NU, -0.03, 0.0, 0.07, B_NU])
    n = 64
    sol = solve_kernel(plant, nus, n=n, method="reference", tol=1e-12)
    xs = sol.x[::8]
    out = ke.kernel_points(pb, xs, nus, orders=tuple(ORDERS))
    for o, name in ORDERS.items():
        lo, hi = out[o]
        ref = getattr(sol, name)[:, ::8]
        scale = 1 + np.abs(ref)
        assert np.all(lo <= ref + REF_TOL * scale) and np.all(ref - REF_TOL * scale <= hi), (text, name)
        assert float(np.max(hi - lo)) < 1e-8 * float(np.max(scale)), (text, name, float(np.max(hi - lo)))


def test_cells_contain_the_reference_solver(case):
    text, plant, pb = case
    xe = np.linspace(0, 1, 9)
    ne = np.linspace(-B_NU, B_NU, 5)
    out = ke.kernel_cells(pb, xe, ne, orders=tuple(ORDERS))
    nus = np.linspace(-B_NU, B_NU, 9)  # edges and midpoints of the 4 ν-cells
    sol = solve_kernel(plant, nus, n=64, method="reference", tol=1e-12)
    for o, name in ORDERS.items():
        lo, hi = out[o]
        ref = getattr(sol, name)
        for i, nu in enumerate(nus):
            for ci in range(4):
                if not (ne[ci] <= nu <= ne[ci + 1]):
                    continue
                for xj in range(0, 65, 4):
                    cx = min(xj // 8, 7)
                    v = ref[i, xj]
                    tol = REF_TOL * (1 + abs(v))
                    assert lo[ci, cx] - tol <= v <= hi[ci, cx] + tol, (text, name, nu, xj)


def test_exact_polynomial_path_at_fixed_nu():
    """β = 3 + 2x cos ν: at ν₀ its ν-Taylor polynomial 3 + 2x(cos ν₀ − sin ν₀ t − cos ν₀ t²/2 + sin ν₀ t³/6)
    gives, by the exact polynomial path, k and its ν-derivatives up to order 3 at ν₀: the two
    rigorous enclosures must intersect, and the general one must be tight."""
    pb = kg.general_polynomial_beta(parse_beta("3+2*x*cos(nu)"), B_NU)
    xs = np.linspace(0, 1, 11)
    orders = ((0, 0), (0, 1), (1, 0), (1, 1), (0, 2), (2, 0), (0, 3))
    for nu0 in (-0.08, 0.0, 0.05):
        c, s = math.cos(nu0), math.sin(nu0)
        # the Taylor polynomial of 2 cos ν about ν₀ (degree 3), as powers of ν for polynomial_beta
        tp = sp.Symbol("t")
        poly = sp.Poly(sp.expand(2 * (c - s * (tp - nu0) - c * (tp - nu0) ** 2 / 2 + s * (tp - nu0) ** 3 / 6)), tp)
        row1 = [float(poly.coeff_monomial(tp**q)) for q in range(4)]
        exact = kb.polynomial_beta([(3.0,), tuple(row1)], B_NU)
        a = ke.kernel_points(pb, xs, [nu0], orders)
        b = ke.kernel_points(exact, xs, [nu0], orders)
        for o in orders:
            (l1, h1), (l2, h2) = a[o], b[o]
            # the float coefficients of the Taylor polynomial carry ~1e-16 relative error: allow it
            slack = 1e-12 * (1 + np.abs(l2))
            assert np.all(l1 <= h2 + slack) and np.all(l2 - slack <= h1), (nu0, o)
            assert float(np.max(h1 - l1)) < 1e-8, (nu0, o)


def test_specialisation_agrees_with_the_exponential_closed_form():
    a0, a1, l0, l1 = 1.0, 0.5, -1.0, 1.0
    text = "(1+0.5*nu)*exp((-1+nu)*x)"
    general = kernel_provider(expression(text), B_NU)
    fast = kernel_provider(plants.exponential(a0=a0, a1=a1, lam0=l0, lam1=l1), B_NU)
    assert general.pb.name == "general" and fast.pb.name == "exponential"
    X, NU = sp.symbols("x nu", real=True)
    a, lam = a0 + a1 * NU, l0 + l1 * NU
    closed = SympyProvider(-a * sp.exp((lam + a) * X), prec=128)
    xs, nus = np.linspace(0, 1, 7), np.array([-0.1, 0.02, 0.1])
    # x-order 4 too: the third-order Taylor form of k̃_x and k̃_xν asks for it (issue 40, item 6)
    orders = ((0, 0), (0, 1), (1, 0), (1, 1), (2, 1), (0, 3), (4, 0), (4, 1), (3, 2))
    pts = [p.points(xs, nus, orders) for p in (general, fast, closed)]
    xe, ne = np.linspace(0, 1, 5), np.linspace(-0.1, 0.1, 3)
    cel = [p.cells(xe, ne, orders) for p in (general, fast, closed)]
    for o in orders:
        for group in (pts, cel):
            (gl, gh), (fl, fh), (cl, ch) = (group[0][o], group[1][o], group[2][o])
            # rigorous enclosures of one function: every pair intersects
            assert np.all(gl <= ch) and np.all(cl <= gh), o
            assert np.all(gl <= fh) and np.all(fl <= gh), o
        gl, gh = pts[0][o]
        # thin points (the total orders 5, cell orders of the third-order form: ≤ 9e-8 of values ~1e-2 to 3)
        assert float(np.max(gh - gl)) < (1e-8 if sum(o) <= 3 else 1e-6), o


def test_polynomial_fast_path_and_general_path_agree():
    plant = plants.polynomial("1,0.5,-2;0,0,0,3;0.25")  # quadratic and cubic in ν
    fast = kernel_provider(plant, B_NU)
    general = kernel_provider(plant, B_NU, general=True)
    assert fast.pb.exact and general.pb.name == "general"
    xs, nus = np.linspace(0, 1, 9), np.array([-0.1, -0.04, 0.1])
    orders = ((0, 0), (0, 1), (1, 1), (0, 2), (2, 0))
    a, b = fast.points(xs, nus, orders), general.points(xs, nus, orders)
    for o in orders:
        (l1, h1), (l2, h2) = a[o], b[o]
        assert np.all(l1 <= h2) and np.all(l2 <= h1), o
        assert float(np.max(h2 - l2)) < 1e-9, o
    sol = solve_kernel(plant, nus, n=64, method="reference", tol=1e-12)
    lo, hi = a[(0, 2)]
    # an independent check of the new any-degree polynomial path: k_νν by differencing the reference
    h = 1e-3
    up = solve_kernel(plant, nus + h, n=64, method="reference", tol=1e-12).k_nu[:, ::8]
    dn = solve_kernel(plant, nus - h, n=64, method="reference", tol=1e-12).k_nu[:, ::8]
    fd = (up - dn) / (2 * h)
    assert np.all(np.abs(fd - 0.5 * (lo + hi)) < 1e-5 * (1 + np.abs(fd)))
    assert sol.k.shape[0] == 3


@pytest.mark.parametrize("text, why", [
    ("tan(2*x)", "not C²"),  # a pole at x = π/4
    ("1/(x-1/3)", "not C²"),  # a pole at x = 1/3
    ("sqrt(x-0.5)+1", "not C²"),  # not real on half of D
    ("x**2.5", "not C²"),  # C², but its formula (exp(2.5 log x)) has no enclosure at x = 0: refused, and said so
])
def test_non_smooth_beta_is_refused(text, why):
    with pytest.raises(InputError, match=why):
        kernel_provider(expression(text), B_NU)


def test_abs_is_refused_by_the_parser_already():
    with pytest.raises(InputError, match="not smooth|smooth"):
        expression("abs(x-0.5)")


def test_jets_match_sympy_derivatives():
    X, NU = sp.symbols("x nu", real=True)
    for text in PLANTS + ["erf(x*nu+1)*tanh(x)", "asin(x/2)+acos(x/3)*log(2+nu)+asinh(x)+acosh(2+x)+atanh(x/2)+(1+x)**(nu+0.5)"]:
        e = parse_beta(text)
        f = jet_evaluator(e)
        tab = f(arb("0.3"), arb("0.05"), 4, 4)
        for i in range(4):
            for j in range(4):
                d = e
                if i:
                    d = sp.diff(d, X, i)
                if j:
                    d = sp.diff(d, NU, j)
                v = float(d.subs({X: sp.Rational(3, 10), NU: sp.Rational(1, 20)}).evalf(30))
                v /= math.factorial(i) * math.factorial(j)
                c = tab[i][j]
                assert abs(float(c.mid()) - v) <= 1e-13 * (1 + abs(v)), (text, i, j)
        # over a box the jets contain the point values
        box = f(arb("0.3", "0.01"), arb("0.05", "0.01"), 4, 4)
        assert all(box[i][j].contains(tab[i][j]) for i in range(4) for j in range(4)), text


def test_eta_bounds_the_sampled_surrogate_error():
    """D_ab ≥ |∂_x^a ∂_ν^b (β − β_P)|/b! at sampled points (jets of β minus the exact polynomial)."""
    text = "exp(sin(3*x))*(1+nu**2)/(2+x)"
    pb = kg.general_polynomial_beta(parse_beta(text), B_NU)
    f = jet_evaluator(parse_beta(text))
    fit = pb.fit
    rng = np.random.default_rng(1)
    for _ in range(6):
        x, nu = float(rng.uniform(0, 1)), float(rng.uniform(-B_NU, B_NU))
        with working_precision(256, 16):
            tab = f(arb(x), arb(nu), 4, 9)
            P = fit.taylor_at(x, nu)
        for a in range(4):
            eta = pb.eta_fn(a, arb(1), arb(nu))[a]
            s = sum(abs(float((tab[a][b] - (P[a][b] if a <= fit.J and b <= fit.K else 0)).mid())) * math.factorial(a)
                    for b in range(9))
            # η_a(ρ = 1) ≥ Σ_b |∂_x^a [t^b] δβ|: with the a! of ∂_x^a
            assert float(eta.mid()) >= s * (1 - 1e-12), (a, x, nu)


def test_variation_over_a_nu_ball_bounds_the_sampled_change():
    """Over a ν-ball the kernel gets β_P's centre coefficients; η adds V ≥ the change of
    ∂_x^a [t^b] β_P across the ball: check V against the change at the ball's end points."""
    pb = kg.general_polynomial_beta(parse_beta("cosh(x-nu)*atan(1+x*nu)"), B_NU)
    fit = pb.fit
    xs = np.linspace(0, 1, 21)
    for c, r in ((0.0, 0.01), (0.05, 0.002), (-0.09, 0.004)):
        V = fit.variation(arb(c, r), 3)
        with working_precision(256, 16):
            P0 = fit._point_coeffs(arb(c), 9)
            for nu in (c - r, c + r):
                P1 = fit._point_coeffs(arb(nu), 9)
                for b in range(9):
                    d = np.array([float((P1[b][i] - P0[b][i]).mid()) for i in range(fit.J + 1)])
                    poly = np.polynomial.Polynomial(d)
                    for a in range(4):
                        change = float(np.max(np.abs(poly.deriv(a)(xs)))) if a else float(np.max(np.abs(poly(xs))))
                        assert V[a, b] >= change * (1 - 1e-9) - 1e-300, (c, r, nu, a, b)
