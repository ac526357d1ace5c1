"""``constants(approach, c, bounds, B_nu, variant, sups)``: the exact constants of a theorem.

See ``full_kernel`` (Theorem 3) and ``gain_only`` (Theorem 5) for the formulas, and
``evaluate`` for the ball arithmetic.  Inputs may be floats (taken exactly) or decimal
strings (enclosed in a ball, so "7.85398" means exactly 7.85398).
"""

from __future__ import annotations

import math
from typing import Mapping



from ..errors import InputError
from . import full_kernel, gain_only
from .chain import APPROACHES, BOUND_NAMES, SUP_NAMES, VARIANTS, Chain
from ..balls import decimal_string, enclosure_strings, log10_of
from ..bounds import BetaBounds
from .evaluate import run_arb
from .result import ConstantValue, Constants


def _number(name: str, v, *, positive: bool = True) -> float | str:
    """Validate one scalar input: a finite positive float or decimal string."""
    if isinstance(v, bool):
        raise InputError(f"{name} must be a positive finite number, got {v!r}")
    if isinstance(v, str):
        try:
            f = float(v)
        except ValueError:
            raise InputError(f"{name} must be a positive finite number, got {v!r}") from None
        keep = v.strip()
    else:
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise InputError(f"{name} must be a positive finite number, got {v!r}") from None
        keep = f
    if not math.isfinite(f) or (positive and not f > 0):
        raise InputError(f"{name} must be a positive finite number, got {v!r}")
    return keep


def chain_for(approach: str, variant: str = "printed", with_sups: bool = False) -> Chain:
    if approach not in APPROACHES:
        raise InputError(f"approach must be one of {', '.join(APPROACHES)}, got {approach!r}")
    if variant not in VARIANTS:
        raise InputError(f"variant must be one of {', '.join(VARIANTS)}, got {variant!r}")
    module = full_kernel if approach == "full-kernel" else gain_only
    return module.chain(variant, with_sups)


def check_inputs(approach, c, bounds, B_nu, variant, sups) -> dict:
    """Validate and collect the inputs as name → float or decimal string."""
    chain_for(approach, variant)  # validates approach / variant
    cc = _number("c", c)
    if hasattr(bounds, "upper"):  # a workbench.bounds.Bounds
        bounds = bounds.upper
    if isinstance(bounds, Mapping):  # beta_bounds as JSON writes it: {B_beta, B_beta_nu, B_beta_x, B_beta_xnu}
        if set(bounds) != set(BOUND_NAMES):
            raise InputError(f"bounds as a mapping must have exactly the keys {', '.join(BOUND_NAMES)}, got {sorted(bounds)}")
        bounds = tuple(bounds[n] for n in BOUND_NAMES)
    if approach == "gain-only" and float(cc) < 1:
        raise InputError(f"c must be ≥ 1 for the gain-only approach (Lemma 8 `lemma:lyap_loc_estimate_pbc`), got {c!r}")
    if isinstance(bounds, (str, bytes)) or not hasattr(bounds, "__len__") or len(bounds) != 4:
        raise InputError(f"bounds must be the 4 numbers (B_beta, B_beta_nu, B_beta_x, B_beta_xnu), got {bounds!r}")
    numbers = {"c": cc, "B_nu": _number("B_nu", B_nu)}
    for name, v in zip(BOUND_NAMES, bounds):
        numbers[name] = _number(f"bounds[{name}]", v)
    if sups is not None:
        if variant != "tightened":
            raise InputError(f"sups are only used by variant 'tightened', got variant {variant!r}")
        if not isinstance(sups, Mapping) or set(sups) != set(SUP_NAMES):
            got = sorted(sups) if isinstance(sups, Mapping) else type(sups).__name__
            raise InputError(f"sups must be a mapping with exactly the keys {', '.join(SUP_NAMES)}, got {got}")
        for k in SUP_NAMES:
            numbers[f"sup_{k}"] = _number(f"sups[{k}]", sups[k])
    return numbers


def constants(approach: str, c, bounds, B_nu, variant: str = "printed", sups: Mapping | None = None) -> Constants:
    """Every constant of Theorem 3 (``full-kernel``) or Theorem 5 (``gain-only``).

    Exact: each constant is an Arb ball evaluated until its decimal value is correct; a
    formula that cannot be evaluated (negative radicand, ...) is returned with
    ``result.failure`` set, never as NaN.

    Parameters
    ----------
    approach : {"full-kernel", "gain-only"}
    c : float or str
        The decay rate (a decimal string is read exactly).
    bounds : sequence of 4 float or str, or mapping
        B̆ = (B_β, B_βν, B_βx, B_βxν), e.g. ``estimate_bounds(plant, B_nu).upper`` (a
        :class:`~workbench.bounds.BetaBounds`), or the ``beta_bounds`` object of a JSON output
        ``{"B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu"}``.
    B_nu : float or str
        Half-width of the scheduling range.
    variant : {"printed", "corrected", "tightened"}, optional
        The formulas as printed in the paper, corrected, or tightened with measured sups.
    sups : mapping, optional
        ``tightened`` only: {"k", "k_nu", "k_x", "k_xnu", "l", "l_nu"} → sup-norm (solver
        error included).

    Returns
    -------
    Constants
        ``result.eps_star``, ``result.Omega0``, ``result.R0``, ... each with ``value``
        (decimal string), ``log10`` and an enclosure; ``result.ok`` is False if a step failed.

    Raises
    ------
    InputError
        (a ``ValueError``) on a bad approach, variant, c, bound or sup.
    """
    numbers = check_inputs(approach, c, bounds, B_nu, variant, sups)
    chain = chain_for(approach, variant, sups is not None)
    balls, failure, prec = run_arb(chain, numbers)
    values = {}
    for step in chain.steps:
        if step.name not in balls:
            continue
        x = balls[step.name]
        lo, hi = enclosure_strings(x)
        values[step.name] = ConstantValue(
            name=step.name, value=decimal_string(x), log10=log10_of(x), lower=lo, upper=hi,
            eq=step.eq, doc=step.doc, latex=step.latex(), correct_bits=int(x.rel_accuracy_bits()),
        )
    return Constants(
        approach=approach, variant=variant, c=float(numbers["c"]), B_nu=float(numbers["B_nu"]),
        beta_bounds=BetaBounds(*(float(numbers[n]) for n in BOUND_NAMES)),
        sups=None if sups is None else {k: float(sups[k]) for k in SUP_NAMES},
        values=values, failure=failure, precision_bits=prec, order=chain.names, balls=balls,
    )
