"""``workbench fit OUT``: a certifiable full-kernel DeepONet for one plant (any family, any --beta),
or for a plant family — one network for every plant of a parameter range: ``--plant chebyshev
--gamma 3:4`` (a shift: the centre plant on a widened ν-range), ``--amplitude 4.5:5.5``,
``--plant exponential --a0 1:2``, ``--beta "a*(1+0.5*sin(2*x+nu))" --beta-param a=1:2`` (training
plants at ``--n-param`` values of the parameter; :mod:`workbench.operator.family_fit`).

The single-plant recipe of :mod:`workbench.operator.single_plant` (smooth random features, the
exact output-layer least squares, float32 rounding by Babai's nearest plane), for the plant the
family flags name; the checkpoint it writes is what ``workbench certify OUT`` takes as it is.
A progress bar (stderr) follows the stages; the dense four-term error is printed at the end
(``--json``: one object on stdout).
"""

from __future__ import annotations

import sys

import numpy as np

from ..errors import InputError
from ..operator.family_fit import DEFAULT_BRANCH_SCALE, DEFAULT_N_PARAM  # torch-free
from .common import (add_plant_arguments, family_from_args, output_dir, plant_from_args, positive_float, print_json,
                     require_memory, require_smooth)


def register(sub) -> None:
    p = sub.add_parser("fit", help="train a certifiable full-kernel DeepONet for one plant (single-plant recipe)")
    p.add_argument("out", metavar="OUT", help="checkpoint directory to write (new, or an empty directory; "
                                              "see --force)")
    p.add_argument("--force", action="store_true",
                   help="write into OUT even when it is not empty (its checkpoint files are replaced)")
    add_plant_arguments(p)
    p.add_argument("--B-nu", dest="B_nu", type=float, default=0.1, help="scheduling range ν ∈ [−B_ν, B_ν] (default 0.1)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--widths", type=int, nargs="+", default=None,
                   help="hidden widths, branch and trunk (default 31 31; a family: 64 64)")
    p.add_argument("--trunk-widths", dest="trunk_widths", type=int, nargs="+", default=None,
                   help="hidden widths of the trunk, when they differ from the branch's (default: --widths)")
    p.add_argument("--p", type=int, default=None, help="number of basis functions (default 32; a family: 64)")
    p.add_argument("--activation", default="tanh", choices=("tanh", "silu"))
    p.add_argument("--branch-scale", dest="branch_scale", type=float, default=None,
                   help="multiply the branch's first layer by this after its Glorot initialisation (default 1; "
                        "a wide family range saturates the default: --gamma 3:8 takes 0.5 with --widths 128 128 "
                        "--trunk-widths 64 64 --p 40, models/chebyshev_family_g3-8; a range of any other parameter: "
                        f"default {DEFAULT_BRANCH_SCALE})")
    p.add_argument("--n-x", dest="n_x", type=int, default=None, help="training grid x = i/n_x (default 300)")
    p.add_argument("--n-nu", dest="n_nu", type=int, default=None,
                   help="Chebyshev–Lobatto ν training points (default 96; a shift family such as --gamma LO:HI: "
                        "192 over the widened range)")
    p.add_argument("--n-param", dest="n_param", type=int, default=None,
                   help="a range of any other parameter (--amplitude LO:HI, --a0 LO:HI, --beta-param NAME=LO:HI, ...): "
                        f"the Chebyshev–Lobatto values of the parameter whose plants are trained on (default "
                        f"{DEFAULT_N_PARAM})")
    p.add_argument("--quick", action="store_true", help="a smaller training grid and dense check (n_x 120, n_nu 40, "
                                                        "dense 129 × 129): a first look, seconds not minutes")
    p.add_argument("--deploy", choices=("float64", "float32"), default="float64",
                   help="the arithmetic the network will be run in: the final solve's candidate is chosen by its "
                        "validation error evaluated in it (float32: the smallest float64 error among those within "
                        "10%% of the best float32 one; docs/float_arithmetic.md). Default float64")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


BRANCH_INPUTS = 102  # the paper grid's 101 values of β plus ν (workbench.operator.model.paper_grid)


def fit_single_plant(*args, **kw):
    """:func:`workbench.operator.single_plant.fit_single_plant`, imported on call (torch is loaded then,
    after the arguments are checked)."""
    from ..operator.single_plant import fit_single_plant as fit

    return fit(*args, **kw)


INTERPRETER_BYTES = 0.3 * 2**30  # Python with torch, numpy, scipy and the workbench imported (0.28 GiB measured)


def fit_memory(widths, trunk_widths, p: int, n_x: int, n_nu: int, eval_n: int = 257, n_plants: int = 1) -> float:
    """Bytes a fit of these sizes needs (an estimate made before any allocation, so that
    ``--widths 100000 100000`` or ``--p 1000000000`` is refused up front, not by torch):

    * the interpreter with its libraries (:data:`INTERPRETER_BYTES`);
    * the network's weights, float64 and float32 copies and the rounding's working copies
      (4 × the parameter count);
    * the output layer's exact least squares (:class:`workbench.operator.single_plant.OutputLayerLS`):
      four blocks, together r = 4·min(R, H+1)·min(n_x+1, p+1) rows × c = (H+1)·p + 1 columns, H the
      branch's last width, R = n_plants·n_ν the branch rows (a family over a parameter that is not a
      shift trains on n_plants plants).  Each weighting's problem stays alive to the end with its
      R, U and Vᵀ (r·c + 3c² each, two weightings), and the second one's making adds the blocks
      before stacking, the QR's copy and Q (2r·c) and the SVD's work space (4c²): 4r·c + 10c² in all;
    * the features and targets on the training grid (R rows) and the dense check (eval_n² points × p).

    Measured peaks (resident set, amplitude 4.5:5.5 with 9 plants): widths = p = 32, --quick:
    0.56 GiB (estimate 0.54); 48: 1.46 GiB (1.42); 64 with the default grid: 3.9 GiB (3.84)."""
    widths, trunk_widths = [int(w) for w in widths], [int(w) for w in trunk_widths]
    layers = lambda sizes: sum(a * b + b for a, b in zip(sizes, sizes[1:]))  # noqa: E731
    params = layers([BRANCH_INPUTS, *widths, p]) + layers([1, *trunk_widths, p])
    H = widths[-1]
    R = int(n_plants) * n_nu
    r = 4 * min(R, H + 1) * min(n_x + 1, p + 1)
    c = (H + 1) * p + 1
    least_squares = 4 * r * c + 10 * c * c
    features = 2 * (R * H + (n_x + 1) * (p + max(trunk_widths))) + eval_n * eval_n * p
    targets = 12 * R * (n_x + 1)  # k, k_ν, k_x, k_xν on the training grid and the finer validation grid
    return INTERPRETER_BYTES + 8.0 * (4 * params + least_squares + 4 * features + targets)


def run(args) -> int:
    fam = family_from_args(args)
    plant = plant_from_args(args) if fam is None else None
    B = positive_float("--B-nu", args.B_nu)
    shift = fam is None or fam.is_shift
    branch_scale = positive_float("--branch-scale", (1.0 if shift else DEFAULT_BRANCH_SCALE)
                                  if args.branch_scale is None else args.branch_scale)
    if plant is not None:
        require_smooth(plant, B)
    n_param = _n_param(args, fam)
    if fam is not None and fam.plant == "expression":
        for v in (fam.lo, 0.5 * (fam.lo + fam.hi), fam.hi):  # a guard at three plants, not a proof for each
            require_smooth(fam.plant_at(v), B)
    widths = args.widths or ([31, 31] if fam is None else [64, 64])
    p = args.p if args.p is not None else (32 if fam is None else 64)
    trunk_widths = args.trunk_widths or widths
    if any(w < 1 for w in widths) or any(w < 1 for w in trunk_widths) or p < 1:
        raise InputError(f"--widths, --trunk-widths and --p must be positive integers, got {widths}, {trunk_widths} "
                         f"and {p}")
    n_nu_default = 192 if fam is not None and fam.is_shift else 96
    if args.quick and (args.n_x is not None or args.n_nu is not None):
        given = " and ".join(f for f, v in (("--n-x", args.n_x), ("--n-nu", args.n_nu)) if v is not None)
        raise InputError(f"--quick sets the training grid (n_x 120, n_nu 40): give either --quick or {given}, "
                         "not both")
    n_x, n_nu, eval_n = (120, 40, 129) if args.quick else (300 if args.n_x is None else args.n_x,
                                                              n_nu_default if args.n_nu is None else args.n_nu, 257)
    if n_x < 4 or n_nu < 3:
        raise InputError(f"--n-x must be >= 4 and --n-nu >= 3, got {n_x} and {n_nu}")
    require_memory(f"fit --widths {' '.join(map(str, widths))} --trunk-widths {' '.join(map(str, trunk_widths))} "
                   f"--p {p} --n-x {n_x} --n-nu {n_nu}" + ("" if n_param is None else f" --n-param {n_param}"),
                   fit_memory(widths, trunk_widths, p, n_x, n_nu, eval_n, 1 if n_param is None else n_param))
    out = output_dir("OUT", args.out)
    if out.is_dir() and not args.force and any(out.iterdir()):
        raise InputError(f"OUT {args.out!r} is a folder that is not empty (it may hold a checkpoint): give a new or "
                         "empty folder, or --force to write into it")
    from ..operator.data import check_seed  # the first import of torch: every other check is made

    check_seed("--seed", args.seed)  # before the training, not when the checkpoint is written
    if fam is not None:
        return _run_family(args, fam, B, out, widths, trunk_widths, p, n_x, n_nu, eval_n, branch_scale, n_param)
    try:
        res = fit_single_plant(plant, B, out, seed=args.seed, widths=widths, trunk_widths=trunk_widths, p=p,
                               activation=args.activation, n_x=n_x, n_nu=n_nu, eval_n=eval_n,
                               branch_scale=branch_scale, progress=not args.json,
                               command=["workbench", "fit", *sys.argv[2:]], deploy=args.deploy)
    except ValueError as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(str(exc)) from None
    if args.json:
        print_json(res)
    else:
        dn = res["dense"]
        from .. import plants

        print(f"wrote {res['out']} for the plant {plants.to_spec(plant)}, B_ν = {B:g}  "
              f"({res['seconds']['total']:.1f} s)", file=sys.stderr)
        print(f"dense four-term error sup(|k̃|+|k̃_ν|+|k̃_x|+|k̃_xν|) = {dn['four_term']:.3e}, two-term "
              f"{dn['two_term']:.3e}  (k {dn['k']:.2e}, k_ν {dn['k_nu']:.2e}, k_x {dn['k_x']:.2e}, "
              f"k_xν {dn['k_xnu']:.2e}); run in float32 (validation grid): four-term "
              f"{res['final_solve']['validation_four_term_float32_eval']:.3e}, k "
              f"{res['final_solve']['validation_k_float32_eval']:.3e}; next: workbench certify {res['out']}")
    return 0


def _n_param(args, fam):
    """The number of parameter nodes of a range that is not a shift (None for one plant or a shift
    range), refused before any work where it does not apply."""
    if fam is None or fam.is_shift:
        if args.n_param is not None:
            what = "one plant" if fam is None else f"the shift range {fam.flag}, fitted at its centre plant on a " \
                                                   "widened ν-range"
            raise InputError(f"--n-param {args.n_param} is for a parameter range such as --amplitude LO:HI, --a0 LO:HI "
                             f"or --beta-param NAME=LO:HI, not for {what}")
        return None
    n = DEFAULT_N_PARAM if args.n_param is None else args.n_param
    if not 2 <= n <= 1000:
        raise InputError(f"--n-param must be an integer in [2, 1000], got {n}")
    return n


def _run_family(args, fam, B, out, widths, trunk_widths, p, n_x, n_nu, eval_n, branch_scale, n_param) -> int:
    from ..operator.family_fit import fit_family

    res = fit_family(fam, B, out, seed=args.seed, widths=widths, trunk_widths=trunk_widths, p=p,
                     activation=args.activation, n_x=n_x, n_nu=n_nu, eval_n=eval_n, branch_scale=branch_scale,
                     n_param=n_param, progress=not args.json, command=["workbench", "fit", *sys.argv[2:]],
                     deploy=args.deploy)
    if args.json:
        print_json(res)
        return 0
    dn = res["dense"]
    sec = res["seconds"]
    print(f"wrote {res['out']} for the {fam.plant} family, {fam.text}, B_ν = {B:g}  "
          f"({sec['total']:.1f} s, and {sec['dense_by_parameter']:.1f} s for the dense check across the range)",
          file=sys.stderr)
    where = "" if fam.parameter not in dn else f", worst at {fam.parameter} = {dn[fam.parameter]:.6g}"
    sweep = res.get("dense_sweep")
    print(f"dense four-term error over the whole family: {dn['four_term']:.3e}{where} (k {dn['k']:.2e}, "
          f"k_ν {dn['k_nu']:.2e}, k_x {dn['k_x']:.2e}, k_xν {dn['k_xnu']:.2e}); at {fam.parameter} = "
          + ", ".join(f"{g}: {v['four_term']:.2e}" for g, v in res["dense_by_parameter"].items())
          + ("" if sweep is None else f"; worst of {len(sweep['values'])} values across the range "
             f"({sweep['grid']} × {sweep['grid']} grid each): {sweep['worst']['four_term']:.2e} at "
             f"{fam.parameter} = {sweep['worst'][fam.parameter]:.6g}")
          + f"; next: workbench certify {res['out']}", file=sys.stderr)
    return 0


__all__ = ["register", "run"]
del np
