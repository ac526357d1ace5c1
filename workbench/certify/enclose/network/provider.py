"""The DeepONet k̂ as an enclosure provider (:mod:`...search` asks it for points and cells).

:class:`NetworkProvider` — by interval Taylor-mode propagation through the branch and trunk
(:mod:`.deeponet`, :mod:`.mlp`), with the branch input β(s_j, ν) and its ν-derivatives enclosed
over each ν-interval (:func:`..beta_taylor.beta_nu_taylor`); for a ReLU network the
ν-derivatives on cells are hulls over the branch's activation patterns
(:func:`.deeponet.branch_pattern_hull`: tight across a switching neuron); k̂ itself on cells is
also bounded by back-substituted linear relaxations (:func:`.linear.kernel_order0`) and the two
enclosures are intersected; with ``linear_jet`` (tanh; ReLU: k̂_ν, k̂_x, k̂_xν on cells by
two-sided planes) the whole jet ∂_x^a ∂_ν^b k̂, a, b ≤
``linear_jet_order`` (3 or 4), on cells and at points, by the linear bounds through the
networks' tangents (:func:`.linear_tangent.kernel_linear`), intersected likewise.
:meth:`NetworkProvider.for_recipe` builds it from a :class:`...recipe.PlantBox` and a
:class:`...recipe.Recipe`.
"""

from __future__ import annotations

import numpy as np

from ....errors import InputError
from ....plants import Plant
from .. import network as nb
from ..beta_taylor import beta_nu_taylor
from ..plant_forms import beta_family
from . import linear as nl
from . import linear_tangent as nlt


def _block_edges(blocks):
    """(L, m) and (L, n) float arrays of the x and ν arrays of L blocks, which must have equal shapes."""
    xs = [np.asarray(x, dtype=float) for x, _ in blocks]
    ns = [np.asarray(n, dtype=float) for _, n in blocks]
    if not xs or len({x.shape for x in xs}) != 1 or len({n.shape for n in ns}) != 1 or xs[0].ndim != 1:
        raise ValueError("blocks must be a non-empty list of (x array, ν array) pairs of equal 1-D shapes")
    return np.stack(xs), np.stack(ns)


def stack_grids(parts: list, orders=None) -> dict:
    """{(a, b): (lo, hi)} of shape (L, n_nu, n_x) from L per-grid results (every order of the
    first part unless ``orders``)."""
    orders = parts[0] if orders is None else orders
    return {o: (np.stack([p[o][0] for p in parts]), np.stack([p[o][1] for p in parts])) for o in orders}


# the largest uniform grid whose linear jet bounds its cross term through the slope vectors too
# (NetworkProvider.cross_slopes): the start grid (64 × 8) and its first refinement
CROSS_SLOPES_MAX_CELLS = 1024


class NetworkProvider:
    """A DeepONet k̂(x, ν) = Σ_q g_q(u(ν)) φ_q(x) + b and its derivatives, enclosed.

    ``plant`` gives the branch input: β at the model's sensor grid, with ν inserted; with
    ``box`` (a parameter box, :func:`check_box`), β of every plant of the box.
    """

    def __init__(self, model, plant: Plant, pattern_hull: bool = True, linear: bool | None = None,
                 linear_jet: bool | None = None, linear_jet_order: int = 3, box=None, cross_slopes: bool = False):
        self.model = model
        # k̂ on cells also by back-substituted linear bounds (∩ the Taylor form).  Default: ReLU
        # only — there k̂'s cell enclosure is the order-0 bound of k̃ that competes with order 1;
        # a smooth network's k̃ uses order 2, whose cell enclosures are the second derivatives,
        # so the (0, 0) enclosure is only the order-0 fallback and the linear pass (≈ 2–3× the
        # cost of a cell) does not pay there (measured in `bench certify`)
        self.linear = (model.config.activation == "relu") if linear is None else bool(linear)
        if self.linear and model.config.activation not in ("relu", "tanh"):
            raise ValueError(f"linear bounds are proved for tanh and relu networks only, not "
                             f"{model.config.activation!r} (enclose.network.linear.relaxation)")
        # the whole jet ∂_x^a ∂_ν^b k̂, a, b ≤ 3 (k̂ itself included), also by back-substituted linear
        # bounds through the networks and their tangents (enclose.network.linear_tangent; tanh only,
        # ignored otherwise), intersected with the Taylor form, on cells and at points (as cells of
        # radius 0: at a point the width is the rounding allowance, which the back-substitution keeps
        # ~300× smaller on the shipped network than the interval pass).  Off by default: on the fine
        # cells of `bench certify` it takes k̂_ν's width ratio from ≈ 600 to ≈ 3, but it changes the
        # bounds, so a shipped tanh certificate would no longer replay (`certify --check`) until it
        # is re-made with it
        # A ReLU network (orders ≤ 1): its derivatives k̂_ν, k̂_x, k̂_xν on cells by the two-sided
        # planes of linear_tangent.relax_relu (σ'·z' bounded by chords of z', not by [0, 1]·z'), k̂
        # itself keeps linear.kernel_order0; its points keep the interval pass (a ReLU point has no
        # rounding allowance worth the linear pass).  Coarse 64 × 8 cells of the paper's network,
        # max width ÷ sampled range (33 samples a side): k̂_ν 19.0 → 2.66, k̂_x 8.3 → 2.00, k̂_xν 32.5 →
        # 5.95 (bench certify)
        self.linear_jet = bool(linear_jet) and model.config.activation in ("tanh", "relu")
        if linear_jet_order not in (3, 4):
            raise ValueError(f"linear_jet_order must be 3 or 4, got {linear_jet_order!r}")
        # the orders a, b ≤ linear_jet_order get the linear bounds: 4 also bounds the third-order
        # form's remainder terms ∂_ν⁴ k̂, ∂_x⁴ k̂, … so (interval-bounded, they were 10⁴× wider than
        # the true values on the shipped network's fine cells; certify's default with --tight), at
        # ~1.8× the cost per cell; 3 (the default) as every certificate made before it
        self.linear_jet_order = int(linear_jet_order)
        # the linear jet's cross term also through the slope vectors (linear_tangent._cross_by_slopes):
        # on the shipped γ = 3 network's coarse 64 × 8 cells the median width ÷ sampled range of k̂,
        # k̂_ν, k̂_x, k̂_xν 92.5, 227, 55.6, 95.7 → 32.8, 71.0, 28.8, 41.9 (the cross term was 92–97 % of
        # the width there).  It doubles the back-substitution's weight vectors, most of the cost of a
        # fine grid, where the cross term is second order and small (a family box's 65 536-cell round
        # 46 → 93 s; --tight on γ = 3 reached 1.05 in 552 s without it and not in 590 s with it): so it
        # applies to a uniform grid of at most CROSS_SLOPES_MAX_CELLS cells (_cross_applies), never to
        # a tanh network's leaves (blocks); a ReLU network's leaves are small grids, so it is a smooth
        # network's only (the recipe turns it on for the verdict search: docs/recipe.md)
        self.cross_slopes = bool(cross_slopes) and model.config.activation != "relu"
        self.pattern_hull = bool(pattern_hull)  # ReLU: ∂_ν k̂ on cells as a hull over activation patterns
        # ``box`` {name: (lo, hi)}: the branch input β(s_j, ν) enclosed over that parameter box too
        self.family, self.params = beta_family(plant, box)
        self.smooth = model.config.activation != "relu"
        self.max_order = nb.MAX_ORDER_BY_ACTIVATION[model.config.activation]
        self.grid = np.asarray(model.config.grid, dtype=float)

    @classmethod
    def for_recipe(cls, model, box, recipe) -> "NetworkProvider":
        """The network provider of a certification: the branch input of the plant box's centre
        (its enclosed parameters as intervals; :class:`...recipe.PlantBox`), with the recipe's
        linear jet and its order (:class:`...recipe.Recipe`)."""
        return cls(model, box.centre, linear_jet=recipe.linear_jet, linear_jet_order=recipe.linear_jet_order,
                   box=box.enclosed_parameters(), cross_slopes=recipe.cross_slopes)

    def _check(self, orders):
        bad = [o for o in orders if max(o) > self.max_order]
        if bad:
            raise InputError(f"derivatives {bad} of a {self.model.config.activation} network are not enclosed "
                             f"(at most order {self.max_order} in x and in ν)")

    def _jets(self, x_lo, x_hi, nu_lo, nu_hi, orders, cells: bool, blocks: int | None = None):
        """Enclosures of ∂_x^a ∂_ν^b k̂ for every (ν-interval, x-interval) pair (with ``blocks`` =
        L: for the pairs inside each of L blocks of consecutive intervals, shape (L, ·, ·)).

        On cells the branch runs in the affine mode of :mod:`.enclose.network` (centre values
        plus a mean-value slope over the cell, one more ν-derivative of the inputs), which
        removes the wrapping effect of plain intervals on wide layers.
        """
        self._check(orders)
        amax = max(a for a, _ in orders)
        bmax = max(b for _, b in orders)
        tj = nb.trunk_taylor(self.model, x_lo, x_hi, order=amax)
        idx = self.model.config.nu_index
        if cells:
            bt = beta_nu_taylor(self.family, self.params, self.grid, nu_lo, nu_hi, order=bmax + 1)
            u = nb.branch_input_derivs([bt[m] for m in range(bmax + 2)], nu_lo, nu_hi, idx)
            nc, _ = nb.cell_center(nu_lo, nu_hi)
            bc = beta_nu_taylor(self.family, self.params, self.grid, nc, nc, order=bmax)
            uc = nb.branch_input_derivs([bc[m] for m in range(bmax + 1)], nc, nc, idx)
            pats = nb.ReluPatterns(len(self.model.net.branch.linears) - 1) if not self.smooth else None
            bj = nb.branch_taylor(self.model, u, order=bmax, u_center=uc, nu_lo=nu_lo, nu_hi=nu_hi, patterns=pats)
        else:
            bt = beta_nu_taylor(self.family, self.params, self.grid, nu_lo, nu_hi, order=bmax)
            u = nb.branch_input_derivs([bt[m] for m in range(bmax + 1)], nu_lo, nu_hi, idx)
            bj = nb.branch_taylor(self.model, u, order=bmax)
        lin = {}
        lin_orders = [o for o in orders if max(o) <= self.linear_jet_order] if cells and self.linear_jet else []
        if not self.smooth:
            lin_orders = [o for o in lin_orders if o != (0, 0)]  # k̂ of a ReLU network: kernel_order0 below
        if lin_orders:
            # the back-substituted linear bounds of k̂ and its tangents (enclose.network.linear_tangent),
            # one forward pass and one set of relaxations per network for all the orders
            _, nr = nb.cell_center(nu_lo, nu_hi)
            lin = nlt.kernel_linear(self.model, [v._pair() for v in u], [v._pair() for v in uc], nr, x_lo, x_hi,
                                    bj, tj, lin_orders, blocks=blocks, cross_slopes=self._cross_applies(
                                        len(x_lo), len(nu_lo), blocks))
        out = {}
        for a, b in orders:
            e = nb.kernel_derivative(bj, tj, a, b)
            if cells and not self.smooth and b >= 1 and self.pattern_hull:
                # a switching branch neuron: the hull over its states, not a box (see branch_pattern_hull)
                e = nb.branch_pattern_hull(self.model, u, uc, nu_lo, nu_hi, tj, pats, a, b, e)
            if cells and (a, b) == (0, 0) and self.linear and (0, 0) not in lin:
                # the back-substituted linear bounds (enclose.network.linear), intersected
                _, nr = nb.cell_center(nu_lo, nu_hi)
                lo, hi = nl.kernel_order0(self.model, [v._pair() for v in u], uc[0]._pair(), nr, x_lo, x_hi, bj, tj)
                e = nb.Enclosure(np.maximum(e.lo, lo), np.minimum(e.hi, hi))
            e_lo, e_hi = e.lo, e.hi
            if blocks is not None:
                e_lo, e_hi = nlt.diagonal_blocks(e_lo, blocks), nlt.diagonal_blocks(e_hi, blocks)
            if (a, b) in lin:
                lo, hi = lin[(a, b)]
                e_lo, e_hi = np.maximum(e_lo, lo), np.minimum(e_hi, hi)
            out[(a, b)] = (e_lo, e_hi)
        return out

    def _cross_applies(self, n_x: int, n_nu: int, blocks) -> bool:
        """Whether a kernel_linear call on n_ν × n_x cells (``blocks``: leaves) bounds its cross term
        through the slopes too: with ``cross_slopes``, on a uniform grid of ≤ CROSS_SLOPES_MAX_CELLS."""
        return self.cross_slopes and blocks is None and n_x * n_nu <= CROSS_SLOPES_MAX_CELLS

    @property
    def evaluates_blocks(self) -> bool:
        """Whether :meth:`cells_blocks` / :meth:`points_blocks` evaluate many blocks in one pass
        (smooth networks; a ReLU network's pattern hull and order-0 linear bounds are per grid)."""
        return self.smooth

    def cells_blocks(self, blocks, orders) -> dict:
        """:meth:`cells` of L equal-shape blocks [(x_edges, nu_edges), …] at once: {(a, b): (lo,
        hi)} of shape (L, n_nu, n_x).  One pass through the networks for all the blocks'
        intervals, the (ν, x) pairs taken inside each block only (the leaves of the branch and
        bound: a 4 × 4 block alone costs ~80 ms, mostly fixed overhead)."""
        xe, ne = _block_edges(blocks)
        return self._jets(xe[:, :-1].ravel(), xe[:, 1:].ravel(), ne[:, :-1].ravel(), ne[:, 1:].ravel(), orders,
                          cells=True, blocks=len(blocks))

    def points_blocks(self, centres, orders) -> dict:
        """:meth:`points` of L equal-shape tensor grids [(xs, nus), …] at once, shape (L, n_nu, n_x)."""
        xs, ns = _block_edges(centres)
        xs, ns = xs.ravel(), ns.ravel()
        return self._jets(xs, xs, ns, ns, orders, cells=self.linear_jet and self.smooth, blocks=len(centres))

    def points(self, xs, nus, orders) -> dict:
        xs = np.asarray(xs, dtype=float)
        nus = np.asarray(nus, dtype=float)
        # with ``linear_jet``: points as cells of radius 0 (the affine and linear passes, ∩ intervals)
        return self._jets(xs, xs, nus, nus, orders, cells=self.linear_jet and self.smooth)

    def _arb_network(self):
        from .exact import ArbNetwork

        if getattr(self, "_arb", None) is None:
            self._arb = ArbNetwork(self.model, self.family, self.params)
        return self._arb

    def precise_points(self, xs, nus, orders) -> dict:
        """Point enclosures from an Arb forward pass (tight even when the float rounding
        allowance is not: used for lower bounds); orders above (1, 1) from :meth:`points`."""
        low = [o for o in orders if max(o) <= 1]
        out = self._arb_network().points(np.asarray(xs, dtype=float), np.asarray(nus, dtype=float), low) if low else {}
        rest = [o for o in orders if o not in out]
        if rest:
            out.update(self.points(xs, nus, rest))
        return out

    def precise_points_blocks(self, centres, orders) -> dict:
        """:meth:`precise_points` of L equal-shape tensor grids [(xs, nus), …], shape (L, n_nu,
        n_x): the orders up to (1, 1) in Arb grid by grid, the others from one
        :meth:`points_blocks` pass."""
        low = [o for o in orders if max(o) <= 1]
        rest = [o for o in orders if o not in low]
        # (rest is empty for a ReLU network, whose orders stop at (1, 1): only smooth networks,
        # which evaluate blocks, reach points_blocks here)
        out = self.points_blocks(centres, rest) if rest else {}
        if low:
            arb = self._arb_network()
            parts = [arb.points(np.asarray(xs, dtype=float), np.asarray(ns, dtype=float), low) for xs, ns in centres]
            out.update(stack_grids(parts, low))
        return out

    def cells(self, x_edges, nu_edges, orders) -> dict:
        xe = np.asarray(x_edges, dtype=float)
        ne = np.asarray(nu_edges, dtype=float)
        return self._jets(xe[:-1], xe[1:], ne[:-1], ne[1:], orders, cells=True)
