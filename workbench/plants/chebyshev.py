"""The paper's plant (Section X): β = A cos((γ+ν) arccos x), A = 5.

With θ = arccos x and m = γ + ν,

    β_x  = A m sin(mθ) / sin θ,                 β_x(1, ν)  = A m²,
    β_ν  = -A θ sin(mθ),
    β_xν = A [sin(mθ) + mθ cos(mθ)] / sin θ,     β_xν(1, ν) = 2 A m.

The quotients have removable singularities at x = 1 (θ = 0); they are evaluated by their
Taylor series in θ there, so no NaN or inf appears anywhere on [0, 1].
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from ..errors import InputError
from .base import NU, X, Array, Parameter, Plant, PlantFamily, finite

# Below this θ the quotients sin(mθ)/sin θ are taken from their Taylor series:
# the series' truncation error is O(θ⁴ m⁵) ≲ 1e-20 for |m| ≤ 1e3, far below rounding.
_THETA_SERIES = 1e-6

# Compiled simulator code (workbench.simulate._compiled.BETA_CHEBYSHEV).
COMPILED_CODE = 0


def _quotients(m: Array, theta: Array, s: Array, c: Array) -> tuple[Array, Array]:
    """sin(mθ)/sin θ and mθ cos(mθ)/sin θ from s = sin(mθ), c = cos(mθ); both → m at θ = 0.

    Below ``_THETA_SERIES`` the Taylor series in θ replaces the 0/0 quotient.
    """
    small = theta < _THETA_SERIES
    inv_sin = 1.0 / np.sin(np.where(small, 1.0, theta))
    t2 = theta * theta
    ratio = np.where(small, m * (1.0 - (m * m - 1.0) * t2 / 6.0), s * inv_sin)
    tcos = np.where(small, m * (1.0 - (3.0 * m * m - 1.0) * t2 / 6.0), m * theta * c * inv_sin)
    return ratio, tcos


def chebyshev(gamma: float, amplitude: float = 5.0) -> Plant:
    """The paper's recirculation β(x, ν) = A cos((γ+ν) arccos x) (Section X, A = 5)."""
    gamma = finite("gamma", gamma)
    amplitude = finite("amplitude", amplitude)
    A = amplitude

    def beta(x, nu):
        return A * np.cos((gamma + nu) * np.arccos(x))

    def beta_x(x, nu):
        th = np.arccos(x)
        m = gamma + nu
        ratio, _ = _quotients(m, th, np.sin(m * th), 0.0)
        return A * m * ratio

    def beta_nu(x, nu):
        th = np.arccos(x)
        return -A * th * np.sin((gamma + nu) * th)

    def beta_xnu(x, nu):
        th = np.arccos(x)
        m = gamma + nu
        mth = m * th
        ratio, tcos = _quotients(m, th, np.sin(mth), np.cos(mth))
        return A * (ratio + tcos)

    def fused(x, nu):
        th = np.arccos(x)  # (1, N)
        m = gamma + nu  # (M, 1)
        mth = m * th
        s, c = np.sin(mth), np.cos(mth)
        ratio, tcos = _quotients(m, th, s, c)
        return {
            "beta": A * c,
            "beta_x": A * m * ratio,
            "beta_nu": -A * th * s,
            "beta_xnu": A * (ratio + tcos),
        }

    return Plant(
        name="chebyshev",
        params=(("gamma", gamma), ("amplitude", amplitude)),
        _beta=beta,
        _beta_x=beta_x,
        _beta_nu=beta_nu,
        _beta_xnu=beta_xnu,
        _fused_samples=fused,
        sympy_beta=sp.Float(A) * sp.cos((sp.Float(gamma) + NU) * sp.acos(X)) if A != 0 else sp.Integer(0),
    )


def _parse(rest: str) -> dict:
    parts = [p for p in rest.split(":") if p]
    if not 1 <= len(parts) <= 2:
        raise InputError(f"plant spec 'chebyshev:{rest}': expected chebyshev:GAMMA[:AMPLITUDE]")
    out = {"gamma": finite("gamma", parts[0])}
    if len(parts) == 2:
        out["amplitude"] = finite("amplitude", parts[1])
    return out


def _format(params: dict) -> str:
    return f"{float(params['gamma'])!r}:{float(params['amplitude'])!r}"


FAMILY = PlantFamily(
    name="chebyshev",
    summary="the paper's β = A cos((γ+ν) arccos x)",
    parameters=(
        Parameter("gamma", 3.0, "Chebyshev γ", lo=0.0, hi=1e3),
        Parameter("amplitude", 5.0, "Chebyshev amplitude A", lo=-1e6, hi=1e6),
    ),
    make=chebyshev,
    parse_spec=_parse,
    format_spec=_format,
    spec_usage="chebyshev:GAMMA[:AMPLITUDE]",
    compiled_code=COMPILED_CODE,
    compiled_params=lambda p: np.array([p.param("gamma"), p.param("amplitude")], dtype=float),
)
