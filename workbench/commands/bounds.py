"""``workbench bounds``: B̆ = (B_β, B_βν, B_βx, B_βxν) and K of a plant over [0,1]×[-B_ν,B_ν].

One plant: the sampled estimates (:func:`workbench.bounds.estimate_bounds`).  A family range
(one plant parameter given as ``LO:HI``, e.g. ``--gamma 3:4``): the rigorous enclosure over every
plant of the range, box by box, as ``certify`` encloses a box
(:func:`workbench.certify.range_bounds.range_bounds`), with the sampled sups at each box's centre
and ends beside it as a sanity lower value.
"""

from __future__ import annotations

import sys

from ..bounds import estimate_bounds
from ..errors import InputError
from .common import (add_plant_arguments, family_from_args, plant_from_args, positive_float, print_json,
                     require_memory, require_smooth)

# Peak memory of estimate_bounds, in float64 arrays of nx × nnu entries (measured: ~7).
_ARRAYS = 10
NAMES = ("B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu")
MAX_BOXES = 1000


def register(sub) -> None:
    p = sub.add_parser("bounds", help="bounds B̆ and Lipschitz constant K of β (Theorems 3 and 5)",
                       description="B̆ and K of one plant (sampled estimates), or — with one plant parameter given as "
                                   "a range LO:HI, e.g. --gamma 3:4 — rigorous upper bounds over every plant of the "
                                   "range (the enclosure `certify` computes for a box), with sampled sups at a few "
                                   "plants of the range beside them.")
    add_plant_arguments(p)
    p.add_argument("--B-nu", dest="B_nu", type=float, default=0.1, help="half-width of the ν range (default 0.1)")
    p.add_argument("--nx", type=int, default=801, help="sampling points in x (default 801)")
    p.add_argument("--nnu", type=int, default=201, help="sampling points in ν (default 201)")
    p.add_argument("--boxes", type=int, default=None,
                   help="with a range: cut it into N equal boxes, each enclosed on its own (per-box bounds and "
                        "their max; tighter for the enclosed route, no gain for the shift route; each box also samples "
                        "its centre and ends, ~0.3 s a plant; default 1)")
    p.add_argument("--route", choices=("shift", "enclosed"), default=None,
                   help="with a range: shift — each box is its centre plant on the widened ν range B_nu + h, exact "
                        "(chebyshev --gamma only; the default there); enclosed — the parameter as an Arb interval "
                        "(the default for every other parameter; looser)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def range_options(args) -> tuple[int, str | None]:
    """(boxes, route) of a range run, checked; InputError naming the flag."""
    boxes = 1 if args.boxes is None else args.boxes
    if not (isinstance(boxes, int) and 1 <= boxes <= MAX_BOXES):
        raise InputError(f"--boxes must be an integer in [1, {MAX_BOXES}], got {boxes!r}")
    return boxes, args.route


def check_route(route: str | None, family) -> None:
    """``--route shift`` on a parameter that is not its family's shift parameter is an error."""
    if route == "shift" and not family.is_shift:
        raise InputError(f"--route shift: the exact shift reduction (one plant on a widened ν range) holds for a "
                         f"family whose β depends on parameter + ν only (chebyshev --gamma); {family.flag} of the "
                         f"{family.plant} family takes --route enclosed (the default for it)")


def refuse_range_options(args) -> None:
    """--boxes and --route without a range are errors (they would be ignored)."""
    for flag, value in (("--boxes", args.boxes), ("--route", args.route)):
        if value is not None:
            raise InputError(f"{flag} needs a parameter range (a plant family), e.g. --plant chebyshev --gamma 3:4")


def run(args) -> int:
    family = family_from_args(args)
    if family is not None:
        return _run_range(args, family)
    refuse_range_options(args)
    plant = plant_from_args(args)
    B_nu = positive_float("--B-nu", args.B_nu)
    require_smooth(plant, B_nu)
    _check_grid(args)
    b = estimate_bounds(plant, B_nu, nx=args.nx, nnu=args.nnu)
    if args.json:
        print_json({"plant": plant.describe(), **b.to_json()})
        return 0
    print(f"plant {plant.describe()}  on [0,1] x [-{b.B_nu:g}, {b.B_nu:g}]", file=sys.stderr)
    # one value per bound: the upper bound every consumer uses (sampled sup + its error estimate),
    # with the sampled sup beside it (issue 43: the line and the vector printed two different B_β)
    upper = dict(zip(NAMES, b.upper))
    for name in (*NAMES, "K"):
        value = upper.get(name, getattr(b, name) + b.errors[name])
        print(f"  {name:11s} = {value:.10g}   (sampled sup {getattr(b, name):.10g} + error estimate "
              f"{b.errors[name]:.2g})", file=sys.stderr)
    print(f"  bounds vector (for `workbench constants --bounds`): {','.join(f'{v:.10g}' for v in b.upper)}", file=sys.stderr)
    return 0


def _check_grid(args) -> None:
    for name, v in (("--nx", args.nx), ("--nnu", args.nnu)):
        if v < 3:
            raise InputError(f"{name} must be an integer >= 3, got {v}")
    require_memory(f"--nx {args.nx} x --nnu {args.nnu}", 8.0 * args.nx * args.nnu * _ARRAYS)


def _run_range(args, family) -> int:
    """``bounds --gamma LO:HI`` (or any one parameter range): the enclosure over every plant."""
    B_nu = positive_float("--B-nu", args.B_nu)
    boxes, route = range_options(args)
    check_route(route, family)
    _check_grid(args)
    from ..certify.range_bounds import range_bounds

    r = range_bounds(family, B_nu, boxes=boxes, route=route, nx=args.nx, nnu=args.nnu)
    if args.json:
        print_json({"plant": family_description(family), **r.to_json()})
        return 0
    _print_range(r)
    return 0


def family_description(family) -> dict:
    """The range's plants in the form of :meth:`workbench.plants.Plant.describe`: ``{name, params}``,
    the range's parameter as the string ``"LO:HI"`` (an expression's formula under ``beta``)."""
    params = ({"beta": family.beta} if family.beta is not None else {}) | dict(family.fixed)
    return {"name": family.plant, "params": params | {family.parameter: f"{family.lo:.17g}:{family.hi:.17g}"}}


def range_text(family) -> str:
    """``chebyshev, gamma ∈ [3, 4] (amplitude = 5)``."""
    fixed = ", ".join(f"{k} = {v:.12g}" for k, v in family.fixed)
    what = f"beta = {family.beta}" if family.beta is not None else family.plant
    return f"{what}, {family.parameter} ∈ [{family.lo:.12g}, {family.hi:.12g}]" + (f" ({fixed})" if fixed else "")


def route_text(r) -> str:
    """The route in words (:data:`workbench.certify.range_bounds.ROUTE_TEXT`)."""
    from ..certify.range_bounds import ROUTE_TEXT

    return "route " + ROUTE_TEXT[r.route]


def _print_range(r) -> None:
    out = sys.stderr
    fam = r.family
    print(f"every plant of {range_text(fam)}, on [0,1] x [-{r.B_nu:g}, {r.B_nu:g}]", file=out)
    print(f"  {route_text(r)}", file=out)
    many = len(r.boxes) > 1
    for i, b in enumerate(r.boxes):
        where = f"centre {fam.parameter} = {dict(b.box.centre.params)[fam.parameter]:.12g}"
        if b.box.route == "shift":
            where += f", h = {b.box.half_width:.6g}, enclosure on |ν'| <= {b.W:.6g}"
        print(f"  box {i + 1}/{len(r.boxes)}: {fam.parameter} ∈ [{b.lo:.12g}, {b.hi:.12g}] ({where})"
              + ("" if b.rigorous.converged else "  [enclosure not converged: its uppers are valid, loose]"), file=out)
        if many:
            cells = "  ".join(f"{n} <= {v:.8g}" for n, v in zip(NAMES, b.upper))
            print(f"      {cells}  K <= {b.rigorous.K_upper:.8g}", file=out)
    samples = sorted({v for b in r.boxes for v in b.sampled})
    shown = ", ".join(f"{v:.6g}" for v in samples[:8]) + (", ..." if len(samples) > 8 else "")
    label = "max over boxes" if many else "enclosed"
    print(f"  {'':11s}   {label + ' (upper bound)':>24s}   sampled sup, max over {fam.parameter} = {shown}", file=out)
    sampled = r.sampled_max
    for name, value in (*zip(NAMES, r.upper), ("K", r.K_upper)):
        print(f"  {name:11s} <= {value:24.10g}   {sampled[name]:.10g}", file=out)
    print(f"  bounds vector (for `workbench constants --bounds`, valid for every plant of the range): "
          f"{','.join(r.upper_strings)}", file=out)
    print(f"  ({r.elapsed_s:.2f} s; `workbench constants` with the same plant flags evaluates ε*(c) with them)", file=out)
