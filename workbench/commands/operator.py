"""Neural-operator sub-commands: ``train``, ``predict``, ``evaluate``, ``import-deepxde``.

All four are registered from this module (the issue asks for one module).
"""

from __future__ import annotations

import argparse
import sys
import warnings

import numpy as np

from ..errors import InputError
from .common import (add_plant_arguments, deprecated, output_dir, plant_from_args, print_json, require_memory,
                     require_smooth)

# Tiny sizes for --quick (CI / smoke tests): seconds, not minutes.
QUICK = {"n_gamma": 4, "n_nu": 10, "epochs": 3, "batch_size": 10, "branch": (64, 64), "trunk": (64, 64)}


def _sizes(text: str, name: str) -> tuple[int, ...]:
    try:
        vals = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise InputError(f"{name} must be comma-separated positive integers, got {text!r}") from None
    if not vals or any(v < 1 for v in vals):
        raise InputError(f"{name} must be comma-separated positive integers, got {text!r}")
    return vals


def _range(text: str, name: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in text.split(":"))
    except ValueError:
        raise InputError(f"{name} must be LO:HI with numbers, got {text!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
        raise InputError(f"{name} must satisfy LO <= HI (finite), got {text!r}")
    return lo, hi


def register(sub) -> None:
    # -- train -----------------------------------------------------------------
    p = sub.add_parser("train", help="train the DeepONet kernel operator (paper settings by default)")
    p.add_argument("--out", required=True, metavar="MODEL", help="checkpoint directory to write")
    p.add_argument("--resume", action="store_true", help="continue from MODEL's last saved epoch")
    p.add_argument("--quick", action="store_true", help="tiny data, network and epoch count (smoke test)")
    add_plant_arguments(p)
    p.add_argument("--B-nu", dest="B_nu", type=float, default=None,
                   help="ν ~ U(−B_ν, B_ν) (default 5, the paper's ν ∈ [−5, 5])")
    g = p.add_argument_group("data")
    g.add_argument("--n-gamma", type=int, default=None,
                   help="number of draws of the ranged parameter (default 100; the paper: γ ~ U(3, 8))")
    g.add_argument("--n-nu", type=int, default=None, help="ν draws per γ (default 200)")
    g.add_argument("--family", default=None, metavar="SPEC",
                   help="deprecated (removed in the next release): use --plant FAMILY with its parameter flags, or --beta")
    g.add_argument("--gamma-range", default=None, metavar="LO:HI",
                   help="deprecated (removed in the next release): use --gamma LO:HI")
    g.add_argument("--nu-range", default=None, metavar="LO:HI",
                   help="deprecated (removed in the next release): use --B-nu B (ν ∈ [−B, B])")
    g.add_argument("--grid-points", type=int, default=100,
                   help="G: sensor/output grid linspace(1/G, 1, G) (default 100, the notebook grid)")
    g.add_argument("--targets", choices=["solver", "notebook"], default="solver",
                   help="k from the project's solver (default) or the notebook's first-order recursion")
    g.add_argument("--data-seed", type=int, default=0, help="seed of the (γ, ν) draws (default 0)")
    g.add_argument("--cache", default=".workbench-cache/operator", help="dataset cache directory")
    g.add_argument("--no-cache", action="store_true", help="do not read or write the dataset cache")
    g = p.add_argument_group("network")
    g.add_argument("--branch", default=None, metavar="H1,H2,..", help="branch hidden+output sizes (default 512,256,256)")
    g.add_argument("--trunk", default=None, metavar="H1,H2,..", help="trunk hidden+output sizes (default 128,256)")
    g.add_argument("--activation", choices=["relu", "tanh", "silu"], default="relu", help="default relu (the paper)")
    g = p.add_argument_group("optimisation")
    g.add_argument("--epochs", type=int, default=None, help="default 500")
    g.add_argument("--batch-size", type=int, default=None, help="default 100")
    g.add_argument("--lr", type=float, default=1e-3)
    g.add_argument("--weight-decay", type=float, default=1e-4)
    g.add_argument("--step-size", type=int, default=50, help="StepLR period in epochs (default 50)")
    g.add_argument("--lr-gamma", type=float, default=0.5, help="StepLR factor (default 0.5)")
    g.add_argument("--test-fraction", type=float, default=0.1)
    g.add_argument("--seed", type=int, default=0, help="initialisation, split and shuffling seed")
    g.add_argument("--loss", choices=["mse", "sobolev"], default="mse")
    g.add_argument("--sobolev-terms", choices=["nu", "full"], default="nu",
                   help="nu: k, k_ν (gain-only); full: k, k_ν, k_x, k_xν (full-kernel)")
    g.add_argument("--no-normalise", action="store_true", help="naive Sobolev sum (no per-term weights)")
    g.add_argument("--save-every", type=int, default=10, help="save resumable state every N epochs")
    g.add_argument("--threads", type=int, default=None, help="torch.set_num_threads (default: torch's)")
    p.add_argument("--json", action="store_true", help="print one JSON summary object")
    p.set_defaults(func=run_train)

    # -- predict ---------------------------------------------------------------
    p = sub.add_parser("predict", help="k̂(x, ν) of a trained model for one plant and ν")
    p.add_argument("model", metavar="MODEL", help="checkpoint directory")
    add_plant_arguments(p)
    p.add_argument("--nu", type=float, required=True, help="scheduling value ν")
    p.add_argument("--dtype", choices=["float64", "float32"], default="float64",
                   help="the arithmetic to run the network in (default float64); a warning names the certificates "
                        "next to MODEL if none covers it (docs/float_arithmetic.md)")
    p.add_argument("--json", action="store_true", help='print {"x": [...], "k": [...]}')
    p.set_defaults(func=run_predict)

    # -- evaluate --------------------------------------------------------------
    p = sub.add_parser("evaluate", help="errors of a model against the kernel solver, per term")
    p.add_argument("model", metavar="MODEL", help="checkpoint directory")
    p.add_argument("--n-gamma", type=int, default=None, help="fresh γ draws (default 10)")
    p.add_argument("--n-nu", type=int, default=None, help="fresh ν draws per γ (default 20)")
    p.add_argument("--gamma-range", default=None, metavar="LO:HI", help="default: the model's training range")
    p.add_argument("--nu-range", default=None, metavar="LO:HI", help="default: the model's training range (--nu-range=-1:1 when LO < 0)")
    p.add_argument("--targets", choices=["solver", "notebook"], default="solver",
                   help="compare k with the solver (default) or the notebook recursion")
    p.add_argument("--seed", type=int, default=12345, help="seed of the evaluation draws")
    p.add_argument("--quick", action="store_true", help="2 γ × 5 ν")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run_evaluate)

    # -- import-deepxde --------------------------------------------------------
    p = sub.add_parser("import-deepxde", help="convert a DeepXDE DeepONetCartesianProd state_dict (no pickle)")
    p.add_argument("state", metavar="STATE.pt", help="torch.save'd state_dict (loaded with weights_only=True)")
    p.add_argument("--layout", default="paper-notebook", choices=["paper-notebook", "paper-notebook-unflipped"])
    p.add_argument("--activation", choices=["relu", "tanh", "silu"], required=True,
                   help="the activation the network was trained with (a state_dict does not record it; "
                        "the paper's notebook uses relu)")
    p.add_argument("--out", required=True, metavar="MODEL", help="checkpoint directory to write")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run_import)


def _seed(name: str, v: int) -> int:
    from ..operator.data import check_seed

    return check_seed(name, v)


def _positive(name: str, v):
    if v is not None and v < 1:
        raise InputError(f"{name} must be a positive integer, got {v}")
    return v


def run_train(args: argparse.Namespace) -> int:
    import torch

    from ..operator.data import DataConfig, generate
    from ..operator.model import ModelConfig
    from ..operator.train import TrainConfig, train

    out_dir = output_dir("--out", args.out)
    if args.resume and not (out_dir / "model.json").exists() and not (out_dir / "train_state.json").exists():
        raise InputError(f"--resume: {args.out!r} holds no checkpoint to resume")
    _seed("--seed", args.seed)
    _seed("--data-seed", args.data_seed)
    if args.threads is not None:
        torch.set_num_threads(_positive("--threads", args.threads))
    quick = QUICK if args.quick else {}
    G = _positive("--grid-points", args.grid_points)
    from ..operator.io import _MAX_GRID

    if not 3 <= G <= _MAX_GRID:  # checked before the grid is built (10^8 points took 62 s and 7 GB to refuse)
        raise InputError(f"--grid-points must be an integer in [3, {_MAX_GRID}] (the checkpoint format's largest "
                         f"sensor grid), got {G}")
    grid = tuple(np.linspace(1.0 / G, 1.0, G).tolist())
    family, gamma_range, amplitude, nu_range = _train_data_flags(args)
    n_gamma = _positive("--n-gamma", args.n_gamma) or quick.get("n_gamma", 100)
    if family != "chebyshev":
        if args.n_gamma is not None:
            raise InputError(f"--n-gamma draws the chebyshev family's γ over --gamma LO:HI; the fixed plant "
                             f"{family!r} has none to draw")
        n_gamma = 1
    data_cfg = DataConfig(
        family=family, gamma_range=gamma_range, n_gamma=n_gamma, amplitude=amplitude, nu_range=nu_range,
        n_nu=_positive("--n-nu", args.n_nu) or quick.get("n_nu", 200), grid=grid, targets=args.targets,
        seed=args.data_seed,
    )
    branch = _sizes(args.branch, "--branch") if args.branch else quick.get("branch", (512, 256, 256))
    trunk = _sizes(args.trunk, "--trunk") if args.trunk else quick.get("trunk", (128, 256))
    model_cfg = ModelConfig(branch=(G + 1, *branch), trunk=(1, *trunk), activation=args.activation,
                            grid=grid, nu_index=G - 1)
    train_cfg = TrainConfig(
        epochs=_positive("--epochs", args.epochs) or quick.get("epochs", 500),
        batch_size=_positive("--batch-size", args.batch_size) or quick.get("batch_size", 100),
        lr=args.lr, weight_decay=args.weight_decay, step_size=args.step_size, lr_gamma=args.lr_gamma,
        test_fraction=args.test_fraction, seed=args.seed, loss=args.loss, sobolev_terms=args.sobolev_terms,
        normalise=not args.no_normalise, save_every=args.save_every,
    )
    n_params = sum(a * b + b for sizes in (model_cfg.branch, model_cfg.trunk) for a, b in zip(sizes[:-1], sizes[1:]))
    # weights, gradients, two Adam moments (float32) and the data set (8 float64 arrays of G)
    require_memory(f"--branch/--trunk ({n_params} parameters) with {data_cfg.size} samples",
                   16.0 * n_params + 8.0 * 12 * data_cfg.size * G + 4.0 * train_cfg.batch_size * G * max(branch + trunk) * 4)
    data = generate(data_cfg, cache_dir=None if args.no_cache else args.cache)
    res = train(model_cfg, data, train_cfg, out_dir=args.out, resume=args.resume)
    summary = {
        "model": str(args.out),
        "epochs": res.epochs,
        "resumed_from": res.resumed_from,
        "seconds": res.seconds,
        "final": {k: v[-1] for k, v in res.history.items()},
        "term_weights": res.weights,
        "data_hash": data.hash,
    }
    if args.json:
        print_json(summary)
    else:
        f = summary["final"]
        print(f"wrote {args.out}: {res.epochs} epochs in {res.seconds:.1f} s; "
              f"train loss {f['train_loss']:.4g}, test MSE(k) {f['test_mse_k']:.4g}", file=sys.stderr)
    return 0


def _train_data_flags(args: argparse.Namespace):
    """(family, gamma_range, amplitude, nu_range) of :class:`~workbench.operator.data.DataConfig`
    from the plant flags ``--plant/--gamma LO:HI/--amplitude/--beta/--B-nu`` (as ``fit``,
    ``certify`` and ``roa`` take them) or, for one release, the old ``--family/--gamma-range/--nu-range``
    (each with a deprecation message on stderr).

    ``--gamma LO:HI`` (the default 3:8) draws γ over the chebyshev family, the paper's data set;
    a single plant (``--gamma 4``, another family, ``--beta``) is a fixed plant, only ν drawn."""
    from .. import plants
    from .common import ParameterRange, _ranges_given, beta_parameters, positive_float

    plant_given = args.plant is not None or args.beta is not None or any(  # --amplitude: --family chebyshev's too
        getattr(args, prm.name, None) is not None for fam in plants.FAMILIES.values()
        for prm in fam.parameters if fam.name != "expression" and prm.name != "amplitude")
    # ν: --B-nu (new) or --nu-range (old)
    if args.nu_range is not None:
        deprecated("train --nu-range LO:HI", "--B-nu B (ν ∈ [−B, B])")
        if args.B_nu is not None:
            raise InputError("give either --nu-range (deprecated) or --B-nu, not both")
        nu_range = _range(args.nu_range, "--nu-range")
    else:
        B = 5.0 if args.B_nu is None else positive_float("--B-nu", args.B_nu)
        nu_range = (-B, B)
    # the plant: --family SPEC (old) or the plant flags (new)
    if args.family is not None:
        deprecated("train --family SPEC", "--plant FAMILY with its parameter flags (e.g. --plant exponential "
                   "--a0 1), or --beta EXPR; --plant chebyshev --gamma LO:HI for the paper's family")
        if plant_given:
            raise InputError("give either --family (deprecated) or the plant flags --plant/--beta/--gamma/..., not both")
    if args.gamma_range is not None:
        deprecated("train --gamma-range LO:HI", "--gamma LO:HI")
        if args.gamma is not None:
            raise InputError("give either --gamma-range (deprecated) or --gamma, not both")
        if args.family not in (None, "chebyshev"):
            raise InputError(f"--gamma-range applies to --family chebyshev only; the fixed plant {args.family!r} "
                             "has no γ to draw")
    if args.family is not None and args.family != "chebyshev":
        if args.amplitude is not None:
            raise InputError(f"--amplitude applies to --family chebyshev only; the fixed plant {args.family!r} "
                             "has no γ to draw")
        try:
            plants.from_spec(args.family)
        except InputError as exc:
            raise InputError(f"--family: {exc}") from None
        return args.family, (3.0, 8.0), 5.0, nu_range
    if isinstance(args.amplitude, ParameterRange):
        raise InputError("--amplitude LO:HI: train draws a range over the chebyshev family's γ only "
                         "(--gamma LO:HI); give a single --amplitude")
    amplitude = 5.0 if args.amplitude is None else float(args.amplitude)
    if args.gamma_range is not None:
        return "chebyshev", _range(args.gamma_range, "--gamma-range"), amplitude, nu_range
    if args.plant in (None, "chebyshev") and args.beta is None:
        if args.gamma is None:  # the paper's data set: γ ~ U(3, 8)
            return "chebyshev", (3.0, 8.0), amplitude, nu_range
        if isinstance(args.gamma, ParameterRange):
            return "chebyshev", tuple(args.gamma), amplitude, nu_range
    ranges = _ranges_given(args) | {k: v for k, v in beta_parameters(args).items() if isinstance(v, ParameterRange)}
    if ranges:
        k = next(iter(ranges))
        flag = f"--{k.replace('_', '-')}" if k in vars(args) else f"--beta-param {k}"
        raise InputError(f"{flag} LO:HI: train draws a range over the chebyshev family's γ only "
                         "(--plant chebyshev --gamma LO:HI); give a single number here, or use `fit` for a "
                         "certifiable network over another parameter's range")
    plant = plant_from_args(args)  # a single plant: only ν is drawn
    require_smooth(plant, max(abs(nu_range[0]), abs(nu_range[1])))
    return plants.to_spec(plant), (3.0, 8.0), 5.0, nu_range


def run_predict(args: argparse.Namespace) -> int:
    from ..operator.io import load_model

    if not np.isfinite(args.nu):
        raise InputError(f"--nu must be finite, got {args.nu}")
    model = load_model(args.model)
    plant = plant_from_args(args)
    require_smooth(plant, abs(args.nu))
    notes = _outside_training(model, plant, args.nu)
    for note in notes:
        warnings.warn(note, stacklevel=1)
    from ..operator.coverage import uncovered_warning

    inside = not notes
    uncovered = uncovered_warning(model.source, args.dtype)
    if uncovered is not None:
        notes.append(uncovered)
        warnings.warn(uncovered, stacklevel=1)
        model._warned.add(args.dtype)  # said once
    k = model.predict_plant(plant, [args.nu], dtype=args.dtype)[0]
    out = {"x": model.grid, "k": k, "nu": args.nu, "dtype": args.dtype, "in_training_box": inside,
           "warnings": notes}
    if args.json:
        print_json(out)
    else:
        for x, v in zip(model.grid, k):
            print(f"{x:.6g}\t{v:.10g}")
    return 0


def _outside_training(model, plant, nu: float) -> list[str]:
    """Why (plant, ν) lies outside the set the model was trained on (empty: inside, or unknown)."""
    meta = model.metadata
    family = meta.get("plant_family")
    ranges = meta.get("training_ranges") or {}
    notes = []
    if isinstance(family, str):
        name = family.split(":", 1)[0]
        name = {"expr": "expression"}.get(name, name)
        if name != plant.name:
            notes.append(f"the model was trained on plant family {family!r}, not {plant.name!r}: "
                         "its prediction is an extrapolation")
        elif ":" in family:
            from .. import plants as _plants

            if _plants.to_spec(plant) != family:
                notes.append(f"the model was trained on the single plant {family!r}, not {_plants.to_spec(plant)!r}")
    nu_box = ranges.get("nu")
    if isinstance(nu_box, list) and len(nu_box) == 2 and not nu_box[0] <= nu <= nu_box[1]:
        notes.append(f"--nu {nu:g} lies outside the training range [{nu_box[0]:g}, {nu_box[1]:g}]")
    g_box = ranges.get("gamma")
    if plant.name == "chebyshev" and family == "chebyshev" and isinstance(g_box, list) and len(g_box) == 2:
        g = dict(plant.params).get("gamma")
        if g is not None and not g_box[0] <= g <= g_box[1]:
            notes.append(f"--gamma {g:g} lies outside the training range [{g_box[0]:g}, {g_box[1]:g}]")
        amp = dict(plant.params).get("amplitude")
        data_amp = ((meta.get("data") or {}).get("config") or {}).get("amplitude")
        if amp is not None and isinstance(data_amp, (int, float)) and amp != data_amp:
            notes.append(f"--amplitude {amp:g} differs from the training amplitude {data_amp:g}")
    return notes


def run_evaluate(args: argparse.Namespace) -> int:
    from ..operator.evaluate import default_eval_config, evaluate
    from ..operator.io import load_model

    _seed("--seed", args.seed)
    if args.quick and (args.n_gamma is not None or args.n_nu is not None):
        raise InputError("--quick fixes 2 γ × 5 ν; give either --quick or --n-gamma/--n-nu")
    if args.quick:
        n_gamma, n_nu = 2, 5
    else:
        n_gamma = 10 if args.n_gamma is None else _positive("--n-gamma", args.n_gamma)
        n_nu = 20 if args.n_nu is None else _positive("--n-nu", args.n_nu)
    model = load_model(args.model)
    G = len(model.config.grid)
    require_memory(f"--n-gamma {n_gamma} x --n-nu {n_nu}", 8.0 * 16 * n_gamma * n_nu * G)
    cfg = default_eval_config(
        model, n_gamma=n_gamma, n_nu=n_nu, seed=args.seed,
        gamma_range=_range(args.gamma_range, "--gamma-range") if args.gamma_range else None,
        nu_range=_range(args.nu_range, "--nu-range") if args.nu_range else None,
        targets=args.targets,
    )
    ev = evaluate(model, cfg, progress=not args.json)
    if args.json:
        print_json({"model": str(args.model), **ev.to_json()})
    else:
        print(f"{ev.n_samples} samples, targets from {cfg.targets}", file=sys.stderr)
        print(f"{'term':8s} {'MSE':>12s} {'rel L2':>12s} {'max abs':>12s} {'sup |q|':>12s}")
        for q, e in ev.terms.items():
            print(f"{q:8s} {e.mse:12.4e} {e.rel_l2:12.4e} {e.max_abs:12.4e} {e.sup_target:12.4e}")
    return 0


def run_import(args: argparse.Namespace) -> int:
    from ..operator.deepxde import load_deepxde
    from ..operator.io import save_model

    out = output_dir("--out", args.out)
    model = load_deepxde(args.state, layout=args.layout, activation=args.activation)
    path = save_model(model, out)
    info = {"model": str(path), "layout": args.layout, "parameters": int(sum(p.numel() for p in model.net.parameters())),
            "architecture": model.config.to_json() | {"grid": f"{len(model.config.grid)} points"}}
    if args.json:
        print_json(info)
    else:
        print(f"wrote {path} ({info['parameters']} parameters, layout {args.layout})", file=sys.stderr)
    return 0
