"""One tensor grid of cells: the per-cell upper and centre lower bounds of each error term.


The quantities (Theorems 3 and 5, label `theorem:loc_stability_base` and
`theorem:loc_stability_base_exact_k`; the accuracy of eq. `khat_property`):

    terms  k̃ = k − k̂,  k̃_ν,  k̃_x,  k̃_xν                     (TERMS: (a, b) = (0,0) (0,1) (1,0) (1,1))
    sums   full-kernel: sup (|k̃| + |k̃_ν| + |k̃_x| + |k̃_xν|),  gain-only: sup (|k̃| + |k̃_ν|)

Inputs are two *providers* of enclosures, the true kernel k and the network k̂: each maps a
tensor grid of points, or a tensor grid of cells, to intervals [lo, hi] (float64, rounded
outward) that contain ∂_x^a ∂_ν^b of the function at every point of the point / cell:

    provider.points(xs, nus, orders) -> {(a, b): (lo, hi)}     arrays of shape (len(nus), len(xs))
    provider.cells(x_edges, nu_edges, orders) -> {(a, b): (lo, hi)}   shape (len(nu_edges)-1, len(x_edges)-1)

Upper bound on a cell C with centre p = (x_c, ν_c) and half-widths r = (r_x, r_ν), for
D = ∂^α k − ∂^α k̂ (Taylor's theorem with the Lagrange remainder, each factor an enclosure):

    order 3:  sup_C |D| ≤ |D(p)| + |D_x(p)| r_x + |D_ν(p)| r_ν
                          + ½ (|D_xx(p)| r_x² + 2 |D_xν(p)| r_x r_ν + |D_νν(p)| r_ν²)
                          + ⅙ (sup_C|D_xxx| r_x³ + 3 sup_C|D_xxν| r_x² r_ν
                               + 3 sup_C|D_xνν| r_x r_ν² + sup_C|D_ννν| r_ν³)
    order 2:  sup_C |D| ≤ |D(p)| + |D_x(p)| r_x + |D_ν(p)| r_ν
                          + ½ (sup_C|D_xx| r_x² + 2 sup_C|D_xν| r_x r_ν + sup_C|D_νν| r_ν²)
    order 1:  sup_C |D| ≤ |D(p)| + sup_C|D_x| r_x + sup_C|D_ν| r_ν        (mean value theorem)
    order 0:  sup_C |D| ≤ max |∂^α k(C) − ∂^α k̂(C)|                          (interval difference)

|·| of an interval is its magnitude (max |end|).  Order 3 (the Lagrange remainder of total
order 3 along the segment from p, its multinomial weights 1, 3, 3, 1) needs the second
derivatives of D at the centre and the third on cells, i.e. a C³ error: the second
derivatives of k and k̂ are then taken *together*, at p, where they nearly cancel, and only
the third are bounded separately over the cell — the order-2 remainder's |k_xx| + |k̂_xx|
(≈ 2 |k_xx|, hundreds on the paper's plant, against an error of ~1e-7) becomes
|D_xx(p)| (~the error's own curvature) plus an O(r³) term.  Order 2 needs the derivatives (a+2, b),
(a+1, b+1), (a, b+2) on cells, i.e. a C² error; order 1 holds for Lipschitz D (Lebourg's
mean value theorem with Clarke derivatives for a ReLU network, whose enclosures are
Clarke-generalised); order 0 for any bounded D.  The bound used is the smallest of the
orders available.  A sum's upper bound on a cell is the sum of its terms' upper bounds,
and the sup over D is the max over a partition of D into cells (every point of D is in a
cell, because the cells' edges run from 0 to 1 and from ν_lo to ν_hi).  All float
arithmetic on these non-negative numbers is rounded upward (×(1 + 2⁻⁴⁸) per step, more
than the ≤ 2⁻⁵³ relative rounding error of each of the ≤ 30 operations).


What it assumes: the providers' enclosures and A4 of :mod:`..arith.floats`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..arith.floats import fsub, mag, mig, up_nonneg
from ..enclose.network.provider import stack_grids


TERMS: dict[str, tuple[int, int]] = {"k": (0, 0), "k_nu": (0, 1), "k_x": (1, 0), "k_xnu": (1, 1)}
SUMS: dict[str, tuple[str, ...]] = {"full-kernel": ("k", "k_nu", "k_x", "k_xnu"), "gain-only": ("k", "k_nu")}


class Provider(Protocol):
    """Enclosures of ∂_x^a ∂_ν^b f on points and on cells (see the module docstring)."""

    def points(self, xs: np.ndarray, nus: np.ndarray, orders) -> dict: ...

    def cells(self, x_edges: np.ndarray, nu_edges: np.ndarray, orders) -> dict: ...


class ZeroProvider:
    """The function 0 (bounds of sup |∂^α k| alone: the 'network' of the kernel sups)."""

    max_order = 9

    def points(self, xs, nus, orders):
        z = np.zeros((len(nus), len(xs)))
        return {o: (z, z) for o in orders}

    def cells(self, x_edges, nu_edges, orders):
        z = np.zeros((len(nu_edges) - 1, len(x_edges) - 1))
        return {o: (z, z) for o in orders}


# ----------------------------------------------------------------------------- one grid of cells
def order_of(taylor_order, term: str) -> int:
    """The Taylor order used for ``term``: an int for all terms, or a dict term → int."""
    return int(taylor_order[term]) if isinstance(taylor_order, dict) else int(taylor_order)


def required_orders(taylor_order, terms) -> tuple[set, set]:
    """(orders needed at points, orders needed on cells) for the given Taylor order(s)."""
    pts, cel = set(), set()
    for name in terms:
        a, b = TERMS[name]
        m = order_of(taylor_order, name)
        cel.add((a, b))  # order 0 is always available as a fallback
        if m >= 1:
            pts.add((a, b))
            cel |= {(a + 1, b), (a, b + 1)}
        if m >= 2:
            pts |= {(a + 1, b), (a, b + 1)}
            cel |= {(a + 2, b), (a + 1, b + 1), (a, b + 2)}
        if m >= 3:
            pts |= {(a + 2, b), (a + 1, b + 1), (a, b + 2)}
            cel |= {(a + 3, b), (a + 2, b + 1), (a + 1, b + 2), (a, b + 3)}
    return pts, cel


@dataclass(frozen=True)
class GridBounds:
    """Bounds on one tensor grid of cells, per term: per-cell uppers (n_nu, n_x), centre lowers,
    |midpoint| of D at the centres (where to look for a lower bound), and the part of each
    upper bound that halving the cells in x (``rem_x``) or in ν (``rem_nu``) would shrink."""

    x_edges: np.ndarray
    nu_edges: np.ndarray
    upper: dict  # term → (n_nu, n_x) per-cell upper bounds of sup |D|
    lower: dict  # term → (n_nu, n_x) mig of D at the cell centres
    mid: dict = field(default_factory=dict)  # term → |midpoint of D| at the centres (not a bound)
    rem_x: dict = field(default_factory=dict)
    rem_nu: dict = field(default_factory=dict)


def block_bounds(kernel, network, x_edges, nu_edges, terms, taylor_order, precise: bool = False):
    """Per-cell bounds of every term on the tensor grid x_edges × nu_edges: {"upper", "lower",
    "mid", "rem_x", "rem_nu"} → term → (n_nu, n_x) array (see :class:`GridBounds`).

    ``precise``: the network's values and first derivatives at the centres (the orders up to
    (1, 1), which carry the Taylor form's |D(p)| term undivided by any cell radius) come from
    its Arb forward pass (``network.precise_points``) instead of its float enclosures.  The
    float ones carry an a-priori rounding allowance which, on a very accurate network with
    large cancelling output weights, is a sizable part of the error itself (4e-9 of k̂_ν's 4.2e-8
    on the shipped γ = 3 network): every cell's upper then stays ≥ |D| + that allowance, and
    no refinement can bring upper / lower below ~1.09.  About 0.6 ms per centre."""
    xc = 0.5 * (x_edges[:-1] + x_edges[1:])
    nc = 0.5 * (nu_edges[:-1] + nu_edges[1:])
    rx = up_nonneg(np.maximum(xc - x_edges[:-1], x_edges[1:] - xc))[None, :]
    rn = up_nonneg(np.maximum(nc - nu_edges[:-1], nu_edges[1:] - nc))[:, None]
    pts, cel = required_orders(taylor_order, terms)
    pts |= {TERMS[t] for t in terms}
    kp = kernel.points(xc, nc, sorted(pts))
    np_ = _precise_points(network, xc, nc, sorted(pts)) if precise else network.points(xc, nc, sorted(pts))
    kc, nc_ = kernel.cells(x_edges, nu_edges, sorted(cel)), network.cells(x_edges, nu_edges, sorted(cel))
    return _term_bounds(kp, np_, kc, nc_, rx, rn, pts, cel, terms, taylor_order)


def blocks_bounds(kernel, network, blocks, terms, taylor_order, precise: bool = False) -> list[dict]:
    """:func:`block_bounds` of each block of ``blocks`` [(x_edges, nu_edges), …].  Blocks of
    equal shape are evaluated together where a provider can (``evaluates_blocks``: one pass
    through the network for all of them, :meth:`..enclose.network.provider.NetworkProvider.cells_blocks`);
    every cell's bounds are the same formulas on the same kind of enclosures, so the result is
    what :func:`block_bounds` gives up to the rounding of a differently shaped product.
    ``precise``: the network's centre values and first derivatives in Arb (see
    :func:`block_bounds`)."""
    blocks = [(np.asarray(xe, dtype=float), np.asarray(ne, dtype=float)) for xe, ne in blocks]
    same = len({(len(xe), len(ne)) for xe, ne in blocks}) == 1
    if len(blocks) < 2 or not same or not any(getattr(p, "evaluates_blocks", False) for p in (kernel, network)):
        return [block_bounds(kernel, network, xe, ne, terms, taylor_order, precise) for xe, ne in blocks]
    XE = np.stack([xe for xe, _ in blocks])  # (L, sx + 1)
    NE = np.stack([ne for _, ne in blocks])  # (L, sn + 1)
    XC = 0.5 * (XE[:, :-1] + XE[:, 1:])
    NC = 0.5 * (NE[:, :-1] + NE[:, 1:])
    rx = up_nonneg(np.maximum(XC - XE[:, :-1], XE[:, 1:] - XC))[:, None, :]
    rn = up_nonneg(np.maximum(NC - NE[:, :-1], NE[:, 1:] - NC))[:, :, None]
    pts, cel = required_orders(taylor_order, terms)
    pts |= {TERMS[t] for t in terms}
    centres = list(zip(XC, NC))
    # cells first: the kernel's per-ν cell models (the longer ν-series) then serve its points too
    kc, nc_ = (_cells_blocks(p, blocks, sorted(cel)) for p in (kernel, network))
    kp = _points_blocks(kernel, centres, sorted(pts))
    network_points = _precise_points_blocks if precise else _points_blocks
    np_ = network_points(network, centres, sorted(pts))
    out = _term_bounds(kp, np_, kc, nc_, rx, rn, pts, cel, terms, taylor_order)
    return [{k: {t: v[t][i] for t in v} for k, v in out.items()} for i in range(len(blocks))]


def _cells_blocks(provider, blocks, orders) -> dict:
    if getattr(provider, "evaluates_blocks", False):
        return provider.cells_blocks(blocks, orders)
    return stack_grids([provider.cells(xe, ne, orders) for xe, ne in blocks])


def _points_blocks(provider, centres, orders) -> dict:
    if getattr(provider, "evaluates_blocks", False):
        return provider.points_blocks(centres, orders)
    return stack_grids([provider.points(xs, ns, orders) for xs, ns in centres])


def _precise_points(network, xs, nus, orders) -> dict:
    if not hasattr(network, "precise_points"):
        raise ValueError(f"precise centres need a network with an Arb forward pass (precise_points); "
                         f"{type(network).__name__} has none")
    return network.precise_points(xs, nus, orders)


def _precise_points_blocks(network, centres, orders) -> dict:
    if hasattr(network, "precise_points_blocks"):
        return network.precise_points_blocks(centres, orders)
    return stack_grids([_precise_points(network, xs, ns, orders) for xs, ns in centres])




def _term_bounds(kp, np_, kc, nc_, rx, rn, pts, cel, terms, taylor_order) -> dict:
    """The per-cell bounds of the module docstring from the point enclosures at the centres
    (``kp``, ``np_``) and the cell enclosures (``kc``, ``nc_``) of the kernel and the network,
    and the half-widths rx, rn (broadcastable to the cell arrays)."""
    D = {o: fsub(kp[o], np_[o]) for o in pts}
    C = {o: fsub(kc[o], nc_[o]) for o in cel}
    out = {k: {} for k in ("upper", "lower", "mid", "rem_x", "rem_nu")}
    for name in terms:
        a, b = TERMS[name]
        m = order_of(taylor_order, name)
        u = mag(C[(a, b)])  # order 0
        rxp, rnp = 0.5 * u, 0.5 * u
        if m >= 1:
            gx, gn = up_nonneg(mag(C[(a + 1, b)]) * rx), up_nonneg(mag(C[(a, b + 1)]) * rn)
            u1 = up_nonneg(mag(D[(a, b)]) + gx + gn)
            better = u1 < u
            rxp, rnp = np.where(better, gx, rxp), np.where(better, gn, rnp)
            u = np.minimum(u, u1)
        if m >= 2:
            hxx = up_nonneg(mag(C[(a + 2, b)]) * up_nonneg(rx * rx))
            hxn = up_nonneg(2.0 * up_nonneg(mag(C[(a + 1, b + 1)]) * up_nonneg(rx * rn)))
            hnn = up_nonneg(mag(C[(a, b + 2)]) * up_nonneg(rn * rn))
            rem = up_nonneg(up_nonneg(hxx + hxn) + hnn)
            # the centre's value and gradient terms, |D| + |D_x| rx + |D_ν| rν (orders 2 and 3)
            lin = up_nonneg(up_nonneg(mag(D[(a, b)]) + up_nonneg(mag(D[(a + 1, b)]) * rx)) + up_nonneg(mag(D[(a, b + 1)]) * rn))
            u2 = up_nonneg(lin + up_nonneg(0.5 * rem))
            better = u2 < u
            rxp = np.where(better, 0.5 * (hxx + 0.5 * hxn), rxp)
            rnp = np.where(better, 0.5 * (hnn + 0.5 * hxn), rnp)
            u = np.minimum(u, u2)
        if m >= 3:
            rx2, rn2 = up_nonneg(rx * rx), up_nonneg(rn * rn)
            # the centre's second-order terms, ½ (|D_xx| rx² + 2|D_xν| rx rν + |D_νν| rν²)
            q = up_nonneg(up_nonneg(up_nonneg(mag(D[(a + 2, b)]) * rx2)
                                    + up_nonneg(2.0 * up_nonneg(mag(D[(a + 1, b + 1)]) * up_nonneg(rx * rn))))
                          + up_nonneg(mag(D[(a, b + 2)]) * rn2))
            # the cell's third-order remainder, ⅙ (|D_xxx| rx³ + 3|D_xxν| rx² rν + 3|D_xνν| rx rν² + |D_ννν| rν³)
            c30 = up_nonneg(mag(C[(a + 3, b)]) * up_nonneg(rx2 * rx))
            c21 = up_nonneg(3.0 * up_nonneg(mag(C[(a + 2, b + 1)]) * up_nonneg(rx2 * rn)))
            c12 = up_nonneg(3.0 * up_nonneg(mag(C[(a + 1, b + 2)]) * up_nonneg(rx * rn2)))
            c03 = up_nonneg(mag(C[(a, b + 3)]) * up_nonneg(rn2 * rn))
            cub = up_nonneg(up_nonneg(up_nonneg(c30 + c21) + c12) + c03)
            u3 = up_nonneg(up_nonneg(lin + up_nonneg(0.5 * q)) + up_nonneg(cub / 6.0))
            better = u3 < u
            # what halving in x / in ν shrinks: the remainder, its mixed terms shared by degree
            rxp = np.where(better, (c30 + (2.0 / 3.0) * c21 + (1.0 / 3.0) * c12) / 6.0, rxp)
            rnp = np.where(better, (c03 + (2.0 / 3.0) * c12 + (1.0 / 3.0) * c21) / 6.0, rnp)
            u = np.where(better, u3, u)  # a NaN (inf·0 of an unbounded enclosure at r = 0) is never taken
        out["upper"][name] = u
        out["lower"][name] = mig(D[(a, b)]) if (a, b) in D else np.zeros_like(u)
        lo, hi = D[(a, b)] if (a, b) in D else (np.zeros_like(u), np.zeros_like(u))
        out["mid"][name] = np.abs(0.5 * lo + 0.5 * hi)
        out["rem_x"][name], out["rem_nu"][name] = rxp, rnp
    return out
