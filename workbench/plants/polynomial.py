"""β(x, ν) = Σ_{j=0}^{J} a_j(ν) x^j with affine coefficients a_j(ν) = c_j0 + c_j1 ν.

All derivatives are polynomials again:

    β_x  = Σ_j j a_j(ν) x^{j-1},     β_ν = Σ_j c_j1 x^j,     β_xν = Σ_j j c_j1 x^{j-1}.

A polynomial β is the case where the kernel's power series k = Σ_n κ_n x^n has an exact
recursion (∫₀ˣ (x-y)^i y^j dy = x^{i+j+1} i! j!/(i+j+1)!), which is what rigorous kernel
enclosures build on; with J = 0 it is the exponential family with λ = 0, k = -a e^{a x}.

Parameter ``coeffs``: the text ``"c00,c01;c10,c11;..."`` (one ``c_j0,c_j1`` pair per power
x^j, lowest power first), or a sequence of pairs.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import sympy as sp

from ..errors import InputError
from .base import NU, X, Parameter, Plant, PlantFamily, finite

MAX_DEGREE = 64


def parse_coeffs(coeffs) -> tuple[tuple[float, float], ...]:
    """``"c00,c01;c10,c11"`` or [(c00, c01), ...] → validated tuple of float pairs."""
    if isinstance(coeffs, str):
        rows = [r for r in coeffs.replace(" ", "").split(";") if r]
        pairs = [r.split(",") for r in rows]
    else:
        try:
            pairs = [list(p) for p in coeffs]
        except TypeError:
            raise InputError(f"coeffs must be 'c00,c01;c10,c11;...' or a list of (c_j0, c_j1) pairs, got {coeffs!r}") from None
    if not pairs:
        raise InputError("coeffs must hold at least one (c_j0, c_j1) pair")
    if len(pairs) > MAX_DEGREE + 1:
        raise InputError(f"coeffs: at most {MAX_DEGREE + 1} powers (degree ≤ {MAX_DEGREE}), got {len(pairs)}")
    out = []
    for j, p in enumerate(pairs):
        if len(p) != 2:
            raise InputError(f"coeffs: power x^{j} needs exactly two numbers c_{j}0,c_{j}1, got {p!r}")
        out.append((finite(f"coeffs[{j}][0]", p[0]), finite(f"coeffs[{j}][1]", p[1])))
    return tuple(out)


def format_coeffs(coeffs: Sequence[tuple[float, float]]) -> str:
    return ";".join(f"{float(c0)!r},{float(c1)!r}" for c0, c1 in coeffs)


def polynomial(coeffs) -> Plant:
    """β = Σ_j (c_j0 + c_j1 ν) x^j (see the module docstring)."""
    cs = parse_coeffs(coeffs)
    c0 = np.array([c[0] for c in cs])
    c1 = np.array([c[1] for c in cs])
    J = len(cs) - 1
    powers = np.arange(J + 1)

    def _poly(coef_of_nu, x, nu, deriv):
        # Σ_j coef_j(ν) d^deriv/dx^deriv x^j, Horner in x
        x = np.asarray(x, dtype=float)
        nu = np.asarray(nu, dtype=float)
        out = np.zeros(np.broadcast_shapes(x.shape, nu.shape))
        for j in range(J, deriv - 1, -1):
            fall = float(np.prod(np.arange(j - deriv + 1, j + 1))) if deriv else 1.0
            out = out * x + fall * coef_of_nu(j, nu)
        return out

    a = lambda j, nu: c0[j] + c1[j] * nu  # noqa: E731
    da = lambda j, nu: c1[j] + 0.0 * nu  # noqa: E731

    def beta(x, nu):
        return _poly(a, x, nu, 0)

    def beta_x(x, nu):
        return _poly(a, x, nu, 1)

    def beta_nu(x, nu):
        return _poly(da, x, nu, 0)

    def beta_xnu(x, nu):
        return _poly(da, x, nu, 1)

    F = sp.Float
    expr = sp.Add(*[(F(c0[j]) + F(c1[j]) * NU) * X ** int(powers[j]) for j in range(J + 1)])
    return Plant(
        name="polynomial",
        params=(("coeffs", format_coeffs(cs)),),
        _beta=beta,
        _beta_x=beta_x,
        _beta_nu=beta_nu,
        _beta_xnu=beta_xnu,
        sympy_beta=expr,
    )


FAMILY = PlantFamily(
    name="polynomial",
    summary="β = Σ_j (c_j0 + c_j1 ν) x^j",
    parameters=(Parameter("coeffs", "1,0.5", "'c00,c01;c10,c11;...' = Σ_j (c_j0 + c_j1 ν) x^j",
                          kind="text"),),
    make=lambda coeffs: polynomial(coeffs),
    parse_spec=lambda rest: {"coeffs": rest},
    format_spec=lambda params: format_coeffs(parse_coeffs(params["coeffs"])),
    spec_usage="polynomial:c00,c01;c10,c11;...",
)
