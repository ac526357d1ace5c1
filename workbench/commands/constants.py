"""``workbench constants``: every constant of Theorem 3 / Theorem 5, exact, as JSON or a table.

    workbench constants --approach full-kernel --c 1 --bounds 5,7.85398,48.0155,30.9529 \\
        --B-nu 0.1 --variant printed --json
    workbench constants --plant chebyshev --gamma 3 --variant tightened --c 0.5:10:96 --json
    workbench constants --approach gain-only --bounds ... --optimize [--epsilon 1e-4] --json
    workbench constants --plant chebyshev --gamma 3:4 --c 1 --json

``--bounds`` takes the four numbers as decimals (each enclosed exactly); without it the
bounds (and, for ``tightened``, the measured kernel sups) come from the plant.  With one plant
parameter given as a range LO:HI, B̆ is the rigorous enclosure over every plant of the range
(:func:`workbench.certify.range_bounds.range_bounds`, the one ``certify`` takes for a box, box
by box with ``--boxes``, the max over the boxes): its upper ends are valid hypotheses of
Theorems 3 and 5 for each plant of the range, so ε*(c) is a valid threshold for every one of
them.  As ``certify`` does for a box, the constants' own B_ν stays the user's ``--B-nu`` (the
shift route's widened range B_ν + h is only where β is enclosed).  Exit
code 0 if every constant could be evaluated, 1 if a precondition fails (which step and
which inequality is printed), 2 if one cannot be decided, 3 on bad input.
"""

from __future__ import annotations

import math
import sys
import warnings

import numpy as np

from ..errors import InputError
from ..constants import constants, optimal_c
from ..constants.chain import APPROACHES, BOUND_NAMES, VARIANTS
from ..verdict import Verdict, combine
from .bounds import check_route, family_description, range_options, range_text, refuse_range_options, route_text
from .common import add_plant_arguments, family_from_args, plant_from_args, positive_float, print_json, require_smooth
from ..report.markdown import constant_text

MAIN = ("eps_star", "R0", "Psi0", "Omega0", "M", "delta", "rho")


def register(sub) -> None:
    p = sub.add_parser("constants", help="exact constants of Theorems 3 and 5 (ε*, R₀, Ω₀, M, ...)")
    p.add_argument("--approach", choices=APPROACHES, default="full-kernel", help="theorem (default full-kernel)")
    p.add_argument("--variant", choices=VARIANTS + ("sharp",), default="printed",
                   help="formulas as printed, corrected or tightened; sharp: the certified region of Lemma S "
                        "(docs/sharp_roa.md), with its own (b, c) search")
    p.add_argument("--eps", default=None,
                   help="with --variant sharp: the network accuracy ε (each of |k̃|, |k̃_ν|, and for full-kernel "
                        "|k̃_x|, |k̃_xν| ≤ ε on the scheduling range); default 0, the exact-kernel (gs-exact) loop")
    p.add_argument("--certificate", default=None, metavar="FILE",
                   help="with --variant sharp: take ε from this certificate's certified sum for --approach "
                        "(read and validated as --check reads it: schema, version, plant; its numbers are not "
                        "re-derived here, run `workbench certify --check FILE` for that)")
    p.add_argument("--c", default=None,
                   help="decay-rate parameter c, or a sweep LO:HI:N (default 1); with --optimize the search "
                        "range LO:HI[:N] (N grid points, default 200)")
    p.add_argument("--bounds", default=None, metavar="B,B_NU,B_X,B_XNU",
                   help="(B_β, B_βν, B_βx, B_βxν) as 4 comma-separated decimals (default: from the plant)")
    p.add_argument("--B-nu", dest="B_nu", default="0.1", help="scheduling range B_ν (default 0.1)")
    p.add_argument("--optimize", action="store_true", help="report the c maximising Ω₀ (IPOPT)")
    p.add_argument("--epsilon", default=None, help="with --optimize: network accuracy ε, constraint ε < ε*(c)")
    p.add_argument("--c-range", default=None, metavar="LO:HI", help="with --optimize: search range for c (same as --c LO:HI)")
    p.add_argument("--elasticities", action="store_true", help="add ∂ln X/∂ln B_i for ε*, R₀, Ω₀, M (CasADi)")
    p.add_argument("--json", action="store_true", help="print one JSON object (a list for a sweep)")
    p.add_argument("--steps", action="store_true",
                   help="a sweep --c LO:HI:N prints every step of the chain per c (default: one summary row per c)")
    add_plant_arguments(p)
    p.add_argument("--boxes", type=int, default=None,
                   help="with a plant parameter range LO:HI: enclose B̆ on N equal boxes and use the max (tighter "
                        "for the enclosed route; default 1)")
    p.add_argument("--route", choices=("shift", "enclosed"), default=None,
                   help="with a range: how B̆ is enclosed over it, as in `workbench bounds` (default shift for "
                        "chebyshev --gamma, else enclosed)")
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
        f = float(t)
    except ValueError:
        raise InputError(f"{name} must be a number, got {t!r}") from None
    if math.isfinite(f) and f == 0.0 and any(ch in "123456789" for ch in str(t).lower().split("e")[0]):
        raise InputError(f"{name} = {str(t).strip()!r} is below the double range (it would read as 0); "
                         "give a number >= 2.3e-308")
    if math.isinf(f) and str(t).strip().lower().lstrip("+-") not in ("inf", "infinity"):
        raise InputError(f"{name} = {str(t).strip()!r} is beyond the double range (it would read as inf)")
    return f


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
    if n > 100_000:
        raise InputError(f"--c LO:HI:N: N = {n} points is more than 100000")
    return [float(v) for v in np.linspace(lo, hi, n)], True


def _search_range(args) -> tuple[tuple[float, float] | None, int]:
    """--optimize: the search range from --c LO:HI[:N] or --c-range LO:HI, and the grid size."""
    if args.c is not None and args.c_range is not None:
        raise InputError("give the search range once: --c LO:HI[:N] or --c-range LO:HI")
    text, name = (args.c, "--c") if args.c is not None else (args.c_range, "--c-range")
    if text is None:
        return None, 200
    parts = text.split(":")
    if len(parts) not in (2, 3) if name == "--c" else len(parts) != 2:
        form = "LO:HI[:N]" if name == "--c" else "LO:HI"
        raise InputError(f"{name} with --optimize is the search range {form}, got {text!r}")
    lo = positive_float(f"{name} LO", _float(name, parts[0]))
    hi = positive_float(f"{name} HI", _float(name, parts[1]))
    if not hi > lo:
        raise InputError(f"{name} search range needs LO < HI, got {text!r}")
    n = 200
    if len(parts) == 3:
        try:
            n = int(parts[2])
        except ValueError:
            raise InputError(f"{name} LO:HI:N needs an integer N ≥ 2, got {parts[2]!r}") from None
        if not 2 <= n <= 100_000:
            raise InputError(f"{name} LO:HI:N needs 2 ≤ N ≤ 100000 grid points, got {n}")
    return (lo, hi), n


def _plant_options_given(args) -> list[str]:
    from .. import plants

    given = []
    for fam in plants.FAMILIES.values():
        for prm in fam.parameters:
            if fam.name != "expression" and getattr(args, prm.name, None) is not None:
                given.append(f"--{prm.name.replace('_', '-')}")
    return given


def _inputs(args):
    """(bounds, sups, plant description, extra JSON fields) from --bounds, from the plant or from a
    plant family range (extra: ``family_range``)."""
    plant_given = args.plant is not None or args.beta is not None
    if args.bounds is not None:
        if plant_given:
            raise InputError("give either --bounds or a plant (--plant/--beta), not both")
        stray = _plant_options_given(args)
        if stray:
            raise InputError(f"{stray[0]} is a plant parameter; with --bounds no plant is used (drop it or --bounds)")
        refuse_range_options(args)
        return _parse_bounds(args.bounds), None, None, {}  # decimal strings: each enclosed exactly
    family = family_from_args(args)
    if family is not None:
        return _range_inputs(args, family)
    refuse_range_options(args)
    from ..bounds import estimate_bounds
    from ..constants import measured_sups

    plant = plant_from_args(args)
    B_nu = positive_float("--B-nu", _float("--B-nu", args.B_nu))
    require_smooth(plant, B_nu)
    b = estimate_bounds(plant, B_nu)
    vec = b.upper
    _refuse_vanishing_bounds(plant, B_nu, vec)
    sups = measured_sups(plant, B_nu) if args.variant == "tightened" else None
    return vec, sups, plant.describe(), {}


TIGHTENED_RANGE_NOTE = ("tightened over a shift range: sup|k|, |k_ν|, |k_x|, |k_xν| measured (sampled, as for one "
                        "plant) on each box's widened ν range, which covers every plant of the box; sup|l| = B_β, "
                        "sup|l_ν| = B_βν (l = -β) from the enclosure")


def _range_inputs(args, family):
    """(B̆'s enclosed upper ends over every plant of ``family``, the tightened sups or None, the
    range's description, {"family_range": ...}): as ``certify`` takes ε*(c) of a box."""
    B_nu = positive_float("--B-nu", _float("--B-nu", args.B_nu))
    boxes, route = range_options(args)
    check_route(route, family)
    if args.variant == "tightened" and (route or ("shift" if family.is_shift else "enclosed")) != "shift":
        raise InputError(f"--variant tightened with {family.text} (route enclosed): the chain's kernel sups over "
                         "every plant of an enclosed range are enclosed only by `certify`; use --variant printed or "
                         "corrected here (or the shift route, chebyshev --gamma)")
    from ..certify.range_bounds import range_bounds

    r = range_bounds(family, B_nu, boxes=boxes, route=route, lipschitz=False, sample=False)
    vec = r.upper_strings
    zero = [n for n, v in zip(BOUND_NAMES, r.upper) if not v > 0]
    if zero:
        raise InputError(f"{family.text}: {', '.join(zero)} = 0 over the range; the paper's constants need every "
                         "bound positive: pass the bounds yourself (--bounds) with a small positive value there")
    sups = None
    if args.variant == "tightened":
        sups = _range_sups(r)
    info = {"family": family.to_json(), "route": r.route, "boxes": len(r.boxes),
            "enclosure_B_nu": max(b.W for b in r.boxes),
            "beta_bounds_upper_strings": list(vec),
            "holds_for": f"every plant of {range_text(family)} on |nu| <= {B_nu:g}",
            "note": route_text(r) + (f"; {TIGHTENED_RANGE_NOTE}" if sups is not None else "")}
    return vec, sups, family_description(family), {"family_range": info}


def _range_sups(r) -> dict:
    """Under tightened, a shift range: the measured kernel sups of each box's centre plant on its
    widened ν range (the max over boxes), sup|l| and sup|l_ν| the enclosed B_β and B_βν."""
    from ..constants import measured_sups

    out = {}
    for b in r.boxes:
        m = measured_sups(b.box.centre, b.W)
        out = {k: max(out.get(k, 0.0), v) for k, v in m.items()}
    out["l"], out["l_nu"] = float(r.upper[0]), float(r.upper[1])
    return out


BOUND_FUNCTION = {"B_beta": "β", "B_beta_nu": "β_ν", "B_beta_x": "β_x", "B_beta_xnu": "β_xν"}


def _refuse_vanishing_bounds(plant, B_nu: float, vec) -> None:
    """A plant whose β (or a derivative) vanishes on [0, 1] × [−B_ν, B_ν] has a bound 0, which
    the paper's chains (logarithms, quotients of the bounds) cannot take: refused naming the β
    property that causes it, with the way out (issue 43: the old message named only the bound)."""
    from ..bounds import FUNCTION_BOUNDS
    from ..plants import to_spec

    zero = [n for n, v in zip(FUNCTION_BOUNDS, vec) if not float(v) > 0]
    if zero:
        which = ", ".join(f"{BOUND_FUNCTION[n]} ≡ 0 ({n} = 0)" for n in zero)
        raise InputError(f"the plant {to_spec(plant)}: {which} on [0, 1] × [−{B_nu:g}, {B_nu:g}]; the "
                         "paper's constants need every bound positive (they take logarithms and quotients of them). "
                         "Any positive number bounds a function that is identically 0: pass the bounds yourself, "
                         "e.g. --bounds B_beta,B_beta_nu,B_beta_x,B_beta_xnu with a small positive value there")


def _check_modes(args) -> None:
    """An option the chosen mode would ignore is an error."""
    if not args.optimize:
        for flag, value in (("--epsilon", args.epsilon), ("--c-range", args.c_range)):
            if value is not None:
                raise InputError(f"{flag} is used only with --optimize")
    elif args.elasticities:
        raise InputError("--elasticities is not computed with --optimize (run it at the optimal c without --optimize)")


def _finite_or_none(v):
    return v if not isinstance(v, float) or math.isfinite(v) else None


def _constants_json(r) -> dict:
    """``r.to_json()`` with every log10 a float, or a decimal string where it leaves double range."""
    from ..balls import log10_json

    obj = r.to_json()
    for name in r.order:
        if name in r.values and isinstance(obj.get(name), dict):
            obj[name]["log10"] = log10_json(r.ball(name))
    return obj


def run(args) -> int:
    if args.variant == "sharp":
        return _run_sharp(args)
    if args.eps is not None or args.certificate is not None:
        raise InputError("--eps and --certificate are used only with --variant sharp")
    _check_modes(args)
    bounds, sups, plant, extra = _inputs(args)
    B_nu = args.B_nu
    positive_float("--B-nu", _float("--B-nu", B_nu))
    if extra and not args.json:
        fr = extra["family_range"]
        print(f"holds for {fr['holds_for']}: B̆ enclosed over the range ({fr['note']})", file=sys.stderr)
    if args.optimize:
        return _optimize(args, bounds, sups, plant, extra)
    cs, sweep = _parse_c("1" if args.c is None else args.c)
    results = []
    for c in cs:
        r = constants(args.approach, c, bounds, B_nu, args.variant, sups)
        obj = _constants_json(r)
        if plant is not None:
            obj["plant"] = plant
        obj.update(extra)
        if args.elasticities and r.ok:
            from ..constants.casadi_ import elasticities

            obj["elasticities"] = elasticities(args.approach, c, bounds, B_nu, args.variant, sups)
        results.append((r, obj))
    if args.json:
        print_json(_json_safe([o for _, o in results] if sweep else results[0][1]))
    elif sweep and not args.steps:
        _print_summary([r for r, _ in results], plant)
    else:
        for r, _ in results:
            _print_table(r)
    return _exit_code([r for r, _ in results])


def _sharp_eps(args, plant, B_nu: float) -> tuple[float, str]:
    """(ε, where it came from) for --variant sharp; a certificate must be of the same plant and
    cover the scheduling range."""
    if args.eps is not None and args.certificate is not None:
        raise InputError("give either --eps or --certificate, not both")
    if args.certificate is not None:
        from .. import plants
        from ..certify.check import read_certificate

        cert = read_certificate(args.certificate)
        row = (cert.get("sums") or {}).get(args.approach)
        if not row or not isinstance(row.get("upper"), (int, float)):
            raise InputError(f"--certificate {args.certificate}: no certified sum for approach {args.approach!r}")
        spec = (cert.get("plant") or {}).get("spec")
        if spec != plants.to_spec(plant):
            raise InputError(f"--certificate {args.certificate} is for plant {spec!r}, not {plants.to_spec(plant)!r}")
        if not B_nu <= float(cert["B_nu"]):
            raise InputError(f"--B-nu {B_nu:g} exceeds the certificate's scheduling range B_nu = {cert['B_nu']}")
        return float(row["upper"]), f"certificate {args.certificate} ({args.approach} sum bound)"
    if args.eps is None:
        return 0.0, "exact kernel (gs-exact)"
    eps = _float("--eps", args.eps)
    if not (math.isfinite(eps) and eps >= 0):
        raise InputError(f"--eps must be a number >= 0, got {args.eps!r}")
    return eps, "--eps"


def _run_sharp(args) -> int:
    """``--variant sharp``: Lemma S's certified Ω₀ for the plant (docs/sharp_roa.md)."""
    from ..certify.sharp import sharp_region

    for flag, value in (("--bounds", args.bounds), ("--optimize", args.optimize or None),
                        ("--elasticities", args.elasticities or None), ("--epsilon", args.epsilon),
                        ("--c-range", args.c_range), ("--steps", args.steps or None)):
        if value is not None:
            raise InputError(f"{flag} is not used with --variant sharp (it needs the plant's kernels, and "
                             "searches its own (b, c); --c fixes c)")
    B_nu = positive_float("--B-nu", _float("--B-nu", args.B_nu))
    c = None if args.c is None else positive_float("--c", _float("--c", args.c))
    family = family_from_args(args)
    if family is not None:
        raise InputError(f"--variant sharp with {family.text}: Lemma S's kernel scalars are enclosed for one plant, "
                         "not over a parameter range; give one value (or use --variant printed, corrected or "
                         "tightened for the range)")
    refuse_range_options(args)
    plant = plant_from_args(args)
    require_smooth(plant, B_nu)
    eps, source = _sharp_eps(args, plant, B_nu)
    r = sharp_region(plant, B_nu, args.approach, eps, c=c)
    obj = r.to_json() | {"plant": plant.describe(), "eps_source": source}
    if args.json:
        print_json(obj)
    else:
        om = r.Omega0
        print(f"{r.approach} (sharp, Lemma S) {_plant_text(plant.describe())}, B_nu = {r.B_nu:g}, eps = {r.eps:g} ({source})")
        print(f"  b = {r.b:.6g}, c = {r.c:.6g}, decay rate of V >= {r.eta * r.c:.3g}")
        print(f"  level r = {r.level.value} (cap |u(0)| <= B_nu: {r.level_cap.value}; binding: {r.binding})")
        print(f"  kappa = sup V/Omega(u) <= {r.kappa:.6g}")
        print(f"  certified Omega0 = {om.value if r.certified else 'none'}"
              + (f"  (log10 {om.log10:.3f})" if r.certified else ""))
    return 0 if r.certified else 1


def _json_safe(obj, path="result"):
    """Refuse (as an internal error naming the field) any non-finite float left in ``obj``."""
    if isinstance(obj, dict):
        return {k: _json_safe(v, f"{path}.{k}") for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v, f"{path}[{i}]") for i, v in enumerate(obj)]
    if isinstance(obj, float) and not math.isfinite(obj):
        raise RuntimeError(f"non-finite float {obj} at {path} would reach the JSON output")
    return obj


def _exit_code(results) -> int:
    """FAIL (1) if a chain's precondition fails, UNDECIDED (2) if one cannot be decided, else 0."""
    return combine(Verdict.PASS if r.failure is None else r.failure.status for r in results).exit_code


def _print_table(r) -> None:
    out = sys.stderr
    print(f"{r.approach} ({r.variant}) c = {r.c:g}, B_nu = {r.B_nu:g}, beta_bounds = {_bounds_text(r.beta_bounds)}",
          file=out)
    for name in r.order:
        if name in r.values:
            v = r.values[name]
            print(f"  {name:13s} {v.value:>26s}  log10 {v.log10:11.4f}  [{v.eq}]", file=out)
    if r.failure is not None:
        print(f"  FAILED: {r.failure.message()}", file=out)


def _bounds_text(b) -> str:
    """``(B_beta 5, B_beta_nu 7.854, ...)``: B̆ with its names (docs/vocabulary.md)."""
    return "(" + ", ".join(f"{k} {v:.10g}" for k, v in b.to_json().items()) + ")"


SUMMARY_LABELS = {"eps_star": "ε*", "R0": "R₀", "Psi0": "Ψ₀", "Omega0": "Ω₀", "M": "M", "delta": "δ", "rho": "ρ"}


def _plant_text(plant: dict) -> str:
    params = ", ".join(f"{k} = {v}" for k, v in (plant.get("params") or {}).items())
    return f"{plant.get('name')}" + (f" ({params})" if params else "")


def _print_summary(results, plant) -> None:
    """A sweep over c: one row per c (the main constants), the failing step where a chain stops."""
    out = sys.stderr
    r0 = results[0]
    print(f"{r0.approach} ({r0.variant}), B_nu = {r0.B_nu:g}, beta_bounds = {_bounds_text(r0.beta_bounds)}"
          + (f", plant {_plant_text(plant)}" if plant else "") + f": {len(results)} values of c "
          "(--steps for every step of the chain, --json for all of it)", file=out)
    head = f"{'c':>10} " + " ".join(f"{SUMMARY_LABELS[n]:>12}" for n in MAIN) + "  status"
    print(head, file=out)
    print("-" * len(head), file=out)
    for r in results:
        cells = " ".join(f"{constant_text(r.values.get(n)):>12}" for n in MAIN)
        status = "ok" if r.failure is None else f"{r.failure.status}: {r.failure.message()}"
        print(f"{r.c:>10.5g} {cells}  {status}", file=out)


def _quantity_text(q: dict | None) -> str:
    return "—" if q is None else f"{q['value']} (log10 {q['log10']})"


def _optimize(args, bounds, sups, plant, extra=None) -> int:
    c_range, n_grid = _search_range(args)
    eps = args.epsilon
    if eps is not None:
        from ..constants.casadi_ import log_positive

        try:
            log_positive("--epsilon", eps)
        except ValueError:
            raise InputError(f"--epsilon must be a positive number (decimal, may be below 1e-308), got {eps!r}") from None
    from ..constants.casadi_ import default_c_range

    c_lo, c_hi = c_range or default_c_range(args.approach)
    o = optimal_c(args.approach, bounds, float(args.B_nu), args.variant, sups, epsilon=eps, c_range=c_range,
                  n_grid=n_grid)
    feasible = o.constants is not None and math.isfinite(o.c)
    optimum = {k: _finite_or_none(v) for k, v in o.to_json().items()}
    optimum["grid_check"] = {k: _finite_or_none(v) for k, v in optimum["grid_check"].items()}
    optimum["feasible"] = feasible
    optimum["search_range"] = [c_lo, c_hi]
    optimum["grid_points"] = n_grid
    edge = None
    if feasible:
        tol = 1e-6 * (c_hi - c_lo)
        edge = "lower" if o.c - c_lo <= tol else ("upper" if c_hi - o.c <= tol else None)
        if o.constants.ok:  # the exact values, log10 a decimal string where it leaves double range
            exact = _constants_json(o.constants)
            for name in ("Omega0", "eps_star"):
                optimum[name] = {"value": exact[name]["value"], "log10": exact[name]["log10"]}
    optimum["at_edge"] = edge
    if edge == "lower" and args.approach == "gain-only" and c_lo == 1.0:
        warnings.warn("the optimum sits at c = 1, the smallest c the gain-only approach allows (Lemma 8 `lemma:lyap_loc_estimate_pbc`)", stacklevel=1)
    elif edge is not None:
        warnings.warn(f"the optimum c = {o.c:.6g} sits on the {edge} edge of the search range [{c_lo:g}, {c_hi:g}]; "
                      "widen --c LO:HI", stacklevel=1)
    if not feasible:
        optimum["infeasible"] = o.solver_status
    from ..bounds import BetaBounds

    obj = {"approach": args.approach, "variant": args.variant, "B_nu": float(args.B_nu),
           "beta_bounds": BetaBounds(*(float(v) for v in bounds)).to_json(), "optimum": optimum}
    if plant is not None:
        obj["plant"] = plant
    obj.update(extra or {})
    if o.constants is not None:
        obj["constants_at_optimum"] = _constants_json(o.constants)
    if args.json:
        print_json(_json_safe(obj))
    elif feasible:
        where = f", at the {edge} end of the search range [{c_lo:g}, {c_hi:g}]" if edge else ""
        print(f"best c = {o.c:.6g}: Ω₀ = {_quantity_text(optimum['Omega0'])}, ε* = {_quantity_text(optimum['eps_star'])} "
              f"[{o.solver_status}{where}; grid best c = {o.grid_c:.4g}]", file=sys.stderr)
    else:
        print(f"no optimum: {o.solver_status} (search range [{c_lo:g}, {c_hi:g}])", file=sys.stderr)
    if not feasible:
        return Verdict.FAIL.exit_code
    return _exit_code([o.constants])
