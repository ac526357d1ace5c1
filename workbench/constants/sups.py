"""Measured sup-norms of the exact kernel quantities, for the ``tightened`` variant.

    sup over [0,1] × [-B_ν, B_ν] of |k|, |k_ν|, |k_x|, |k_xν|    (kernel solver, Romberg ``reference``)
    sup|l| = B_β,  sup|l_ν| = B_βν                               (exact: l = -β, from k = -β + β∗k)

The kernel is solved on two nested grids (n, m) and (2n, 2m-1) in (x, ν).  Each sup is
the larger grid maximum plus: the change between the two grids (what the grid still
misses), the solver's error estimate, and, for *every* quantity q, the first-order margin
between grid points (mean value theorem: the true maximiser is within h/2 in x and Δν/2 in
ν of a grid point of the fine grid, so sup|q| ≤ grid max + h/2·sup|∂_x q| + Δν/2·sup|∂_ν q|).
The derivative sups are the solved quantities where they exist (∂_x k = k_x, ∂_ν k = k_ν,
∂_ν k_x = ∂_x k_ν = k_xν) and, for k_xx, k_νν, k_xxν, k_xνν, the largest difference quotient
of the fine grid.  (Before issue 19 k_x and k_xν had no margin and k_ν none in ν: sup|k_xν|
for the Chebyshev plant γ = 3, B_ν = 0.1 came out 151.41297, below the true 151.41362.)

These are upper *estimates*, not enclosures: the solver's error and the difference quotients
are estimates.  Where a proof needs the sups, ``workbench certify --variant tightened`` takes
them from the rigorous kernel enclosure instead (:mod:`workbench.certify.enclose.kernel`).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..bounds import estimate_bounds
from ..kernels import solve_kernel

KERNEL_QUANTITIES = ("k", "k_nu", "k_x", "k_xnu")


def _quotient(F: np.ndarray, step: float, axis: int) -> float:
    """The largest |difference quotient| of the grid values F along ``axis`` (0 if one point)."""
    if F.shape[axis] < 2 or step <= 0:
        return 0.0
    return float(np.max(np.abs(np.diff(F, axis=axis)))) / step


def measured_sups(plant, B_nu, n: int = 128, m: int = 41) -> dict[str, float]:
    """{"k", "k_nu", "k_x", "k_xnu", "l", "l_nu"} → measured sup-norm: an upper estimate (grid
    maximum + grid change + solver error + a first-order margin between grid points, for every
    quantity; see the module docstring)."""
    if not (isinstance(B_nu, (int, float)) and math.isfinite(B_nu) and B_nu > 0):
        raise InputError(f"B_nu must be a positive finite number, got {B_nu!r}")
    if not (isinstance(n, int) and n >= 8):
        raise InputError(f"n must be an integer ≥ 8, got {n!r}")
    if not (isinstance(m, int) and m >= 3):
        raise InputError(f"m must be an integer ≥ 3, got {m!r}")
    coarse = solve_kernel(plant, np.linspace(-B_nu, B_nu, m), n, method="reference", quantities=KERNEL_QUANTITIES)
    fine = solve_kernel(plant, np.linspace(-B_nu, B_nu, 2 * m - 1), 2 * n, method="reference",
                        quantities=KERNEL_QUANTITIES)
    h, dnu = 1.0 / (2 * n), 2.0 * B_nu / (2 * m - 2)  # the fine grid's spacings
    base = {}
    for q in KERNEL_QUANTITIES:
        a, b = coarse.sup(q), fine.sup(q)
        base[q] = max(a, b) + abs(b - a) + float(fine.error_estimate.get(q, 0.0))
    # sup|∂_x q|, sup|∂_ν q|: solved quantities where they exist, else difference quotients
    d_x = {"k": base["k_x"], "k_nu": base["k_xnu"], "k_x": _quotient(fine.k_x, h, axis=1),
           "k_xnu": _quotient(fine.k_xnu, h, axis=1)}
    d_nu = {"k": base["k_nu"], "k_nu": _quotient(fine.k_nu, dnu, axis=0), "k_x": base["k_xnu"],
            "k_xnu": _quotient(fine.k_xnu, dnu, axis=0)}
    out = {q: base[q] + h / 2 * d_x[q] + dnu / 2 * d_nu[q] for q in KERNEL_QUANTITIES}
    b = estimate_bounds(plant, B_nu)
    out["l"] = b.upper[0]
    out["l_nu"] = b.upper[1]
    return {k: float(out[k]) for k in ("k", "k_nu", "k_x", "k_xnu", "l", "l_nu")}
