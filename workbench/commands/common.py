"""Argument helpers shared by sub-commands (plant selection, JSON output)."""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from ..errors import InputError
from .. import plants


def add_plant_arguments(parser: argparse.ArgumentParser, default: str | None = "chebyshev") -> None:
    """--plant FAMILY with every registered family's parameters, or --beta EXPRESSION."""
    g = parser.add_argument_group("plant")
    choices = [name for name in plants.FAMILIES if name != "expression"]
    g.add_argument("--plant", choices=choices, default=None,
                   help=f"recirculation family (default: {default}; ignored with --beta)")
    for fam in plants.FAMILIES.values():
        for prm in fam.parameters:
            if fam.name == "expression":
                continue
            kind = float if prm.kind == "float" else str
            g.add_argument(f"--{prm.name.replace('_', '-')}", dest=prm.name, type=kind, default=None,
                           help=f"{fam.name}: {prm.help}" + (f" (default {prm.default})" if prm.default is not None else ""))
    g.add_argument("--beta", default=None, metavar="EXPR",
                   help='β as a sympy expression in x and nu, e.g. "(1+0.5*nu)*exp((-1+nu)*x)"')
    parser.set_defaults(_plant_default=default)


def plant_from_args(args: argparse.Namespace) -> plants.Plant:
    """The plant the --plant/--beta arguments name; a parameter of another family is an error."""
    if args.beta is not None:
        if args.plant is not None:
            raise InputError("give either --plant or --beta, not both")
        kind = "expression"
    else:
        kind = args.plant or args._plant_default
    fam = plants.family(kind)
    own = {p.name for p in fam.parameters}
    for other in plants.FAMILIES.values():
        for prm in other.parameters:
            if prm.name not in own and other.name != "expression" and getattr(args, prm.name, None) is not None:
                raise InputError(f"--{prm.name.replace('_', '-')} belongs to the {other.name} family, "
                                 f"not to --plant {kind}")
    if kind == "expression":
        return plants.expression(args.beta)
    return fam.build(**{p.name: getattr(args, p.name, None) for p in fam.parameters})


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
