"""Rigorous enclosures of β and its derivatives (workbench.certify.arith, .enclose.beta, .enclose.expr, .search.beta_sups).

Every enclosure is checked against dense float samples of *independent* numpy
references (closed forms written here, or sympy expressions lambdified to numpy), so a
non-rigorous evaluation (e.g. the midpoint instead of the ball) fails these tests.
"""

from __future__ import annotations

import math
from decimal import Decimal

import numpy as np
import pytest
import sympy as sp
from flint import arb, ctx

from workbench.balls import arb_precision
from workbench.certify.arith.arb_float import decimal_up, exact_arb, float_down, float_up, interval_ball
from workbench.certify.enclose import beta as be
from workbench.certify.enclose.beta import chebyshev_beta_arb, exponential_beta_arb, expression_beta_arb
from workbench.certify.enclose.beta_taylor import beta_nu_taylor
from workbench.certify.enclose.expr import arb_evaluator
from workbench.certify.search.beta_sups import rigorous_bounds, rigorous_sup_abs

X, NU = sp.symbols("x nu", real=True)
FIRST = ("beta", "beta_x", "beta_nu", "beta_xnu")
SECOND = ("beta_xx", "beta_nu2", "beta_xxnu", "beta_xnu2", "beta_nu3", "beta_xnu3")
ORDERS = {
    "beta": (0, 0), "beta_x": (1, 0), "beta_nu": (0, 1), "beta_xnu": (1, 1),
    "beta_xx": (2, 0), "beta_nu2": (0, 2), "beta_xxnu": (2, 1), "beta_xnu2": (1, 2),
    "beta_nu3": (0, 3), "beta_xnu3": (1, 3),
}


# ---------------------------------------------------------------------------
# independent numpy references
# ---------------------------------------------------------------------------


def sympy_refs(expr, names):
    """name → numpy function (x, nu) from sympy differentiation + lambdify."""
    out = {}
    for n in names:
        i, j = ORDERS[n]
        e = expr
        if i:
            e = sp.diff(e, X, i)
        if j:
            e = sp.diff(e, NU, j)
        f = sp.lambdify((X, NU), e, modules="numpy")
        out[n] = lambda x, nu, f=f: np.broadcast_to(np.asarray(f(x, nu), dtype=float), np.broadcast(x, nu).shape)
    return out


def cheb_refs(gamma, A):
    """Closed forms in θ (valid for x < 1) plus the x = 1 limits."""
    refs = sympy_refs(A * sp.cos((gamma + NU) * sp.acos(X)), FIRST + SECOND)

    def beta_x(x, nu):
        th, m = np.arccos(x), gamma + nu
        return A * m * np.sin(m * th) / np.sin(th)

    def beta_xnu(x, nu):
        th, m = np.arccos(x), gamma + nu
        return A * (np.sin(m * th) + m * th * np.cos(m * th)) / np.sin(th)

    refs["beta_x"], refs["beta_xnu"] = beta_x, beta_xnu
    refs["beta_nu"] = lambda x, nu: -A * np.arccos(x) * np.sin((gamma + nu) * np.arccos(x))
    limits = {  # at x = 1 (θ = 0)
        "beta": lambda m: A + 0 * m,
        "beta_x": lambda m: A * m**2,
        "beta_nu": lambda m: 0 * m,
        "beta_xnu": lambda m: 2 * A * m,
        "beta_xx": lambda m: A * m**2 * (m**2 - 1) / 3,
        "beta_nu2": lambda m: 0 * m,
        "beta_xxnu": lambda m: A * m * (4 * m**2 - 2) / 3,
        "beta_xnu2": lambda m: 2 * A + 0 * m,
        "beta_nu3": lambda m: 0 * m,
        "beta_xnu3": lambda m: 0 * m,
    }
    return refs, limits


def exp_refs(a0, a1, l0, l1):
    def parts(x, nu):
        a, lam = a0 + a1 * nu, l0 + l1 * nu
        return a, lam, np.exp(lam * x)

    def b(x, nu):
        a, lam, e = parts(x, nu)
        return a * e

    def bx(x, nu):
        a, lam, e = parts(x, nu)
        return a * lam * e

    def bn(x, nu):
        a, lam, e = parts(x, nu)
        return (a1 + a * l1 * x) * e

    def bxn(x, nu):
        a, lam, e = parts(x, nu)
        return (a1 * lam + a * l1 + a * lam * l1 * x) * e

    refs = sympy_refs((a0 + a1 * NU) * sp.exp((l0 + l1 * NU) * X), SECOND)
    refs.update(beta=b, beta_x=bx, beta_nu=bn, beta_xnu=bxn)
    return refs


def check_contains(enc: arb, values: np.ndarray, what: str):
    """Every float sample lies in the ball (up to the samples' own rounding)."""
    assert enc.is_finite(), f"{what}: enclosure not finite: {enc}"
    lo, hi = float(enc.lower()), float(enc.upper())
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v)]
    slack = 1e-9 * np.maximum(1.0, np.abs(v))
    bad = (v < lo - slack) | (v > hi + slack)
    assert not bad.any(), f"{what}: samples {v[bad][:3]} outside [{lo}, {hi}]"


def random_boxes(rng, n, nu_span=0.3):
    boxes = []
    for k in range(n):
        w = [1.0, 0.25, 1e-2, 1e-4][k % 4]
        if k % 5 == 0:
            a = 1.0 - w  # touching x = 1
        elif k % 5 == 1:
            a = 0.0  # touching x = 0
        else:
            a = rng.uniform(0, 1 - w)
        wn = [0.6, 0.1, 1e-3, 0.0][(k // 4) % 4]
        c = rng.uniform(-nu_span + wn / 2, nu_span - wn / 2)
        boxes.append((a, min(1.0, a + w), c - wn / 2, c + wn / 2))
    return boxes


def sample_box(rng, b, n=25, x_max=1.0):
    xs = np.concatenate([[b[0], b[1]], rng.uniform(b[0], b[1], n)])
    ns = np.concatenate([[b[2], b[3]], rng.uniform(b[2], b[3], n)])
    xs = np.minimum(xs, x_max)
    return xs[:, None], ns[None, :]


# ---------------------------------------------------------------------------
# enclosures contain samples
# ---------------------------------------------------------------------------

CHEB_PARAMS = [(3.0, 5.0), (0.5, -2.0), (7.3, 1.0), (-1.2, 3.0)]
EXP_PARAMS = [(1.0, 0.5, -1.0, 1.0), (-2.0, 1.5, 0.7, -2.0), (0.3, 0.0, 2.0, 0.5)]


@pytest.mark.parametrize("gamma,A", CHEB_PARAMS)
def test_chebyshev_enclosures_contain_samples(gamma, A):
    rng = np.random.default_rng(int(1000 * abs(gamma)) + 7)
    fns = chebyshev_beta_arb(gamma, A)
    refs, limits = cheb_refs(gamma, A)
    with arb_precision(80):
        for b in random_boxes(rng, 24):
            X_, N_ = interval_ball(b[0], b[1]), interval_ball(b[2], b[3])
            for name in FIRST + SECOND:
                # the lambdified second derivatives cancel catastrophically near x = 1
                xs, ns = sample_box(rng, b, x_max=1.0 - (1e-7 if name in FIRST else 1e-4))
                enc = fns[name](X_, N_)
                with np.errstate(all="ignore"):
                    vals = refs[name](xs, ns)
                check_contains(enc, vals, f"{name} on {b}")
                if b[1] == 1.0:
                    check_contains(enc, limits[name](gamma + ns), f"{name} at x=1 on {b}")


@pytest.mark.parametrize("gamma,A", CHEB_PARAMS[:2])
def test_chebyshev_points_are_tight(gamma, A):
    """Point enclosures (x = 1 included) are tiny balls around the reference values."""
    fns = chebyshev_beta_arb(gamma, A)
    refs, limits = cheb_refs(gamma, A)
    for nu in (-0.1, 0.0, 0.07):
        for name in FIRST + SECOND:
            v = fns[name](arb(1), arb(nu))
            assert v.rad() < 1e-12 * (1 + abs(float(v.mid())))
            assert abs(float(v.mid()) - limits[name](gamma + nu)) < 1e-10 * (1 + abs(limits[name](gamma + nu)))
            x = 0.37
            v = fns[name](arb(x), arb(nu))
            assert abs(float(v.mid()) - float(refs[name](x, nu))) < 1e-9 * (1 + abs(float(v.mid())))


@pytest.mark.parametrize("params", EXP_PARAMS)
def test_exponential_enclosures_contain_samples(params):
    rng = np.random.default_rng(11)
    fns = exponential_beta_arb(*params)
    refs = exp_refs(*params)
    for b in random_boxes(rng, 20, nu_span=0.5):
        xs, ns = sample_box(rng, b)
        X_, N_ = interval_ball(b[0], b[1]), interval_ball(b[2], b[3])
        for name in FIRST + SECOND:
            check_contains(fns[name](X_, N_), refs[name](xs, ns), f"{name} on {b}")


EXPRESSIONS = [
    sp.sin(3 * X + NU) * sp.exp(-X * NU) + sp.sqrt(1 + X),
    (1 + NU**2) / (2 + sp.cos(5 * X)) + sp.atan(X - NU) - sp.log(2 + X + NU),
    sp.tanh(4 * X * NU) * sp.cosh(X) + (1 + X) ** sp.Rational(3, 2) * NU + sp.Float(0.1) * sp.asin(X / 2),
    2 ** (X * NU) + sp.pi * sp.sinh(X - 0.5) ** 3 + sp.acos(X / 3) * sp.E,
]


@pytest.mark.parametrize("k", range(len(EXPRESSIONS)))
def test_expression_enclosures_contain_samples(k):
    expr = EXPRESSIONS[k]
    rng = np.random.default_rng(100 + k)
    fns = expression_beta_arb(expr)
    refs = sympy_refs(expr, FIRST + SECOND)
    for b in random_boxes(rng, 16, nu_span=0.5):
        xs, ns = sample_box(rng, b)
        X_, N_ = interval_ball(b[0], b[1]), interval_ball(b[2], b[3])
        for name in FIRST + SECOND:
            check_contains(fns[name](X_, N_), refs[name](xs, ns), f"{name} of {expr} on {b}")


def test_elementary_functions_contain_samples():
    """Each supported function on random balls, incl. ones straddling extrema of sin/cos."""
    rng = np.random.default_rng(5)
    cases = {
        sp.sin(X): np.sin, sp.cos(X): np.cos, sp.tan(X): np.tan, sp.exp(X): np.exp,
        sp.log(X): np.log, sp.sqrt(X): np.sqrt, sp.sinh(X): np.sinh, sp.cosh(X): np.cosh,
        sp.tanh(X): np.tanh, sp.atan(X): np.arctan, sp.asin(X): np.arcsin, sp.acos(X): np.arccos,
        sp.Abs(X): np.abs, X**3: lambda v: v**3, X**-2: lambda v: v**-2.0, X**4: lambda v: v**4,
        X ** sp.Rational(1, 3): np.cbrt, X**2.5: lambda v: v**2.5, sp.sign(X): np.sign,
        sp.Max(X, 1 - X): lambda v: np.maximum(v, 1 - v), sp.cot(X): lambda v: 1 / np.tan(v),
    }
    for expr, ref in cases.items():
        f = arb_evaluator(expr)
        for _ in range(60):
            c = rng.uniform(-8, 8)
            r = 10.0 ** rng.uniform(-6, 0.7)
            ball = interval_ball(c - r, c + r)
            v = f(ball, arb(0))
            xs = np.concatenate([[c - r, c + r, c], rng.uniform(c - r, c + r, 200)])
            with np.errstate(all="ignore"):
                vals = ref(xs)
            if not v.is_finite():
                continue  # an indeterminate ball claims nothing
            assert np.all(np.isfinite(vals)), f"{expr}: finite enclosure {v} but samples leave the domain"
            check_contains(v, vals, f"{expr} on [{c - r}, {c + r}]")
    # tight at extrema: cos on a ball around 0 is [cos r, 1], not 1 + r
    v = arb_evaluator(sp.cos(X))(interval_ball(-0.5, 0.5), arb(0))
    # (the returned ball's 30-bit radius adds up to ~2^-30 of the width)
    assert 1.0 <= float(v.upper()) <= 1.0 + 1e-9 and math.cos(0.5) - 1e-9 <= float(v.lower()) <= math.cos(0.5)


@pytest.mark.parametrize("kind", ["sinc", "C2", "S3", "Q3"])
def test_entire_helper_functions(kind):
    """sinc, C2 = (1-cos t)/t², S3 = (t-sin t)/t³, Q3 = (sin t - t cos t)/t³ on random balls."""
    rng = np.random.default_rng(len(kind))

    def ref(t):
        t = np.asarray(t, dtype=float)
        with np.errstate(all="ignore"):
            direct = {
                "sinc": np.sin(t) / t,
                "C2": (1 - np.cos(t)) / t**2,
                "S3": (t - np.sin(t)) / t**3,
                "Q3": (np.sin(t) - t * np.cos(t)) / t**3,
            }[kind]
        u = t * t  # short Taylor series where the direct forms cancel
        series = {
            "sinc": 1 - u / 6 + u * u / 120,
            "C2": 0.5 - u / 24 + u * u / 720,
            "S3": 1 / 6 - u / 120 + u * u / 5040,
            "Q3": 1 / 3 - u / 30 + u * u / 840,
        }[kind]
        return np.where(np.abs(t) < 1e-2, series, direct)

    for _ in range(150):
        c = rng.uniform(-7, 7) * rng.choice([1.0, 1e-3])
        r = 10.0 ** rng.uniform(-8, 0.5)
        v = be._even_fn(kind, interval_ball(c - r, c + r))
        ts = np.concatenate([[c - r, c + r, c, 0.0 if abs(c) < r else c], rng.uniform(c - r, c + r, 300)])
        check_contains(v, ref(ts), f"{kind} on [{c - r}, {c + r}]")
    at0 = {"sinc": 1.0, "C2": 0.5, "S3": 1 / 6, "Q3": 1 / 3}[kind]
    with arb_precision(80):
        v = be._even_fn(kind, arb(0))
    assert abs(float(v.mid()) - at0) < 1e-16 and v.rad() < 1e-20


def test_budget_exhaustion_keeps_a_valid_upper_bound():
    f = exponential_beta_arb()["beta_nu"]
    full = rigorous_sup_abs(f, 0.1)
    short = rigorous_sup_abs(f, 0.1, max_boxes=5)
    assert full.converged and not short.converged and "budget" in short.message
    assert short.upper >= full.lower and short.lower <= full.upper


def test_checker_catches_a_midpoint_evaluation():
    """The containment check fails for a non-rigorous (midpoint-only) 'enclosure'."""
    fns = chebyshev_beta_arb(3.0, 5.0)
    refs, _ = cheb_refs(3.0, 5.0)
    b = (0.2, 0.6, -0.1, 0.1)
    mid_only = fns["beta_x"](arb(0.4), arb(0.0))
    xs, ns = sample_box(np.random.default_rng(0), b)
    with pytest.raises(AssertionError):
        check_contains(mid_only, refs["beta_x"](xs, ns), "midpoint")


# ---------------------------------------------------------------------------
# singularities, unsupported nodes, edges
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "expr",
    [1 / (X - sp.Rational(1, 2)), 1 / (X - 0.3 + NU), sp.log(X) + NU, sp.tan(2 * X) * (1 + NU),
     sp.sqrt(X - sp.Rational(1, 4))],
)
def test_genuine_singularity_gives_infinite_upper(expr):
    s = rigorous_sup_abs(arb_evaluator(expr), 0.1)
    assert s.upper == math.inf and not s.finite and not s.converged
    assert s.message


def test_singular_expression_family_is_not_finite():
    r = rigorous_bounds("expression", {"expr": NU / (X - sp.Rational(1, 3))}, 0.1, lipschitz=False)
    assert not r.finite
    assert r.sups["beta"].upper == math.inf
    assert r.upper_strings[0] == "inf"


def test_removable_singularity_in_generic_form_is_never_finite_but_family_form_is():
    """sympy's β_x of the Chebyshev plant is 0·∞ at x = 1: generic Arb can only say ∞."""
    generic = expression_beta_arb(5 * sp.cos((3 + NU) * sp.acos(X)))
    s = rigorous_sup_abs(generic["beta_x"], 0.1, max_boxes=20_000)
    assert s.upper == math.inf
    fam = rigorous_sup_abs(chebyshev_beta_arb(3.0)["beta_x"], 0.1)
    assert fam.finite and fam.converged


def test_edge_boxes_stay_in_the_domain():
    """Boxes touching x = 0 or x = 1 are exact balls: sqrt(x), sqrt(1-x) stay finite."""
    for expr, sup in [(sp.sqrt(X), 1.0), (sp.sqrt(1 - X) * (1 + NU), 1.1), (sp.asin(X) + NU, math.pi / 2 + 0.1)]:
        s = rigorous_sup_abs(arb_evaluator(expr), 0.1)
        assert s.converged and sup <= s.upper <= sup * (1 + 1e-3) + 1e-12


@pytest.mark.parametrize(
    "expr,name",
    [(sp.gamma(X), "gamma"), (sp.besselj(0, X), "besselj"), (sp.Function("g")(X), "g"),
     (X + sp.Symbol("y"), "y"), (sp.erf(X) * NU, "erf"), (sp.I * X, "ImaginaryUnit"),
     (sp.Piecewise((X, X > 0.5), (NU, True)), "Piecewise")],
)
def test_unsupported_nodes_raise_naming_the_node(expr, name):
    with pytest.raises(ValueError, match=name):
        arb_evaluator(expr)


def test_precision_is_restored():
    old = ctx.prec
    rigorous_sup_abs(chebyshev_beta_arb(3.0)["beta"], 0.1, prec=200)
    arb_evaluator(sp.sin(X), prec=150)
    assert ctx.prec == old
    with pytest.raises(RuntimeError):
        with arb_precision(300):
            raise RuntimeError
    assert ctx.prec == old


def test_outward_rounding_helpers():
    rng = np.random.default_rng(3)
    for _ in range(200):
        v = arb(rng.normal()) / 3 + arb(0, 10.0 ** rng.uniform(-20, -1))
        up, dn = float_up(v), float_down(v)
        assert exact_arb(up) >= v.upper() and exact_arb(dn) <= v.lower()
        assert Decimal(decimal_up(up)) >= Decimal(up)
    assert float_up(arb.nan()) == math.inf
    # the float 48.05 is 48.04999999999999715783...: rounded up to 17 digits
    assert decimal_up(48.05) == "48.049999999999998"
    assert decimal_up(0.1) == "0.10000000000000001"
    b = interval_ball(0.0, 0.5)
    assert b.lower() == 0 and b.upper() == arb(0.5)


# ---------------------------------------------------------------------------
# known sups
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("gamma,A,B_nu", [(3.0, 5.0, 0.1), (2.0, 1.5, 0.3), (5.5, 2.0, 0.05)])
def test_chebyshev_corner_sups(gamma, A, B_nu):
    """β_x and β_xν are largest at the corner (1, B_ν): A m² and 2 A m."""
    tol = 1e-3
    fns = chebyshev_beta_arb(gamma, A)
    m = gamma + B_nu
    for name, exact in (("beta_x", A * m * m), ("beta_xnu", 2 * A * m)):
        s = rigorous_sup_abs(fns[name], B_nu, tol_rel=tol)
        assert s.converged
        assert s.upper >= exact and s.lower <= exact * (1 + 1e-14)
        assert s.upper <= (1 + tol) * exact
        assert abs(s.argmax[0] - 1.0) < 1e-2 and abs(s.argmax[1] - B_nu) < 1e-2 * B_nu + 1e-12


def test_chebyshev_paper_plant_bounds():
    """γ = 3, A = 5, B_ν = 0.1: the sampled B̆ (workbench.bounds) lies below the guaranteed
    upper ends, which are within 0.1 % of it; K ≥ |∇β_xν(1, B_ν)|."""
    r = rigorous_bounds("chebyshev", {"gamma": 3.0, "amplitude": 5.0}, 0.1)
    m = 3.1
    sampled = (5.0, 5 * math.pi / 2, 5 * m * m, 2 * 5 * m)
    for (lo, hi), s, dec in zip(r.pairs, sampled, r.upper_strings):
        assert lo <= s * (1 + 1e-12) and s <= hi <= s * (1 + 1e-3)
        assert Decimal(dec) >= Decimal(hi)
    assert r.converged and r.finite
    kxx = 5 * m * m * (m * m - 1) / 3
    kxxnu, kxnunu = 5 * m * (4 * m * m - 2) / 3, 10.0
    assert r.K.upper >= math.hypot(kxxnu, kxnunu) >= r.K.lower * (1 - 1e-12)
    assert r.lipschitz["beta_x"].upper >= math.hypot(kxx, 2 * 5 * m)
    assert r.K.upper <= 1.001 * math.hypot(kxxnu, kxnunu)


@pytest.mark.parametrize("params", [(1.0, 0.5, -1.0, 1.0), (2.0, 1.0, 0.5, 0.8), (-1.5, -0.4, -2.0, 0.3)])
def test_exponential_sup_beta_at_corners(params):
    """|a(ν)| e^{λ(ν)x} with a of fixed sign and log|a| + λ monotone: sup at a corner."""
    B_nu, tol = 0.2, 1e-3
    refs = exp_refs(*params)
    corners = max(abs(float(refs["beta"](x, n))) for x in (0.0, 1.0) for n in (-B_nu, B_nu))
    s = rigorous_sup_abs(exponential_beta_arb(*params)["beta"], B_nu, tol_rel=tol)
    assert s.converged and corners <= s.upper <= (1 + tol) * corners


@pytest.mark.parametrize("family,params,B_nu", [
    ("chebyshev", {"gamma": 2.5, "amplitude": 3.0}, 0.2),
    ("exponential", {}, 0.1),
    ("expression", EXPRESSIONS[0], 0.3),
])
def test_rigorous_bounds_dominate_dense_sampling(family, params, B_nu):
    """Upper ≥ max over a dense grid of |f| and of the central-difference |∇f|; lower ≤ it·(1+tol)."""
    r = rigorous_bounds(family, params, B_nu)
    assert r.finite
    if family == "chebyshev":
        refs, _ = cheb_refs(params["gamma"], params["amplitude"])
    elif family == "exponential":
        refs = exp_refs(1.0, 0.5, -1.0, 1.0)
    else:
        refs = sympy_refs(params, FIRST + SECOND)
    x = np.linspace(0, 1 - 1e-9, 401)[:, None]
    nu = np.linspace(-B_nu, B_nu, 81)[None, :]
    for name in FIRST:
        with np.errstate(all="ignore"):
            F = refs[name](x, nu)
        top = np.nanmax(np.abs(F))
        s = r.sups[name]
        assert top <= s.upper and s.lower <= s.upper
        with np.errstate(all="ignore"):
            at = abs(float(refs[name](*s.argmax)))  # nan for the 0/0 forms at x = 1: skipped
        assert not s.lower > at * (1 + 1e-9) + 1e-12
        assert s.upper <= (1 + 2e-3) * max(top, s.lower) + 1e-12
        gx, gn = np.gradient(F, x[:, 0], nu[0, :])
        assert np.nanmax(np.hypot(gx, gn)[2:-2, 2:-2]) <= r.lipschitz[name].upper * (1 + 1e-3)
    assert r.K.upper >= max(s.upper for s in r.lipschitz.values()) * (1 - 1e-15)


def test_decimal_strings_feed_the_constants_engine_format():
    r = rigorous_bounds("exponential", {}, 0.1, lipschitz=False)
    for s, hi in zip(r.upper_strings, r.upper):
        assert Decimal(s) >= Decimal(hi) and float(s) >= hi
        assert "e" not in s.lower()
    d = r.to_json()
    assert d["bounds_upper_strings"] == list(r.upper_strings)


# ---------------------------------------------------------------------------
# ν-Taylor enclosures at sensor points
# ---------------------------------------------------------------------------


def _cheb_dnu(gamma, A, k, s, nu):
    th = np.arccos(s)
    t = (gamma + nu) * th
    return A * th**k * np.cos(t + k * np.pi / 2)


def _exp_dnu(a0, a1, l0, l1, k, s, nu):
    a, lam = a0 + a1 * nu, l0 + l1 * nu
    return np.exp(lam * s) * (a * (l1 * s) ** k + k * a1 * (l1 * s) ** max(k - 1, 0))


@pytest.mark.parametrize("method", ["auto", "arb"])
@pytest.mark.parametrize("family", ["chebyshev", "exponential"])
def test_beta_nu_taylor_contains_samples(family, method):
    rng = np.random.default_rng(21)
    s = np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 8)])
    c = rng.uniform(-0.3, 0.3, 12)
    w = np.where(np.arange(12) % 3 == 0, 0.0, rng.uniform(0, 0.2, 12))
    lo, hi = c - w, c + w
    if family == "chebyshev":
        params = {"gamma": 3.7, "amplitude": -2.5}
        ref = lambda k, ss, nn: _cheb_dnu(3.7, -2.5, k, ss, nn)  # noqa: E731
    else:
        params = {"a0": 1.2, "a1": -0.7, "lam0": 0.4, "lam1": 1.3}
        ref = lambda k, ss, nn: _exp_dnu(1.2, -0.7, 0.4, 1.3, k, ss, nn)  # noqa: E731
    order = 4
    enc = beta_nu_taylor(family, params, s, lo, hi, order=order, method=method)
    assert enc.lo.shape == (order + 1, 12, 10) and enc.order == order
    assert enc.method == ("float" if method == "auto" else "arb")
    nus = lo[:, None] + (hi - lo)[:, None] * np.linspace(0, 1, 41)[None, :]  # (12, 41)
    for k in range(order + 1):
        L, H = enc[k]
        v = ref(k, s[None, None, :], nus[:, :, None])  # (12, 41, 10)
        slack = 1e-12 * np.maximum(1.0, np.abs(v))
        assert np.all(v >= L[:, None, :] - slack) and np.all(v <= H[:, None, :] + slack)
        if method == "auto" or family == "chebyshev":
            # exact-range methods: the width is the sampled range up to a tiny excess
            rng_w = v.max(axis=1) - v.min(axis=1)
            assert np.all(H - L <= 1.02 * rng_w + 1e-10)


def test_beta_nu_taylor_float_agrees_with_arb():
    rng = np.random.default_rng(8)
    s = rng.uniform(0, 1, 15)
    c = rng.uniform(-0.1, 0.1, 30)
    w = rng.uniform(0, 0.01, 30)
    fl = beta_nu_taylor("chebyshev", {"gamma": 3.0}, s, c - w, c + w, 3)
    ar = beta_nu_taylor("chebyshev", {"gamma": 3.0}, s, c - w, c + w, 3, method="arb")
    assert fl.method == "float" and ar.method == "arb"
    # both are exact ranges; Arb's ν ball has a 30-bit radius (rounded up by ≤ 2^-30)
    width_a = ar.hi - ar.lo
    assert np.all(fl.lo <= ar.hi) and np.all(fl.hi >= ar.lo)
    assert np.all(np.abs(fl.lo - ar.lo) <= 1e-12 + 1e-7 * width_a)
    assert np.all(np.abs(fl.hi - ar.hi) <= 1e-12 + 1e-7 * width_a)


def test_beta_nu_taylor_expression_uses_arb():
    expr = sp.sin(2 * X + NU**2) + NU * X
    s = np.array([0.0, 0.3, 1.0])
    enc = beta_nu_taylor("expression", expr, s, [-0.1, 0.2], [0.1, 0.2], order=3)
    assert enc.method == "arb"
    refs = sympy_refs(expr, ("beta", "beta_nu", "beta_nu2", "beta_nu3"))
    for k, n in enumerate(("beta", "beta_nu", "beta_nu2", "beta_nu3")):
        for i, (a, b) in enumerate([(-0.1, 0.1), (0.2, 0.2)]):
            v = refs[n](s[None, :], np.linspace(a, b, 21)[:, None])
            assert np.all(v >= enc.lo[k, i] - 1e-12) and np.all(v <= enc.hi[k, i] + 1e-12)


def test_beta_nu_taylor_rejects_bad_input():
    with pytest.raises(ValueError):
        beta_nu_taylor("chebyshev", {"gamma": 3.0}, [0.5, 1.2], [0.0], [0.1])
    with pytest.raises(ValueError):
        beta_nu_taylor("chebyshev", {"gamma": 3.0}, [0.5], [0.2], [0.1])
    with pytest.raises(ValueError):
        beta_nu_taylor("nope", {}, [0.5], [0.0], [0.1])


@pytest.mark.timeout(120)  # a hang guard; the speed itself is a benchmark's business, not a test's
def test_beta_nu_taylor_on_many_intervals():
    """~2000 intervals × 100 sensors × 4 orders (the float path's batch shape)."""
    rng = np.random.default_rng(1)
    c = rng.uniform(-0.1, 0.1, 2000)
    w = rng.uniform(0, 0.01, 2000)
    enc = beta_nu_taylor("chebyshev", {"gamma": 3.0}, np.linspace(0, 1, 100), c - w, c + w, 3)
    assert enc.lo.shape == (4, 2000, 100) and np.all(enc.lo <= enc.hi)


@pytest.mark.slow
def test_slow_many_parameter_sets():
    """Wider sweep: rigorous bounds dominate sampling for several Chebyshev plants."""
    for gamma, A, B in [(1.0, 5.0, 0.5), (4.0, 2.0, 0.25), (9.0, 1.0, 0.1), (0.2, 3.0, 0.15)]:
        test_rigorous_bounds_dominate_dense_sampling("chebyshev", {"gamma": gamma, "amplitude": A}, B)
