"""``workbench roa``: empirical region-of-attraction boundaries, side by side with Theorems 3 and 5.

Exit code 0 when every point finished, 1 when some point failed (its error is in the
output and in the results file; a rerun retries it), >= 3 on bad arguments.
"""

from __future__ import annotations

import math
import pathlib
import sys

from ..errors import InputError
from .. import plants, roa
from ..simulate import controllers as ctl
from ..simulate import schemes
from ..simulate.run import DEFAULT_MAX_STEPS
from .common import (add_plant_arguments, deprecated, parse_range, plants_from_args, positive_float, print_json,
                     require_memory,
                     require_smooth)
from .simulate import _TABLE_ARRAYS


def _floats(text: str, name: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"{name} must be a comma-separated list of numbers, got {text!r}") from None
    if not vals:
        raise InputError(f"{name} must list at least one number")
    return vals


def _names(text: str, name: str) -> list[str]:
    vals = [v.strip() for v in text.split(",") if v.strip()]
    if not vals:
        raise InputError(f"{name} must list at least one entry")
    return vals


def register(sub) -> None:
    p = sub.add_parser("roa", help="stability-boundary amplitudes by bisection, vs the theorems' Ω₀")
    add_plant_arguments(p)
    p.add_argument("--gammas", default=None, metavar="G1,G2,...",
                   help="deprecated (removed in the next release): use --gamma G1,G2,... (any parameter flag, or "
                        "--beta-param NAME=V1,V2,..., takes a comma list: one plant per value)")
    p.add_argument("--shapes", default="const", help="comma list of shapes: const, sin:M, random:SEED, file:PATH.npy")
    p.add_argument("--controllers", default="linear,gs-exact",
                   help="comma list from open, linear, gs-exact, gs-table, gs-operator (default linear,gs-exact)")
    p.add_argument("--model", default=None, metavar="PATH",
                   help="gs-operator: checkpoint (workbench.operator.io.load_model), loaded once per worker")
    p.add_argument("--strict-range", dest="strict_range", nargs="?", const="certified", default=None, metavar="B_NU",
                   help="gs-operator: a run that schedules the network beyond |ν| ≤ B_NU counts as not stable, so the "
                        "boundary is where the certified loop holds (default B_NU: the B_ν a PASS certificate next to "
                        "--model certifies for the plants)")
    p.add_argument("--scheme", choices=list(schemes.SCHEMES), default="accurate", help="default accurate")
    p.add_argument("--n", type=int, default=None, help="accurate scheme grid (default 100)")
    p.add_argument("--dt", type=float, default=None, help="paper scheme time step (default 1e-4)")
    p.add_argument("--kernel", choices=list(ctl.KERNELS), default=None, help="kernel on the grid (scheme default)")
    p.add_argument("--table-range", default="-1:1", metavar="LO:HI", help="gs-table ν-range (default -1:1)")
    p.add_argument("--table-points", type=int, default=201, help="gs-table ν-points (default 201)")
    p.add_argument("--horizon", type=float, default=10.0, help="stability horizon T (default 10)")
    p.add_argument("--fraction", type=float, default=1e-2, help="stable if Ω(u(T)) <= fraction·Ω(u0) (default 1e-2)")
    p.add_argument("--blowup-l2", type=float, default=100.0,
                   help="blow-up when ‖u‖_L2 exceeds this (default 100; grid-independent)")
    p.add_argument("--blowup-omega", type=float, default=None,
                   help="also a blow-up threshold on Ω (default: off; Ω sees jumps and depends on the grid)")
    p.add_argument("--amp-min", type=float, default=1e-3, help="bracket low end (default 1e-3)")
    p.add_argument("--amp-max", type=float, default=2.0, help="bracket high end (default 2)")
    p.add_argument("--rtol", type=float, default=1e-2, help="bisect until hi/lo <= 1 + rtol (default 1e-2)")
    p.add_argument("--scan", type=int, default=0, metavar="K",
                   help="after bisecting, run K amplitudes evenly spaced around the result and report the boundary "
                        "as a band [first failure, last success] where stable and unstable amplitudes interleave "
                        "(default 0: no scan)")
    p.add_argument("--scan-width", type=float, default=0.01, metavar="W",
                   help="the scan covers [lo(1-W), hi(1+W)] (default 0.01)")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: all cores; 1 = serial)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="run on this Dask scheduler instead")
    p.add_argument("--results", default="runs/roa.jsonl", metavar="PATH",
                   help="JSONL results file, appended as points finish and reused on rerun (default runs/roa.jsonl)")
    p.add_argument("--no-theory", action="store_true", help="skip the theoretical Ω₀ (constants engine)")
    p.add_argument("--B-nu-list", default="0.01,0.05,0.1,0.2,0.5,1", metavar="LIST",
                   help="B_ν values over which the theory's Ω₀ is maximised (default 0.01,...,1)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _strict_range(args, plant_list) -> float | None:
    """``--strict-range``: a number, or ``certified`` — the one B_ν that PASS certificates next to
    ``--model`` certify for every plant of the sweep."""
    if args.strict_range is None:
        return None
    if args.model is None:
        raise InputError("--strict-range applies to the gs-operator controller (--model PATH)")
    if args.strict_range != "certified":
        return positive_float("--strict-range", args.strict_range)
    from ..operator.coverage import certified_B_nu

    found = {certified_B_nu(pathlib.Path(args.model), p) for p in plant_list}
    found = {None if f is None else f[0] for f in found}
    if None in found or len(found) != 1:
        raise InputError("--strict-range: no single certified B_ν for the sweep's plants (a PASS certificate next to "
                         f"--model for each, with one B_ν; found {sorted(found, key=str)}); give it, --strict-range B_NU")
    return found.pop()


def run(args) -> int:
    if args.gammas is not None and (args.beta is not None or args.plant not in (None, "chebyshev")):
        given = "--beta" if args.beta is not None else f"--plant {args.plant}"
        raise InputError(f"--gammas sweeps the chebyshev family's γ and cannot be combined with {given}: "
                         "drop --gammas to sweep the plant given")
    if args.gammas is not None:
        deprecated("roa --gammas G1,G2,...", "--gamma G1,G2,... (one plant per value)")
        if args.gamma is not None:
            raise InputError("give either --gammas (deprecated) or --gamma, not both")
        plant_list = [plants.family("chebyshev").build(gamma=g, amplitude=args.amplitude)
                      for g in _floats(args.gammas, "--gammas")]
    else:
        plant_list = plants_from_args(args)
    specs = [plants.to_spec(p) for p in plant_list]
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be a positive integer, got {args.workers}")
    # Every setting is checked here, before any run and before the results file is touched:
    # a bad one is an error (exit 3), never a FAILED row.
    if args.scheme == "accurate" and args.n is not None and not 4 <= args.n <= roa.points.MAX_N:
        raise InputError(f"--n must be an integer in [4, {roa.points.MAX_N}] (the accurate scheme's grid), got {args.n}")
    if args.dt is not None and not (math.isfinite(args.dt) and args.dt > 0):
        raise InputError(f"--dt must be a positive finite time step, got {args.dt}")
    if args.table_points < 2:
        raise InputError(f"--table-points must be an integer >= 2, got {args.table_points}")
    if not (isinstance(args.fraction, float) and 0.0 < args.fraction < 1.0):
        raise InputError(f"--fraction must lie in (0, 1) (stable if Ω(u(T)) <= fraction·Ω(u0)), got {args.fraction}")
    if not (args.horizon > 0 and args.horizon < float("inf")):
        raise InputError(f"--horizon must be positive and finite, got {args.horizon}")
    for name, v in (("--amp-min", args.amp_min), ("--amp-max", args.amp_max)):
        if not roa.points.MIN_AMPLITUDE <= v <= roa.points.MAX_AMPLITUDE:
            raise InputError(f"{name} must lie in [{roa.points.MIN_AMPLITUDE:g}, {roa.points.MAX_AMPLITUDE:g}] "
                             f"(Ω(u0) ∝ A² must stay a normal double), got {v}")
    if not roa.points.MIN_RTOL <= args.rtol < 1:
        raise InputError(f"--rtol must lie in [{roa.points.MIN_RTOL:g}, 1), got {args.rtol}")
    if not 0 <= args.scan <= roa.points.MAX_SCAN:
        raise InputError(f"--scan must be an integer in [0, {roa.points.MAX_SCAN}], got {args.scan}")
    B_list = None if args.no_theory else _floats(args.B_nu_list, "--B-nu-list")
    if B_list is not None and not all(math.isfinite(b) and b > 0 for b in B_list):
        raise InputError(f"--B-nu-list must list positive finite numbers, got {args.B_nu_list!r}")
    for p in plant_list:  # β must be C² where the theory columns read its bounds (and at ν = 0)
        require_smooth(p, max(B_list or [0.0]))
    controllers = _names(args.controllers, "--controllers")
    if ("gs-operator" in controllers) != (args.model is not None):
        raise InputError("--model PATH is required with (and only with) the gs-operator controller")
    if args.model is not None:
        from ..operator.io import load_model

        load_model(args.model)  # fail here, with the loader's message, not inside every worker
    strict = _strict_range(args, plant_list)
    settings = roa.SimSettings(scheme=args.scheme, n=(100 if args.n is None else args.n) if args.scheme == "accurate" else args.n,
                               dt=args.dt, kernel=args.kernel,
                               table_range=parse_range(args.table_range, "--table-range"),
                               table_points=args.table_points,
                               model=str(pathlib.Path(args.model).resolve()) if args.model else None,
                               strict_range=strict)
    crit = roa.Criterion(args.horizon, args.fraction, args.blowup_omega, args.blowup_l2)
    steps = crit.horizon / settings.dt_effective()
    if steps > DEFAULT_MAX_STEPS + 1:
        raise InputError(f"--horizon {crit.horizon:g} at dt = {settings.dt_effective():g} needs "
                         f"{f'{steps:.4g}' if math.isfinite(steps) else 'more than 1e308'} steps per "
                         f"run, above the simulator's cap of {DEFAULT_MAX_STEPS}: shorten --horizon")
    if args.scheduler is not None:
        from ..scheduler import check_address

        check_address(args.scheduler)
    shapes = _names(args.shapes, "--shapes")
    from ..simulate import initial

    x = schemes.grid(settings.scheme, settings.n if settings.scheme == "accurate" else None)
    if "gs-table" in controllers:
        require_memory(f"--table-points {args.table_points} on {len(x)} grid points",
                       8.0 * args.table_points * len(x) * _TABLE_ARRAYS)
    for sh in shapes:  # refuse a bad shape before any run
        try:
            initial.shape_values(sh, x)
        except InputError as exc:
            raise InputError(f"--shapes: {exc}") from None
    points = roa.sweep_points(specs, shapes, controllers, settings=settings,
                              criterion=crit, amp_min=args.amp_min, amp_max=args.amp_max, rtol=args.rtol,
                              scan=args.scan, scan_width=args.scan_width)
    res = roa.roa_sweep(points, results_path=args.results, workers=args.workers, scheduler=args.scheduler)
    theory = {}
    if B_list is not None:
        for spec, plant in zip(specs, plant_list):
            theory[spec] = roa.theory_omega0(plant, B_list)
    rows = roa.summary_rows(res, theory)
    print(f"criterion: stable = no blow-up (‖u‖_L2 <= {crit.blowup_l2:g}"
          + (f", Ω <= {crit.blowup_omega:g}" if crit.blowup_omega else "") + f") and Ω(u(T)) <= {crit.fraction:g}·Ω(u0) "
          f"at T = {crit.horizon:g}; scheme {settings.scheme}"
          + (f", n = {settings.n}" if settings.scheme == "accurate" else f", dt = {settings.dt or 1e-4:g}")
          + f"; bisection to hi/lo <= 1 + {args.rtol:g}; {res.reused} points reused, {res.computed} computed "
          f"(results: {args.results})", file=sys.stderr)
    print(roa.format_table(rows), file=sys.stderr)
    columns = roa.omega0_columns(theory)
    for spec in specs:
        print(roa.omega0_columns_text(spec, columns.get(spec), B_list), file=sys.stderr)
    if args.json:
        print_json({"criterion": {"horizon": crit.horizon, "fraction": crit.fraction, "blowup_omega": crit.blowup_omega,
                                  "blowup_l2": crit.blowup_l2},
                    "settings": {"scheme": settings.scheme, "n": settings.n, "dt": settings.dt,
                                 "kernel": settings.kernel or ctl.default_kernel(settings.scheme),
                                 "model_sha256": settings.model_sha256},
                    "scan": args.scan, "scan_width": args.scan_width,
                    "rtol": args.rtol, "results_path": args.results, "reused": res.reused, "computed": res.computed,
                    "plants": specs, "omega0_columns": columns, "B_nu_list": B_list,
                    "points": rows, "theory": theory})
    return 1 if res.failed else 0

