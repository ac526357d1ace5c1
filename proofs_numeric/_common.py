"""Shared objects of the claim checks: seeded plants from several families, kernels with
pointwise error estimates, and small quadratures on the grid x_i = i/n."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from workbench import kernels, plants
from workbench.bounds import estimate_bounds

SEED = 20240611
PAPER = ("chebyshev γ=3", 0.1)  # the paper's plant and scheduling range


@dataclass(frozen=True)
class Case:
    """One plant on one scheduling range [-B_ν, B_ν]."""

    name: str
    plant: object
    B_nu: float


def _random_expression(rng) -> str:
    a, b, c = rng.uniform(0.5, 2.0), rng.uniform(-1.5, 1.5), rng.uniform(0.5, 3.0)
    d, e = rng.uniform(-1, 1), rng.uniform(-1, 1)
    return f"({a:.3f}+{d:.3f}*nu)*exp({b:.3f}*x) + {e:.3f}*sin({c:.3f}*x + nu)"


@lru_cache(maxsize=None)
def cases(quick: bool) -> tuple[Case, ...]:
    """The paper's plant first, then one seeded plant of each other family."""
    rng = np.random.default_rng(SEED)
    out = [Case("chebyshev γ=3", plants.chebyshev(3.0), 0.1)]
    out.append(Case("chebyshev γ=5", plants.chebyshev(5.0), 0.1))
    a0, a1 = rng.uniform(0.5, 2.0), rng.uniform(-1, 1)
    l0, l1 = rng.uniform(-2, 1), rng.uniform(-1, 1)
    out.append(Case(f"exponential a=({a0:.2f},{a1:.2f}) λ=({l0:.2f},{l1:.2f})", plants.exponential(a0, a1, l0, l1), 0.5))
    coeffs = tuple((float(rng.uniform(-2, 2)), float(rng.uniform(-1, 1))) for _ in range(4))
    out.append(Case("polynomial (seeded, degree 3)", plants.polynomial(coeffs), 0.5))
    text = _random_expression(rng)
    out.append(Case(f"expression {text}", plants.expression(text), 0.3))
    if not quick:
        out.append(Case("chebyshev γ=4 A=2", plants.chebyshev(4.0, 2.0), 0.2))
        text2 = _random_expression(rng)
        out.append(Case(f"expression {text2}", plants.expression(text2), 0.3))
    return tuple(out)


@lru_cache(maxsize=None)
def bounds_of(case: Case, quick: bool):
    return estimate_bounds(case.plant, case.B_nu, nx=201 if quick else 801, nnu=41 if quick else 201)


@lru_cache(maxsize=None)
def constants_of(case: Case, quick: bool, approach: str, variant: str = "printed", c: float = 1.0):
    """The constants engine at the plant's B̆ (``bounds_of``) and B_ν."""
    from workbench.constants import constants

    return constants(approach, c, bounds_of(case, quick).upper, case.B_nu, variant)


@dataclass(frozen=True)
class PointKernel:
    """Kernel quantities on x_i = i/n (rows: ν), each with a pointwise error estimate."""

    x: np.ndarray
    nus: np.ndarray
    values: dict
    errors: dict


_ROUND = 1e-13


def point_kernel(plant, nus, n: int, quantities=kernels.QUANTITIES) -> PointKernel:
    """Trapezoid solutions on n and 2n; value = Richardson extrapolation on the n-grid,
    error = |extrapolated - fine| (the fine grid's own error, a safe over-estimate of the
    extrapolated one) + a rounding floor: 1e-13·max|q| away from x = 0, 8 ulp of the value
    at x = 0 (there every quantity is its boundary value, k(0) = -β(0), k_ν(0) = -β_ν(0),
    computed without any convolution)."""
    nus = np.atleast_1d(np.asarray(nus, float))
    coarse = kernels.solve_kernel(plant, nus, n, method="fft", quantities=tuple(quantities))
    fine = kernels.solve_kernel(plant, nus, 2 * n, method="fft", quantities=tuple(quantities))
    values, errors = {}, {}
    for q in quantities:
        c, f = getattr(coarse, q), getattr(fine, q)[:, ::2]
        r = f + (f - c) / 3.0
        scale = max(1.0, float(np.max(np.abs(r))))
        err = np.abs(r - f) + _ROUND * scale
        err[:, 0] = np.abs(r[:, 0] - f[:, 0]) + 8 * np.finfo(float).eps * np.abs(r[:, 0])
        values[q], errors[q] = r, err
    return PointKernel(coarse.x, nus, values, errors)


def l2(f, h: float, axis=-1):
    """∫₀¹ f² by the trapezoid rule on a uniform grid."""
    f = np.asarray(f)
    w = np.full(f.shape[axis], h)
    w[0] = w[-1] = h / 2
    return np.tensordot(f**2, w, axes=([axis], [0]))


def conv(a, b, h):
    """(a∗b)(x_i) = ∫₀^{x_i} a(x_i - y) b(y) dy, trapezoid rule."""
    return kernels.trapezoid_convolution(np.atleast_2d(a), np.atleast_2d(b), h)
