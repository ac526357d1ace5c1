"""β = a(ν) e^{λ(ν)x} with a = a0 + a1 ν, λ = lam0 + lam1 ν: a closed-form kernel.

Closed form of eq. `kernel`: in Laplace variables K = -B/(1-B) with B = a/(s-λ),
so K = -a/(s-λ-a) and k = -a e^{(λ+a)x}. With μ = λ + a, μ' = lam1 + a1:

    k_ν  = -a1 e^{μx} - a μ' x e^{μx},
    k_x  = -a μ e^{μx},
    k_xν = -(a1 μ + a μ') e^{μx} - a μ μ' x e^{μx}.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from ..errors import InputError
from .base import NU, X, Parameter, Plant, PlantFamily, finite

# Compiled simulator code (workbench.simulate._compiled.BETA_EXPONENTIAL).
COMPILED_CODE = 1
PARAMS = ("a0", "a1", "lam0", "lam1")


def exponential(a0: float = 1.0, a1: float = 0.5, lam0: float = -1.0, lam1: float = 1.0) -> Plant:
    """β = a(ν) e^{λ(ν)x}, a = a0 + a1 ν, λ = lam0 + lam1 ν (closed-form kernel, see module doc)."""
    a0, a1, lam0, lam1 = (finite(n, v) for n, v in zip(PARAMS, (a0, a1, lam0, lam1)))

    def a(nu):
        return a0 + a1 * nu

    def lam(nu):
        return lam0 + lam1 * nu

    def beta(x, nu):
        return a(nu) * np.exp(lam(nu) * x)

    def beta_x(x, nu):
        return a(nu) * lam(nu) * np.exp(lam(nu) * x)

    def beta_nu(x, nu):
        return (a1 + a(nu) * lam1 * x) * np.exp(lam(nu) * x)

    def beta_xnu(x, nu):
        e = np.exp(lam(nu) * x)
        return (a1 * lam(nu) + a(nu) * lam1) * e + a(nu) * lam(nu) * lam1 * x * e

    def kernel(x, nu):
        x = np.asarray(x, dtype=float)
        nu = np.asarray(nu, dtype=float)
        aa, mu, dmu = a(nu), lam(nu) + a(nu), lam1 + a1
        e = np.exp(mu * x)
        k = -aa * e
        k_nu = -a1 * e - aa * dmu * x * e
        k_x = -aa * mu * e
        k_xnu = -(a1 * mu + aa * dmu) * e - aa * mu * dmu * x * e
        return k, k_nu, k_x, k_xnu

    F = sp.Float
    return Plant(
        name="exponential",
        params=(("a0", a0), ("a1", a1), ("lam0", lam0), ("lam1", lam1)),
        _beta=beta,
        _beta_x=beta_x,
        _beta_nu=beta_nu,
        _beta_xnu=beta_xnu,
        closed_form_kernel=kernel,
        sympy_beta=(F(a0) + F(a1) * NU) * sp.exp((F(lam0) + F(lam1) * NU) * X),
    )


def _parse(rest: str) -> dict:
    vals = [p for p in rest.split(",") if p] if rest else []
    if len(vals) not in (0, 4):
        raise InputError(f"plant spec 'exponential:{rest}': expected exponential:a0,a1,lam0,lam1")
    return {n: finite(n, v) for n, v in zip(PARAMS, vals)}


def _format(params: dict) -> str:
    return ",".join(repr(float(params[n])) for n in PARAMS)


FAMILY = PlantFamily(
    name="exponential",
    summary="β = (a0 + a1 ν) exp((lam0 + lam1 ν) x), closed-form kernel",
    parameters=(
        Parameter("a0", 1.0, "a(ν) = a0 + a1 ν", lo=-1e3, hi=1e3),
        Parameter("a1", 0.5, "a(ν) = a0 + a1 ν", lo=-1e3, hi=1e3),
        Parameter("lam0", -1.0, "λ(ν) = lam0 + lam1 ν", lo=-1e2, hi=1e2),
        Parameter("lam1", 1.0, "λ(ν) = lam0 + lam1 ν", lo=-1e2, hi=1e2),
    ),
    make=exponential,
    parse_spec=_parse,
    format_spec=_format,
    spec_usage="exponential:a0,a1,lam0,lam1",
    compiled_code=COMPILED_CODE,
    compiled_params=lambda p: np.array([p.param(n) for n in PARAMS], dtype=float),
)
