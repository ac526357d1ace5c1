"""Argument helpers shared by sub-commands (plant selection, JSON output)."""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import sys

import numpy as np

from ..errors import InputError
from .. import plants


def add_plant_arguments(parser: argparse.ArgumentParser, default: str | None = "chebyshev") -> None:
    """--plant FAMILY with every registered family's parameters, or --beta EXPRESSION."""
    g = parser.add_argument_group("plant")
    choices = [name for name in plants.FAMILIES if name != "expression"]
    g.add_argument("--plant", choices=choices, default=None,
                   help=f"recirculation family (default: {default}; not together with --beta)")
    for fam in plants.FAMILIES.values():
        for prm in fam.parameters:
            if fam.name == "expression":
                continue
            kind = number_or_range if prm.kind == "float" else str
            g.add_argument(f"--{prm.name.replace('_', '-')}", dest=prm.name, type=kind, default=None,
                           help=f"{fam.name}: {prm.help}" + (f" (default {prm.default})" if prm.default is not None else ""))
    g.add_argument("--beta", default=None, metavar="EXPR",
                   help='β as a formula in x and nu, e.g. "(1+0.5*nu)*exp((-1+nu)*x)": numbers, x, nu, pi, E, '
                        '+ - * / ** and smooth functions (exp, log, sqrt, sin, cos, tanh, acos, ...); never evaluated as code')
    g.add_argument("--beta-param", dest="beta_params", action="append", default=None, metavar="NAME=VALUE",
                   help="a free parameter of the --beta formula and its value (repeat for several), e.g. "
                        "--beta \"a*cos((3+nu)*x)\" --beta-param a=5; VALUE may be a range LO:HI (fit, certify, train, bounds, constants) or a "
                        "list V1,V2,... (roa)")
    parser.set_defaults(_plant_default=default)


def beta_parameters(args) -> dict:
    """{NAME: float or ParameterRange} from the repeated ``--beta-param NAME=VALUE`` ({} if none)."""
    out = {}
    for item in getattr(args, "beta_params", None) or []:
        name, eq, value = str(item).partition("=")
        name = name.strip()
        if not eq or not name:
            raise InputError(f"--beta-param {item!r}: expected NAME=VALUE, e.g. a=5 or a=4.9:5.1")
        if name in out:
            raise InputError(f"--beta-param {name} is given twice")
        try:
            out[name] = number_or_range(value.strip())
        except argparse.ArgumentTypeError as exc:
            raise InputError(f"--beta-param {name}: {exc}") from None
    if out and getattr(args, "beta", None) is None:
        raise InputError("--beta-param needs --beta (the formula it is a parameter of)")
    return out


RANGE_COMMANDS = "`fit`, `certify`, `train`, `bounds` and `constants`"  # the commands that take a family range


class ParameterRange(tuple):
    """A plant parameter given as ``LO:HI`` (a family range: :data:`RANGE_COMMANDS` take one)."""


class ParameterList(tuple):
    """A plant parameter given as a comma list ``V1,V2,...`` (a sweep: ``roa`` takes one)."""


def number_or_range(text: str):
    """argparse type of a float plant parameter: a number, ``LO:HI`` (a :class:`ParameterRange`) or
    a comma list ``V1,V2,...`` (a :class:`ParameterList`)."""
    if "," in str(text):
        try:
            vals = [float(v) for v in str(text).split(",") if v.strip()]
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a comma list of numbers V1,V2,..., got {text!r}") from None
        if not vals or not all(math.isfinite(v) for v in vals):
            raise argparse.ArgumentTypeError(f"expected a comma list of finite numbers, got {text!r}")
        return ParameterList(vals)
    if ":" in str(text):
        try:
            return ParameterRange(parse_range(text, "a parameter range"))
        except InputError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number or a range LO:HI, got {text!r}") from None


def _ranges_given(args) -> dict:
    return {k: v for k, v in vars(args).items() if isinstance(v, ParameterRange)}


def _lists_given(args) -> dict:
    return {k: v for k, v in vars(args).items() if isinstance(v, ParameterList)}


def _refuse_lists(args, command: str = "this command") -> None:
    lists = _lists_given(args)
    lists.update({f"beta-param {k}": v for k, v in beta_parameters(args).items() if isinstance(v, ParameterList)})
    if lists:
        k = next(iter(lists))
        flag = f"--{k.replace('_', '-')}" if not k.startswith("beta-param") else f"--{k}"
        raise InputError(f"{flag} {','.join(f'{v:g}' for v in lists[k])} is a list (a sweep): only `roa` takes one; "
                         "give a single number (or a range LO:HI where the command takes a family)")


def plants_from_args(args: argparse.Namespace) -> list[plants.Plant]:
    """The plants the flags name, for a sweep (``roa``): one parameter may be a comma list
    ``--gamma 3,4,5`` (or ``--beta-param a=1,2``), each value one plant; else the single plant
    of :func:`plant_from_args`."""
    lists = dict(_lists_given(args))
    blists = {k: v for k, v in beta_parameters(args).items() if isinstance(v, ParameterList)}
    if len(lists) + len(blists) > 1:
        names = [f"--{k.replace('_', '-')}" for k in lists] + [f"--beta-param {k}" for k in blists]
        raise InputError(f"one parameter may be a list, got {', '.join(names)}")
    if not lists and not blists:
        return [plant_from_args(args)]
    out = []
    if lists:
        (name, vals), = lists.items()
        for v in vals:
            one = argparse.Namespace(**(vars(args) | {name: v}))
            out.append(plant_from_args(one))
        return out
    (name, vals), = blists.items()
    others = [item for item in args.beta_params if str(item).partition("=")[0].strip() != name]
    for v in vals:
        one = argparse.Namespace(**(vars(args) | {"beta_params": others + [f"{name}={v!r}"]}))
        out.append(plant_from_args(one))
    return out


def family_from_args(args: argparse.Namespace):
    """The family range (:class:`workbench.operator.family.FamilyRange`) the plant flags name, or
    None when every parameter is a number.  At most one parameter may be a range."""
    _refuse_lists(args)
    ranges = _ranges_given(args)
    bparams = beta_parameters(args)
    branges = {k: v for k, v in bparams.items() if isinstance(v, ParameterRange)}
    if not ranges and not branges:
        return None
    if len(ranges) + len(branges) > 1:
        names = [f"--{k.replace('_', '-')}" for k in ranges] + [f"--beta-param {k}" for k in branges]
        raise InputError(f"one parameter may be a range, got {', '.join(names)}")
    from ..operator.family import FamilyRange

    if args.beta is not None:
        if ranges:
            raise InputError(f"--beta with --{next(iter(ranges)).replace('_', '-')} LO:HI: an expression's range is "
                             "over one of its own parameters (--beta-param NAME=LO:HI)")
        _refuse_other_families(args, "expression")
        (name, (lo, hi)), = branges.items()
        fixed = {k: v for k, v in bparams.items() if k != name}
        return FamilyRange("expression", name, lo, hi, tuple(fixed.items()), beta=args.beta)

    (name, (lo, hi)), = ranges.items()
    kind = args.plant or args._plant_default
    _refuse_other_families(args, kind)
    fam = plants.family(kind)
    fixed = {p.name: getattr(args, p.name) for p in fam.parameters
             if p.name != name and getattr(args, p.name, None) is not None}
    return FamilyRange(kind, name, lo, hi, tuple(fixed.items()))


def _refuse_other_families(args, kind: str) -> None:
    """A parameter flag of another family than ``kind`` is an error (--plant with --beta too)."""
    if kind == "expression" and args.plant is not None:
        raise InputError("give either --plant or --beta, not both")
    own = {p.name for p in plants.family(kind).parameters}
    for other in plants.FAMILIES.values():
        for prm in other.parameters:
            if prm.name not in own and other.name != "expression" and getattr(args, prm.name, None) is not None:
                raise InputError(f"--{prm.name.replace('_', '-')} belongs to the {other.name} family, "
                                 f"not to --plant {kind}" if kind != "expression" else
                                 f"--{prm.name.replace('_', '-')} belongs to the {other.name} family, not to --beta "
                                 "(give the formula's own parameters with --beta-param NAME=VALUE)")


def plant_from_args(args: argparse.Namespace) -> plants.Plant:
    """The plant the --plant/--beta arguments name; a parameter of another family is an error."""
    _refuse_lists(args)
    ranges = _ranges_given(args)
    if ranges:
        k = next(iter(ranges))
        raise InputError(f"--{k.replace('_', '-')} {ranges[k][0]:g}:{ranges[k][1]:g} is a range (a plant family): "
                         f"only {RANGE_COMMANDS} take one; give a single number here")
    if args.beta is not None:
        if args.plant is not None:
            raise InputError("give either --plant or --beta, not both")
        kind = "expression"
    else:
        kind = args.plant or args._plant_default
    fam = plants.family(kind)
    _refuse_other_families(args, kind)
    if kind == "expression":
        bparams = beta_parameters(args)
        for k, v in bparams.items():
            if isinstance(v, ParameterRange):
                raise InputError(f"--beta-param {k}={v[0]:g}:{v[1]:g} is a range (a plant family): only "
                                 f"{RANGE_COMMANDS} take one; give a single number here")
        try:
            return plants.expression(args.beta, bparams)
        except InputError as exc:
            raise InputError(f"--beta: {exc}") from None
    elif getattr(args, "beta_params", None):
        raise InputError("--beta-param needs --beta (the formula it is a parameter of)")
    return fam.build(**{p.name: getattr(args, p.name, None) for p in fam.parameters})


def plant_flags_given(args) -> bool:
    """Whether any plant flag (``--plant``, ``--beta`` or a family parameter) was given."""
    names = {prm.name for fam in plants.FAMILIES.values() for prm in fam.parameters if fam.name != "expression"}
    return args.plant is not None or args.beta is not None or any(getattr(args, n, None) is not None for n in names)


def _sidecar(model: str) -> dict:
    from ..operator.io import SIDECAR, read_json

    path = pathlib.Path(model)
    return read_json((path if path.is_dir() else path.parent) / SIDECAR, "model sidecar")


def checkpoint_plant(model: str, flag: str = "MODEL"):
    """The single plant a checkpoint was fitted for (its sidecar's ``plant.spec``), or None (a
    family network, or no plant recorded): then the command's plant flags decide."""
    side = _sidecar(model)
    spec = (side.get("plant") or {}).get("spec") if isinstance(side.get("plant"), dict) else None
    ranges = side.get("training_ranges") or {}
    single = all(isinstance(v, list) and len(v) == 2 and v[0] == v[1] for k, v in ranges.items() if k != "nu")
    if not isinstance(spec, str) or not single:
        return None
    try:
        return plants.from_spec(spec)
    except InputError as exc:
        raise InputError(f"{flag} {model!r}: the sidecar's plant spec {spec[:80]!r} is not valid ({exc})") from None


def checkpoint_family(model: str, flag: str = "MODEL"):
    """The family range a checkpoint was fitted for (its sidecar's ``family``), or None."""
    from ..operator.family import FAMILY_KEYS, FamilyRange

    fam = _sidecar(model).get("family")
    if not isinstance(fam, dict):
        return None
    return FamilyRange.from_json({k: fam.get(k) for k in FAMILY_KEYS if k != "beta" or k in fam},
                                 f"{flag} {model!r}: the sidecar's family")


def _checkpoint_plant_or_family(model: str, flag: str):
    """(plant, None) or (None, family) from a checkpoint's sidecar, or an InputError saying to give
    the plant flags."""
    fam = checkpoint_family(model, flag)
    if fam is not None:
        return None, fam
    plant = checkpoint_plant(model, flag)
    if plant is None:
        raise InputError(f"{flag} {model!r}: its sidecar records no single plant nor family range; give the plant "
                         "flags (--plant/--beta/...)")
    return plant, None


def deprecated(old: str, new: str) -> None:
    """The one-release deprecation message of an old flag spelling, on stderr (issue 43: the old
    spellings keep working for one release)."""
    print(f"[deprecated] {old} will be removed in the next release: use {new}", file=sys.stderr)


def require_smooth(plant: plants.Plant, B_nu: float) -> None:
    """A --beta plant must be C² on D = [0,1] × [−B_ν, B_ν] (the theorems' B̆ and K are sups of
    β's first and second derivatives): decided soundly by Arb enclosures of its jets on boxes
    (:func:`workbench.certify.enclose.kernel_general.require_c2`), else exit 3.  Plants of the
    closed-form families are smooth by construction."""
    if plant.name != "expression":
        return
    from ..certify.enclose.kernel_general import require_c2

    try:
        require_c2(plant.sympy_beta, float(B_nu))
    except InputError as exc:
        raise InputError(f"--beta: {exc}") from None


def parse_range(text: str, name: str) -> tuple[float, float]:
    """``LO:HI`` → (lo, hi), finite with lo < hi, or an InputError naming ``name``."""
    try:
        lo, hi = (float(v) for v in str(text).split(":"))
    except ValueError:
        raise InputError(f"{name} must be LO:HI with numbers, got {text!r} (write {name}=-1:1 when LO < 0)") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise InputError(f"{name} must satisfy LO < HI (finite), got {text!r}")
    return lo, hi


def positive_float(name: str, value: float) -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise InputError(f"{name} must be a positive finite number, got {value!r}")
    return float(value)


def _default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.bool_,)):
        return bool(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def print_json(obj) -> None:
    """One JSON object on stdout (the --json contract). Non-finite floats are refused."""
    sys.stdout.write(json.dumps(obj, default=_default, allow_nan=False) + "\n")


# ---------------------------------------------------------------------------
# Checks made before a long run: memory, output paths
# ---------------------------------------------------------------------------

PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")

# Refuse a run whose estimated memory exceeds this fraction of the memory available now.
MEMORY_FRACTION = 0.5


def available_memory() -> int:
    """Bytes of memory available now (MemAvailable; physical memory where that is unknown)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return 8 * 2**30


def _bytes(n: float) -> str:
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n / 1024:.3g} KiB"


def require_memory(what: str, nbytes: float) -> None:
    """InputError naming ``what`` (the arguments) when ``nbytes`` would not fit in memory."""
    avail = available_memory()
    if nbytes > MEMORY_FRACTION * avail:
        raise InputError(f"{what} needs about {_bytes(nbytes)} of memory; {_bytes(avail)} are available "
                         f"(at most {MEMORY_FRACTION:.0%} is used): reduce it")


def output_file(name: str, path: str | None, suffixes: tuple[str, ...] = ()) -> pathlib.Path | None:
    """Check, before any work, that ``path`` can be written as a file (its folder exists, it is
    not a folder nor any other non-regular file, the suffix is one of ``suffixes`` when given);
    InputError naming ``name``.  Write it with :mod:`workbench.atomic_write`."""
    if path is None:
        return None
    from ..atomic_write import refuse_non_regular

    p = pathlib.Path(path)
    if str(path) == "" or p.is_dir():
        raise InputError(f"{name} {str(path)!r} is a folder; expected a file path")
    refuse_non_regular(name, p)  # a FIFO, device or socket: open() would block or write into it
    parent = p.parent if str(p.parent) else pathlib.Path(".")
    if not parent.is_dir():
        raise InputError(f"{name} {str(path)!r}: folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise InputError(f"{name} {str(path)!r}: folder {str(parent)!r} is not writable")
    if suffixes and p.suffix.lower() not in suffixes:
        raise InputError(f"{name} {str(path)!r} must end in {' or '.join(suffixes)}")
    return p


def output_dir(name: str, path: str, must_be_new_or_dir: bool = True) -> pathlib.Path:
    """Check that ``path`` is a folder or can become one (nothing in the way); InputError naming ``name``."""
    p = pathlib.Path(path)
    if str(path) == "":
        raise InputError(f"{name} must be a folder path, got ''")
    if p.exists() and not p.is_dir():
        raise InputError(f"{name} {str(path)!r} exists and is not a folder")
    probe = p
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise InputError(f"{name} {str(path)!r}: {str(probe)!r} is a file, not a folder")
    if not os.access(probe, os.W_OK):
        raise InputError(f"{name} {str(path)!r}: {str(probe)!r} is not writable")
    return p
