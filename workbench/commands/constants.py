"""``workbench constants``: every constant of Theorem 3 / Theorem 5, exact, as JSON or a table.

    workbench constants --approach full-kernel --c 1 --bounds 5,7.85398,48.0155,30.9529 \\
        --B-nu 0.1 --variant printed --json
    workbench constants --plant chebyshev --gamma 3 --variant tightened --c 0.5:10:96 --json
    workbench constants --approach gain-only --bounds ... --optimize [--epsilon 1e-4] --json

``--bounds`` takes the four numbers as decimals (each enclosed exactly); without it the
bounds (and, for ``tightened``, the measured kernel sups) come from the plant.  Exit
code 0 if every constant could be evaluated, 1 if a precondition fails (which step and
which inequality is printed), 2 if one cannot be decided, 3 on bad input.
"""

from __future__ import annotations

import sys

import numpy as np

from ..errors import InputError
from ..constants import constants, optimal_c
from ..constants.chain import APPROACHES, BOUND_NAMES, VARIANTS
from ..verdict import Verdict, combine
from .common import add_plant_arguments, plant_from_args, positive_float, print_json

MAIN = ("eps_star", "R0", "Psi0", "Omega0", "M", "delta", "rho")


def register(sub) -> None:
    p = sub.add_parser("constants", help="exact constants of Theorems 3 and 5 (ε*, R₀, Ω₀, M, ...)")
    p.add_argument("--approach", choices=APPROACHES, default="full-kernel", help="theorem (default full-kernel)")
    p.add_argument("--variant", choices=VARIANTS, default="printed", help="formulas as printed, corrected or tightened")
    p.add_argument("--c", default="1", help="decay-rate parameter c, or a sweep LO:HI:N (default 1)")
    p.add_argument("--bounds", default=None, metavar="B,B_NU,B_X,B_XNU",
                   help="(B_β, B_βν, B_βx, B_βxν) as 4 comma-separated decimals (default: from the plant)")
    p.add_argument("--B-nu", dest="B_nu", default="0.1", help="scheduling range B_ν (default 0.1)")
    p.add_argument("--optimize", action="store_true", help="report the c maximising Ω₀ (IPOPT)")
    p.add_argument("--epsilon", default=None, help="with --optimize: network accuracy ε, constraint ε < ε*(c)")
    p.add_argument("--c-range", default=None, metavar="LO:HI", help="with --optimize: search range for c")
    p.add_argument("--elasticities", action="store_true", help="add ∂ln X/∂ln B_i for ε*, R₀, Ω₀, M (CasADi)")
    p.add_argument("--json", action="store_true", help="print one JSON object (a list for a sweep)")
    add_plant_arguments(p)
    p.set_defaults(func=run)


def _parse_bounds(text: str) -> tuple[str, ...]:
    parts = [t.strip() for t in text.split(",")]
    if len(parts) != 4:
        raise InputError(f"--bounds must be 4 comma-separated numbers B_beta,B_beta_nu,B_beta_x,B_beta_xnu, got {text!r}")
    for name, t in zip(BOUND_NAMES, parts):
        positive_float(f"--bounds ({name})", _float(f"--bounds ({name})", t))
    return tuple(parts)


def _float(name: str, t: str) -> float:
    try:
        return float(t)
    except ValueError:
        raise InputError(f"{name} must be a number, got {t!r}") from None


def _parse_c(text: str):
    """'1.5' -> ['1.5']; 'LO:HI:N' -> N evenly spaced floats (a sweep)."""
    if ":" not in text:
        positive_float("--c", _float("--c", text))
        return [text.strip()], False
    parts = text.split(":")
    if len(parts) != 3:
        raise InputError(f"--c must be a number or LO:HI:N, got {text!r}")
    lo, hi = positive_float("--c (LO)", _float("--c", parts[0])), positive_float("--c (HI)", _float("--c", parts[1]))
    try:
        n = int(parts[2])
    except ValueError:
        raise InputError(f"--c LO:HI:N needs an integer N ≥ 1, got {parts[2]!r}") from None
    if n < 1 or hi < lo:
        raise InputError(f"--c LO:HI:N needs N ≥ 1 and HI ≥ LO, got {text!r}")
    return [float(v) for v in np.linspace(lo, hi, n)], True


def _inputs(args):
    """(bounds, sups, plant description) from --bounds or from the plant."""
    plant_given = args.plant is not None or args.beta is not None
    if args.bounds is not None:
        if plant_given:
            raise InputError("give either --bounds or a plant (--plant/--beta), not both")
        return _parse_bounds(args.bounds), None, None
    from ..bounds import estimate_bounds
    from ..constants import measured_sups

    plant = plant_from_args(args)
    B_nu = positive_float("--B-nu", _float("--B-nu", args.B_nu))
    b = estimate_bounds(plant, B_nu)
    vec = b.upper
    sups = measured_sups(plant, B_nu) if args.variant == "tightened" else None
    return vec, sups, plant.describe()


def run(args) -> int:
    bounds, sups, plant = _inputs(args)
    B_nu = args.B_nu
    positive_float("--B-nu", _float("--B-nu", B_nu))
    if args.optimize:
        return _optimize(args, bounds, sups, plant)
    cs, sweep = _parse_c(args.c)
    results = []
    for c in cs:
        r = constants(args.approach, c, bounds, B_nu, args.variant, sups)
        obj = r.to_json()
        if plant is not None:
            obj["plant"] = plant
        if args.elasticities and r.ok:
            from ..constants.casadi_ import elasticities

            obj["elasticities"] = elasticities(args.approach, c, bounds, B_nu, args.variant, sups)
        results.append((r, obj))
    if args.json:
        print_json([o for _, o in results] if sweep else results[0][1])
    else:
        for r, _ in results:
            _print_table(r)
    return _exit_code([r for r, _ in results])


def _exit_code(results) -> int:
    """FAIL (1) if a chain's precondition fails, UNDECIDED (2) if one cannot be decided, else 0."""
    return combine(Verdict.PASS if r.failure is None else r.failure.status for r in results).exit_code


def _print_table(r) -> None:
    out = sys.stderr
    print(f"{r.approach} ({r.variant}) c = {r.c:g}, B_nu = {r.B_nu:g}, bounds = {r.bounds}", file=out)
    for name in r.order:
        if name in r.values:
            v = r.values[name]
            print(f"  {name:13s} {v.value:>26s}  log10 {v.log10:11.4f}  [{v.eq}]", file=out)
    if r.failure is not None:
        print(f"  FAILED: {r.failure.message()}", file=out)


def _optimize(args, bounds, sups, plant) -> int:
    c_range = None
    if args.c_range is not None:
        parts = args.c_range.split(":")
        if len(parts) != 2:
            raise InputError(f"--c-range must be LO:HI, got {args.c_range!r}")
        c_range = (positive_float("--c-range LO", _float("--c-range", parts[0])),
                   positive_float("--c-range HI", _float("--c-range", parts[1])))
    eps = args.epsilon
    if eps is not None:
        from ..constants.casadi_ import log_positive

        try:
            log_positive("--epsilon", eps)
        except ValueError:
            raise InputError(f"--epsilon must be a positive number (decimal, may be below 1e-308), got {eps!r}") from None
    o = optimal_c(args.approach, bounds, float(args.B_nu), args.variant, sups, epsilon=eps, c_range=c_range)
    obj = {"approach": args.approach, "variant": args.variant, "B_nu": float(args.B_nu), "bounds": list(bounds),
           "optimum": o.to_json()}
    if plant is not None:
        obj["plant"] = plant
    if o.constants is not None:
        obj["constants_at_optimum"] = o.constants.to_json()
    if args.json:
        print_json(obj)
    else:
        print(f"best c = {o.c:.6g}: log10 Ω₀ = {o.log10_Omega0:.6g}, log10 ε* = {o.log10_eps_star:.6g} "
              f"[{o.solver_status}; grid best c = {o.grid_c:.4g}]", file=sys.stderr)
    if o.constants is None:
        return 1
    return _exit_code([o.constants])
