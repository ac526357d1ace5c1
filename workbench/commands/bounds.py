"""``workbench bounds``: B̆ = (B_β, B_βν, B_βx, B_βxν) and K of a plant over [0,1]×[-B_ν,B_ν]."""

from __future__ import annotations

import sys

from ..bounds import estimate_bounds
from ..errors import InputError
from .common import add_plant_arguments, plant_from_args, positive_float, print_json, require_memory, require_smooth

# Peak memory of estimate_bounds, in float64 arrays of nx × nnu entries (measured: ~7).
_ARRAYS = 10


def register(sub) -> None:
    p = sub.add_parser("bounds", help="bounds B̆ and Lipschitz constant K of β (Theorems 3 and 5)")
    add_plant_arguments(p)
    p.add_argument("--B-nu", dest="B_nu", type=float, default=0.1, help="half-width of the ν range (default 0.1)")
    p.add_argument("--nx", type=int, default=801, help="sampling points in x (default 801)")
    p.add_argument("--nnu", type=int, default=201, help="sampling points in ν (default 201)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    plant = plant_from_args(args)
    B_nu = positive_float("--B-nu", args.B_nu)
    require_smooth(plant, B_nu)
    for name, v in (("--nx", args.nx), ("--nnu", args.nnu)):
        if v < 3:
            raise InputError(f"{name} must be an integer >= 3, got {v}")
    require_memory(f"--nx {args.nx} x --nnu {args.nnu}", 8.0 * args.nx * args.nnu * _ARRAYS)
    b = estimate_bounds(plant, B_nu, nx=args.nx, nnu=args.nnu)
    if args.json:
        print_json({"plant": plant.describe(), **b.to_json()})
        return 0
    print(f"plant {plant.describe()}  on [0,1] x [-{b.B_nu:g}, {b.B_nu:g}]", file=sys.stderr)
    # one value per bound: the upper bound every consumer uses (sampled sup + its error estimate),
    # with the sampled sup beside it (issue 43: the line and the vector printed two different B_β)
    upper = dict(zip(("B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu"), b.upper))
    for name in ("B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu", "K"):
        value = upper.get(name, getattr(b, name) + b.errors[name])
        print(f"  {name:11s} = {value:.10g}   (sampled sup {getattr(b, name):.10g} + error estimate "
              f"{b.errors[name]:.2g})", file=sys.stderr)
    print(f"  bounds vector (for `workbench constants --bounds`): {','.join(f'{v:.10g}' for v in b.upper)}", file=sys.stderr)
    return 0
