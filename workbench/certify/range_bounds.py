"""B̆ and K over a plant family range, enclosed box by box as ``certify`` encloses them (issue 40, item 5).

``certify`` takes ε*(c) of a parameter box from B̆ enclosed over the whole box
(:class:`.recipe.PlantBox`, two routes):

* ``shift`` — the shift parameter of a shift-invariant family (chebyshev γ): the box [a, b] is
  exactly its centre plant γ₀ on the widened range |ν'| ≤ B_ν + h (h ≥ max(γ₀ − a, b − γ₀)), so
  B̆ and K of that single plant there bound every plant of the box (:mod:`workbench.operator.family`);
  β does not depend on a network, so this route needs none;
* ``enclosed`` — any other parameter (the amplitude, the exponential family's a₀ … λ₁, a
  ``--beta`` formula's ``--beta-param``), or γ when asked: the parameter carried as an Arb
  interval through β's enclosures — sound for every plant of the box, looser.

:func:`box_beta_bounds` is that enclosure, the one :func:`.certificate.beta_bounds` calls for a
certificate; :func:`range_bounds` applies it to each of ``boxes`` equal boxes of a
:class:`workbench.operator.family.FamilyRange` and takes, per bound, the largest upper end: an
upper bound of B̆ (and K) for every plant of the range, hence a valid hypothesis of Theorems 3
and 5 for each of them.  Beside it, the sampled sups (:func:`workbench.bounds.estimate_bounds`)
at a few real plants of each box (its centre and ends, :func:`.box_lower.box_plants`), on the
user's ν range: a sanity lower value the enclosure must lie above.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from ..bounds import FUNCTION_BOUNDS, FUNCTIONS, BetaBounds
from ..errors import InputError
from .arith.arb_float import decimal_up
from .recipe import ROUTES, PlantBox

BETA_TOL = 1e-4  # Recipe.beta_tol's default: B̆'s relative tolerance on a single plant (and the shift route)
BOX_BETA_MAX_BOXES = 20_000  # B̆'s branch and bound over an enclosed parameter box: evaluations per function


def box_beta_bounds(box: PlantBox, B_nu: float, beta_tol: float = BETA_TOL, *, lipschitz: bool = False):
    """Rigorous B̆ (and K with ``lipschitz``) for every plant of the resolved ``box`` on |ν| ≤ B_ν:
    :func:`.search.beta_sups.rigorous_bounds` on [0, 1] × [−W, W], W =
    :meth:`.recipe.PlantBox.enclosure_half_range` (B_ν + h for the shift route, else B_ν), with
    the box's enclosed parameters as intervals.

    Over an enclosed box the point lower bounds are the box's lowest values, so the gap
    upper/lower stays ≈ 1 + the box's relative width: search to a few times that, on a fixed
    budget of boxes (deterministic: ``--check`` replays it); the uppers stay valid."""
    from .enclose.plant_forms import beta_family
    from .search.beta_sups import rigorous_bounds

    if not box.single and box.route is None:
        raise InputError("box_beta_bounds: resolve the box first (PlantBox.resolve) so that its route is fixed")
    W = box.enclosure_half_range(float(B_nu))
    params = box.enclosed_parameters()
    fam, p = beta_family(box.centre, params)
    if params:
        rel = max((hi - lo) / max(abs(lo), abs(hi), 1e-300) for lo, hi in params.values())
        return rigorous_bounds(fam, p, W, tol_rel=max(beta_tol, 4.0 * rel), lipschitz=lipschitz,
                               max_boxes=BOX_BETA_MAX_BOXES)
    return rigorous_bounds(fam, p, W, tol_rel=beta_tol, lipschitz=lipschitz)


@dataclass(frozen=True)
class BoxBounds:
    """One box [lo, hi] of a range: its resolved :class:`.recipe.PlantBox`, the enclosure's ν
    half-range ``W``, the rigorous B̆ and K (:class:`.search.beta_sups.RigorousBounds`) and the
    sampled sups at its probe plants ({parameter value: :class:`workbench.bounds.Bounds`})."""

    lo: float
    hi: float
    box: PlantBox
    W: float
    rigorous: object
    sampled: dict

    @property
    def upper(self) -> BetaBounds:
        return BetaBounds(*self.rigorous.upper)

    @property
    def sampled_max(self) -> dict:
        """Per bound (and K) the largest sampled sup over the probe plants (a lower value; {} unsampled)."""
        if not self.sampled:
            return {}
        out = {n: max(getattr(b, n) for b in self.sampled.values()) for n in FUNCTION_BOUNDS}
        out["K"] = max(b.K for b in self.sampled.values())
        return out

    def to_json(self, parameter: str) -> dict:
        rb = self.rigorous
        return {"range": [self.lo, self.hi], "route": self.box.route,
                "centre": float(dict(self.box.centre.params)[parameter]),
                "half_width": self.box.half_width, "enclosure_B_nu": self.W,
                "beta_bounds": {b: {"upper": rb.sups[n].upper, "upper_decimal": rb.sups[n].upper_decimal,
                                    "converged": rb.sups[n].converged}
                                for n, b in zip(FUNCTIONS, FUNCTION_BOUNDS)},
                "K": {"upper": rb.K_upper, "upper_decimal": decimal_up(rb.K_upper)} if rb.K is not None else None,
                "sampled": [{parameter: v, **b.sampled.to_json(), "K": b.K} for v, b in self.sampled.items()],
                "converged": rb.converged, "elapsed_s": rb.elapsed_s}


@dataclass(frozen=True)
class RangeBounds:
    """B̆ and K over every plant of ``family`` on |ν| ≤ ``B_nu``: per box, and the max over boxes
    (see the module docstring).  :attr:`upper_strings` is the ``bounds`` argument of
    :func:`workbench.constants.constants` that makes ε*(c) valid for every plant of the range
    (with the constants' own B_ν = ``B_nu``)."""

    family: object  # FamilyRange
    B_nu: float
    route: str
    boxes: tuple
    elapsed_s: float = 0.0

    @property
    def upper(self) -> BetaBounds:
        """Per bound the largest upper end over the boxes."""
        return BetaBounds(*(max(b.rigorous.upper[i] for b in self.boxes) for i in range(4)))

    @property
    def upper_strings(self) -> tuple[str, str, str, str]:
        """Decimal strings ≥ :attr:`upper` (each box's own upper decimal, the largest)."""
        out = []
        for n in FUNCTIONS:
            worst = max(self.boxes, key=lambda b: b.rigorous.sups[n].upper)
            out.append(worst.rigorous.sups[n].upper_decimal)
        return tuple(out)

    @property
    def K_upper(self) -> float:
        return max(b.rigorous.K_upper for b in self.boxes)

    @property
    def sampled_max(self) -> dict:
        """Per bound (and K) the largest sampled sup over every probe plant of every box ({} unsampled)."""
        if not all(b.sampled for b in self.boxes):
            return {}
        return {n: max(b.sampled_max[n] for b in self.boxes) for n in (*FUNCTION_BOUNDS, "K")}

    @property
    def converged(self) -> bool:
        return all(b.rigorous.converged for b in self.boxes)

    def to_json(self) -> dict:
        fam = self.family
        return {"family": fam.to_json(), "range": [fam.lo, fam.hi], "parameter": fam.parameter,
                "route": self.route, "route_text": ROUTE_TEXT[self.route], "B_nu": self.B_nu,
                "beta_bounds": {n: float(v) for n, v in zip(FUNCTION_BOUNDS, self.upper)},
                "bounds_upper_strings": list(self.upper_strings), "K": self.K_upper,
                "sampled_max": self.sampled_max, "converged": self.converged,
                "boxes": [b.to_json(fam.parameter) for b in self.boxes], "elapsed_s": self.elapsed_s}


ROUTE_TEXT = {"shift": ("shift: each box is its centre plant on the widened ν range |ν'| <= B_nu + h (exact for "
                        "every plant of the box; β's bounds do not depend on a network)"),
              "enclosed": "enclosed: the parameter carried as an Arb interval through β's enclosures (sound, looser)"}


def range_boxes(family, boxes: int = 1, route: str | None = None, model=None) -> list[tuple]:
    """[(lo, hi, h, the resolved box)] of ``family`` cut into ``boxes`` equal boxes, each around the
    plant at its centre with covering half-width h (:meth:`workbench.operator.family.FamilyRange.box_plant`),
    with ``route`` (None: shift where it applies — for ``model``, a network, only if it is ν-blind —
    else enclosed).  ``certify_family`` cuts its range with it too."""
    if route is not None and route not in ROUTES:
        raise InputError(f"route must be one of {', '.join(ROUTES)}, got {route!r}")
    out = []
    for lo, hi in family.boxes(boxes):
        plant0, h = family.box_plant(lo, hi)
        box = PlantBox.of(plant0, {family.parameter: (float(lo), float(hi))}, route).resolve(model)
        out.append((lo, hi, h, box))
    return out


def range_bounds(family, B_nu: float, *, boxes: int = 1, route: str | None = None, beta_tol: float = BETA_TOL,
                 lipschitz: bool = True, sample: bool = True, nx: int = 801, nnu: int = 201) -> RangeBounds:
    """B̆ and K over every plant of ``family`` (a :class:`workbench.operator.family.FamilyRange`)
    on [0, 1] × [−B_ν, B_ν]: :func:`box_beta_bounds` of each box (``lipschitz``: with K), and
    with ``sample`` the sampled sups (``nx`` × ``nnu``) at each box's centre and ends.

    Raises
    ------
    InputError
        A bad ``B_nu``, ``boxes`` or ``route``; a route that does not apply (``shift`` on a
        parameter that is not its family's shift parameter); an enclosure that stays infinite
        (β or a derivative may be singular for some plant of the range).
    """
    from ..bounds import estimate_bounds
    from .box_lower import box_plants

    t0 = time.perf_counter()
    if not (isinstance(B_nu, (int, float)) and math.isfinite(B_nu) and B_nu > 0):
        raise InputError(f"B_nu must be a positive finite number, got {B_nu!r}")
    out = []
    for lo, hi, _, box in range_boxes(family, boxes, route):
        rb = box_beta_bounds(box, float(B_nu), beta_tol, lipschitz=lipschitz)
        if not rb.finite:
            bad = [b for n, b in zip(FUNCTIONS, FUNCTION_BOUNDS) if not rb.sups[n].finite]
            raise InputError(f"{family.text}: no finite enclosure of {', '.join(bad) or 'K'} over the box "
                             f"[{lo:g}, {hi:g}] ({rb.sups[FUNCTIONS[0]].message or 'infinite enclosure'}): β or a "
                             "derivative may be singular for some plant of the range")
        sampled = {}
        if sample:
            for params, plant in box_plants(box):
                value = float(dict(plant.params)[family.parameter])
                sampled[value] = estimate_bounds(plant, float(B_nu), nx=nx, nnu=nnu)
            sampled = dict(sorted(sampled.items()))
        out.append(BoxBounds(float(lo), float(hi), box, box.enclosure_half_range(float(B_nu)), rb, sampled))
    return RangeBounds(family, float(B_nu), out[0].box.route, tuple(out), time.perf_counter() - t0)


__all__ = ["BOX_BETA_MAX_BOXES", "BoxBounds", "RangeBounds", "box_beta_bounds", "range_bounds", "range_boxes"]
