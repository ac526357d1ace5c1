"""Measured sup-norms of the exact kernel quantities, for the ``tightened`` variant.

    sup over [0,1] × [-B_ν, B_ν] of |k|, |k_ν|, |k_x|, |k_xν|    (kernel solver, Romberg ``reference``)
    sup|l| = B_β,  sup|l_ν| = B_βν                               (exact: l = -β, from k = -β + β∗k)

The kernel is solved on two nested grids (n, m) and (2n, 2m-1) in (x, ν).  Each sup is
the larger grid maximum plus: the change between the two grids (what the grid still
misses), the solver's error estimate, and, where the derivative is itself computed, the
first-order margin between grid points (h/2·sup|k_x| + Δν/2·sup|k_ν| for k,
h/2·sup|k_xν| for k_ν).  These are careful estimates, not enclosures.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..bounds import estimate_bounds
from ..kernels import solve_kernel

KERNEL_QUANTITIES = ("k", "k_nu", "k_x", "k_xnu")


def measured_sups(plant, B_nu, n: int = 128, m: int = 41) -> dict[str, float]:
    """{"k", "k_nu", "k_x", "k_xnu", "l", "l_nu"} → measured sup-norm (errors included)."""
    if not (isinstance(B_nu, (int, float)) and math.isfinite(B_nu) and B_nu > 0):
        raise InputError(f"B_nu must be a positive finite number, got {B_nu!r}")
    if not (isinstance(n, int) and n >= 8):
        raise InputError(f"n must be an integer ≥ 8, got {n!r}")
    if not (isinstance(m, int) and m >= 3):
        raise InputError(f"m must be an integer ≥ 3, got {m!r}")
    coarse = solve_kernel(plant, np.linspace(-B_nu, B_nu, m), n, method="reference", quantities=KERNEL_QUANTITIES)
    fine = solve_kernel(plant, np.linspace(-B_nu, B_nu, 2 * m - 1), 2 * n, method="reference",
                        quantities=KERNEL_QUANTITIES)
    h, dnu = 1.0 / (2 * n), 2.0 * B_nu / (2 * m - 2)
    out = {}
    for q in KERNEL_QUANTITIES:
        a, b = coarse.sup(q), fine.sup(q)
        out[q] = max(a, b) + abs(b - a) + float(fine.error_estimate.get(q, 0.0))
    out["k"] += h / 2 * out["k_x"] + dnu / 2 * out["k_nu"]
    out["k_nu"] += h / 2 * out["k_xnu"]
    b = estimate_bounds(plant, B_nu)
    out["l"] = b.upper[0]
    out["l_nu"] = b.upper[1]
    return {k: float(out[k]) for k in ("k", "k_nu", "k_x", "k_xnu", "l", "l_nu")}
