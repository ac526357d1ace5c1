"""Formula plants on the compiled loop: β's sympy tree lowered to a postfix program (``_program``)
and interpreted in numba (``_compiled.program_eval``), against the numpy loop's lambdified β."""

import dataclasses
import json

import numpy as np
import pytest
import sympy as sp

from workbench import plants
from workbench.cli import main
from workbench.plants.expression import FUNCTIONS
from workbench.simulate import Controller, grid, initial_condition, simulate
from workbench.simulate import _compiled as cc
from workbench.simulate import _program as pg

# every whitelisted function once, each argument inside its domain for |ν| ≲ 1
EVERY_FUNCTION = ("0.1*(exp(x*nu)/5 + log(2+tanh(x*nu)) + ln(2+x*tanh(nu)) + sqrt(2+x+tanh(nu)) + sin(x+nu)"
                  " + cos(nu*x) + tan(0.3*tanh(x*nu)) + sinh(x*nu) + cosh(x-nu) + tanh(nu+x)"
                  " + asin(0.5*tanh(x*nu)) + arcsin(0.3*x*nu) + acos(0.4*x+0.1*tanh(nu)) + arccos(0.2*tanh(nu*x))"
                  " + atan(x*nu) + arctan(nu-x) + asinh(x+nu) + acosh(2+x+nu**2) + atanh(0.5*tanh(x*nu))"
                  " + erf(x-nu))")
FORMULAS = {
    "chebyshev-like": "5*cos((3+nu)*acos(x))",
    "nu-free": "3*cos(2*x) + x**3",
    "every function": EVERY_FUNCTION,
    "powers and quotients": "(1+x)**nu + 2**(x*nu) + (1+x)**(-1.5) + 1/(2+nu) + x/(1+nu**2) - sqrt(1+x)/(3+x*nu)",
}
# the opcode each whitelisted name must lower to (so sympy did not simplify it away)
NAME_OPS = {"exp": cc.OP_EXP, "log": cc.OP_LOG, "ln": cc.OP_LOG, "sqrt": cc.OP_SQRT, "sin": cc.OP_SIN,
            "cos": cc.OP_COS, "tan": cc.OP_TAN, "sinh": cc.OP_SINH, "cosh": cc.OP_COSH, "tanh": cc.OP_TANH,
            "asin": cc.OP_ASIN, "acos": cc.OP_ACOS, "atan": cc.OP_ATAN, "arcsin": cc.OP_ASIN,
            "arccos": cc.OP_ACOS, "arctan": cc.OP_ATAN, "asinh": cc.OP_ASINH, "acosh": cc.OP_ACOSH,
            "atanh": cc.OP_ATANH, "erf": cc.OP_ERF}


def _plant(key):
    return plants.polynomial("0.5,1;0,0,-0.3;2") if key == "polynomial" else plants.expression(FORMULAS[key])


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
def test_every_whitelisted_function_lowers_and_matches_numpy(name):
    assert name in NAME_OPS, f"{name} is on the formula whitelist but not lowered to the compiled engine"
    shift = "1.5 + " if name == "acosh" else ""
    p = plants.expression(f"{name}({shift}0.5 + 0.3*x*nu) * (1 + nu)")
    prog = pg.lower(p.sympy_beta)
    assert NAME_OPS[name] in prog.ops and prog.reads_nu
    x = grid("accurate", 50)
    for nu in (-0.9, 0.0, 0.4, 1.0):
        np.testing.assert_allclose(pg.evaluate(prog, x, nu), p.beta(x, nu), rtol=1e-13, atol=1e-15,
                                   err_msg=f"{name} at nu = {nu}")


@pytest.mark.parametrize("key", [*FORMULAS, "polynomial"])
def test_program_rows_match_the_numpy_beta(key):
    p = _plant(key)
    prog = pg.lower(p.sympy_beta)
    x = grid("accurate", 80)
    for nu in (-1.0, -0.3, 0.0, 0.25, 0.8):
        want = p.beta(x, nu)
        np.testing.assert_allclose(pg.evaluate(prog, x, nu), want, rtol=1e-13, atol=1e-14 * np.max(np.abs(want)))
        for i in (0, 37):  # the one-node path of the accurate scheme's fixed point
            assert pg.evaluate_point(prog, x, i, nu) == pytest.approx(want[i], rel=1e-13, abs=1e-14)


def test_nu_free_subtrees_are_hoisted_out_of_the_step():
    """arccos x is computed once per run (a slot), not in every step; a ν-free β is one slot."""
    cheb = pg.lower(plants.expression("5*cos((3+nu)*acos(x))").sympy_beta)
    assert cc.OP_ACOS not in {int(op) for op in cheb.code[0::2]} and cheb.n_slots == 1
    assert [int(op) for op in cheb.setup[0].code[0::2]] == [cc.OP_X, cc.OP_ACOS]
    free = pg.lower(plants.expression(FORMULAS["nu-free"]).sympy_beta)
    assert not free.reads_nu and free.code.tolist() == [cc.OP_SLOT, 0]


@pytest.mark.parametrize("key", [*FORMULAS, "polynomial"])
@pytest.mark.parametrize("scheme, ctrl", [("paper", "gs-exact"), ("accurate", "open"), ("accurate", "linear"),
                                          ("accurate", "gs-exact"), ("accurate", "gs-table")])
def test_compiled_formula_plant_equals_the_numpy_loop(key, scheme, ctrl):
    p = _plant(key)
    n = 64 if scheme == "accurate" else None
    x = grid(scheme, n)
    u0 = np.array([initial_condition("const:0.05", x), initial_condition("sin:1:0.05", x)])
    T = 0.05 if scheme == "paper" else 1.5  # 500 steps / 96 steps (the jump reaches x = 0 once)
    a = simulate(p, ctrl, u0, scheme=scheme, n=n, T=T, engine="numba")
    b = simulate(p, ctrl, u0, scheme=scheme, n=n, T=T, engine="numpy")
    assert (a.engine, b.engine) == ("numba", "numpy") and a.engine_note == ""
    # β agrees to rounding; the accurate scheme's kernel is solved by forward substitution in the
    # loop and by FFT in numpy, which differ by up to ~1e-12 relative on their own
    rtol = 1e-12 if (scheme == "paper" or ctrl == "open") else 1e-10
    scale = np.max(np.abs(b.u_final))
    np.testing.assert_allclose(a.u_final, b.u_final, rtol=rtol, atol=rtol * scale)
    np.testing.assert_allclose(a.omega, b.omega, rtol=rtol, atol=rtol * np.nanmax(b.omega))
    np.testing.assert_allclose(a.effort, b.effort, rtol=rtol, atol=1e-14)


@pytest.mark.parametrize("family, text", [(plants.chebyshev(3.0), "5*cos((3+nu)*acos(x))"),
                                          (plants.exponential(1.0, 0.5, -1.0, 1.0), "(1+0.5*nu)*exp((-1+nu)*x)")])
@pytest.mark.parametrize("scheme", ["paper", "accurate"])
def test_a_formula_of_a_family_gives_the_family_trajectory(family, text, scheme):
    """The same β written as a formula runs the family's own compiled trajectory (the same
    floating-point operations in the same order: equal to the last bit on this machine)."""
    x = grid(scheme)
    u0 = np.array([initial_condition("const:0.3", x), initial_condition("sin:2:0.2", x)])
    T = 0.5 if scheme == "paper" else 3.0
    a = simulate(family, "gs-exact", u0, scheme=scheme, T=T, engine="numba")
    b = simulate(plants.expression(text), "gs-exact", u0, scheme=scheme, T=T, engine="numba")
    np.testing.assert_allclose(b.u_final, a.u_final, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(b.omega, a.omega, rtol=1e-13, atol=1e-15)


def _counting(plant):
    """The plant with its β wrapped: returns (plant, calls), calls = list of the x shapes asked for."""
    calls = []
    inner = plant._beta

    def beta(x, nu):
        calls.append(np.shape(x)[-1])
        return inner(x, nu)

    return dataclasses.replace(plant, _beta=beta), calls


def test_numpy_loop_evaluates_each_beta_once():
    n = 32
    x = grid("accurate", n)
    u0 = initial_condition("sin:1:0.1", x)
    # ν-free: once per run
    p, calls = _counting(plants.expression(FORMULAS["nu-free"]))
    simulate(p, "open", u0, scheme="accurate", n=n, T=1.0, engine="numpy")
    assert calls == [n + 1]
    # ν-dependent: per step a row at v = u(0,t), a row at the fixed point v⁺, and β(0, ·) alone for
    # the fixed point's three sweeps (the row at u(0,0) of the first record is reused by step 1)
    p, calls = _counting(plants.expression(FORMULAS["chebyshev-like"]))
    r = simulate(p, "open", u0, scheme="accurate", n=n, T=1.0, engine="numpy")
    assert calls.count(n + 1) == 2 * r.steps and calls.count(1) == 3 * r.steps and len(calls) == 5 * r.steps


def _without_erf(monkeypatch):
    ops = {f: op for f, op in pg.FUNCTION_OPS.items() if f is not sp.erf}
    monkeypatch.setattr(pg, "FUNCTION_OPS", ops)
    pg.lower.cache_clear()  # (cleared again after the test by the fixture)


@pytest.fixture
def fresh_lowering():
    pg.lower.cache_clear()
    yield
    pg.lower.cache_clear()


def test_an_unsupported_function_falls_back_to_numpy_or_is_refused(monkeypatch, fresh_lowering, capsys):
    _without_erf(monkeypatch)
    p = plants.expression("erf(x)*nu + 1")
    x = grid("accurate", 16)
    u0 = initial_condition("const:0.1", x)
    r = simulate(p, "linear", u0, scheme="accurate", n=16, T=0.5)
    assert r.engine == "numpy" and "erf" in r.engine_note
    with pytest.raises(ValueError, match=r"engine='numba' cannot run this case: .*no operation for erf"):
        simulate(p, "linear", u0, scheme="accurate", n=16, T=0.5, engine="numba")
    argv = ["simulate", "--beta", "erf(x)*nu + 1", "--ic", "const:0.1", "--scheme", "accurate", "--n", "16",
            "--T", "0.5", "--engine", "numba", "--json"]
    assert main(argv) == 3
    err = capsys.readouterr().err
    assert "engine='numba'" in err and "erf" in err
    assert main(argv[:-3] + ["--json"]) in (0, 1)  # auto: runs, on numpy, and says why
    captured = capsys.readouterr()
    assert json.loads(captured.out)["engine"] == "numpy"
    assert "the numpy loop ran: plant 'expression': the compiled simulator has no operation for erf" in captured.err


def test_a_plant_without_a_formula_is_refused_by_the_compiled_engine():
    base = plants.chebyshev(3.0)
    p = plants.Plant("hand-made", (), base._beta, base._beta_x, base._beta_nu, base._beta_xnu)
    x = grid("accurate", 16)
    with pytest.raises(ValueError, match="no sympy form of beta"):
        simulate(p, "linear", np.zeros(17), scheme="accurate", n=16, T=0.1, engine="numba")
    r = simulate(p, "linear", initial_condition("const:0.1", x), scheme="accurate", n=16, T=0.1)
    assert r.engine == "numpy" and "no sympy form" in r.engine_note


@pytest.mark.parametrize("engine", ["numba", "numpy"])
def test_a_non_finite_beta_is_an_error_on_both_engines(engine):
    """x**nu is infinite at x = 0 once ν < 0: the run stops with an error, not a 'blow-up'."""
    p = plants.expression("x**nu + 1")
    x = grid("accurate", 32)
    with pytest.raises(ValueError, match="non-finite beta"):
        simulate(p, "linear", initial_condition("sin:1:-0.3", x), scheme="accurate", n=32, T=1.0, engine=engine)


def test_malformed_programs_are_rejected_by_the_depth_check():
    ok = np.array([cc.OP_X, 0, cc.OP_CONST, 0, cc.OP_MUL, 0], dtype=np.int64)
    assert cc.program_depth(ok, 1, 1) == 2
    for bad in ([cc.OP_X, 0, cc.OP_MUL, 0], [cc.OP_CONST, 5], [cc.OP_X, 0, cc.OP_X, 0], [99, 0], [cc.OP_X]):
        assert cc.program_depth(np.array(bad, dtype=np.int64), 1, 1) == -1, bad


def test_unknown_sympy_nodes_and_symbols_are_unsupported():
    x, nu = plants.X, plants.NU
    with pytest.raises(pg.Unsupported, match="no operation for besselj"):
        pg.lower(sp.besselj(0, x) * nu)
    with pytest.raises(pg.Unsupported, match=r"free symbols \['a'\]"):
        pg.lower(sp.Symbol("a") * x)


def test_operator_controller_gets_the_whole_batch_in_one_call():
    """gs-operator: one predict call per kernel evaluation with every live row, and one
    interpolation for all rows (equal to the per-row interpolation)."""
    from workbench import kernels
    from workbench.simulate import controllers as ctl

    n = 40
    x = grid("accurate", n)
    g = np.linspace(0.01, 1.0, 57)
    shapes = []

    def predict(beta, nu):
        shapes.append(beta.shape)
        xf = np.arange(801) / 800
        kf = kernels.kernel_from_samples(plants.chebyshev(3.0).beta(xf[None, :], nu[:, None]), 1 / 800)
        return np.stack([np.interp(g, xf, row) for row in kf])

    u0 = np.array([initial_condition(f"random:{s}:0.1", x) for s in range(3)])
    r = simulate(plants.chebyshev(3.0), Controller("gs-operator", predict=predict, grid_x=g), u0,
                 scheme="accurate", n=n, T=1.0)
    assert r.engine == "numpy" and "torch" in r.engine_note
    assert set(shapes) == {(3, len(g))} and r.steps + 1 <= len(shapes) <= r.steps + 3
    rows = np.random.default_rng(0).normal(size=(4, len(g)))
    w = ctl.interpolation_weights(x, g)
    for row, got in zip(rows, w.apply(rows)):
        inside = x >= g[0]
        np.testing.assert_allclose(got[inside], np.interp(x[inside], g, row), rtol=1e-14, atol=1e-14)
        slope = (row[1] - row[0]) / (g[1] - g[0])
        np.testing.assert_allclose(got[~inside], row[0] + (x[~inside] - g[0]) * slope, rtol=1e-14, atol=1e-14)
