"""The polynomial family β = Σ_j (c_j0 + c_j1 ν) x^j: derivatives, spec, and its kernel.

Two independent checks of the kernel: the constant-in-x case is the exponential family with
λ = 0 (closed form k = -a e^{a x}); a general polynomial against the exact power series
k = Σ κ_n x^n, κ_n = -a_n + Σ_{i+j+1=n} a_i κ_j i! j!/n! (from ∫₀ˣ (x-y)^i y^j dy =
x^{i+j+1} i! j!/(i+j+1)!), summed in exact rational arithmetic.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import sympy as sp
import pytest

from workbench import plants
from workbench.kernels import solve_kernel

COEFFS = "0.8,0.3;-1.5,0.5;0.7,-0.4;0.25,0.1"


def _series_kernel(a: list[float], x: np.ndarray, terms: int = 80) -> np.ndarray:
    a = [Fraction(v) for v in a] + [Fraction(0)] * terms
    kappa = []
    for n in range(terms):
        s = -a[n]
        for i in range(n):
            j = n - 1 - i
            s += a[i] * kappa[j] * Fraction(math.factorial(i) * math.factorial(j), math.factorial(n))
        kappa.append(s)
    return np.array([float(sum(kappa[n] * Fraction(xi) ** n for n in range(terms))) for xi in x])


def test_derivatives_match_finite_differences():
    p = plants.polynomial(COEFFS)
    x = np.linspace(0.05, 0.95, 7)[:, None]
    nu = np.linspace(-0.4, 0.4, 5)[None, :]
    h = 1e-6
    assert np.allclose(p.beta_x(x, nu), (p.beta(x + h, nu) - p.beta(x - h, nu)) / (2 * h), atol=1e-7)
    assert np.allclose(p.beta_nu(x, nu), (p.beta(x, nu + h) - p.beta(x, nu - h)) / (2 * h), atol=1e-7)
    assert np.allclose(p.beta_xnu(x, nu), (p.beta_x(x, nu + h) - p.beta_x(x, nu - h)) / (2 * h), atol=1e-6)
    # the value itself, from the definition
    c = plants.family("polynomial").parse_spec(COEFFS)["coeffs"]
    rows = [r.split(",") for r in c.split(";")]
    direct = sum((float(c0) + float(c1) * nu) * x**j for j, (c0, c1) in enumerate(rows))
    assert np.allclose(p.beta(x, nu), direct, rtol=1e-14)


def test_spec_round_trip_and_sympy_form():
    p = plants.polynomial(COEFFS)
    q = plants.from_spec(plants.to_spec(p))
    assert q.params == p.params
    import sympy as sp

    f = sp.lambdify((plants.X, plants.NU), p.sympy_beta)
    assert np.isclose(f(0.3, 0.2), p.beta(0.3, 0.2))


def test_constant_polynomial_kernel_is_the_exponential_closed_form():
    p = plants.polynomial([(1.2, 0.5)])
    e = plants.exponential(1.2, 0.5, 0.0, 0.0)
    nus = np.array([-0.3, 0.0, 0.4])
    sol = solve_kernel(p, nus, n=256, method="reference", tol=1e-11)
    k, k_nu, k_x, k_xnu = e.closed_form_kernel(sol.x[None, :], nus[:, None])
    for name, ref in (("k", k), ("k_nu", k_nu), ("k_x", k_x), ("k_xnu", k_xnu)):
        assert np.max(np.abs(getattr(sol, name) - ref)) < 1e-9, name


def test_general_polynomial_kernel_matches_exact_power_series():
    p = plants.polynomial(COEFFS)
    c = [tuple(float(v) for v in r.split(",")) for r in COEFFS.split(";")]
    nus = np.array([-0.5, 0.25])
    sol = solve_kernel(p, nus, n=256, method="reference", tol=1e-11)
    xs = sol.x[::32]
    for m, nu in enumerate(nus):
        exact = _series_kernel([c0 + c1 * nu for c0, c1 in c], xs)
        assert np.max(np.abs(sol.k[m, ::32] - exact)) < 1e-9


@pytest.mark.parametrize("bad", ["", "1,,2", "a,b", "1,nan", ";".join(["1,0"] * 70), ",".join(["1"] * 40)])
def test_bad_coefficients_are_refused_with_the_argument_named(bad):
    with pytest.raises(ValueError, match="coeffs"):
        plants.polynomial(bad)


def test_any_degree_in_nu_matches_its_sympy_form():
    # rows of any length: a_j(ν) = Σ_q c_jq ν^q; "1" is a constant row, "1,2,3" a quadratic one
    p = plants.polynomial("1;0.5,2,-3;0,0,0,0.25")
    x, nu = np.linspace(0, 1, 7), np.linspace(-0.4, 0.4, 7)
    a = [1 + 0 * nu, 0.5 + 2 * nu - 3 * nu**2, 0.25 * nu**3]
    da = [0 * nu, 2 - 6 * nu, 0.75 * nu**2]
    assert np.allclose(p.beta(x, nu), a[0] + a[1] * x + a[2] * x**2, rtol=1e-14, atol=1e-14)
    assert np.allclose(p.beta_nu(x, nu), da[0] + da[1] * x + da[2] * x**2, rtol=1e-14, atol=1e-14)
    assert np.allclose(p.beta_xnu(x, nu), da[1] + 2 * da[2] * x, rtol=1e-14, atol=1e-14)
    f = sp.lambdify((sp.Symbol("x", real=True), sp.Symbol("nu", real=True)), p.sympy_beta)
    assert np.allclose(f(x, nu), p.beta(x, nu), rtol=1e-14, atol=1e-14)


def test_polynomial_runs_in_the_simulator_on_the_compiled_loop():
    """Its sympy form is lowered to the compiled loop's program (issue 43), equal to the numpy loop."""
    from workbench.simulate import simulate

    r = simulate(plants.polynomial(COEFFS), "gs-exact", np.full(100, 0.05), scheme="paper", T=0.05)
    ref = simulate(plants.polynomial(COEFFS), "gs-exact", np.full(100, 0.05), scheme="paper", T=0.05, engine="numpy")
    assert r.engine == "numba" and np.all(np.isfinite(r.omega_final))
    np.testing.assert_allclose(r.u_final, ref.u_final, rtol=1e-12, atol=1e-15)
