"""Rigorous enclosures of the DeepONet k̂(x, ν) and its derivatives over cells.

What is enclosed
----------------
The network of :mod:`workbench.operator.model` (DeepXDE's ``DeepONetCartesianProd``),

    k̂(x, ν) = Σ_q g_q(u(ν)) φ_q(x) + b,      φ_q(x) = σ(f_q(t(x))),

with branch MLP g, trunk MLP f (σ after every hidden layer, σ once more on the trunk
output), branch input u(ν) = β(s_1 … s_G, ν) with ν inserted at ``nu_index``, and trunk
input t(x) = x, or t(x) = c − x with c = fl(s_1 + s_G) (exactly the float constant
``OperatorModel.trunk_points`` uses) for an ``output_reversed`` model.  The weights are
the stored float32/float64 numbers, cast exactly to float64: the enclosed function is
the *real-arithmetic* network with those weights.  Every routine here returns, for
every cell, an interval [lo, hi] that contains the exact real value of the quantity for
every point of the cell, in spite of floating-point rounding.

ReLU: orders 0 and 1 only.  Where a branch neuron switches inside a ν-cell, ∂_ν k̂ jumps, and
[0, 1] per neuron turns the p branch derivatives into independent intervals (a box);
:func:`branch_pattern_hull` replaces that by the hull over the 2^m activation patterns of the
m uncertain neurons.  The Taylor and affine propagation is :mod:`.mlp`.

What it assumes: :mod:`.mlp` and :mod:`...arith` (A1–A4 of :mod:`...arith.floats`).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ...arith.floats import affine_radius, fadd, midrad, next_down, next_up, spacing_abs
from ...arith.intervals import Enclosure, matmul_intervals
from .mlp import (
    Jet,
    a_act_taylor,
    a_kernel,
    a_range,
    a_taylor_layers,
    act_taylor,
    as_derivs,
    check_order,
    layers_of,
    taylor_layers,
    cell_center,
    mlp_taylor,
)


def net_and_config(model):
    from ....operator.model import DeepONet, OperatorModel  # torch: only once a network is used

    if isinstance(model, OperatorModel):
        return model.net, model.config
    if isinstance(model, DeepONet):
        return model, model.config
    raise TypeError("model must be an OperatorModel or a DeepONet")


def _trunk_coordinate(config, x_lo, x_hi):
    """Enclosure of t(x) over [x_lo, x_hi] and dt/dx (the model's trunk_points, exactly)."""
    if config.output_reversed:
        g = config.grid
        c = g[0] + g[-1]  # the same float constant as OperatorModel.trunk_points
        return (next_down(c - x_hi), next_up(c - x_lo)), -1.0
    return (x_lo, x_hi), 1.0


def _intersect_pairs(a, b):
    return np.maximum(a[0], b[0]), np.minimum(a[1], b[1])


def trunk_taylor(model, x_lo, x_hi, order: int = 1, affine: bool = True) -> Jet:
    """Enclosures of the p trunk features φ_q(x) = σ(f_q(t(x))) and d^a φ_q/dx^a, a ≤ order.

    ``x_lo``, ``x_hi``: 1-D arrays of x-interval ends (x_lo == x_hi for points).  Returns a
    :class:`Jet` whose ``[a]`` has shape (n_x, p); dt/dx = ±1 is included.  ``affine``
    (default) also propagates affine forms in x − centre and intersects both enclosures.
    """
    net, config = net_and_config(model)
    act = config.activation
    check_order(order, act)
    x_lo = np.asarray(x_lo, dtype=np.float64)
    x_hi = np.asarray(x_hi, dtype=np.float64)
    if x_lo.ndim != 1 or x_lo.shape != x_hi.shape or x_lo.size == 0:
        raise ValueError("x_lo and x_hi must be non-empty 1-D arrays of the same shape")
    Enclosure(x_lo, x_hi)  # validates finiteness and lo <= hi
    layers = layers_of(net.trunk)
    n = x_lo.size
    with np.errstate(over="ignore", invalid="ignore"):
        (t_lo, t_hi), dt = _trunk_coordinate(config, x_lo, x_hi)
        Z = [(t_lo[:, None], t_hi[:, None])]
        for m in range(1, order + 1):
            v = np.full((n, 1), dt if m == 1 else 0.0)
            Z.append((v, v))
        out = act_taylor(act, taylor_layers(layers, act, Z))
        aff = r = None
        if affine:
            xc, r = cell_center(x_lo, x_hi)
            xc, r = xc[:, None], r[:, None]
            if config.output_reversed:
                g = config.grid
                tc = (g[0] + g[-1]) - xc
                A = [(tc, np.full_like(xc, -1.0), spacing_abs(tc))]
            else:
                A = [(xc, np.ones_like(xc), np.zeros_like(xc))]
            zero = np.zeros_like(xc)
            for m in range(1, order + 1):
                A.append((np.full_like(xc, dt) if m == 1 else zero, zero, zero))
            aff = tuple(a_act_taylor(act, a_taylor_layers(layers, act, A, r), r))
            out = [_intersect_pairs(o, a_range(a, r)) for o, a in zip(out, aff)]
    return Jet(tuple(Enclosure(*p) for p in out), 0.0, aff, r)


def branch_input_derivs(beta_derivs: Sequence, nu_lo, nu_hi, nu_index: int) -> list[Enclosure]:
    """Branch-input enclosures ∂_ν^m u over ν-cells from enclosures of ∂_ν^m β(s_j, ν).

    ``beta_derivs[m]``: Enclosure or (lo, hi) of shape (n_cells, G); the ν entry inserted
    at ``nu_index`` is [nu_lo, nu_hi], 1, 0, 0 for m = 0, 1, 2, 3 (for the cell centres
    pass nu_lo = nu_hi = the centres).
    """
    nu_lo = np.asarray(nu_lo, dtype=np.float64).reshape(-1, 1)
    nu_hi = np.asarray(nu_hi, dtype=np.float64).reshape(-1, 1)
    out = []
    for m, e in enumerate(beta_derivs):
        e = Enclosure.coerce(e)
        if e.lo.ndim != 2 or e.shape[0] != nu_lo.shape[0]:
            raise ValueError(f"beta_derivs[{m}] must have shape (n_cells={nu_lo.shape[0]}, G), got {e.shape}")
        if m == 0:
            ins = (nu_lo, nu_hi)
        else:
            v = np.full_like(nu_lo, 1.0 if m == 1 else 0.0)
            ins = (v, v)
        lo = np.concatenate([e.lo[:, :nu_index], ins[0], e.lo[:, nu_index:]], axis=1)
        hi = np.concatenate([e.hi[:, :nu_index], ins[1], e.hi[:, nu_index:]], axis=1)
        out.append(Enclosure(lo, hi))
    return out


class ReluPatterns:
    """The activation patterns of one ReLU MLP over a batch of cells, layer by layer.

    ``known[i]`` (n_cells, width): the state (1 on, 0 off) of each neuron of hidden layer i
    where some pass (interval or affine mode: both are enclosures of its pre-activation)
    proved it constant on the closed cell, NaN where none did (an *uncertain* neuron, whose
    pre-activation enclosure meets 0, so that σ' ∈ [0, 1]).  ``forces``: optional, per
    hidden layer an array (n_cells, width) of states (0 or 1, NaN: not forced); the
    derivative passes then use the forced state for a neuron they find uncertain instead of
    [0, 1] (the values are not affected: only σ' is forced).
    """

    def __init__(self, n_layers: int, forces: list | None = None):
        self.known: list = [None] * n_layers
        self.forces = forces

    @property
    def uncertain(self) -> list:
        return [None if k is None else np.isnan(k) for k in self.known]

    def layer(self, i: int) -> "_PatternLayer":
        return _PatternLayer(self, i)


class _PatternLayer:
    __slots__ = ("owner", "i")

    def __init__(self, owner: ReluPatterns, i: int):
        self.owner, self.i = owner, i

    def record(self, known: np.ndarray) -> None:
        old = self.owner.known[self.i]
        self.owner.known[self.i] = known.copy() if old is None else np.where(np.isnan(old), known, old)

    def force_for(self, shape) -> np.ndarray | None:
        if self.owner.forces is None:
            return None
        f = self.owner.forces[self.i]
        if f.shape != tuple(shape):
            raise ValueError(f"forced pattern of layer {self.i} has shape {f.shape}, the layer {tuple(shape)}")
        return f


def branch_pattern_hull(model, u_derivs, u_center, nu_lo, nu_hi, trunk_jet, patterns: ReluPatterns, a: int, b: int,
                        base: Enclosure, max_uncertain: int = 6) -> Enclosure:
    """A tighter enclosure of ∂_x^a ∂_ν^b k̂ (b ≥ 1) of a ReLU DeepONet over (ν-cell, x-cell)
    pairs: the hull, over the branch's activation patterns on each ν-cell, of the enclosure
    with that pattern's derivative, intersected with ``base``.

    Why: on a ν-cell where a branch neuron switches, the Clarke derivative σ' ∈ [0, 1] of
    that neuron makes each of the p branch derivatives g'_q an independent interval, and
    Σ_q g'_q φ_q then spans a box far wider than the two one-sided values of ∂_ν k̂ (the
    jump): 8× too wide on the paper network, and no refinement of the cell removes it.

    Soundness.  ``patterns`` holds the uncertain neurons of every hidden layer on every
    ν-cell, from the passes that computed ``base``.  A cell with 1 ≤ m ≤ ``max_uncertain``
    of them is evaluated 2^m times, each time with a different assignment of states to
    those m neurons (all others keep their state, which is the same on the whole closed
    cell).  At any ν of the cell where the branch is differentiable, its actual pattern
    agrees with one assignment, and that run encloses the derivative there (its σ' contain
    the actual ones; a neuron a rerun finds uncertain but unassigned keeps [0, 1]), so the
    hull over the 2^m runs contains ∂_ν k̂ at every such ν.  At the other ν, Clarke's
    generalised derivative is the convex hull of limits of those values (neurons of fixed
    sign on the closed cell keep it nearby, and the pattern Jacobians are continuous), which
    an interval hull contains.  Cells with m = 0 or m > ``max_uncertain`` keep ``base``.
    """
    unc = patterns.uncertain
    if b < 1 or any(u is None for u in unc):
        return base
    known = patterns.known
    counts = sum(u.sum(axis=1) for u in unc)
    sel = np.nonzero((counts >= 1) & (counts <= max_uncertain))[0]
    if sel.size == 0:
        return base
    rows, forces = [], [[] for _ in unc]
    starts = []
    for c in sel:
        idx = [(li, j) for li, u in enumerate(unc) for j in np.nonzero(u[c])[0]]
        m = len(idx)
        starts.append(len(rows))
        bits = (np.arange(2**m)[:, None] >> np.arange(m)[None, :]) & 1  # (2^m, m)
        # every neuron's state: the known ones as proved, the m uncertain ones enumerated
        block = [np.repeat(k[c][None, :], 2**m, axis=0) for k in known]
        for k, (li, j) in enumerate(idx):
            block[li][:, j] = bits[:, k]
        rows.extend([c] * 2**m)
        for li in range(len(unc)):
            forces[li].append(block[li])
    rows = np.asarray(rows)
    forced = ReluPatterns(len(unc), [np.concatenate(f, axis=0) for f in forces])
    nu_lo = np.asarray(nu_lo, dtype=np.float64)
    nu_hi = np.asarray(nu_hi, dtype=np.float64)
    pick = [Enclosure.coerce(e)[rows] for e in u_derivs]
    pick_c = [Enclosure.coerce(e)[rows] for e in u_center]
    bj = branch_taylor(model, pick, b, u_center=pick_c, nu_lo=nu_lo[rows], nu_hi=nu_hi[rows], patterns=forced)
    kv = kernel_derivative(bj, trunk_jet, a, b)
    lo = np.minimum.reduceat(kv.lo, starts, axis=0)
    hi = np.maximum.reduceat(kv.hi, starts, axis=0)
    out_lo, out_hi = base.lo.copy(), base.hi.copy()
    out_lo[sel] = np.maximum(out_lo[sel], lo)
    out_hi[sel] = np.minimum(out_hi[sel], hi)
    return Enclosure(out_lo, out_hi)


def branch_taylor(
    model,
    u_derivs: Sequence,
    order: int | None = None,
    *,
    u_center: Sequence | None = None,
    nu_lo=None,
    nu_hi=None,
    patterns=None,
) -> Jet:
    """Enclosures of the p branch coefficients g_q(u(ν)) and ∂_ν^m g_q, m ≤ order.

    ``u_derivs``: list (length ≥ order + 1) of enclosures (Enclosure or (lo, hi), shape
    (n_cells, G + 1)) of ∂_ν^m u over each ν-interval (see :func:`branch_input_derivs`).
    Returns a :class:`Jet` (``[m]`` of shape (n_cells, p)) carrying the output bias b.

    Affine mode (much tighter on wide layers): give ``nu_lo``, ``nu_hi`` (the cells),
    ``u_center`` (length ≥ order + 1: enclosures of ∂_ν^m u at the centres of
    :func:`cell_center`) and ``u_derivs`` of length ≥ order + 2 (one more order over the
    cells, for the mean-value slope: ∂^m u(ν) ∈ ∂^m u(ν_c) + ∂^{m+1} u(cell)·(ν − ν_c)).
    """
    net, config = net_and_config(model)
    act = config.activation
    if order is None:
        order = len(u_derivs) - 1 - (u_center is not None)
    jet = mlp_taylor(net.branch, u_derivs, order, act, patterns)
    bias = float(net.b.detach().cpu().double())
    if u_center is None:
        return Jet(jet.derivs, bias)
    if nu_lo is None or nu_hi is None:
        raise ValueError("affine mode needs nu_lo and nu_hi (the ν-cells)")
    if len(u_derivs) < order + 2 or len(u_center) < order + 1:
        raise ValueError(f"affine mode of order {order} needs {order + 2} cell and {order + 1} centre enclosures")
    layers = layers_of(net.branch)
    cells = as_derivs(u_derivs[: order + 2], layers[0].Wt.shape[0])
    centre = as_derivs(u_center[: order + 1], layers[0].Wt.shape[0])
    _, r = cell_center(nu_lo, nu_hi)
    r = r.reshape(-1, 1)
    if r.shape[0] != cells[0][0].shape[0] or centre[0][0].shape != cells[0][0].shape:
        raise ValueError("u_center, u_derivs and the ν-cells must have the same number of cells")
    with np.errstate(over="ignore", invalid="ignore"):
        A = []
        for m in range(order + 1):
            c, e0 = midrad(*centre[m])
            lam, rho = midrad(*cells[m + 1])
            A.append((c, lam, affine_radius(e0 + rho * r)))
        aff = tuple(a_taylor_layers(layers, act, A, r, patterns))
        out = [_intersect_pairs(d._pair(), a_range(a, r)) for d, a in zip(jet.derivs, aff)]
    return Jet(tuple(Enclosure(*p) for p in out), bias, aff, r)


def kernel_derivative(branch_enc, trunk_enc, a: int, b: int, bias: float | None = None) -> Enclosure:
    """Enclosure of ∂_x^a ∂_ν^b k̂ = Σ_q g_q^{(b)} φ_q^{(a)} (+ bias if a = b = 0), shape (n_nu, n_x).

    ``branch_enc``/``trunk_enc``: the :class:`Jet` of :func:`branch_taylor` /
    :func:`trunk_taylor` (or sequences of Enclosures; ``bias`` defaults to the branch
    jet's).  A rounding-safe midpoint–radius interval product for all (ν-cell, x-cell)
    pairs, intersected with the product of the affine forms when both jets carry them.
    """
    if b >= len(branch_enc) or a >= len(trunk_enc) or a < 0 or b < 0:
        raise ValueError(f"(a, b) = ({a}, {b}) exceeds the orders of the jets ({len(trunk_enc) - 1}, {len(branch_enc) - 1})")
    G = Enclosure.coerce(branch_enc[b])
    P = Enclosure.coerce(trunk_enc[a])
    if G.shape[1] != P.shape[1]:
        raise ValueError(f"branch width {G.shape[1]} and trunk width {P.shape[1]} differ")
    with np.errstate(over="ignore", invalid="ignore"):
        pair = matmul_intervals(G._pair(), (P.lo.T, P.hi.T))
        ga = getattr(branch_enc, "affine", None)
        pa = getattr(trunk_enc, "affine", None)
        if ga is not None and pa is not None:
            pair = _intersect_pairs(pair, a_kernel(ga[b], branch_enc.radius, pa[a], trunk_enc.radius))
        if a == 0 and b == 0:
            if bias is None:
                bias = getattr(branch_enc, "bias", 0.0)
            bias = float(bias)
            pair = fadd(pair, (bias, bias))
    return Enclosure(*pair)


def kernel_enclosures(branch_enc, trunk_enc, max_a: int | None = None, max_b: int | None = None) -> dict:
    """{(a, b): :func:`kernel_derivative`} for all a ≤ max_a, b ≤ max_b (default: the jets' orders)."""
    max_a = len(trunk_enc) - 1 if max_a is None else max_a
    max_b = len(branch_enc) - 1 if max_b is None else max_b
    return {(a, b): kernel_derivative(branch_enc, trunk_enc, a, b) for a in range(max_a + 1) for b in range(max_b + 1)}


