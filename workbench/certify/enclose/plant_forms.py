"""The forms of a plant, and of a parameter box, that the enclosures take (issue 22).

* :func:`check_box` — a parameter box {name: (lo, hi)} for a plant's family, validated: the
  chebyshev (γ, A) and exponential (a₀, a₁, λ₀, λ₁) parameters (:data:`BOX_PARAMETERS`), and an
  expression's own (``--beta-param``);
* :func:`beta_family` — (family, params) in the form :func:`.beta.family_functions` and
  :func:`.beta_taylor.beta_nu_taylor` take, the boxed parameters as intervals;
* :func:`expression_box` — an expression's formula re-parsed with its boxed parameters as symbols.

A boxed parameter travels as Arb balls (β's functions, the polynomial β_P and tails of the kernel
series, the Arb network) and as float intervals (the Chebyshev branch-input path), so every
enclosure holds for each plant of the box by inclusion — sound, and as loose as interval
arithmetic over the parameter is (no correlation is kept).
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from ...errors import InputError
from ...plants import Plant


# family → the parameters that may be boxed (given as an interval; see :func:`check_box`)
BOX_PARAMETERS = {"chebyshev": ("gamma", "amplitude"), "exponential": ("a0", "a1", "lam0", "lam1")}


def check_box(plant: Plant, box) -> dict:
    """A parameter box {name: (lo, hi)} for ``plant``'s family, validated (None: {}).

    A boxed parameter is carried as an interval through every enclosure (β's Arb functions and
    float enclosures, the polynomial β_P of the kernel series, the branch input), each of which
    then holds for every plant of the box by inclusion; ``plant`` is the box's centre plant."""
    if not box:
        return {}
    allowed = BOX_PARAMETERS.get(plant.name, ())
    if plant.name == "expression":  # the formula's own parameters (--beta-param)
        allowed = tuple(k for k, _ in plant.params if k != "beta")
    out = {}
    for name, v in dict(box).items():
        if name not in allowed:
            raise InputError(f"a parameter box over {name!r} of the {plant.name} family is not enclosed "
                             f"(boxed parameters: {', '.join(f'{f}: {list(n)}' for f, n in BOX_PARAMETERS.items())}, "
                             "and an expression's own --beta-param names)")
        try:
            lo, hi = (float(e) for e in v)
        except (TypeError, ValueError):
            raise InputError(f"parameter box {name}: expected (lo, hi), got {v!r}") from None
        if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
            raise InputError(f"parameter box {name}: expected finite lo <= hi, got {v!r}")
        out[name] = (lo, hi)
    return out


def beta_family(plant: Plant, box=None) -> tuple[str, object]:
    """(family, params) in the form :func:`.enclose.beta.family_functions` takes, for a registered
    plant; ``box`` {name: (lo, hi)}: those parameters as intervals (a parameter box)."""
    p = dict(plant.params) | check_box(plant, box)
    val = (lambda v: v if isinstance(v, tuple) else float(v))
    if plant.name == "chebyshev":
        return "chebyshev", {"gamma": val(p["gamma"]), "amplitude": val(p["amplitude"])}
    if plant.name == "exponential":
        return "exponential", {k: val(p[k]) for k in ("a0", "a1", "lam0", "lam1")}
    if plant.sympy_beta is None:
        raise InputError(f"plant {plant.name!r} has no sympy form: no rigorous β enclosure")
    if plant.name == "expression" and box:
        template, bindings = expression_box(plant, box)
        return "expression", {"expr": template, "bindings": bindings}
    return "expression", plant.sympy_beta


def expression_box(plant: Plant, box) -> tuple:
    """(the formula with the boxed parameters as symbols — the others at their exact values —,
    {name: (lo, hi)}) of an expression plant and a parameter box."""
    from ...plants.expression import parse_beta

    box = check_box(plant, box)
    p = dict(plant.params)
    names = tuple(k for k in p if k != "beta")
    template = parse_beta(p["beta"], names)
    fixed = {sp.Symbol(k, real=True): sp.Rational(float(p[k])) for k in names if k not in box}
    return template.subs(fixed), box
