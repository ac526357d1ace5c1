"""Rigorous kernel enclosures (workbench.certify.enclose.kernel): containment and thinness.

Independent references: the closed-form kernel of the exponential family (derivatives by
sympy), k = −b e^{bx} for a constant β = b, and the Romberg reference solver
(workbench.kernels.solve_kernel, method="reference") for the paper's Chebyshev plant.
Mutation tests show the suite notices a dropped tail bound / residual term.
"""

from __future__ import annotations

import math

import flint
import numpy as np
import pytest
import sympy as sp
from flint import arb, arb_poly

from workbench.certify.arith.arb_float import working_precision
from workbench.certify.enclose import kernel as ke
from workbench.certify.enclose import kernel_beta as kb
from workbench.certify.enclose import series as ps

X, V = sp.symbols("x nu")


def _diff(k, a, b):
    d = sp.diff(k, X, a) if a else k
    return sp.diff(d, V, b) if b else d


def _exact(v: float) -> sp.Rational:
    """The float v as an exact rational (a sympy Float would round every product of the
    derivative's constants to 53 bits: 3e-16 off at ∂_x³∂_ν² for λ₀ = 0.7)."""
    return sp.Rational(*float(v).as_integer_ratio())


def _exp_kernel_expr(a0, a1, lam0, lam1, a, b):
    a0, a1, lam0, lam1 = (_exact(v) for v in (a0, a1, lam0, lam1))
    aa = a0 + a1 * V
    return _diff(-aa * sp.exp((lam0 + lam1 * V + aa) * X), a, b)


def _exp_kernel_fn(a0, a1, lam0, lam1, a, b):
    """Float evaluation (≈ 1e-16 relative error): only for the looser cell checks."""
    f = sp.lambdify((X, V), _exp_kernel_expr(a0, a1, lam0, lam1, a, b), "numpy")
    return lambda x, nu: np.broadcast_to(f(x, nu), np.broadcast_shapes(np.shape(x), np.shape(nu))).astype(float)


def _exact_inside(expr, xs, nus, lo, hi):
    """Check lo ≤ expr(x, ν) ≤ hi with the expression evaluated in mpmath at 40 digits
    (floats converted exactly; the 1e-40 evaluation error is far below one ulp of lo/hi)."""
    import mpmath

    f = sp.lambdify((X, V), expr, "mpmath")
    bad = []
    with mpmath.workdps(40):
        for i, nu in enumerate(nus):
            for j, x in enumerate(xs):
                v = f(mpmath.mpf(float(x)), mpmath.mpf(float(nu)))
                if not (lo[i, j] <= v <= hi[i, j]):
                    bad.append((float(x), float(nu), float(v), lo[i, j], hi[i, j]))
    return bad


def _inside(lo, hi, v, slack=0.0):
    return bool(np.all(lo - slack <= v) and np.all(v <= hi + slack))


# --------------------------------------------------------------------------- low level


def test_precision_context_restored():
    before = (flint.ctx.prec, flint.ctx.cap)
    pb = kb.exponential_polynomial_beta(1.0, 0.5, -1.0, 1.0, 0.1)
    ke.kernel_points(pb, [0.0, 0.5, 1.0], [0.0])
    ke.kernel_cells(pb, [0.0, 0.5], [0.0, 0.01], orders=[(0, 0)])
    with pytest.raises(RuntimeError):
        with working_precision(300, 500):
            raise RuntimeError("boom")
    assert (flint.ctx.prec, flint.ctx.cap) == before


def test_clenshaw_error_bound_is_rigorous(rng):
    """Float Clenshaw value ± its bound contains the exact value (arb at 300 bits), incl. x < 1/4."""
    G = rng.standard_normal((6, 40)) * np.logspace(0, -12, 40) * 1e3
    G[1] = rng.standard_normal(40)  # no decay: large cancellation
    x = np.concatenate([rng.uniform(0, 1, 20), [0.0, 1.0, 0.25, 1e-300, 3e-17, 0.1 + 1e-17]])
    S, err = ps.clenshaw(G, x)
    with working_precision(300, 64):
        for i in range(G.shape[0]):
            for j, xj in enumerate(x):
                y = 2 * arb(xj) - 1
                t_prev, t_cur = arb(1), y
                exact = arb(G[i, 0]) + arb(G[i, 1]) * y
                for k in range(2, G.shape[1]):
                    t_prev, t_cur = t_cur, 2 * y * t_cur - t_prev
                    exact += arb(G[i, k]) * t_cur
                diff = abs(float((exact - arb(S[i, j])).mid()))
                assert diff <= err[i, j], (i, xj, diff, err[i, j])
    assert np.max(err) < 1e-9


def test_chebyshev_conversion_and_derivative():
    with working_precision(256, 64):
        p = [arb(v) / 7 for v in (3, -2, 5, 1, -4, 2)]
        (c,) = ps.mono_to_cheb01([p], 6)
        dc = ps.cheb01_derivative(c)
        ddc = ps.cheb01_derivative(dc)
        poly = arb_poly(p)
        for xv in (0.0, 0.3, 0.77, 1.0):
            x = arb(xv)
            y = 2 * x - 1
            T = [arb(1), y]
            for _ in range(5):
                T.append(2 * y * T[-1] - T[-2])
            val = sum((c[k] * T[k] for k in range(6)), arb(0))
            dval = sum((dc[k] * T[k] for k in range(len(dc))), arb(0))
            ddval = sum((ddc[k] * T[k] for k in range(len(ddc))), arb(0))
            assert (val - poly(x)).abs_upper() < arb(1e-60)
            assert (dval - poly.derivative()(x)).abs_upper() < arb(1e-60)
            assert (ddval - poly.derivative().derivative()(x)).abs_upper() < arb(1e-60)
        g, eps = ps.round_cheb(c)
        assert eps < 1e-15


def test_chebyshev_polynomial_beta_matches_plant(rng):
    """β_P and its derivatives against the plant's numpy formulas, within η + float rounding."""
    from workbench import plants

    gamma, A, B = 3.0, 5.0, 0.1
    pb = kb.chebyshev_polynomial_beta(gamma, A, B)
    pl = plants.chebyshev(gamma, A)
    xs = np.concatenate([rng.uniform(0, 1, 6), [0.0, 1.0]])
    for nu in (-0.1, 0.037, 0.1):
        with working_precision(256, 64):
            P = pb.monomials(arb(nu), 2)
            p0, p1 = arb_poly(P[0]), arb_poly(P[1])
            vals = {
                "beta": [float(p0(arb(x)).mid()) for x in xs],
                "beta_nu": [float(p1(arb(x)).mid()) for x in xs],
                "beta_x": [float(p0.derivative()(arb(x)).mid()) for x in xs],
                "beta_xnu": [float(p1.derivative()(arb(x)).mid()) for x in xs],
            }
        s = pl.samples(xs, [nu])
        for name, tol in (("beta", 1e-12), ("beta_nu", 1e-11), ("beta_x", 1e-9), ("beta_xnu", 1e-8)):
            np.testing.assert_allclose(vals[name], s[name][0], rtol=0, atol=tol, err_msg=name)
    eta = pb.eta
    assert eta[(0, 0)] < 1e-25 and eta[(3, 3)] < 1e-20


# --------------------------------------------------------------------------- exponential family


EXP = (1.0, 0.5, -1.0, 1.0)
EXP2 = (-1.5, 2.0, 0.7, -3.0)  # a < 0, stronger ν dependence


@pytest.mark.parametrize("params", [EXP, EXP2])
def test_exponential_points_contain_closed_form_and_are_thin(params, rng):
    B = 0.1
    pb = kb.exponential_polynomial_beta(*params, B)
    xs = np.concatenate([[0.0, 1.0, 0.25], rng.uniform(0, 1, 30), rng.uniform(0, 1e-3, 3)])
    nus = np.concatenate([[-B, 0.0, B], rng.uniform(-B, B, 4)])
    out = ke.kernel_points(pb, xs, nus, orders=ke.CELL_ORDERS)  # also the a+b = 4 orders
    for (a, b), (lo, hi) in out.items():
        assert lo.shape == (nus.size, xs.size)
        bad = _exact_inside(_exp_kernel_expr(*params, a, b), xs, nus, lo, hi)
        assert not bad, (a, b, bad[:3])
        assert np.max(hi - lo) <= 1e-9, (a, b, np.max(hi - lo))


@pytest.mark.parametrize("params", [EXP, EXP2])
def test_exponential_cells_contain_closed_form(params, rng):
    B = 0.1
    pb = kb.exponential_polynomial_beta(*params, B)
    x_edges = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 5)]))
    nu_edges = np.sort(np.concatenate([[-B, B], rng.uniform(-B, B, 3)]))
    out = ke.kernel_cells(pb, x_edges, nu_edges)
    _cells_contain_exp_kernel(out, params, x_edges, nu_edges, rng, 40)


def _cells_contain_exp_kernel(out, params, x_edges, nu_edges, rng, n):
    """Every cell enclosure of ``out`` holds the exponential family's closed-form kernel at n × n
    random points of the cell and at its corners."""
    for (a, b), (lo, hi) in out.items():
        assert lo.shape == (nu_edges.size - 1, x_edges.size - 1)
        f = _exp_kernel_fn(*params, a, b)
        for i in range(nu_edges.size - 1):
            for j in range(x_edges.size - 1):
                xx = np.concatenate([rng.uniform(x_edges[j], x_edges[j + 1], n), x_edges[j : j + 2]])
                vv = np.concatenate([rng.uniform(nu_edges[i], nu_edges[i + 1], n), nu_edges[i : i + 2]])
                vals = f(xx[None, :], vv[:, None])
                assert lo[i, j] <= vals.min() and vals.max() <= hi[i, j], (a, b, i, j)


def test_exponential_small_cells_are_tight():
    """On small cells the enclosure width is close to the true range (no blow-up)."""
    pb = kb.exponential_polynomial_beta(*EXP, 0.1)
    x_edges = np.linspace(0.4, 0.6, 5)
    nu_edges = np.linspace(0.0, 0.004, 3)
    out = ke.kernel_cells(pb, x_edges, nu_edges)
    for (a, b), (lo, hi) in out.items():
        f = _exp_kernel_fn(*EXP, a, b)
        xx = np.linspace(0.4, 0.6, 201)
        vv = np.linspace(0.0, 0.004, 21)
        vals = f(xx[None, :], vv[:, None])
        true_range = vals.max() - vals.min()
        assert np.max(hi - lo) <= 4 * true_range + 1e-9, (a, b)


# --------------------------------------------------------------------------- polynomial family


def test_constant_beta_exact_kernel():
    """β = b (constant): k = −b e^{bx};  with b = c0 + c1 ν the ν-derivatives too."""
    c0, c1 = 2.5, -3.0
    pb = kb.polynomial_beta([(c0, c1)], B_nu=0.1)
    assert pb.exact and pb.eta[(0, 0)] == 0.0
    xs = np.linspace(0, 1, 17)
    nus = np.array([-0.1, 0.0, 0.06])
    out = ke.kernel_points(pb, xs, nus)
    bb = c0 + c1 * V
    k = -bb * sp.exp(bb * X)
    for (a, b), (lo, hi) in out.items():
        bad = _exact_inside(_diff(k, a, b), xs, nus, lo, hi)
        assert not bad, (a, b, bad[:3])
        assert np.max(hi - lo) <= 1e-9
    # c1 = 0 as in the brief: k = −b e^{bx}
    pb0 = kb.polynomial_beta([(-1.25, 0.0)], B_nu=0.1)
    lo, hi = ke.kernel_points(pb0, xs, [0.0], orders=[(0, 0)])[(0, 0)]
    assert not _exact_inside(sp.Rational(5, 4) * sp.exp(-sp.Rational(5, 4) * X), xs, [0.0], lo, hi)
    assert np.max(hi - lo) < 1e-13


def test_polynomial_family_against_reference_solver():
    from workbench import plants
    from workbench.kernels import solve_kernel

    coeffs = [(1.0, 0.5), (-2.0, 1.0), (3.0, 0.0), (0.5, -2.0)]
    pl = plants.polynomial(coeffs)
    nus = np.array([-0.1, 0.02, 0.1])
    sol = solve_kernel(pl, nus, n=64, method="reference", quantities=("k", "k_nu", "k_x", "k_xnu"))
    pb = kb.polynomial_beta(coeffs, B_nu=0.1)
    out = ke.kernel_points(pb, sol.x, nus, orders=[(0, 0), (0, 1), (1, 0), (1, 1)])
    for order, q in (((0, 0), "k"), ((0, 1), "k_nu"), ((1, 0), "k_x"), ((1, 1), "k_xnu")):
        lo, hi = out[order]
        assert _inside(lo, hi, getattr(sol, q), slack=sol.error_estimate[q] + 1e-12), q


# --------------------------------------------------------------------------- the paper's plant


@pytest.fixture(scope="module")
def paper_pb():
    return kb.chebyshev_polynomial_beta(3.0, 5.0, 0.1)


def test_chebyshev_points_against_reference_solver(paper_pb):
    from workbench import plants
    from workbench.kernels import solve_kernel

    nus = np.array([-0.1, -0.04, 0.0, 0.065, 0.1])
    sol = solve_kernel(plants.chebyshev(3.0, 5.0), nus, n=64, method="reference", quantities=("k", "k_nu", "k_x", "k_xnu"))
    out = ke.kernel_points(paper_pb, sol.x, nus, orders=[(0, 0), (0, 1), (1, 0), (1, 1)])
    for order, q in (((0, 0), "k"), ((0, 1), "k_nu"), ((1, 0), "k_x"), ((1, 1), "k_xnu")):
        lo, hi = out[order]
        ref = getattr(sol, q)
        assert _inside(lo, hi, ref, slack=sol.error_estimate[q]), (q, np.max(np.maximum(lo - ref, ref - hi)))
        assert np.max(hi - lo) <= 1e-8, (q, np.max(hi - lo))
    lo, hi = out[(1, 1)]
    assert 150.0 < np.max(np.abs(lo)) < 152.0  # sup|k_xν| ≈ 151 (attained at ν = B_ν)


def test_chebyshev_float_path_matches_arb_evaluation(paper_pb):
    """The float enclosure contains the direct ball evaluation of the truncated series k_N."""
    nu = 0.0731
    xs = np.array([0.0, 0.1, 0.2499, 0.5, 0.93, 1.0])
    out = ke.kernel_points(paper_pb, xs, [nu])
    with working_precision(256, 400):
        P = paper_pb.monomials(arb(nu), 3)
        kappa, _ = ke._kernel_series(P, paper_pb.degree + 30)
        for (a, b), (lo, hi) in out.items():
            p = arb_poly(kappa[b])
            for _ in range(a):
                p = p.derivative()
            for j, x in enumerate(xs):
                v = float((p(arb(x)) * math.factorial(b)).mid())
                assert lo[0, j] <= v <= hi[0, j], (a, b, x)


def test_chebyshev_cells_contain_point_values(paper_pb, rng):
    """Every cell enclosure (all 13 orders) contains the point enclosures at points of the cell."""
    x_edges = np.array([0.0, 0.1, 0.35, 0.36, 0.8, 1.0])
    nu_edges = np.array([-0.1, -0.0992, 0.03, 0.0308, 0.1])
    cells = ke.kernel_cells(paper_pb, x_edges, nu_edges)
    for i in range(nu_edges.size - 1):
        nus = np.concatenate([nu_edges[i : i + 2], rng.uniform(nu_edges[i], nu_edges[i + 1], 2)])
        for j in range(x_edges.size - 1):
            xs = np.concatenate([x_edges[j : j + 2], rng.uniform(x_edges[j], x_edges[j + 1], 6)])
            pts = ke.kernel_points(paper_pb, xs, nus, orders=ke.CELL_ORDERS)
            for order, (clo, chi) in cells.items():
                plo, phi = pts[order]
                assert clo[i, j] <= plo.min() and phi.max() <= chi[i, j], (order, i, j)
    # small cells: the enclosure of k_xν is not much wider than the true variation
    # cell [0.35, 0.36] × [0.03, 0.0308]: true variation ≲ 0.01·|k_xxν| + 8e-4·|k_xνν| ≲ 6.5
    lo, hi = cells[(1, 1)]
    assert hi[2, 2] - lo[2, 2] < 13.0


# --------------------------------------------------------------------------- mutation tests


def test_dropping_the_tail_bound_is_detected():
    """A low-degree β_P with η set to 0 (tail dropped) misses the reference; with η it contains it."""
    from workbench import plants
    from workbench.kernels import solve_kernel

    nus = np.array([-0.1, 0.05])
    sol = solve_kernel(plants.chebyshev(3.0, 5.0), nus, n=64, method="reference", quantities=("k", "k_xnu"))
    good = kb.chebyshev_polynomial_beta(3.0, 5.0, 0.1, J=12)
    bad = kb.PolynomialBeta("no-tail", {}, 0.1, good.degree, good.coeff_fn, None, None)
    for order, q in (((0, 0), "k"), ((1, 1), "k_xnu")):
        lo, hi = ke.kernel_points(good, sol.x, nus, orders=[order])[order]
        assert _inside(lo, hi, getattr(sol, q))
        lo, hi = ke.kernel_points(bad, sol.x, nus, orders=[order])[order]
        assert not _inside(lo, hi, getattr(sol, q))


def test_dropping_the_residual_is_detected(monkeypatch):
    """With N small and the residual term removed the enclosure misses the exact kernel."""
    c = 2.0
    pb = kb.polynomial_beta([(c, 0.0)], B_nu=0.1)
    xs = np.linspace(0, 1, 9)
    exact = -c * np.exp(c * xs)
    m = ke._build_model(pb, 0.0, 1, 0, 0, N=6)  # honest: the residual bound keeps it valid
    S, err = ps.clenshaw(m.G[0][0], xs)
    assert np.all(np.abs(S[0] - exact) <= err[0] + m.conv[0, 0] + m.ker[0, 0])

    real = ke._kernel_series
    monkeypatch.setattr(ke, "_kernel_series", lambda P, N: (real(P, N)[0], [[] for _ in P]))
    m = ke._build_model(pb, 0.0, 1, 0, 0, N=6)
    S, err = ps.clenshaw(m.G[0][0], xs)
    assert not np.all(np.abs(S[0] - exact) <= err[0] + m.conv[0, 0] + m.ker[0, 0])


def test_dropping_the_cell_remainder_is_detected(monkeypatch):
    """One wide ν-cell with a short ν-Taylor model (L = 3): the a-priori remainder is what makes
    the enclosure valid; replacing it by 0 gives enclosures that miss the closed form."""
    orders = [(0, 0), (1, 0), (0, 1), (1, 1), (0, 2)]
    xx, vv = np.linspace(0, 1, 101), np.linspace(-0.1, 0.1, 101)

    def all_inside(out):
        ok = True
        for (a, b), (lo, hi) in out.items():
            f = _exp_kernel_fn(*EXP2, a, b)
            for j in range(2):
                xs = xx[(xx >= 0.5 * j) & (xx <= 0.5 * (j + 1))]
                vals = f(xs[None, :], vv[:, None])
                ok &= bool(lo[0, j] <= vals.min() and vals.max() <= hi[0, j])
        return ok

    kw = dict(orders=orders, L=3, max_nu_width=1.0)
    pb = kb.exponential_polynomial_beta(*EXP2, 0.1)
    assert all_inside(ke.kernel_cells(pb, [0.0, 0.5, 1.0], [-0.1, 0.1], **kw))
    monkeypatch.setattr(ke, "_cell_remainder", lambda pb, c, h, L, amax: np.zeros(amax + 1))
    pb = kb.exponential_polynomial_beta(*EXP2, 0.1)  # fresh caches
    assert not all_inside(ke.kernel_cells(pb, [0.0, 0.5, 1.0], [-0.1, 0.1], **kw))


def test_input_validation():
    pb = kb.polynomial_beta([(1.0, 0.0)], B_nu=0.1)
    with pytest.raises(ValueError):
        ke.kernel_points(pb, [1.5], [0.0])
    with pytest.raises(ValueError):
        ke.kernel_points(pb, [0.5], [0.0], orders=[(5, 0)])
    with pytest.raises(ValueError):
        ke.kernel_cells(pb, [0.5, 0.2], [0.0, 0.1])
    with pytest.raises(ValueError):
        kb.polynomial_beta([], B_nu=0.1)


# --------------------------------------------------------------------------- timing (slow)


@pytest.mark.slow
def test_timing_256x256(paper_pb):
    import time

    xs = (np.arange(256) + 0.5) / 256
    nus = -0.1 + 0.2 * (np.arange(256) + 0.5) / 256
    t = time.process_time()
    pts = ke.kernel_points(paper_pb, xs, nus)
    t_pts = time.process_time() - t
    t = time.process_time()
    cells = ke.kernel_cells(paper_pb, np.linspace(0, 1, 257), np.linspace(-0.1, 0.1, 257))
    t_cells = time.process_time() - t
    print(f"points {t_pts:.1f}s cpu, cells {t_cells:.1f}s cpu")
    assert max(np.max(hi - lo) for lo, hi in pts.values()) < 1e-9
    assert t_pts < 60 and t_cells < 120
    lo, hi = cells[(1, 1)]
    assert np.max(np.maximum(np.abs(lo), np.abs(hi))) < 152.0  # rigorous sup|k_xν| bound
