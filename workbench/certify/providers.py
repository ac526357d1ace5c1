"""Enclosure providers for :mod:`.search`: the true kernel k and a DeepONet k̂, for one plant.

Both map a tensor grid of points or of cells to intervals containing ∂_x^a ∂_ν^b of the
function at every point of the point / cell (``points(xs, nus, orders)``,
``cells(x_edges, nu_edges, orders)``; see :mod:`.search.cells`).

* :class:`SeriesKernelProvider` — the true kernel of eq. `kernel`, from the rigorous power
  series of :mod:`.enclose.kernel` (β replaced by a polynomial with a proved error bound,
  the kernel of that polynomial by its exact Taylor series plus a proved residual bound).
* :class:`NetworkProvider` — the DeepONet, by interval Taylor-mode propagation through its
  branch and trunk (:mod:`.enclose.network`), with the branch input β(s_j, ν) and its
  ν-derivatives enclosed over each ν-interval (:func:`.enclose.beta_taylor.beta_nu_taylor`);
  for a ReLU network the ν-derivatives on cells are hulls over the branch's activation
  patterns (:func:`.enclose.network.branch_pattern_hull`: tight across a switching neuron);
  k̂ itself on cells is also bounded by back-substituted linear relaxations
  (:func:`.enclose.network.linear.kernel_order0`) and the two enclosures are intersected; with
  ``linear_jet`` (tanh; off by default) the whole jet ∂_x^a ∂_ν^b k̂, a, b ≤ ``linear_jet_order``
  (3 or 4), on cells and at points, by the linear bounds through the networks' tangents
  (:func:`.enclose.network.linear_tangent.kernel_linear`), intersected likewise.

* :class:`SympyProvider` — a closed-form f(x, ν) (e.g. the exponential family's kernel
  k = −a e^{(λ+a)x}): ∂_x^a ∂_ν^b f by sympy differentiation, enclosed by :func:`.enclose.expr.arb_evaluator`
  on Arb balls (a point, or a cell as an exact ball); a non-finite enclosure becomes [−inf, inf].
  It loops in Python (fine for ≤ ~10⁵ evaluations): the tests' independent reference.

A parameter box (``box={name: (lo, hi)}``, :func:`check_box`; issue 22): the chebyshev (γ, A) and
exponential (a₀, a₁, λ₀, λ₁) parameters, and an expression's own (``--beta-param``; the formula
re-parsed with them as symbols, :func:`expression_box`, its kernel by the general path with β_P
fitted at the centre and D_ab proved with the box's jets), may be given as intervals.  They then travel as Arb balls
(β's functions, the polynomial β_P and tails of the kernel series, the Arb network) and as float
intervals (the Chebyshev branch-input path; the exponential one takes the Arb path), so every
enclosure holds for each plant of the box by inclusion — sound, and as loose as interval
arithmetic over the parameter is (no correlation is kept).

:func:`kernel_provider` and :func:`beta_family` pick the forms for a plant family.  The kernel
enclosure of any plant with a sympy form (the ``expression`` family and every other one) is the
general one, :func:`.enclose.kernel_general.general_polynomial_beta` (a Chebyshev surrogate of β
with its error proved by Arb Taylor jets over boxes); chebyshev, exponential and polynomial have
fast paths of their own (closed-form series and tails).  Exponential and polynomial are
cross-checked against the general path in the tests; chebyshev cannot be (its formula
5 cos((γ+ν) arccos x) has no derivative of arccos at x = 1, so the general path refuses it).  A β that is not C² (smooth) on D is refused with the reason (InputError, exit 3).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from ..balls import arb_precision
from ..errors import InputError
from ..plants import Plant
from .arith.arb_float import float_down, float_up, interval_ball
from .enclose import kernel as ke
from .enclose import kernel_beta as kb
from .enclose import kernel_general as kg
from .enclose import network as nb
from .enclose.network import linear as nl
from .enclose.network import linear_tangent as nlt
from .enclose.beta_taylor import beta_nu_taylor
from .enclose.expr import arb_evaluator


# family → the parameters that may be boxed (given as an interval; see :func:`check_box`)
BOX_PARAMETERS = {"chebyshev": ("gamma", "amplitude"), "exponential": ("a0", "a1", "lam0", "lam1")}


def check_box(plant: Plant, box) -> dict:
    """A parameter box {name: (lo, hi)} for ``plant``'s family, validated (None: {}).

    A boxed parameter is carried as an interval through every enclosure (β's Arb functions and
    float enclosures, the polynomial β_P of the kernel series, the branch input), each of which
    then holds for every plant of the box by inclusion; ``plant`` is the box's centre plant."""
    if not box:
        return {}
    allowed = BOX_PARAMETERS.get(plant.name, ())
    if plant.name == "expression":  # the formula's own parameters (--beta-param)
        allowed = tuple(k for k, _ in plant.params if k != "beta")
    out = {}
    for name, v in dict(box).items():
        if name not in allowed:
            raise InputError(f"a parameter box over {name!r} of the {plant.name} family is not enclosed "
                             f"(boxed parameters: {', '.join(f'{f}: {list(n)}' for f, n in BOX_PARAMETERS.items())}, "
                             "and an expression's own --beta-param names)")
        try:
            lo, hi = (float(e) for e in v)
        except (TypeError, ValueError):
            raise InputError(f"parameter box {name}: expected (lo, hi), got {v!r}") from None
        if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
            raise InputError(f"parameter box {name}: expected finite lo <= hi, got {v!r}")
        out[name] = (lo, hi)
    return out


def beta_family(plant: Plant, box=None) -> tuple[str, object]:
    """(family, params) in the form :func:`.enclose.beta.family_functions` takes, for a registered
    plant; ``box`` {name: (lo, hi)}: those parameters as intervals (a parameter box)."""
    p = dict(plant.params) | check_box(plant, box)
    val = (lambda v: v if isinstance(v, tuple) else float(v))
    if plant.name == "chebyshev":
        return "chebyshev", {"gamma": val(p["gamma"]), "amplitude": val(p["amplitude"])}
    if plant.name == "exponential":
        return "exponential", {k: val(p[k]) for k in ("a0", "a1", "lam0", "lam1")}
    if plant.sympy_beta is None:
        raise InputError(f"plant {plant.name!r} has no sympy form: no rigorous β enclosure")
    if plant.name == "expression" and box:
        template, bindings = expression_box(plant, box)
        return "expression", {"expr": template, "bindings": bindings}
    return "expression", plant.sympy_beta


def expression_box(plant: Plant, box) -> tuple:
    """(the formula with the boxed parameters as symbols — the others at their exact values —,
    {name: (lo, hi)}) of an expression plant and a parameter box."""
    from ..plants.expression import parse_beta

    box = check_box(plant, box)
    p = dict(plant.params)
    names = tuple(k for k in p if k != "beta")
    template = parse_beta(p["beta"], names)
    fixed = {sp.Symbol(k, real=True): sp.Rational(float(p[k])) for k in names if k not in box}
    return template.subs(fixed), box


FAST_KERNEL_FAMILIES = ("chebyshev", "exponential", "polynomial")  # closed-form series; the rest: general


def kernel_max_x_order(plant: Plant, general: bool = False) -> int:
    """The highest x-order of :func:`kernel_provider`'s enclosures for ``plant``: 4 on the fast
    paths, :data:`.enclose.kernel_general.A_MAX` (3) on the general one."""
    return 4 if not general and plant.name in FAST_KERNEL_FAMILIES else kg.A_MAX


def kernel_provider(plant: Plant, B_nu: float, general: bool = False,
                    anchor_spacing: float | None = None, x_order: int = 3, box=None) -> "SeriesKernelProvider":
    """The rigorous kernel provider for a plant on ν ∈ [-B_ν, B_ν].

    chebyshev, exponential and polynomial take their fast paths (``general=True`` forces the
    general one, for cross-checks); any other plant with a sympy form takes the general path.
    ``anchor_spacing``: serve every ν from the Taylor shift of a model on the lattice
    spacing·ℤ (:func:`.enclose.kernel.use_anchors`); ignored where β's η covers too few
    ν-orders (the general path), so read the provider's ``anchor_spacing`` for what was applied.
    ``x_order`` (3 or 4): the highest x-order of the cells asked for (4: the third-order Taylor
    form of ∂_x k̃ and ∂_x∂_ν k̃); it sets the anchored models' canonical lengths.
    :func:`kernel_max_x_order` says what β's enclosure supports (3 on the general path).
    ``box`` {name: (lo, hi)} (:func:`check_box`): the kernel of every plant of that parameter
    box (chebyshev and exponential fast paths, their parameters as balls).
    """
    box = check_box(plant, box)
    p = dict(plant.params) | box
    if box and general and plant.name != "expression":
        raise InputError("a parameter box is enclosed on the fast kernel paths only, not the general one")
    if general or plant.name not in FAST_KERNEL_FAMILIES:
        if plant.sympy_beta is None:
            raise InputError(f"plant {plant.name!r} has no sympy form: no rigorous kernel enclosure")
        text = str(p.get("beta", plant.sympy_beta))
        if box:
            from .arith.arb_float import param_arb

            template, _ = expression_box(plant, box)
            pb = kg.general_polynomial_beta(plant.sympy_beta, float(B_nu), text=text, box_expr=template,
                                            bindings={n: param_arb(v) for n, v in box.items()})
        else:
            pb = kg.general_polynomial_beta(plant.sympy_beta, float(B_nu), text=text)
    elif plant.name == "chebyshev":
        _, q = beta_family(plant, box)
        pb = kb.chebyshev_polynomial_beta(q["gamma"], q["amplitude"], float(B_nu))
    elif plant.name == "exponential":
        _, q = beta_family(plant, box)
        pb = kb.exponential_polynomial_beta(*(q[k] for k in ("a0", "a1", "lam0", "lam1")), float(B_nu))
    elif plant.name == "polynomial":
        from ..plants.polynomial import parse_coeffs

        pb = kb.polynomial_beta(parse_coeffs(p["coeffs"]), float(B_nu))
    if anchor_spacing is not None and (pb.nu_terms is None or pb.nu_terms > ke.ANCHOR_L):
        try:
            ke.use_anchors(pb, float(anchor_spacing), x_order=x_order)
        except (TypeError, ValueError) as exc:
            raise InputError(f"kernel_anchor_spacing: {exc}") from None
        _share_anchor_models(pb, (plant.name, repr(sorted((k, repr(v)) for k, v in p.items())),
                                  str(plant.sympy_beta), bool(general)))
    return SeriesKernelProvider(pb)


_ANCHOR_CACHES: dict = {}  # key -> (anchor models, remainders) shared by equal anchored kernels
_ANCHOR_CACHES_MAX = 8


def _share_anchor_models(pb, plant_key: tuple) -> None:
    """Give ``pb`` the anchor models and cell remainders of an earlier provider built from the
    same inputs in this process (a ``--check`` replay, a family's boxes in one process, the next
    certify of a report or a test).

    Sound by construction: an anchored kernel serves every ν from the model of its lattice point
    ν_A (``_anchor_models[ν_A]``, built at the canonical lengths) and Lemma-G remainders keyed by
    (centre, half-width, L, a) (``_remainders``); each entry is a function of its key and of the
    β enclosure alone, which is fixed by ``plant_key`` (family, parameters and box, formula),
    B_ν, the anchor settings and the Arb precision, all in the key here.  So a shared entry is the
    one this provider would have built, bit for bit, and the enclosures do not depend on what ran
    before (the per-ν ``_models``, whose reuse of a larger model does depend on the order of the
    calls, are not shared).  At most :data:`_ANCHOR_CACHES_MAX` kernels are kept (oldest dropped).
    """
    key = plant_key + (pb.B_nu, pb.degree, pb.prec, pb.nu_terms, pb.anchor_spacing, pb.anchor_tail_tol,
                       pb.anchor_a_poly, pb.anchor_a_ker)
    shared = _ANCHOR_CACHES.pop(key, None)
    if shared is None:
        shared = (pb._anchor_models, pb._remainders)
    else:
        pb._anchor_models, pb._remainders = shared
    _ANCHOR_CACHES[key] = shared  # most recent last
    while len(_ANCHOR_CACHES) > _ANCHOR_CACHES_MAX:
        _ANCHOR_CACHES.pop(next(iter(_ANCHOR_CACHES)))


def clear_shared_kernel_models() -> None:
    """Forget the anchor models shared between equal providers (:func:`_share_anchor_models`): a
    benchmark times each run from a cold start with it."""
    _ANCHOR_CACHES.clear()


class SeriesKernelProvider:
    """The true kernel k (and derivatives) from :mod:`.enclose.kernel`."""

    def __init__(self, pb):
        self.pb = pb

    @property
    def anchor_spacing(self) -> float | None:
        """The ν-lattice spacing of anchored kernel models, or None (a model at every ν)."""
        return self.pb.anchor_spacing

    def points(self, xs, nus, orders) -> dict:
        return ke.kernel_points(self.pb, np.asarray(xs, dtype=float), np.asarray(nus, dtype=float), tuple(orders))

    def cells(self, x_edges, nu_edges, orders) -> dict:
        return ke.kernel_cells(self.pb, np.asarray(x_edges, dtype=float), np.asarray(nu_edges, dtype=float),
                               tuple(orders))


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


class NetworkProvider:
    """A DeepONet k̂(x, ν) = Σ_q g_q(u(ν)) φ_q(x) + b and its derivatives, enclosed.

    ``plant`` gives the branch input: β at the model's sensor grid, with ν inserted; with
    ``box`` (a parameter box, :func:`check_box`), β of every plant of the box.
    """

    def __init__(self, model, plant: Plant, pattern_hull: bool = True, linear: bool | None = None,
                 linear_jet: bool | None = None, linear_jet_order: int = 3, box=None):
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
        self.linear_jet = bool(linear_jet) and model.config.activation == "tanh"
        if linear_jet_order not in (3, 4):
            raise ValueError(f"linear_jet_order must be 3 or 4, got {linear_jet_order!r}")
        # the orders a, b ≤ linear_jet_order get the linear bounds: 4 also bounds the third-order
        # form's remainder terms ∂_ν⁴ k̂, ∂_x⁴ k̂, … so (interval-bounded, they were 10⁴× wider than
        # the true values on the shipped network's fine cells; certify's default with --tight), at
        # ~1.8× the cost per cell; 3 (the default) as every certificate made before it
        self.linear_jet_order = int(linear_jet_order)
        self.pattern_hull = bool(pattern_hull)  # ReLU: ∂_ν k̂ on cells as a hull over activation patterns
        # ``box`` {name: (lo, hi)}: the branch input β(s_j, ν) enclosed over that parameter box too
        self.family, self.params = beta_family(plant, box)
        self.smooth = model.config.activation != "relu"
        self.max_order = nb.MAX_ORDER_BY_ACTIVATION[model.config.activation]
        self.grid = np.asarray(model.config.grid, dtype=float)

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
        if lin_orders:
            # the back-substituted linear bounds of k̂ and its tangents (enclose.network.linear_tangent),
            # one forward pass and one set of relaxations per network for all the orders
            _, nr = nb.cell_center(nu_lo, nu_hi)
            lin = nlt.kernel_linear(self.model, [v._pair() for v in u], [v._pair() for v in uc], nr, x_lo, x_hi,
                                    bj, tj, lin_orders, blocks=blocks)
        out = {}
        for a, b in orders:
            e = nb.kernel_derivative(bj, tj, a, b)
            if cells and not self.smooth and b >= 1 and self.pattern_hull:
                # a switching branch neuron: the hull over its states, not a box (see branch_pattern_hull)
                e = nb.branch_pattern_hull(self.model, u, uc, nu_lo, nu_hi, tj, pats, a, b, e)
            if cells and (a, b) == (0, 0) and self.linear and not lin:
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
        return self._jets(xs, xs, ns, ns, orders, cells=self.linear_jet, blocks=len(centres))

    def points(self, xs, nus, orders) -> dict:
        xs = np.asarray(xs, dtype=float)
        nus = np.asarray(nus, dtype=float)
        # with ``linear_jet``: points as cells of radius 0 (the affine and linear passes, ∩ intervals)
        return self._jets(xs, xs, nus, nus, orders, cells=self.linear_jet)

    def _arb_network(self):
        from .enclose.network.exact import ArbNetwork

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
