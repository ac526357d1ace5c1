"""β(x, ν) = Σ_{j=0}^{J} a_j(ν) x^j with polynomial coefficients a_j(ν) = Σ_q c_jq ν^q (any degree).

All derivatives are polynomials again:

    β_x  = Σ_j j a_j(ν) x^{j-1},     β_ν = Σ_j a_j'(ν) x^j,     β_xν = Σ_j j a_j'(ν) x^{j-1}.

A polynomial β is the case where the kernel's power series k = Σ_n κ_n x^n has an exact
recursion (∫₀ˣ (x-y)^i y^j dy = x^{i+j+1} i! j!/(i+j+1)!), which is what rigorous kernel
enclosures build on; with J = 0 it is the exponential family with λ = 0, k = -a e^{a x}.

Parameter ``coeffs``: the text ``"c00,c01;c10,c11,c12;..."`` (one row ``c_j0,c_j1,...`` per power
x^j, lowest power first, each row the coefficients of a_j(ν) = c_j0 + c_j1 ν + c_j2 ν² + …, lowest
first; rows may differ in length), or a sequence of such rows.  A row of one number is a constant.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import sympy as sp

from ..errors import InputError
from .base import NU, X, Parameter, Plant, PlantFamily, finite

MAX_DEGREE = 64
MAX_NU_DEGREE = 32


def parse_coeffs(coeffs) -> tuple[tuple[float, ...], ...]:
    """``"c00,c01;c10,c11,c12"`` or [(c00, c01), ...] → validated tuple of float rows (one per power of x)."""
    if isinstance(coeffs, str):
        rows = [r for r in coeffs.replace(" ", "").split(";") if r]
        pairs = [r.split(",") for r in rows]
    else:
        try:
            pairs = [list(p) for p in coeffs]
        except TypeError:
            raise InputError(f"coeffs must be 'c00,c01;c10,c11;...' or a list of (c_j0, c_j1, ...) rows, got {coeffs!r}") from None
    if not pairs:
        raise InputError("coeffs must hold at least one row (c_j0, c_j1, ...)")
    if len(pairs) > MAX_DEGREE + 1:
        raise InputError(f"coeffs: at most {MAX_DEGREE + 1} powers (degree ≤ {MAX_DEGREE}), got {len(pairs)}")
    out = []
    for j, p in enumerate(pairs):
        if not 1 <= len(p) <= MAX_NU_DEGREE + 1:
            raise InputError(f"coeffs: power x^{j} needs 1 to {MAX_NU_DEGREE + 1} numbers c_{j}0,c_{j}1,... "
                             f"(the coefficients of a_{j}(ν), lowest power first), got {p!r}")
        out.append(tuple(finite(f"coeffs[{j}][{q}]", v) for q, v in enumerate(p)))
    return tuple(out)


def format_coeffs(coeffs: Sequence[Sequence[float]]) -> str:
    return ";".join(",".join(repr(float(c)) for c in row) for row in coeffs)


def polynomial(coeffs) -> Plant:
    """β = Σ_j (Σ_q c_jq ν^q) x^j (see the module docstring)."""
    cs = parse_coeffs(coeffs)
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

    def a(j, nu):
        out = 0.0 * nu
        for c in reversed(cs[j]):
            out = out * nu + c
        return out

    def da(j, nu):
        out = 0.0 * nu
        for q in range(len(cs[j]) - 1, 0, -1):
            out = out * nu + q * cs[j][q]
        return out

    def beta(x, nu):
        return _poly(a, x, nu, 0)

    def beta_x(x, nu):
        return _poly(a, x, nu, 1)

    def beta_nu(x, nu):
        return _poly(da, x, nu, 0)

    def beta_xnu(x, nu):
        return _poly(da, x, nu, 1)

    F = sp.Float
    expr = sp.Add(*[sp.Add(*[F(c) * NU**q for q, c in enumerate(cs[j])]) * X ** int(powers[j]) for j in range(J + 1)])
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
    summary="β = Σ_j (c_j0 + c_j1 ν + c_j2 ν² + …) x^j",
    parameters=(Parameter("coeffs", "1,0.5", "'c00,c01;c10,c11,c12;...' = Σ_j (Σ_q c_jq ν^q) x^j",
                          kind="text"),),
    make=lambda coeffs: polynomial(coeffs),
    parse_spec=lambda rest: {"coeffs": rest},
    format_spec=lambda params: format_coeffs(parse_coeffs(params["coeffs"])),
    spec_usage="polynomial:c00,c01;c10,c11;...",
)
