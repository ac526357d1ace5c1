"""block_bounds (one grid of cells) on providers whose error D = k − k̂ is known exactly (issue 19).

k − k̂ is formed in floats: a subtraction that is not rounded outward loses the sub-ulp part
of, e.g., 1 − 2^-60, and a lower bound then exceeds the exact |D|.  The quadratic case has
a cell where the second-order Taylor bound is the exact sup, so any shrunk remainder fails.
"""

from __future__ import annotations

import math
from fractions import Fraction as F

import numpy as np
import pytest

from workbench.certify.arith.floats import fsq
from workbench.certify.search.cells import TERMS, ZeroProvider, block_bounds


class Const:
    """f ≡ v (a float): exact enclosures, derivatives 0."""

    max_order = 9

    def __init__(self, v):
        self.v = float(v)

    def _grid(self, shape, orders):
        out = {}
        for o in orders:
            val = self.v if o == (0, 0) else 0.0
            out[o] = (np.full(shape, val), np.full(shape, val))
        return out

    def points(self, xs, nus, orders):
        return self._grid((len(nus), len(xs)), orders)

    def cells(self, x_edges, nu_edges, orders):
        return self._grid((len(nu_edges) - 1, len(x_edges) - 1), orders)


class Square:
    """f = x² (exact enclosures on points and cells)."""

    max_order = 9

    def _enc(self, lo, hi, shape, o):
        if o == (0, 0):
            a, b = fsq((lo, hi))
        elif o == (1, 0):
            a, b = 2 * lo, 2 * hi
        elif o == (2, 0):
            a, b = np.full_like(lo, 2.0), np.full_like(hi, 2.0)
        else:
            a, b = np.zeros_like(lo), np.zeros_like(hi)
        return np.broadcast_to(a, shape).copy(), np.broadcast_to(b, shape).copy()

    def points(self, xs, nus, orders):
        x = np.asarray(xs, dtype=float)[None, :]
        return {o: self._enc(x, x, (len(nus), len(xs)), o) for o in orders}

    def cells(self, x_edges, nu_edges, orders):
        lo, hi = np.asarray(x_edges[:-1])[None, :], np.asarray(x_edges[1:])[None, :]
        return {o: self._enc(lo, hi, (len(nu_edges) - 1, len(x_edges) - 1), o) for o in orders}


@pytest.mark.parametrize("order", [0, 1, 2])
@pytest.mark.parametrize("k, khat", [(1.0, 2.0**-60), (-1.0, 2.0**-60), (2.0**-60, -1.0), (1.0, 1.0 / 3.0), (1e-300, -5e-324)])
def test_difference_of_constants_is_rounded_outward(order, k, khat):
    exact = abs(F(k) - F(khat))
    assert F(k - khat) != F(k) - F(khat) or (k, khat) == (1e-300, -5e-324)
    xe, ne = np.array([0.0, 0.5, 1.0]), np.array([-0.1, 0.1])
    out = block_bounds(Const(k), Const(khat), xe, ne, tuple(TERMS), order)
    for t in TERMS:
        e = exact if t == "k" else F(0)
        assert np.all([F(v) >= e for v in out["upper"][t].ravel()]), (t, out["upper"][t])
        assert np.all([F(v) <= e for v in out["lower"][t].ravel()]), (t, out["lower"][t])


def test_second_order_bound_of_x_squared_is_the_exact_sup():
    """x² on the cell [0, 1] (ν a point): |D(½)| + |D_x(½)|·½ + ½·sup|D_xx|·¼ = ¼ + ½ + ¼ = 1 = sup."""
    out = block_bounds(Square(), ZeroProvider(), np.array([0.0, 1.0]), np.array([0.0, 0.0]), ("k",), 2)
    assert F(out["upper"]["k"][0, 0]) >= 1
    assert out["upper"]["k"][0, 0] <= 1.0 + 1e-12
    out = block_bounds(Square(), ZeroProvider(), np.array([0.0, 0.25, 0.5, 1.0]), np.array([0.0, 0.0]), ("k",), 1)
    ups = out["upper"]["k"][0]
    assert [F(u) >= F(b) ** 2 for u, b in zip(ups, (0.25, 0.5, 1.0))] == [True] * 3
    assert [F(v) <= F(c) ** 2 for v, c in zip(out["lower"]["k"][0], (0.125, 0.375, 0.75))] == [True] * 3


class CubeOfSum:
    """f = (x + ν)³ on dyadic points and cells with x + ν ≥ 0 (exact enclosures there):
    ∂^α f = 3!/(3 − |α|)! (x + ν)^{3−|α|}, increasing in x + ν.  On cells the orders below 3 are
    widened to [−100, 100] (valid, useless), so that only the order-3 form can be tight."""

    max_order = 9

    @staticmethod
    def _enc(slo, shi, o):
        n = o[0] + o[1]
        if n > 3:
            return np.zeros_like(slo), np.zeros_like(shi)
        c = float(math.factorial(3) // math.factorial(3 - n))
        return c * slo ** (3 - n), c * shi ** (3 - n)

    def points(self, xs, nus, orders):
        s = np.asarray(nus, dtype=float)[:, None] + np.asarray(xs, dtype=float)[None, :]
        return {o: self._enc(s, s, o) for o in orders}

    def cells(self, x_edges, nu_edges, orders):
        xe, ne = np.asarray(x_edges, dtype=float), np.asarray(nu_edges, dtype=float)
        slo = ne[:-1, None] + xe[None, :-1]
        shi = ne[1:, None] + xe[None, 1:]
        wide = (np.full_like(slo, -100.0), np.full_like(shi, 100.0))
        return {o: self._enc(slo, shi, o) if sum(o) >= 3 else wide for o in orders}


def test_third_order_bound_of_a_cube_is_the_exact_sup():
    """(x + ν)³ on [0, 1]²: 1 + 3·½·2 + ½·6·(¼ + 2·¼ + ¼) + ⅙·6·(⅛ + 3·⅛ + 3·⅛ + ⅛) = 8 = the sup
    at (1, 1): each of the order-3 form's terms (the centre's second derivatives with their ½ and
    mixed 2, the remainder's ⅙ and multinomial 3, 3) is needed to reach it.  x³ alone on [0, 1]
    (ν a point): ⅛ + ⅜ + ⅜ + ⅛ = 1."""
    out = block_bounds(CubeOfSum(), ZeroProvider(), np.array([0.0, 1.0]), np.array([0.0, 1.0]), ("k",), 3)
    assert F(out["upper"]["k"][0, 0]) >= 8
    assert out["upper"]["k"][0, 0] <= 8.0 * (1 + 1e-12)
    out = block_bounds(CubeOfSum(), ZeroProvider(), np.array([0.0, 1.0]), np.array([0.0, 0.0]), ("k",), 3)
    assert F(out["upper"]["k"][0, 0]) >= 1 and out["upper"]["k"][0, 0] <= 1.0 + 1e-12
    # orders 0–2 alone have only the wide enclosures
    o2 = block_bounds(CubeOfSum(), ZeroProvider(), np.array([0.0, 1.0]), np.array([0.0, 1.0]), ("k",), 2)
    assert o2["upper"]["k"][0, 0] > 50


def test_third_order_needs_the_second_and_third_derivatives():
    from workbench.certify.search.cells import required_orders

    pts, cel = required_orders(3, ("k_xnu",))
    assert {(2, 1), (1, 2), (3, 1), (2, 2), (1, 3)} <= pts
    assert {(4, 1), (3, 2), (2, 3), (1, 4)} <= cel


def _stack(parts):
    return {o: (np.stack([p[o][0] for p in parts]), np.stack([p[o][1] for p in parts])) for o in parts[0]}


class WideSquare(Square):
    """x² whose float point enclosures are widened by ±½ (a rounding allowance as large as
    the function), with exact Arb-style ``precise_points`` for the orders up to (1, 1); on
    cells the order 0 is widened to [−100, 100], so that only the Taylor forms can be tight."""

    def cells(self, x_edges, nu_edges, orders):
        out = super().cells(x_edges, nu_edges, orders)
        if (0, 0) in out:
            lo, hi = out[(0, 0)]
            out[(0, 0)] = (np.full_like(lo, -100.0), np.full_like(hi, 100.0))
        return out

    evaluates_blocks = True  # so that blocks_bounds takes its batched path (a NetworkProvider's)

    def cells_blocks(self, blocks, orders):
        return _stack([self.cells(xe, ne, orders) for xe, ne in blocks])

    def points_blocks(self, centres, orders):
        return _stack([self.points(xs, ns, orders) for xs, ns in centres])

    def points(self, xs, nus, orders):
        out = super().points(xs, nus, orders)
        return {o: (lo - 0.5, hi + 0.5) for o, (lo, hi) in out.items()}

    def precise_points(self, xs, nus, orders):
        low = [o for o in orders if max(o) <= 1]
        out = super().points(xs, nus, low)
        out.update(self.points(xs, nus, [o for o in orders if o not in out]))
        return out


@pytest.mark.parametrize("order", [1, 2, 3])
def test_precise_centres_remove_the_point_allowance(order):
    """Cells [0, ½] and [½, 1] of x² (as the 'network', the kernel 0): with the centre values
    from ``precise_points`` the order-1 bounds are |D(c)| + sup|D_x| r, i.e. 1/16 + 1·¼ = 5/16 and
    9/16 + 2·¼ = 17/16, the order-2 (and so order-3) bounds |D(c)| + |D_x(c)| r + ½ sup|D_xx| r²,
    the exact sups 1/16 + ⅛ + 1/16 = ¼ and 9/16 + ⅜ + 1/16 = 1; with the widened
    float points every bound is at least ½ larger, and every lower bound ½ smaller (or 0)."""
    from workbench.certify.search.cells import blocks_bounds

    xe, ne = np.array([0.0, 0.5, 1.0]), np.array([0.0, 0.0])
    exact = {1: (F(5, 16), F(17, 16)), 2: (F(1, 4), F(1)), 3: (F(1, 4), F(1))}[order]
    sharp = block_bounds(ZeroProvider(), WideSquare(), xe, ne, ("k",), order, precise=True)
    blunt = block_bounds(ZeroProvider(), WideSquare(), xe, ne, ("k",), order)
    for u, e in zip(sharp["upper"]["k"][0], exact):
        assert F(u) >= e and u <= float(e) * (1 + 1e-12)
    for v, e in zip(sharp["lower"]["k"][0], (F(1, 16), F(9, 16))):  # mig of 0 − x², rounded outward
        assert F(v) <= e and v >= float(e) * (1 - 1e-15)
    assert np.all(blunt["upper"]["k"][0] >= sharp["upper"]["k"][0] + 0.5)
    assert blunt["lower"]["k"][0, 0] == 0.0 and F(blunt["lower"]["k"][0, 1]) <= F(9, 16) - F(1, 2)
    # the batched path (one pass for all blocks) takes the same centres
    two = blocks_bounds(ZeroProvider(), WideSquare(), [(xe, ne), (xe, ne)], ("k",), order, precise=True)
    assert all(np.array_equal(b["upper"]["k"], sharp["upper"]["k"]) for b in two)
    assert all(np.array_equal(b["lower"]["k"], sharp["lower"]["k"]) for b in two)


def test_precise_centres_need_a_network_with_an_arb_pass():
    with pytest.raises(ValueError, match="precise_points"):
        block_bounds(ZeroProvider(), Square(), np.array([0.0, 1.0]), np.array([0.0, 0.0]), ("k",), 2, precise=True)
