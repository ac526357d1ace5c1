"""β(x, ν) and its derivatives as Arb functions, for each plant family.

What it proves: :func:`family_functions` returns, per derivative name, a function of two Arb
balls whose value contains that derivative of β at every point of the balls (or ``nan``).
The Chebyshev forms use θ = arccos x and the entire functions sinc, C2, S3, Q3 (below) so the
removable singularities at x = 1 never appear.

What it assumes: Arb's guarantees; the
truncation bound of the even series (Leibniz, see ``_COEFFS``).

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

import math
from typing import Callable, Mapping
from fractions import Fraction

import sympy as sp
from flint import arb

from ...balls import arb_precision
from ..arith.arb_float import exact_arb, float_up, is_interval_param, param_arb, param_bounds
from ..arith.arb_interval import (
    ARB_ZERO,
    ball_cos,
    ball_finite,
    ball_ipow,
    ball_nan,
    ball_recip,
    ball_sin,
    ball_sq,
)
from .expr import DEFAULT_PREC, ArbFunction, arb_evaluator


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
    s, c = ball_sin(t), ball_cos(t)
    if kind == "C2":
        return (1 - c) * ball_recip(ball_sq(t))
    if kind == "S3":
        return (t - s) * ball_recip(ball_ipow(t, 3))
    if kind == "Q3":
        return (s - t * c) * ball_recip(ball_ipow(t, 3))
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
    if not ball_finite(b):
        return ball_nan()
    lo, hi = b.lower(), b.upper()
    if lo >= 0:
        a, c = lo, hi
    elif hi <= 0:
        a, c = -hi, -lo
    else:
        a, c = ARB_ZERO, (-lo).max(hi)
    g_lo, g_hi = _GLOBAL[kind]
    glob = exact_arb(g_lo).union(exact_arb(g_hi))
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
    if not ball_finite(x):
        return ball_nan()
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
    return (ball_cos(t), -ball_sin(t), -ball_cos(t), ball_sin(t))[k]


def _sin_deriv(k: int, t: arb) -> arb:
    k %= 4
    return (ball_sin(t), ball_cos(t), -ball_sin(t), -ball_cos(t))[k]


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
                c[key] = ball_cos(self.t)
            elif key == "sin":
                c[key] = ball_sin(self.t)
            elif key.endswith("_t"):
                c[key] = _even_fn(key[:-2], self.t)
            elif key.endswith("_th"):
                c[key] = _even_fn(key[:-3], self.th)
            else:  # pragma: no cover
                raise KeyError(key)
        return c[key]


def _chebyshev_curvatures(pieces):
    """(β_xx, β_xxν) of the Chebyshev plant, from the θ = arccos x pieces (:class:`_Cheb`): for K."""

    def _P(p: _Cheb) -> arb:
        m2 = ball_sq(p.m)
        return (
            m2 * p.get("Q3_t")
            - p.get("Q3_th")
            + m2 * ball_sq(p.th) * (p.get("S3_t") * p.get("C2_th") - p.get("C2_t") * p.get("S3_th"))
        )

    def beta_xx(x, nu):
        p = pieces(x, nu)
        return p.A * ball_sq(p.m) * _P(p) * ball_recip(ball_ipow(p.get("sinc_th"), 3))

    def beta_xxnu(x, nu):
        p = pieces(x, nu)
        inner = _P(p) + ball_sq(p.m) * p.get("sinc_th") * p.get("sinc_t") - p.get("Q3_th") * p.get("cos")
        return p.A * p.m * inner * ball_recip(ball_ipow(p.get("sinc_th"), 3))

    return beta_xx, beta_xxnu


def _chebyshev_nu_orders(pieces, beta_x, beta_xnu):
    """(k ↦ ∂_ν^k β, k ↦ ∂_ν^k β_x) of the Chebyshev plant, from the θ = arccos x pieces."""

    def nu_k(k: int) -> ArbFn:
        def f(x, nu):
            p = pieces(x, nu)
            return p.A * ball_ipow(p.th, k) * _cos_deriv(k, p.t)

        return f

    def x_nu_k(k: int) -> ArbFn:
        if k == 0:
            return beta_x
        if k == 1:
            return beta_xnu

        def f(x, nu):
            p = pieces(x, nu)
            num = p.m * ball_ipow(p.th, k - 1) * _sin_deriv(k, p.t) + k * ball_ipow(p.th, k - 2) * _sin_deriv(k - 1, p.t)
            return p.A * num * ball_recip(p.get("sinc_th"))

        return f

    return nu_k, x_nu_k


def chebyshev_beta_arb(gamma, amplitude=5.0, max_nu_order: int = 3) -> dict[str, ArbFn]:
    """Arb functions (x_ball, nu_ball) → ball for the Chebyshev plant β = A cos((γ+ν) arccos x).

    ``gamma``, ``amplitude``: floats, or intervals ``(lo, hi)`` (a parameter box: the balls
    then contain the value of every plant of the box).

    Keys: ``beta, beta_x, beta_nu, beta_xnu`` (B̆), ``beta_xx, beta_nu2, beta_xxnu,
    beta_xnu2`` (for K), and ``beta_nu{k}`` = ∂_ν^k β, ``beta_xnu{k}`` = ∂_ν^k β_x for
    k ≤ ``max_nu_order`` (``beta_nu1``/``beta_xnu1`` are aliases).  Forms with sinc/C2/S3/Q3
    in θ = arccos x (module docstring): finite and tight at x = 1.  x is intersected
    with [0, 1], the domain of arccos.
    """
    for name, v in (("gamma", gamma), ("amplitude", amplitude)):
        if not all(math.isfinite(e) for e in param_bounds(v)):
            raise ValueError(f"{name} must be finite, got {v!r}")
    # a float exactly, or an interval (lo, hi) as a ball: every formula below is algebraic in
    # (A, γ), so its ball value then contains the derivative of every plant of the box
    G, A = param_arb(gamma), param_arb(amplitude)

    def pieces(x, nu) -> _Cheb:
        x = x if isinstance(x, arb) else exact_arb(x)
        nu = nu if isinstance(nu, arb) else exact_arb(nu)
        return _Cheb(A, G, x, nu)

    def beta(x, nu):
        p = pieces(x, nu)
        return p.A * p.get("cos")

    def beta_nu(x, nu):
        p = pieces(x, nu)
        return -p.A * p.th * p.get("sin")

    def beta_x(x, nu):
        p = pieces(x, nu)
        return p.A * ball_sq(p.m) * p.get("sinc_t") * ball_recip(p.get("sinc_th"))

    def beta_xnu(x, nu):
        p = pieces(x, nu)
        return p.A * p.m * (p.get("sinc_t") + p.get("cos")) * ball_recip(p.get("sinc_th"))

    def beta_nu2(x, nu):
        p = pieces(x, nu)
        return -p.A * ball_sq(p.th) * p.get("cos")

    def beta_xnu2(x, nu):
        p = pieces(x, nu)
        return p.A * (2 * p.get("cos") - p.t * p.get("sin")) * ball_recip(p.get("sinc_th"))

    beta_xx, beta_xxnu = _chebyshev_curvatures(pieces)
    nu_k, x_nu_k = _chebyshev_nu_orders(pieces, beta_x, beta_xnu)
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


def _symbols_of(expr: sp.Expr, bound=()) -> tuple[sp.Symbol, sp.Symbol]:
    """The expression's own x and nu symbols (matched by name), or the module's; any other
    symbol must be one of the ``bound`` names (parameters bound to balls)."""
    xs, ns = X_SYM, NU_SYM
    for s in expr.free_symbols:
        if s.name == "x":
            xs = s
        elif s.name == "nu":
            ns = s
        elif s.name not in bound:
            raise ValueError(f"unsupported symbol {s.name!r}: only x and nu are allowed")
    return xs, ns


def expression_beta_arb(expr: sp.Expr, max_nu_order: int = 3, prec: int = DEFAULT_PREC,
                        bindings: Mapping[str, arb] | None = None) -> dict[str, ArbFn]:
    """Arb functions for β given as a sympy expression: derivatives by ``sp.diff``, then compiled.

    Same keys as :func:`chebyshev_beta_arb`.  Compilation errors (unsupported nodes) are
    raised here, eagerly.  ``bindings``: symbols other than x and nu (a parameter box's
    parameter) by name, each evaluated as the given constant ball.
    """
    if not isinstance(expr, sp.Expr):
        raise ValueError(f"expected a sympy expression, got {type(expr).__name__}")
    bindings = dict(bindings or {})
    xs, ns = _symbols_of(expr, tuple(bindings))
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
            cache[(i, j)] = arb_evaluator(e, prec=prec, bindings=bindings)
        out[name] = cache[(i, j)]
    return out


def _exponential_expr(a0, a1, lam0, lam1) -> sp.Expr:
    """The exponential family's β; a parameter given as an interval stays a symbol of its name."""
    r = [sp.Symbol(n, real=True) if is_interval_param(v) else sp.Rational(float(v))  # exact binary values
         for n, v in (("a0", a0), ("a1", a1), ("lam0", lam0), ("lam1", lam1))]
    return (r[0] + r[1] * NU_SYM) * sp.exp((r[2] + r[3] * NU_SYM) * X_SYM)


def exponential_beta_arb(a0=1.0, a1=0.5, lam0=-1.0, lam1=1.0,
                         max_nu_order: int = 3, prec: int = DEFAULT_PREC) -> dict[str, ArbFn]:
    """Arb functions for β = (a0 + a1 ν) e^{(lam0 + lam1 ν) x} (closed forms by sympy, exact
    parameters; a parameter given as an interval (lo, hi) is a symbol bound to its ball)."""
    given = {"a0": a0, "a1": a1, "lam0": lam0, "lam1": lam1}
    for n, v in given.items():
        if not all(math.isfinite(e) for e in param_bounds(v)):
            raise ValueError(f"{n} must be finite, got {v!r}")
    with arb_precision(prec):
        bindings = {n: param_arb(v) for n, v in given.items() if is_interval_param(v)}
    return expression_beta_arb(_exponential_expr(a0, a1, lam0, lam1), max_nu_order=max_nu_order, prec=prec,
                               bindings=bindings)


_EXP_DEFAULTS = {"a0": 1.0, "a1": 0.5, "lam0": -1.0, "lam1": 1.0}


def _param(v, name: str):
    """A parameter value: a float, or an interval (lo, hi) of floats, lo ≤ hi (a family box)."""
    if isinstance(v, (tuple, list)):
        if len(v) != 2:
            raise ValueError(f"{name}: an interval parameter is (lo, hi), got {v!r}")
        lo, hi = float(v[0]), float(v[1])
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ValueError(f"{name}: an interval parameter needs finite lo <= hi, got {v!r}")
        return (lo, hi) if lo < hi else lo
    return float(v)


def normalise_family(family: str, params) -> tuple[str, dict]:
    if family == "chebyshev":
        p = dict(params or {})
        if "gamma" not in p:
            raise ValueError("chebyshev needs params['gamma']")
        unknown = set(p) - {"gamma", "amplitude"}
        if unknown:
            raise ValueError(f"unknown chebyshev params {sorted(unknown)}")
        return family, {"gamma": _param(p["gamma"], "gamma"), "amplitude": _param(p.get("amplitude", 5.0), "amplitude")}
    if family == "exponential":
        p = dict(_EXP_DEFAULTS)
        given = dict(params or {})
        unknown = set(given) - set(p)
        if unknown:
            raise ValueError(f"unknown exponential params {sorted(unknown)}")
        p.update({k: _param(v, k) for k, v in given.items()})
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
        bindings = dict(params.get("bindings") or {}) if isinstance(params, Mapping) else {}
        if bindings:  # a parameter box: {name: (lo, hi)} for the formula's free symbols
            return family, {"expr": e, "bindings": {k: _param(v, k) for k, v in bindings.items()}}
        return family, {"expr": e}
    raise ValueError(f"unknown family {family!r}; expected chebyshev, exponential or expression")


def family_functions(family: str, params, max_nu_order: int = 3, prec: int = DEFAULT_PREC) -> dict[str, ArbFn]:
    """Dispatch to :func:`chebyshev_beta_arb` / :func:`exponential_beta_arb` / :func:`expression_beta_arb`."""
    family, p = normalise_family(family, params)
    if family == "chebyshev":
        return chebyshev_beta_arb(p["gamma"], p["amplitude"], max_nu_order=max_nu_order)
    if family == "exponential":
        return exponential_beta_arb(**p, max_nu_order=max_nu_order, prec=prec)
    with arb_precision(prec):
        bindings = {k: param_arb(v) for k, v in p.get("bindings", {}).items()}
    return expression_beta_arb(p["expr"], max_nu_order=max_nu_order, prec=prec, bindings=bindings)

