"""``workbench simulate``: one closed-loop run; prints the verdict (``--json``) and draws it (``--plot``).

Exit code 0 when the run completed (converged or not: ``converged`` is in the output),
>= 3 on bad arguments.
"""

from __future__ import annotations

import sys

from ..errors import InputError
from ..simulate import controllers as ctl
from ..simulate import initial, schemes
from ..simulate.run import ENGINES, simulate
from .common import parse_range, add_plant_arguments, plant_from_args, print_json


def register(sub) -> None:
    p = sub.add_parser("simulate", help="simulate the closed loop u_t = u_x + β(x,u(0,t))u(0,t), u(1,t) = U(t)")
    add_plant_arguments(p)
    p.add_argument("--ic", required=True, metavar="SPEC",
                   help="initial condition: const:A | sin:M:A | random:SEED:A | file:PATH.npy")
    p.add_argument("--controller", choices=list(ctl.CONTROLLERS), default="gs-exact",
                   help="boundary feedback (default gs-exact)")
    p.add_argument("--scheme", choices=list(schemes.SCHEMES), default="paper",
                   help="paper: notebook's Euler/upwind on 100 nodes; accurate: CFL-1 characteristics (default paper)")
    p.add_argument("--dt", type=float, default=None, help="time step (paper: default 1e-4, CFL <= 1; accurate: must be 1/n)")
    p.add_argument("--T", type=float, default=10.0, help="horizon (default 10)")
    p.add_argument("--n", type=int, default=None, help="accurate scheme: grid x_i = i/n (default 100)")
    p.add_argument("--kernel", choices=list(ctl.KERNELS), default=None,
                   help="kernel on the grid: paper (notebook recursion) | accurate (project solver); "
                        "default: paper on the paper scheme, accurate otherwise")
    p.add_argument("--table-range", default="-1:1", metavar="LO:HI", help="gs-table ν-range (default -1:1)")
    p.add_argument("--table-points", type=int, default=201, help="gs-table ν-points (default 201)")
    p.add_argument("--model", default=None, metavar="PATH", help="gs-operator: checkpoint for workbench.operator.io.load_model")
    p.add_argument("--engine", choices=list(ENGINES), default="auto", help="numba | numpy | auto (default)")
    p.add_argument("--blowup-omega", type=float, default=1e8, help="stop when Ω exceeds this (default 1e8)")
    p.add_argument("--converge-fraction", type=float, default=1e-2,
                   help="converged = Ω(u(T)) <= fraction·Ω(u0) and no blow-up (default 1e-2)")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="draw u(x,t) and u(1,t)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def controller_from_args(args) -> ctl.Controller:
    if args.controller == "gs-operator" and not args.model:
        raise InputError("--model PATH is required with --controller gs-operator")
    if args.model and args.controller != "gs-operator":
        raise InputError("--model is only used with --controller gs-operator")
    return ctl.make(args.controller, kernel=args.kernel, model=args.model,
                    table_range=parse_range(args.table_range, "--table-range"), table_points=args.table_points)


def run(args) -> int:
    plant = plant_from_args(args)
    controller = controller_from_args(args)
    if args.scheme == "paper" and args.n is not None:
        raise InputError("--n applies to the accurate scheme only (the paper scheme has 100 nodes)")
    x = schemes.grid(args.scheme, args.n)
    u0 = initial.initial_condition(args.ic, x)
    res = simulate(plant, controller, u0, scheme=args.scheme, dt=args.dt, T=args.T, n=args.n,
                   engine=args.engine, record_state=bool(args.plot), blowup_omega=args.blowup_omega,
                   converge_fraction=args.converge_fraction, progress=True)
    out = res.summary(0)
    out["ic"] = args.ic
    if args.plot:
        from ..simulate.plot import plot_trajectory

        plot_trajectory(res, args.plot, title=f"{plant.name} {dict(plant.params)}, u0 = {args.ic}, "
                                              f"{controller.kind}, {args.scheme} scheme")
        print(f"wrote {args.plot}", file=sys.stderr)
    if args.json:
        print_json(out)
    else:
        blew = "no blow-up" if out["blew_up_at"] is None else f"blew up at t = {out['blew_up_at']:.6g}"
        print(f"converged: {out['converged']} ({blew}); Ω(u0) = {out['Omega_initial']:.6g}, "
              f"Ω(u(T)) = {out['Omega_final']}, max Ω = {out['Omega_max']}, ‖u(T)‖ = {out['L2_final']}",
              file=sys.stderr)
    return 0
