import numpy as np
import pytest
from scipy.integrate import quad
from scipy.interpolate import make_interp_spline

from workbench import kernels, plants
from workbench.errors import InputError

QS = ("k", "k_nu", "k_x", "k_xnu")


def _exact(p, sol):
    return dict(zip(QS, p.closed_form_kernel(sol.x[None, :], sol.nus[:, None])))


def test_constant_beta_closed_form():
    """β ≡ b gives k = -b e^{bx} (eq. `kernel` with a constant recirculation)."""
    b = 1.7
    p = plants.exponential(a0=b, a1=0.0, lam0=0.0, lam1=0.0)
    sol = kernels.solve_kernel(p, [0.0], 2000)
    assert np.max(np.abs(sol.k[0] - (-b * np.exp(b * sol.x)))) < 5e-6
    assert np.max(np.abs(sol.k_nu)) < 1e-12  # β does not depend on ν
    assert np.max(np.abs(sol.k_x[0] - (-b * b * np.exp(b * sol.x)))) < 5e-6


def test_nu_dependent_exponential_all_derivatives():
    p = plants.exponential(a0=0.8, a1=-0.6, lam0=0.5, lam1=1.3)
    sol = kernels.solve_kernel(p, np.linspace(-0.9, 0.9, 7), 1000)
    ex = _exact(p, sol)
    for q in QS:
        scale = np.max(np.abs(ex[q]))
        assert np.max(np.abs(getattr(sol, q) - ex[q])) < 1e-5 * scale, q


def test_inverse_kernel_equals_minus_beta():
    """l = k + k∗l together with k = -β + β∗k gives l = -β and l_ν = -β_ν exactly."""
    for p in (plants.chebyshev(3.0), plants.exponential(), plants.expression("sin(2*x+nu)+x*nu")):
        nus = np.array([-0.4, 0.1, 0.9])
        sol = kernels.solve_kernel(p, nus, 500)
        X, NU = sol.x[None, :], nus[:, None]
        assert np.max(np.abs(sol.l + p.beta(X, NU))) < 1e-11
        assert np.max(np.abs(sol.l_nu + p.beta_nu(X, NU))) < 1e-10


@pytest.mark.parametrize("make", [plants.exponential, lambda: plants.chebyshev(3.0)])
def test_observed_order_at_least_two(make):
    p = make()
    nus = np.array([-0.3, 0.35])
    ref = kernels.solve_kernel(p, nus, 50, method="reference")
    errs = {q: [] for q in QS}
    for n in (50, 100, 200, 400):
        s = kernels.solve_kernel(p, nus, n)
        for q in QS:
            errs[q].append(np.max(np.abs(getattr(s, q)[:, :: n // 50] - getattr(ref, q))))
    for q, e in errs.items():
        orders = np.log2(np.array(e[:-1]) / np.array(e[1:]))
        assert np.all(orders > 1.9), (q, orders)


def _slow_direct(beta, h):
    """Independent plain-Python forward substitution of the trapezoid rule."""
    n1 = len(beta)
    k = [0.0] * n1
    k[0] = -beta[0]
    for i in range(1, n1):
        s = 0.5 * beta[i] * k[0]
        for j in range(1, i):
            s += beta[i - j] * k[j]
        k[i] = (-beta[i] + h * s) / (1.0 - 0.5 * h * beta[0])
    return np.array(k)


def test_fft_solve_matches_slow_direct_solver_chebyshev():
    for g, nu in ((3.0, 0.37), (5.0, 0.04), (8.0, -4.0)):
        p = plants.chebyshev(g)
        n = 400
        x = np.arange(n + 1) / n
        fast = kernels.solve_kernel(p, [nu], n, quantities=("k",)).k[0]
        slow = _slow_direct(p.beta(x, nu), 1.0 / n)
        assert np.max(np.abs(fast - slow)) < 1e-12 * max(1.0, np.max(np.abs(slow)))
        vec = kernels.solve_kernel_direct(p.beta(x, nu), 1.0 / n)[0]
        assert np.max(np.abs(vec - slow)) < 1e-12 * max(1.0, np.max(np.abs(slow)))


def test_reference_mode_closed_form_and_estimate():
    p = plants.exponential()
    sol = kernels.solve_kernel(p, np.linspace(-1, 1, 9), 100, method="reference", tol=1e-12)
    ex = _exact(p, sol)
    for q in QS:
        err = np.max(np.abs(getattr(sol, q) - ex[q]))
        assert err < 1e-12 * max(1.0, np.max(np.abs(ex[q]))), (q, err)


def test_reference_mode_residual_chebyshev():
    """Independent check: the continuous residual k + β - ∫β(x-y)k(y)dy of the reference solution,
    with k interpolated by a degree-7 spline and the integral done by adaptive Gauss-Kronrod."""
    p = plants.chebyshev(3.0)
    nu = 0.2
    sol = kernels.solve_kernel(p, [nu], 400, method="reference", tol=1e-12, quantities=("k",))
    spline = make_interp_spline(sol.x, sol.k[0], k=7)
    for x in (0.13, 0.5, 0.871, 1.0):
        integral, _ = quad(lambda y: p.beta(x - y, nu) * spline(y), 0.0, x, epsabs=1e-13, epsrel=1e-13, limit=200)
        r = float(spline(x)) + float(p.beta(x, nu)) - integral
        assert abs(r) < 1e-9, (x, r)


def test_reference_mode_reports_failure():
    with pytest.raises(RuntimeError, match="did not reach tol") as info:
        kernels.solve_kernel(plants.chebyshev(3.0), [0.0], 10, method="reference", tol=1e-13, max_levels=3)
    assert isinstance(info.value, InputError)  # the request was too strict: bad input (exit 3), not a bug
    # a tolerance under the rounding floor is refused before any level is solved
    with pytest.raises(InputError, match="rounding floor"):
        kernels.solve_kernel(plants.chebyshev(3.0), [0.0], 10, method="reference", tol=1e-300)


def test_batched_equals_one_by_one():
    p = plants.chebyshev(5.0)
    nus = np.array([-0.2, 0.04, 0.3])
    batch = kernels.solve_kernel(p, nus, 300)
    for i, nu in enumerate(nus):
        one = kernels.solve_kernel(p, [nu], 300)
        for q in kernels.QUANTITIES:
            assert np.max(np.abs(getattr(batch, q)[i] - getattr(one, q)[0])) < 1e-12 * max(1, batch.sup(q))


def test_fft_error_estimate_is_realistic():
    p = plants.exponential()
    sol = kernels.solve_kernel(p, [0.3], 400, error_estimate=True)
    ex = _exact(p, sol)
    for q in QS:
        true = np.max(np.abs(getattr(sol, q) - ex[q]))
        assert 0.5 * true < sol.error_estimate[q] < 2.0 * true, q


def test_bad_input():
    p = plants.chebyshev(3.0)
    with pytest.raises(ValueError, match="n must be an integer >= 2"):
        kernels.solve_kernel(p, [0.0], 1)
    with pytest.raises(ValueError, match="nus must be finite"):
        kernels.solve_kernel(p, [0.0, np.nan], 10)
    with pytest.raises(ValueError, match="nus must be finite"):
        kernels.solve_kernel(p, [np.inf], 10)
    with pytest.raises(ValueError, match="unknown method"):
        kernels.solve_kernel(p, [0.0], 10, method="magic")
    with pytest.raises(ValueError, match="unknown kernel quantities"):
        kernels.solve_kernel(p, [0.0], 10, quantities=("q",))
    with pytest.raises(ValueError, match="NaN or inf"):
        kernels.kernel_from_samples(np.array([1.0, np.nan, 2.0, 3.0]), 0.1)
    with pytest.raises(ValueError, match="non-finite"):
        kernels.solve_kernel(plants.expression("1/(x-0.5)"), [0.0], 10)


def test_uncomputed_quantity_is_refused():
    sol = kernels.solve_kernel(plants.chebyshev(3.0), [0.0], 50, quantities=("k",))
    assert sol.sup("k") > 0
    with pytest.raises(ValueError, match="k_nu was not computed"):
        sol.sup("k_nu")
