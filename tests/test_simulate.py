"""Simulator: closed-form solutions, convergence order, engine/batch cross-checks, bad input."""

import numpy as np
import pytest
import scipy.linalg as sl

from workbench import kernels, plants
from workbench.simulate import Controller, grid, initial_condition, schemes, simulate
from workbench.studies import convergence
from workbench.simulate import _compiled as cc

CONTROLLERS4 = ["open", "linear", "gs-exact", "gs-table"]


# ---------------------------------------------------------------------------
# Building blocks
# ---------------------------------------------------------------------------


def test_paper_kernel_is_the_notebook_triangular_system(rng):
    """κ_i - 0.01 Σ_{m=1}^{i-1} κ_{i-m} β_m = -β_i solved as a dense triangular system."""
    b = rng.standard_normal((3, 40))
    kap = schemes.paper_kernel(b)
    for r in range(3):
        N = b.shape[1]
        A = np.eye(N)
        for i in range(N):
            for j in range(1, i):  # κ_j multiplies β_{i-j}, j = i-m for m = 1..i-1
                A[i, j] -= 0.01 * b[r, i - j]
        ref = sl.solve_triangular(A, -b[r], lower=True)
        np.testing.assert_allclose(kap[r], ref, rtol=1e-13, atol=1e-13)


def test_compiled_kernels_match_reference(rng):
    b = rng.standard_normal(60)
    out = np.empty(60)
    cc._solve_kernel(b, 0, 1 / 59, out)
    np.testing.assert_allclose(out, schemes.paper_kernel(b)[0], rtol=1e-12, atol=1e-12)
    cc._solve_kernel(b, 1, 1 / 59, out)
    np.testing.assert_allclose(out, kernels.solve_kernel_direct(b, 1 / 59)[0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out, kernels.kernel_from_samples(b, 1 / 59), rtol=1e-10, atol=1e-11)


@pytest.mark.parametrize("M", [1, 3])
def test_omega_matches_closed_form(M):
    """Ω(A sin Mπx) = A²(0 + 1/2 + (Mπ)²/2) up to the O(h²) quadrature error."""
    A = 0.7
    exact = A**2 * (0.5 + (M * np.pi) ** 2 / 2)
    errs = []
    for n in (100, 200):
        x = np.arange(n + 1) / n
        errs.append(abs(schemes.omega(A * np.sin(M * np.pi * x), 1 / n)[0] - exact))
    assert errs[1] < 1e-3 * exact
    assert 3.5 < errs[0] / errs[1] < 4.5


# ---------------------------------------------------------------------------
# Known solutions
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("scheme", ["paper", "accurate"])
@pytest.mark.parametrize("engine", ["numba", "numpy"])
@pytest.mark.parametrize("ctrl", CONTROLLERS4)
def test_zero_stays_zero(scheme, engine, ctrl):
    x = grid(scheme)
    T = 0.05 if (scheme, engine) == ("paper", "numpy") else 0.5
    r = simulate(plants.chebyshev(3.0), ctrl, np.zeros_like(x), scheme=scheme, T=T, engine=engine)
    assert np.all(r.u_final == 0.0)
    assert np.all(r.omega == 0.0) and r.converged[0]


@pytest.mark.parametrize("gamma, amp", [(3.0, 0.38), (5.0, 0.04)])
def test_open_loop_does_not_converge_in_paper_cases(gamma, amp):
    x = grid("paper")
    r = simulate(plants.chebyshev(gamma), "open", initial_condition(f"const:{amp}", x), scheme="paper", T=10)
    assert not r.converged[0]
    assert np.isnan(r.blew_up_at[0])  # a limit cycle: bounded, not decaying
    late = r.omega[0, r.t > 5]
    assert late.min() > r.omega_initial[0]


def test_pure_transport_is_exact_at_cfl_one():
    """β ≡ 0, open loop: u(x, t) = u₀(x + t) for x + t ≤ 1 (and 0 behind the inflow)."""
    p = plants.expression("0*x + 0*nu")
    n = 64
    x = grid("accurate", n)
    u0 = np.sin(3 * x) + x**2
    r = simulate(p, "open", u0, scheme="accurate", n=n, T=0.25, engine="numpy")
    shift = 16
    np.testing.assert_allclose(r.u_final[0, : n + 1 - shift], u0[shift:], rtol=0, atol=1e-15)
    assert np.all(r.u_final[0, n + 1 - shift :] == 0.0)


def _linear_closed_loop_exact(a, lam, w0, x, t):
    return convergence.linear_closed_loop_exact(a, lam, x, t, w0=w0)


def test_accurate_scheme_is_second_order_on_a_closed_form_solution():
    a, lam = 2.0, -1.0
    p = plants.exponential(a, 0.0, lam, 0.0)

    def w0(y):
        return (1 - y) ** 3 * np.cos(2 * y)  # C² compatible with w(1, t) = 0

    T = 0.5
    errs = []
    for n in (40, 80, 160):
        x = grid("accurate", n)
        u0 = _linear_closed_loop_exact(a, lam, w0, x, 0.0)
        r = simulate(p, "gs-exact", u0, scheme="accurate", n=n, T=T)
        exact = _linear_closed_loop_exact(a, lam, w0, x, T)
        errs.append(np.max(np.abs(r.u_final[0] - exact)))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert errs[-1] < 1e-3
    assert np.all(orders > 1.8), (errs, orders)
    # after t = 1 the exact solution is identically zero (finite-time extinction)
    n = 80
    x = grid("accurate", n)
    r = simulate(p, "gs-exact", _linear_closed_loop_exact(a, lam, w0, x, 0.0), scheme="accurate", n=n, T=1.5)
    assert np.max(np.abs(r.u_final)) < 4 * errs[1]


def test_accurate_scheme_self_converges_on_the_nonlinear_plant():
    """Chebyshev γ = 3, gs-exact, smooth compatible data: successive differences shrink ~4x."""
    p = plants.chebyshev(3.0)
    # u₀ = s + c x³ with c chosen so that u₀(1) = ∫₀¹ k(1-y, u₀(0)) u₀(y) dy (zeroth-order
    # compatibility with the feedback), the integrals from a fine-grid kernel
    nf = 4000
    xf = np.arange(nf + 1) / nf
    kf = kernels.kernel_from_samples(p.beta(xf, 0.2), 1 / nf)[::-1]  # k(1 - y)
    wts = np.full(nf + 1, 1 / nf)
    wts[[0, -1]] /= 2
    s_f = 0.2 * np.cos(2 * xf) * (1 - xf) ** 3
    c = np.sum(wts * kf * s_f) / (1 - np.sum(wts * kf * xf**3))
    finals = []
    for n in (50, 100, 200):
        x = grid("accurate", n)
        u0 = 0.2 * (1 - x) ** 3 * np.cos(2 * x) + c * x**3
        finals.append(simulate(p, "gs-exact", u0, scheme="accurate", n=n, T=0.6).u_final[0])
    # compare on the common coarse nodes x = i/50
    c0, c1, c2 = finals[0], finals[1][::2], finals[2][::4]
    d1, d2 = np.max(np.abs(c0 - c1)), np.max(np.abs(c1 - c2))
    assert d2 < d1 and 3.0 < d1 / d2 < 5.0, (d1, d2)


# ---------------------------------------------------------------------------
# Cross-checks: engines, batching, controllers
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("scheme", ["paper", "accurate"])
@pytest.mark.parametrize("ctrl", CONTROLLERS4)
@pytest.mark.parametrize("plant", [plants.chebyshev(3.0), plants.exponential()])
def test_numba_equals_numpy(scheme, ctrl, plant):
    x = grid(scheme)
    u0 = np.array([initial_condition("const:0.3", x), initial_condition("sin:2:0.2", x)])
    T = 0.2 if scheme == "paper" else 2.0
    a = simulate(plant, ctrl, u0, scheme=scheme, T=T, engine="numba")
    b = simulate(plant, ctrl, u0, scheme=scheme, T=T, engine="numpy")
    assert a.engine == "numba" and b.engine == "numpy"
    np.testing.assert_allclose(a.u_final, b.u_final, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(a.omega, b.omega, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(a.effort, b.effort, rtol=1e-10, atol=1e-14)


@pytest.mark.parametrize("scheme", ["paper", "accurate"])
@pytest.mark.parametrize("engine", ["numba", "numpy"])
def test_batched_equals_one_by_one(engine, scheme):
    """The batched compiled path (rows in parallel threads) equals one-by-one runs to the last bit."""
    p = plants.chebyshev(5.0)
    x = grid(scheme)
    u0 = np.array([initial_condition(s, x) for s in ("const:0.03", "sin:1:0.05", "random:4:0.04", "const:0.06")])
    T = (0.3 if engine == "numba" else 0.05) if scheme == "paper" else 3.0
    batch = simulate(p, "gs-exact", u0, scheme=scheme, T=T, engine=engine)
    for r in range(len(u0)):
        one = simulate(p, "gs-exact", u0[r], scheme=scheme, T=T, engine=engine)
        np.testing.assert_array_equal(batch.u_final[r], one.u_final[0])
        np.testing.assert_array_equal(batch.omega[r], one.omega[0])


def test_blow_up_is_a_result_with_its_time():
    """The linear controller fails for γ = 5 (paper, Fig. `gainScheduleLinear`): ‖u‖ crosses the threshold."""
    p = plants.chebyshev(5.0)
    x = grid("paper")
    u0 = initial_condition("const:0.05", x)
    a = simulate(p, "linear", u0, scheme="paper", T=10)
    assert np.isfinite(a.blew_up_at[0]) and 0 < a.blew_up_at[0] < 10
    assert not a.converged[0] and a.summary()["blew_up_at"] == a.blew_up_at[0]
    assert a.summary()["outcome"] == "blew_up"
    assert a.l2_final[0] > a.blowup_l2 or not np.isfinite(a.omega_final[0])
    # an Ω threshold can be added and stops earlier
    b = simulate(p, "linear", u0, scheme="paper", T=10, blowup_omega=1e3)
    assert b.blew_up_at[0] < a.blew_up_at[0]
    # the two engines stop at the same step (accurate scheme: few steps for the numpy loop)
    xa = grid("accurate", 100)
    ua = np.array([initial_condition("const:0.05", xa), initial_condition("const:0.01", xa)])
    c = simulate(p, "linear", ua, scheme="accurate", T=12, engine="numba")
    d = simulate(p, "linear", ua, scheme="accurate", T=12, engine="numpy", record_every=7)
    assert np.isfinite(c.blew_up_at[0]) and c.blew_up_at[0] == d.blew_up_at[0]
    assert c.steps_done[0] == d.steps_done[0] < c.steps
    # rounding differences grow with the unstable mode: compare relative to the size reached
    np.testing.assert_allclose(c.u_final, d.u_final, rtol=0, atol=1e-9 * np.max(np.abs(c.u_final)))


def test_blow_up_time_converges_with_the_grid():
    """Criterion ‖u‖_L2 > 100: the blow-up time of γ = 3, u₀ = 0.39 (GS) converges with n
    (under the old Ω > 1e8 rule it moved from 2.955 at n = 200 to 2.58 at n = 400)."""
    p = plants.chebyshev(3.0)
    times = []
    for n in (100, 200, 400):
        r = simulate(p, "gs-exact", np.full(n + 1, 0.39), scheme="accurate", n=n, T=5)
        assert r.outcome(0) == "blew_up"
        times.append(float(r.blew_up_at[0]))
    d1, d2 = abs(times[0] - times[1]), abs(times[1] - times[2])
    assert 3.0 < times[-1] < 3.2, times
    assert d2 <= 0.5 * d1 + 2.5e-3 and d2 <= 0.01, times  # within two steps of the finest grid


def test_settled_elsewhere_is_its_own_outcome():
    """Above the linear controller's γ = 3 boundary the run ends on a second equilibrium."""
    p = plants.chebyshev(3.0)
    r = simulate(p, "linear", np.full(101, 0.45), scheme="accurate", n=100, T=12)
    assert r.outcome(0) == "settled_elsewhere" and not r.converged[0]
    assert -4.1 < r.u_final[0, 0] < -3.85 and 2.9 < r.l2_final[0] < 3.2
    good = simulate(p, "linear", np.full(101, 0.3), scheme="accurate", n=100, T=12)
    assert good.outcome(0) == "converged"


def test_gs_table_converges_to_gs_exact_at_second_order_in_the_table_step():
    p = plants.chebyshev(3.0)
    x = grid("paper")
    u0 = initial_condition("const:0.3", x)
    exact = simulate(p, "gs-exact", u0, scheme="paper", T=1.0).u_final[0]
    errs = []
    for pts in (21, 41, 81):
        c = Controller("gs-table", table_range=(-1.0, 1.0), table_points=pts)
        errs.append(np.max(np.abs(simulate(p, c, u0, scheme="paper", T=1.0).u_final[0] - exact)))
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all(ratios > 3.0), (errs, ratios)


def test_gs_operator_with_the_exact_kernel_equals_gs_exact():
    p = plants.chebyshev(3.0)
    n = 100
    x = grid("accurate", n)
    u0 = initial_condition("sin:1:0.3", x)
    ref = simulate(p, Controller("gs-exact", kernel="accurate"), u0, scheme="accurate", n=n, T=2.0)

    def predict_same_grid(beta, nu):
        assert beta.shape == (len(nu), n + 1)
        return kernels.kernel_from_samples(beta, 1.0 / n)

    op = Controller("gs-operator", predict=predict_same_grid, grid_x=x)
    r = simulate(p, op, u0, scheme="accurate", n=n, T=2.0)
    assert r.engine == "numpy"
    np.testing.assert_allclose(r.u_final, ref.u_final, rtol=1e-9, atol=1e-12)

    # an operator on its own (finer) grid, interpolated: close to, not equal to, gs-exact
    g = np.linspace(0, 1, 401)

    def predict_fine(beta, nu):
        return kernels.kernel_from_samples(beta, 1.0 / 400)

    r2 = simulate(p, Controller("gs-operator", predict=predict_fine, grid_x=g), u0, scheme="accurate", n=n, T=2.0)
    assert 0 < np.max(np.abs(r2.u_final - ref.u_final)) < 1e-3 * np.max(np.abs(u0))

    # the paper's DeepONet grid, linspace(0.01, 1, 100), omits x = 0: linear extension there
    gp = np.linspace(0.01, 1.0, 100)
    xf = np.arange(2001) / 2000

    def predict_paper_grid(beta, nu):
        kf = kernels.kernel_from_samples(p.beta(xf[None, :], nu[:, None]), 1 / 2000)
        return np.stack([np.interp(gp, xf, row) for row in kf])

    r3 = simulate(p, Controller("gs-operator", predict=predict_paper_grid, grid_x=gp), u0, scheme="accurate",
                  n=n, T=2.0)
    assert np.max(np.abs(r3.u_final - ref.u_final)) < 1e-3 * np.max(np.abs(u0))


# ---------------------------------------------------------------------------
# Bad input
# ---------------------------------------------------------------------------


def test_bad_input_gives_clear_errors(tmp_path):
    p = plants.chebyshev(3.0)
    x = grid("paper")
    u0 = initial_condition("const:0.1", x)
    with pytest.raises(ValueError, match="dt"):
        simulate(p, "linear", u0, dt=0.0)
    with pytest.raises(ValueError, match="dt"):
        simulate(p, "linear", u0, dt=-1e-4)
    with pytest.raises(ValueError, match="CFL"):
        simulate(p, "linear", u0, dt=0.02)
    with pytest.raises(ValueError, match="CFL"):
        simulate(p, "linear", np.zeros(101), scheme="accurate", n=100, dt=0.02)
    with pytest.raises(ValueError, match="CFL = 1"):
        simulate(p, "linear", np.zeros(101), scheme="accurate", n=100, dt=0.005)
    with pytest.raises(ValueError, match=r"u0 must have shape \(100,\)"):
        simulate(p, "linear", np.zeros(99))
    bad = u0.copy()
    bad[5] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        simulate(p, "linear", bad)
    with pytest.raises(ValueError, match="controller must be one of"):
        simulate(p, "pid", u0)
    with pytest.raises(ValueError, match="scheme must be one of"):
        simulate(p, "linear", u0, scheme="rk4")
    with pytest.raises(ValueError, match="T must be"):
        simulate(p, "linear", u0, T=float("nan"))
    with pytest.raises(ValueError, match="kernel='notebook'"):
        simulate(p, Controller("linear", kernel="paper"), np.zeros(101), scheme="accurate")
    with pytest.raises(ValueError, match="engine='numba' cannot run this case: the gs-operator controller"):
        simulate(p, Controller("gs-operator", predict=lambda b, nu: b, grid_x=x), u0, T=0.01, engine="numba")
    with pytest.raises(ValueError, match="grid_x"):
        Controller("gs-operator", predict=lambda b, nu: b, grid_x=np.linspace(-0.1, 1, 5))
    with pytest.raises(ValueError, match="predict returned shape"):
        simulate(p, Controller("gs-operator", predict=lambda b, nu: b[:, :3], grid_x=x), u0, T=0.01, engine="numpy")


def test_initial_condition_specs(tmp_path):
    x = grid("paper")
    np.testing.assert_array_equal(initial_condition("const:0.37", x), np.full(100, 0.37))
    np.testing.assert_allclose(initial_condition("sin:2:0.5", x), 0.5 * np.sin(2 * np.pi * x))
    r = initial_condition("random:7:0.2", x)
    assert abs(np.max(np.abs(r)) - 0.2) < 1e-15
    np.testing.assert_array_equal(r, initial_condition("random:7:0.2", x))
    assert not np.array_equal(r, initial_condition("random:8:0.2", x))
    good = tmp_path / "u0.npy"
    np.save(good, np.linspace(0, 1, 100))
    np.testing.assert_array_equal(initial_condition(f"file:{good}", x), np.linspace(0, 1, 100))
    short = tmp_path / "short.npy"
    np.save(short, np.zeros(50))
    with pytest.raises(ValueError, match="50 values but the grid has 100"):
        initial_condition(f"file:{short}", x)
    obj = tmp_path / "obj.npy"
    np.save(obj, np.array([{"a": 1}] * 100, dtype=object), allow_pickle=True)
    with pytest.raises(ValueError, match="plain .npy"):
        initial_condition(f"file:{obj}", x)
    junk = tmp_path / "junk.npy"
    junk.write_bytes(b"\x93NUMPY garbage")
    with pytest.raises(ValueError, match="cannot read"):
        initial_condition(f"file:{junk}", x)
    nanf = tmp_path / "nan.npy"
    np.save(nanf, np.full(100, np.nan))
    with pytest.raises(ValueError, match="NaN"):
        initial_condition(f"file:{nanf}", x)
    for spec in ("const", "const:abc", "sin:2", "random:x:1", "tri:1", "const:inf"):
        with pytest.raises(ValueError, match="initial condition"):
            initial_condition(spec, x)
    with pytest.raises(FileNotFoundError):
        initial_condition(f"file:{tmp_path / 'missing.npy'}", x)


def test_closed_form_convergence_study_reports_second_order():
    study = convergence.closed_form_convergence(ns=(40, 80))
    assert study.orders[0] > 1.8 and study.errors[1] < 1e-3


@pytest.mark.parametrize("gamma, amp, ctrl", [(3.0, 0.3, "gs-exact"), (5.0, 0.03, "gs-exact"), (3.0, 0.37, "linear")])
def test_second_order_on_constant_initial_data(gamma, amp, ctrl):
    """The paper's incompatible data u₀ = A (jump at x = 1, reaching x = 0 at t = 1, 2):
    self-convergence over three grids, on the state past two arrivals and on u(0, t)."""
    study = convergence.constant_data_convergence(gamma, amp, controller=ctrl, ns=(50, 100, 200), T=2.5)
    assert min(study.orders) >= 1.8, study
    trace = convergence.constant_data_convergence(gamma, amp, controller=ctrl, ns=(50, 100, 200), T=2.5,
                                                  norm="trace")
    assert min(trace.orders) >= 1.8, trace


def test_jump_is_carried_with_both_one_sided_values():
    """Open loop from u₀ = A: u = A + ∫f left of x + t = 1, U = 0 behind it; the jump keeps its size."""
    p = plants.chebyshev(3.0)
    n = 40
    r = simulate(p, "open", np.full(n + 1, 0.2), scheme="accurate", n=n, T=0.25, engine="numpy")
    s = simulate(p, "open", np.full(n + 1, 0.2), scheme="accurate", n=n, T=0.25, engine="numba")
    assert r.jump_node == s.jump_node == n - 10
    np.testing.assert_allclose(r.jump_final, -0.2, rtol=0, atol=1e-15)
    np.testing.assert_allclose(s.u_final, r.u_final, rtol=1e-12, atol=1e-15)
    # the broken norms see the jump as two smooth pieces: ‖u‖² by the trapezoid rule on each
    h = 1 / n
    J = n - 10
    left, right = r.u_final[0, : J + 1], np.r_[r.u_final[0, J] + r.jump_final[0], r.u_final[0, J + 1:]]
    trap = lambda v: h * (np.sum(v**2) - 0.5 * (v[0] ** 2 + v[-1] ** 2))  # noqa: E731
    assert abs(r.l2_final[0] ** 2 - trap(left) - trap(right)) < 1e-14
