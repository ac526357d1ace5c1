"""Cross-check of the constants engine: Arb vs mpmath (60 digits) vs CasADi (log domain).

Three evaluators of the same sympy chains; they must agree (the mpmath value inside the Arb
ball, CasADi's ln X within 1e-8 relative).  A separate module because it needs both the
exact API (``api``) and the CasADi functions (``casadi_``), which themselves build on ``api``.
"""

from __future__ import annotations

from typing import Mapping

import mpmath

from ..errors import InputError
from .api import chain_for, check_inputs, constants
from .casadi_ import log_values
from .chain import BOUND_NAMES
from .evaluate import run_mpmath


def cross_check(approach: str, c, bounds, B_nu, variant: str = "printed", sups: Mapping | None = None) -> dict:
    """Arb vs mpmath (60 digits) vs CasADi (double, log domain) for every constant.

    Returns {"mpmath_in_enclosure": bool, "max_rel_log_casadi": float, "worst": name}: the
    mpmath value must lie in the Arb ball (widened by 1e-50 relative) and CasADi's ln X
    must match mpmath's within 1e-8 relative (the issue's tolerance).
    """
    r = constants(approach, c, bounds, B_nu, variant, sups)
    numbers = check_inputs(approach, c, bounds, B_nu, variant, sups)
    mp_vals, failure = run_mpmath(chain_for(approach, variant, sups is not None), numbers)
    if r.failure is not None or failure is not None:
        raise InputError(f"cross_check needs a chain that evaluates: {(r.failure or failure).message()}")
    lv = log_values(approach, float(numbers["c"]), [float(numbers[n]) for n in BOUND_NAMES], float(numbers["B_nu"]),
                    variant, None if sups is None else {k: float(v) for k, v in sups.items()})
    inside, worst, worst_name = True, 0.0, ""
    with mpmath.workdps(60):
        for name, ball in r.balls.items():
            mid = mpmath.mpf(ball.mid().str(60, radius=False, more=True))
            rad = mpmath.mpf(ball.rad().str(20, radius=False, more=True))
            if abs(mp_vals[name] - mid) > rad + abs(mid) * mpmath.mpf(10) ** -50:
                inside = False
            ln = float(mpmath.log(mp_vals[name]))
            rel = abs(lv[name] - ln) / max(1.0, abs(ln))
            if rel > worst:
                worst, worst_name = rel, name
    return {"mpmath_in_enclosure": inside, "max_rel_log_casadi": worst, "worst": worst_name}
