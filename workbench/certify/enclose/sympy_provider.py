"""A closed-form f(x, ν) as an enclosure provider: the tests' independent reference.

:class:`SympyProvider` — e.g. the exponential family's kernel k = −a e^{(λ+a)x}: ∂_x^a ∂_ν^b f by
sympy differentiation, enclosed by :func:`.expr.arb_evaluator` on Arb balls (a point, or a cell
as an exact ball); a non-finite enclosure becomes [−inf, inf].  It loops in Python (fine for
≤ ~10⁵ evaluations).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from ...balls import arb_precision
from ..arith.arb_float import float_down, float_up, interval_ball
from .expr import arb_evaluator


class SympyProvider:
    """Enclosures of ∂_x^a ∂_ν^b of a closed-form f(x, ν) on points and on cells."""

    max_order = 8

    def __init__(self, expr: sp.Expr, prec: int = 96):
        if not isinstance(expr, sp.Expr):
            raise ValueError(f"SympyProvider needs a sympy expression, got {type(expr).__name__}")
        self.expr = expr
        self.prec = int(prec)
        names = {s.name: s for s in expr.free_symbols}
        unknown = set(names) - {"x", "nu"}
        if unknown:
            raise ValueError(f"SympyProvider: only the symbols x and nu are allowed, got {sorted(unknown)}")
        self._x = names.get("x", sp.Symbol("x", real=True))
        self._nu = names.get("nu", sp.Symbol("nu", real=True))

    @lru_cache(maxsize=64)
    def _fn(self, a: int, b: int):
        e = self.expr
        if a:
            e = sp.diff(e, self._x, a)
        if b:
            e = sp.diff(e, self._nu, b)
        return arb_evaluator(e, prec=self.prec)

    def _eval(self, orders, xs_balls, nus_balls) -> dict:
        out = {}
        with arb_precision(self.prec):
            for a, b in orders:
                f = self._fn(int(a), int(b))
                lo = np.empty((len(nus_balls), len(xs_balls)))
                hi = np.empty_like(lo)
                for j, nu_ball in enumerate(nus_balls):
                    for i, xb in enumerate(xs_balls):
                        v = f(xb, nu_ball)
                        if v.is_finite():
                            lo[j, i], hi[j, i] = float_down(v), float_up(v)
                        else:
                            lo[j, i], hi[j, i] = -np.inf, np.inf
                out[(a, b)] = (lo, hi)
        return out

    def points(self, xs, nus, orders) -> dict:
        xs_b = [interval_ball(float(v), float(v)) for v in np.asarray(xs, dtype=float)]
        nus_b = [interval_ball(float(v), float(v)) for v in np.asarray(nus, dtype=float)]
        return self._eval(orders, xs_b, nus_b)

    def cells(self, x_edges, nu_edges, orders) -> dict:
        xe = np.asarray(x_edges, dtype=float)
        ne = np.asarray(nu_edges, dtype=float)
        xs_b = [interval_ball(float(a), float(b)) for a, b in zip(xe[:-1], xe[1:])]
        nus_b = [interval_ball(float(a), float(b)) for a, b in zip(ne[:-1], ne[1:])]
        return self._eval(orders, xs_b, nus_b)
