"""Argument helpers shared by sub-commands (plant selection, JSON output)."""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from .. import plants


def add_plant_arguments(parser: argparse.ArgumentParser, default: str | None = "chebyshev") -> None:
    """--plant chebyshev|exponential with its parameters, or --beta EXPRESSION."""
    g = parser.add_argument_group("plant")
    g.add_argument("--plant", choices=["chebyshev", "exponential"], default=None,
                   help=f"recirculation family (default: {default}; ignored with --beta)")
    g.add_argument("--gamma", type=float, default=3.0, help="Chebyshev γ (default 3)")
    g.add_argument("--amplitude", type=float, default=5.0, help="Chebyshev amplitude A (default 5)")
    g.add_argument("--a0", type=float, default=1.0, help="exponential: a(ν) = a0 + a1 ν")
    g.add_argument("--a1", type=float, default=0.5)
    g.add_argument("--lam0", type=float, default=-1.0, help="exponential: λ(ν) = lam0 + lam1 ν")
    g.add_argument("--lam1", type=float, default=1.0)
    g.add_argument("--beta", default=None, metavar="EXPR",
                   help='β as a sympy expression in x and nu, e.g. "(1+0.5*nu)*exp((-1+nu)*x)"')
    parser.set_defaults(_plant_default=default)


def plant_from_args(args: argparse.Namespace) -> plants.Plant:
    if args.beta is not None:
        if args.plant is not None:
            raise ValueError("give either --plant or --beta, not both")
        return plants.expression(args.beta)
    kind = args.plant or args._plant_default
    if kind == "chebyshev":
        return plants.chebyshev(args.gamma, args.amplitude)
    if kind == "exponential":
        return plants.exponential(args.a0, args.a1, args.lam0, args.lam1)
    raise ValueError(f"--plant must be chebyshev or exponential, got {kind!r}")


def positive_float(name: str, value: float) -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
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
