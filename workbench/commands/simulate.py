"""``workbench simulate``: one closed-loop run; prints the verdict (``--json``), draws it
(``--plot``) and stores it (``--save RUN.npz``).

Exit code 0 when the run converged (Ω(u(T)) ≤ fraction·Ω(u₀), no blow-up), 1 when it did
not (blew up, settled on another equilibrium, or still above the threshold at T: the
``outcome`` says which), 130 when interrupted with Ctrl-C (what was computed so far is
printed and saved), >= 3 on bad arguments.
"""

from __future__ import annotations

import math
import pathlib
import sys

from ..errors import InputError
from ..simulate import controllers as ctl
from ..simulate import initial, schemes
from ..simulate.run import DEFAULT_BLOWUP_L2, DEFAULT_MAX_STEPS, ENGINES, simulate, step_count
from ..verdict import EXIT_FAIL, EXIT_INTERRUPTED, EXIT_PASS
from .common import add_plant_arguments, parse_range, plant_from_args, positive_float, print_json, require_memory

# Peak memory of building the gs-table, in float64 arrays of table_points × grid points (measured: ~10).
_TABLE_ARRAYS = 16

EPILOG = ("exit status: 0 converged, 1 not converged (blew up / settled elsewhere / not settled at T; see "
          "'outcome'), 130 interrupted (partial results printed and saved), 3 bad arguments")


def register(sub) -> None:
    p = sub.add_parser("simulate", help="simulate the closed loop u_t = u_x + β(x,u(0,t))u(0,t), u(1,t) = U(t)",
                       description="Simulate the closed loop; " + EPILOG + ".", epilog=EPILOG)
    add_plant_arguments(p)
    p.add_argument("--ic", required=True, metavar="SPEC",
                   help="initial condition: const:A | sin:M:A | random:SEED:A | file:PATH.npy")
    p.add_argument("--controller", choices=list(ctl.CONTROLLERS), default="gs-exact",
                   help="boundary feedback (default gs-exact)")
    p.add_argument("--scheme", choices=list(schemes.SCHEMES), default="accurate",
                   help="accurate: CFL-1 characteristics, second order (default, as for roa); paper: the notebook's "
                        "Euler/upwind on 100 nodes, dt = 1e-4, to reproduce the paper")
    p.add_argument("--dt", type=float, default=None, help="time step (paper: default 1e-4, CFL <= 1; accurate: must be 1/n)")
    p.add_argument("--T", type=float, default=10.0, help="horizon (default 10)")
    p.add_argument("--n", type=int, default=None, help="accurate scheme: grid x_i = i/n (default 100)")
    p.add_argument("--kernel", choices=list(ctl.KERNELS), default=None,
                   help="kernel on the grid: notebook (the notebook's first-order recursion, paper scheme only) | "
                        "trapezoid (the project's second-order solver); default: notebook on the paper scheme, "
                        "trapezoid on the accurate one. The JSON reports the one used.")
    p.add_argument("--table-range", default="-1:1", metavar="LO:HI", help="gs-table ν-range (default -1:1)")
    p.add_argument("--table-points", type=int, default=201, help="gs-table ν-points (default 201)")
    p.add_argument("--model", default=None, metavar="PATH", help="gs-operator: checkpoint for workbench.operator.io.load_model")
    p.add_argument("--strict-range", dest="strict_range", nargs="?", const="certified", default=None,
                   metavar="B_NU",
                   help="gs-operator: stop the run at the first step whose ν = u(0, t) leaves |ν| ≤ B_NU (default: "
                        "the B_ν a PASS certificate next to --model certifies for this plant, else its training range)")
    p.add_argument("--engine", choices=list(ENGINES), default="auto", help="numba | numpy | auto (default)")
    p.add_argument("--blowup-l2", type=float, default=DEFAULT_BLOWUP_L2,
                   help=f"blow-up when ‖u‖_L2 exceeds this (default {DEFAULT_BLOWUP_L2:g}; grid-independent)")
    p.add_argument("--blowup-omega", type=float, default=None,
                   help="also stop when Ω exceeds this (default: off; Ω sees jumps, so it depends on the grid)")
    p.add_argument("--converge-fraction", type=float, default=1e-2,
                   help="converged = Ω(u(T)) <= fraction·Ω(u0) and no blow-up (default 1e-2, in (0, 1))")
    p.add_argument("--max-steps", type=int, default=DEFAULT_MAX_STEPS,
                   help=f"refuse runs of more steps than this (default {DEFAULT_MAX_STEPS:.0e})")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="draw u(x,t) and u(1,t)")
    p.add_argument("--save", default=None, metavar="RUN.npz",
                   help="store t, u0 = u(0,t), U, L2, Omega (numpy .npz, no pickle; the JSON summary inside)")
    p.add_argument("--save-u", type=int, default=None, metavar="EVERY",
                   help="with --save: also store u(x,t) at every EVERY-th recorded time")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def controller_from_args(args) -> ctl.Controller:
    if args.controller == "gs-operator" and not args.model:
        raise InputError("--model PATH is required with --controller gs-operator")
    if args.model and args.controller != "gs-operator":
        raise InputError("--model is only used with --controller gs-operator")
    if args.kernel is not None and args.controller in ("open", "gs-operator"):
        raise InputError(f"--kernel is not used by --controller {args.controller}")
    return ctl.make(args.controller, kernel=args.kernel, model=args.model,
                    table_range=parse_range(args.table_range, "--table-range"), table_points=args.table_points)


def _check_out_path(path: str | None, flag: str, suffix: str) -> None:
    """Refuse an output path that cannot be written, before a long run."""
    if path is None:
        return
    p = pathlib.Path(path)
    if p.suffix.lower() != suffix:
        raise InputError(f"{flag} must name a {suffix} file, got {path!r}")
    if p.is_dir():
        raise InputError(f"{flag} {path} is a directory")
    if not p.parent.exists() or not p.parent.is_dir():
        raise InputError(f"{flag} {path}: the folder {p.parent} does not exist")
    from ..atomic_write import refuse_non_regular

    refuse_non_regular(flag, p)  # a FIFO: open() would block after the whole run


def network_ranges(args, plant):
    """(certified (B_ν, file) or None, training (lo, hi) or None, the strict-range limit or None) of
    ``--model`` for ``plant`` (gs-operator); the limit from ``--strict-range`` (a number, or
    ``certified``: the certified B_ν, else the training range's half-width)."""
    if args.controller != "gs-operator":
        if args.strict_range is not None:
            raise InputError("--strict-range applies to --controller gs-operator (a network's certified range)")
        return None, None, None
    from ..certify.certificate import training_nu_range
    from ..operator.coverage import certified_B_nu
    from ..simulate.controllers import load_operator

    model = load_operator(str(args.model))
    certified = certified_B_nu(model.source, plant)
    training = training_nu_range(model)
    limit = None
    if args.strict_range == "certified":
        if certified is not None:
            limit = certified[0]
        elif training is not None:
            limit = min(-training[0], training[1])
        else:
            raise InputError("--strict-range: no PASS certificate next to --model certifies this plant and its "
                             "sidecar records no training range; give the range, --strict-range B_NU")
    elif args.strict_range is not None:
        limit = positive_float("--strict-range", args.strict_range)
    return certified, training, limit


def run(args) -> int:
    plant = plant_from_args(args)
    controller = controller_from_args(args)
    if args.scheme == "paper" and args.n is not None:
        raise InputError("--n applies to the accurate scheme only (the paper scheme has 100 nodes)")
    if not (math.isfinite(args.converge_fraction) and 0 < args.converge_fraction < 1):
        raise InputError(f"--converge-fraction must lie in (0, 1), got {args.converge_fraction!r}")
    if args.max_steps < 1:
        raise InputError(f"--max-steps must be a positive integer, got {args.max_steps}")
    if args.save_u is not None and (args.save is None or args.save_u < 1):
        raise InputError("--save-u EVERY needs --save RUN.npz and EVERY >= 1")
    _check_out_path(args.plot, "--plot", ".png")
    _check_out_path(args.save, "--save", ".npz")
    x = schemes.grid(args.scheme, args.n)
    if args.controller == "gs-table":
        require_memory(f"--table-points {args.table_points} on {len(x)} grid points",
                       8.0 * args.table_points * len(x) * _TABLE_ARRAYS)
    u0 = initial.initial_condition(args.ic, x)
    certified, training, limit = network_ranges(args, plant)
    res = simulate(plant, controller, u0, scheme=args.scheme, dt=args.dt, T=args.T, n=args.n,
                   engine=args.engine, record_state=bool(args.plot) or args.save_u is not None,
                   blowup_l2=args.blowup_l2, blowup_omega=args.blowup_omega,
                   converge_fraction=args.converge_fraction, progress=True, max_steps=args.max_steps,
                   interruptible=True, strict_range=limit)
    out = res.summary(0)
    out["ic"] = args.ic
    if res.nu_max_visited is not None:
        from ..operator.coverage import range_warning

        nu_max = float(res.nu_max_visited[0])
        out["certified_B_nu"] = None if certified is None else certified[0]
        out["left_certified_range"] = bool(certified is not None and nu_max > certified[0])
        text = range_warning(nu_max, certified, training)
        if text is not None:
            print(f"simulate: warning: {text}", file=sys.stderr)
        if out["left_range_at"] is not None:
            print(f"simulate: stopped at t = {out['left_range_at']:.6g}: ν left |ν| ≤ {limit:g} (--strict-range)",
                  file=sys.stderr)
    if res.engine_note and args.engine == "auto":
        print(f"simulate: the numpy loop ran: {res.engine_note}", file=sys.stderr)
    if res.interrupted:
        print(f"simulate: interrupted at t = {res.T:.6g} of {args.T:g} ({res.steps} of "
              f"{step_count(args.T, res.dt)} steps); the partial run is reported", file=sys.stderr)
    if args.save:
        res.save(args.save, 0, states_every=args.save_u)
        print(f"wrote {args.save}", file=sys.stderr)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        from ..simulate.plot import default_title, plot_trajectory, save

        save(plot_trajectory(res, title=f"u₀ = {args.ic}; {default_title(res, 0)}"), args.plot)
        print(f"wrote {args.plot}", file=sys.stderr)
    if args.json:
        print_json(out)
    else:
        blew = "no blow-up" if out["blew_up_at"] is None else f"blew up at t = {out['blew_up_at']:.6g}"
        settle = "" if out["settle_time"] is None else f", settles at t = {out['settle_time']:.4g}"
        print(f"{out['outcome']} ({blew}{settle}); Ω(u0) = {out['Omega_initial']:.6g}, "
              f"Ω(u(T)) = {out['Omega_final']}, max Ω = {out['Omega_max']}, ‖u(T)‖ = {out['L2_final']}, "
              f"u(0,T) = {out['u0_final']}; kernel {out['kernel']}; {out['wall_s']:.3g} s", file=sys.stderr)
    if res.interrupted:
        return EXIT_INTERRUPTED
    return EXIT_PASS if out["converged"] else EXIT_FAIL
