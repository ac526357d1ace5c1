import numpy as np
import pytest
import sympy as sp

from workbench import plants


def _fd(f, x, nu, h=1e-6, wrt="x"):
    if wrt == "x":
        return (f(x + h, nu) - f(x - h, nu)) / (2 * h)
    return (f(x, nu + h) - f(x, nu - h)) / (2 * h)


@pytest.mark.parametrize("make", [lambda: plants.chebyshev(3.0), lambda: plants.chebyshev(5.3, 2.0),
                                  lambda: plants.exponential(),
                                  lambda: plants.expression("sin(3*x)*cos(nu) + x**2*nu")])
def test_derivatives_match_finite_differences(make):
    p = make()
    x = np.linspace(0.05, 0.95, 19)[:, None]
    nu = np.linspace(-0.7, 0.7, 5)[None, :]
    assert np.allclose(p.beta_x(x, nu), _fd(p.beta, x, nu), rtol=1e-6, atol=1e-6)
    assert np.allclose(p.beta_nu(x, nu), _fd(p.beta, x, nu, wrt="nu"), rtol=1e-6, atol=1e-6)
    assert np.allclose(p.beta_xnu(x, nu), _fd(p.beta_nu, x, nu), rtol=1e-6, atol=1e-5)


def test_chebyshev_removable_singularity_at_one():
    A, g = 5.0, 3.0
    p = plants.chebyshev(g, A)
    nu = np.array([-0.3, 0.0, 0.1, 0.77])
    assert np.allclose(p.beta_x(1.0, nu), A * (g + nu) ** 2, rtol=1e-14)
    assert np.allclose(p.beta_xnu(1.0, nu), 2 * A * (g + nu), rtol=1e-14)
    # continuous approach to x = 1 from inside, no NaN anywhere on [0, 1]
    x = 1.0 - np.logspace(-16, -2, 60)
    bx = p.beta_x(x[:, None], nu[None, :])
    assert np.all(np.isfinite(bx))
    assert np.allclose(bx[0], A * (g + nu) ** 2, rtol=1e-9)
    xs = np.linspace(0, 1, 10001)
    for f in (p.beta, p.beta_x, p.beta_nu, p.beta_xnu):
        assert np.all(np.isfinite(f(xs[:, None], nu[None, :])))


def test_chebyshev_is_a_chebyshev_polynomial_at_integer_order():
    p = plants.chebyshev(3.0, 1.0)
    x = np.linspace(0, 1, 101)
    assert np.allclose(p.beta(x, 0.0), 4 * x**3 - 3 * x, atol=1e-13)  # T_3
    assert np.allclose(p.beta_x(x, 0.0), 12 * x**2 - 3, atol=1e-10)


def test_fused_samples_equal_separate_evaluation():
    p = plants.chebyshev(4.2)
    x = np.concatenate([np.linspace(0, 1, 201), [1 - 1e-12, 1 - 1e-7]])
    nus = np.linspace(-5, 5, 11)
    s = p.samples(x, nus)
    for name in ("beta", "beta_x", "beta_nu", "beta_xnu"):
        assert np.allclose(s[name], getattr(p, name)(x[None, :], nus[:, None]), rtol=1e-12, atol=1e-11)


def test_expression_derivatives_are_symbolic():
    p = plants.expression("(1+0.5*nu)*exp((-1+nu)*x)")
    q = plants.exponential(1.0, 0.5, -1.0, 1.0)
    x = np.linspace(0, 1, 33)[:, None]
    nu = np.array([-0.4, 0.3])[None, :]
    for name in ("beta", "beta_x", "beta_nu", "beta_xnu"):
        assert np.allclose(getattr(p, name)(x, nu), getattr(q, name)(x, nu), rtol=1e-13)
    # sympy really differentiated: compare against sympy directly
    X, NU = sp.symbols("x nu")
    e = (1 + sp.Rational(1, 2) * NU) * sp.exp((-1 + NU) * X)
    val = float(sp.diff(e, X, NU).subs({X: 0.25, NU: 0.3}))
    assert p.beta_xnu(0.25, 0.3) == pytest.approx(val, rel=1e-13)


@pytest.mark.parametrize("text, match", [("x + y", "unknown symbols"), ("foo(x)", "unknown functions"),
                                         ("x +* 2", "cannot parse"), ("", "non-empty")])
def test_expression_bad_input(text, match):
    with pytest.raises(ValueError, match=match):
        plants.expression(text)


def test_expression_constant_broadcasts():
    p = plants.expression("2")
    out = p.beta_x(np.linspace(0, 1, 5)[:, None], np.zeros((1, 3)))
    assert out.shape == (5, 3) and np.all(out == 0)


def test_every_whitelisted_function_evaluates_on_arrays():
    """Each function of the formula whitelist runs on numpy arrays (erf once printed as math.erf)."""
    import math

    from workbench.plants.expression import FUNCTIONS

    x = np.linspace(0, 1, 7)
    arg = "0.3 + 0.2*x"  # inside every domain, acosh's shifted by 1
    for name in FUNCTIONS:
        p = plants.expression(f"{name}({'1 + ' if name == 'acosh' else ''}{arg}) * nu")
        got = p.beta(x, 2.0)
        ref = [2.0 * getattr(math, {"ln": "log", "arcsin": "asin", "arccos": "acos", "arctan": "atan"}.get(name, name))(
            (1.0 if name == "acosh" else 0.0) + 0.3 + 0.2 * xi) for xi in x]
        np.testing.assert_allclose(got, ref, rtol=1e-14, err_msg=name)


def test_bad_arguments():
    p = plants.chebyshev(3.0)
    with pytest.raises(ValueError, match="nu must be finite"):
        p.beta(0.5, np.nan)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        p.beta(1.5, 0.0)
    with pytest.raises(ValueError, match="gamma must be finite"):
        plants.chebyshev(np.inf)
    with pytest.raises(ValueError, match="non-finite"):
        plants.expression("1/x").beta(0.0, 0.0)


def test_from_spec():
    assert plants.from_spec("chebyshev:3").params == (("gamma", 3.0), ("amplitude", 5.0))
    assert plants.from_spec("exponential:1,0.5,-1,1").name == "exponential"
    with pytest.raises(ValueError, match="unknown plant spec"):
        plants.from_spec("nope:1")


def test_to_spec_writes_the_stored_forms_and_round_trips():
    """Specs key resumable ROA results and checkpoints: the written form must stay the stored one."""
    cases = {
        "chebyshev:3.0:5.0": plants.chebyshev(3.0),
        "exponential:1.0,0.5,-1.0,1.0": plants.exponential(),
        "expr:x*nu": plants.expression("x*nu"),
        "polynomial:1.0,0.5;0.0,1.0": plants.polynomial("1,0.5;0,1"),
    }
    for spec, p in cases.items():
        assert plants.to_spec(p) == spec
        assert plants.from_spec(spec).params == p.params
