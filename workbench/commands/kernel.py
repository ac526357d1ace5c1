"""``workbench kernel``: solve eq. `kernel` (and k_ν, k_x, k_xν, l, l_ν) at one ν; save npz / plot."""

from __future__ import annotations

import sys

import numpy as np

from ..errors import InputError
from ..kernels import QUANTITIES, solve_kernel
from .common import parse_range, add_plant_arguments, plant_from_args, print_json


def register(sub) -> None:
    p = sub.add_parser("kernel", help="gain kernel k(x, ν) and its derivatives (Lemma 1)")
    add_plant_arguments(p)
    p.add_argument("--nu", type=float, default=0.0, help="scheduling value ν (default 0)")
    p.add_argument("--n", type=int, default=1000, help="grid x_i = i/n (default 1000)")
    p.add_argument("--method", choices=["fft", "reference"], default="fft",
                   help="fft: 2nd-order trapezoid; reference: Romberg to --tol")
    p.add_argument("--tol", type=float, default=1e-12, help="reference-mode tolerance (default 1e-12)")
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
    sol = solve_kernel(plant, [args.nu], args.n, method=args.method, tol=args.tol,
                       error_estimate=(args.method == "fft" and args.n % 2 == 0))
    one = sol.at(0)
    if args.out:
        np.savez(args.out, **one, nu=np.array(args.nu))
        print(f"wrote {args.out}", file=sys.stderr)
    if args.plot:
        from ..report.figures import plot_kernel_family

        lo, hi = parse_range(args.nu_range, "--nu-range") if args.nu_range else (args.nu - 0.5, args.nu + 0.5)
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
    }
    if args.json:
        print_json(summary)
    else:
        for q in QUANTITIES:
            print(f"  sup|{q}| = {summary['sup'][q]:.10g}", file=sys.stderr)
    return 0
