"""The true kernel k of eq. `kernel` as an enclosure provider (:mod:`..search` asks it for
points and cells), built from the plant, the ν half-range and the recipe's kernel settings.

:func:`kernel_provider` picks the enclosure for a plant family: chebyshev, exponential and
polynomial take their fast paths (closed-form series and tails, :mod:`.kernel_beta`); any other
plant with a sympy form the general one, :func:`.kernel_general.general_polynomial_beta` (a
Chebyshev surrogate of β with its error proved by Arb Taylor jets over boxes).  Exponential and
polynomial are cross-checked against the general path in the tests; chebyshev cannot be (its
formula 5 cos((γ+ν) arccos x) has no derivative of arccos at x = 1, so the general path refuses
it).  A β that is not C² (smooth) on D is refused with the reason (InputError, exit 3).
:func:`kernel_provider_for` builds it from a :class:`..recipe.PlantBox` and a
:class:`..recipe.Recipe` — what :func:`..certificate.enclosures` and the Dask workers call.
"""

from __future__ import annotations

import numpy as np

from ...errors import InputError
from ...plants import Plant
from . import kernel as ke
from . import kernel_beta as kb
from . import kernel_general as kg
from .plant_forms import beta_family, check_box, expression_box


FAST_KERNEL_FAMILIES = ("chebyshev", "exponential", "polynomial")  # closed-form series; the rest: general


def kernel_max_x_order(plant: Plant, general: bool = False) -> int:
    """The highest x-order of :func:`kernel_provider`'s enclosures for ``plant``: 4 on the fast
    paths, :data:`.enclose.kernel_general.A_MAX` (4) on the general one."""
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
    :func:`kernel_max_x_order` says what β's enclosure supports (4 on every path).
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
            from ..arith.arb_float import param_arb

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
        from ...plants.polynomial import parse_coeffs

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

    def prepare(self, nu_edges, orders, deadline=None, progress=None) -> tuple[int, int]:
        """The expensive, order-independent part of :meth:`cells` on these ν-edges done ahead, up
        to ``deadline``: (ν-pieces prepared, in all) (:func:`.enclose.kernel.prepare_cells`)."""
        return ke.prepare_cells(self.pb, np.asarray(nu_edges, dtype=float), tuple(orders), deadline=deadline,
                                progress=progress)

    def cells(self, x_edges, nu_edges, orders) -> dict:
        return ke.kernel_cells(self.pb, np.asarray(x_edges, dtype=float), np.asarray(nu_edges, dtype=float),
                               tuple(orders))


def kernel_provider_for(box, W: float, recipe) -> "SeriesKernelProvider":
    """The kernel provider of a certification: the plant box's centre (its enclosed parameters as
    intervals; :class:`..recipe.PlantBox`) on ν ∈ [-W, W], with the recipe's anchor lattice and the
    x-order its Taylor form asks (:class:`..recipe.Recipe`)."""
    return kernel_provider(box.centre, W, anchor_spacing=recipe.kernel_anchor_spacing, x_order=recipe.kernel_x_order,
                           box=box.enclosed_parameters())
