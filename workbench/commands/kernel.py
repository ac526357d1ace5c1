"""``workbench kernel``: solve eq. `kernel` (and k_ν, k_x, k_xν, l, l_ν) at one ν; save npz / plot."""

from __future__ import annotations

import sys
import warnings

import numpy as np

from ..errors import InputError
from ..kernels import QUANTITIES, solve_kernel
from .common import (PLOT_SUFFIXES, add_plant_arguments, output_file, parse_range, plant_from_args, print_json,
                     require_memory, require_smooth)

# Peak memory of one kernel solve, in float64 arrays of n + 1 entries (measured: ~48).
_ARRAYS_PER_SOLVE = 64


def register(sub) -> None:
    p = sub.add_parser("kernel", help="gain kernel k(x, ν) and its derivatives (Lemma 1)")
    add_plant_arguments(p)
    p.add_argument("--nu", type=float, default=0.0, help="scheduling value ν (default 0)")
    p.add_argument("--n", type=int, default=1000, help="grid x_i = i/n (default 1000)")
    p.add_argument("--method", choices=["fft", "reference"], default="fft",
                   help="fft: 2nd-order trapezoid; reference: Romberg to --tol")
    p.add_argument("--tol", type=float, default=None, help="reference-mode tolerance (default 1e-12; only with --method reference)")
    p.add_argument("--out", default=None, metavar="FILE.npz", help="save x, k, k_nu, k_x, k_xnu, l, l_nu")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="draw k(x, ν) over a ν-range")
    p.add_argument("--nu-range", default=None, metavar="LO:HI",
                   help="ν-range for --plot (default: ν-0.5:ν+0.5)")
    p.add_argument("--json", action="store_true", help="print one JSON object with sup norms")
    p.set_defaults(func=run)


def run(args) -> int:
    plant = plant_from_args(args)
    if not np.isfinite(args.nu):
        raise InputError(f"--nu must be finite, got {args.nu}")
    if args.n < 2:
        raise InputError(f"--n must be an integer >= 2 (grid x_i = i/n), got {args.n}")
    require_memory(f"--n {args.n}", 8.0 * (args.n + 1) * _ARRAYS_PER_SOLVE * (2 if args.method == "reference" else 1))
    out = output_file("--out", args.out)
    if out is not None and out.suffix != ".npz":
        out = out.with_name(out.name + ".npz")  # what np.savez writes
    output_file("--plot", args.plot, PLOT_SUFFIXES)
    nu_range = parse_range(args.nu_range, "--nu-range") if args.nu_range else None
    if nu_range is not None and not args.plot:
        raise InputError("--nu-range is used only with --plot")
    if args.tol is not None and args.method != "reference":
        raise InputError("--tol is used only with --method reference")
    tol = 1e-12 if args.tol is None else args.tol
    if not (np.isfinite(tol) and tol > 0):
        raise InputError(f"--tol must be a positive number, got {tol}")
    from ..kernels import _ROUNDING_FLOOR

    if tol < _ROUNDING_FLOOR:
        raise InputError(f"--tol {tol:g} is below the reference mode's rounding floor {_ROUNDING_FLOOR:.3g} "
                         "(relative): no refinement can reach it")
    require_smooth(plant, max([abs(args.nu)] + [abs(v) for v in (nu_range or ())]))
    sol = solve_kernel(plant, [args.nu], args.n, method=args.method, tol=tol,
                       error_estimate=(args.method == "fft" and args.n % 2 == 0))
    one = sol.at(0)
    err = sol.error_estimate or {}
    loose = [q for q in QUANTITIES if q in err and err[q] is not None and np.isfinite(err[q])
             and err[q] > 0.01 * max(float(np.max(np.abs(one[q]))), 1e-300)]
    if loose:
        warnings.warn(f"the solver's error estimate exceeds 1% of sup|q| for {', '.join(loose)} "
                      f"(e.g. {loose[0]}: error {err[loose[0]]:.3g} vs sup {float(np.max(np.abs(one[loose[0]]))):.3g}); "
                      "raise --n or use --method reference", stacklevel=1)
    if out is not None:
        from ..atomic_write import write_with

        write_with(out, lambda fh: np.savez(fh, **one, nu=np.array(args.nu)), "--out")
        print(f"wrote {out}", file=sys.stderr)
    if args.plot:
        from ..report.figures import plot_kernel_family

        lo, hi = nu_range or (args.nu - 0.5, args.nu + 0.5)
        fam = solve_kernel(plant, np.linspace(lo, hi, 41), min(args.n, 1000), quantities=("k",))
        plot_kernel_family(fam, args.plot, title=f"k(x, ν) for {plant.name} {dict(plant.params)}")
        print(f"wrote {args.plot}", file=sys.stderr)
    summary = {
        "plant": plant.describe(),
        "nu": args.nu,
        "n": args.n,
        "method": sol.method,
        "sup": {q: float(np.max(np.abs(one[q]))) for q in QUANTITIES},
        "k_at_1": float(one["k"][-1]),
        "error_estimate": sol.error_estimate,
        "warnings": [f"error estimate > 1% of sup for {q}" for q in loose],
    }
    if args.json:
        print_json(summary)
    else:
        for q in QUANTITIES:
            print(f"  sup|{q}| = {summary['sup'][q]:.10g}", file=sys.stderr)
    return 0
