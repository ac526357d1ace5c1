"""The constants as CasADi Functions in the log domain: elasticities and IPOPT optimisation.

Every constant X > 0 is represented by ln X, built from the same sympy chain as the
Arb/mpmath evaluator, with rules that never overflow or underflow in double:

    ln(a·b) = ln a + ln b,   ln(a^p) = p ln a,   ln(e^z) = z,   ln min(a, b) = min(ln a, ln b)
    ln(Σ⁺ - Σ⁻) = L⁺ + ln(-expm1(L⁻ - L⁺)),  L^± = logsumexp of the positive / negative terms

(exponents such as α, k̄, c stay moderate and are built in the value domain).  The
fixed point y₁ of R₁ (full-kernel) is solved by 40 unrolled iterations of its log-domain
contraction (factor ≤ 1/4), so its derivatives are those of the implicit function.

Inputs of every Function: ``c``, ``logB`` = ln(B_β, B_βν, B_βx, B_βxν), ``B_nu`` and
``logS`` = ln(sup|k|, sup|k_ν|, sup|k_x|, sup|k_xν|, sup|l|, sup|l_ν|) (ignored unless
the chain uses measured sups).  Output ``logX``: the natural logs of every constant, in
chain order.

Uses: ``log_values`` (cross-checked against mpmath in the tests, ≤ 1e-8 relative),
``elasticities`` (∂ ln X / ∂ ln B_i: which bound drives the conservatism) and
``optimal_c`` (IPOPT: the c maximising Ω₀, optionally subject to ε < ε*(c)).  Min/max
make these functions piecewise smooth; IPOPT is started from the best point of a
200-point grid and its answer is re-checked against that grid and re-evaluated exactly.
"""

from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import mpmath
import numpy as np
import sympy as sp

from ..errors import InputError
from .api import chain_for, check_inputs, constants
from .chain import BOUND_NAMES, SUP_NAMES, Chain, c as C_SYM, B_nu as BNU_SYM
from .result import OptimalC, Quantity

FIXED_POINT_ITERATIONS = 40


class _Builder:
    """Translate sympy expressions into CasADi SX log-domain (``L``) or value (``V``) form."""

    def __init__(self, logs: dict, c_value):
        self.logs = logs  # symbol name -> SX (natural log)
        self.c_value = c_value

    def L(self, e):
        if isinstance(e, sp.Symbol):
            return self.logs[e.name]
        if isinstance(e, sp.Rational):
            if e <= 0:
                raise InputError(f"log of a non-positive constant {e}")
            return ca.SX(math.log(float(e)))
        if isinstance(e, sp.Mul):
            coeff, rest = e.as_coeff_Mul()
            if coeff < 0:
                raise InputError(f"log of a negative product {e}")
            out = ca.SX(math.log(float(coeff))) if coeff != 1 else ca.SX(0)
            for a in sp.Mul.make_args(rest):
                out = out + self.L(a)
            return out
        if isinstance(e, sp.Pow):
            b, p = e.args
            return float(p) * self.L(b)
        if isinstance(e, sp.exp):
            return self.V(e.args[0])
        if isinstance(e, sp.Min):
            return _fold(ca.fmin, [self.L(a) for a in e.args])
        if isinstance(e, sp.Max):
            return _fold(ca.fmax, [self.L(a) for a in e.args])
        if isinstance(e, sp.Add):
            pos, neg = [], []
            for t in e.args:
                coeff, rest = t.as_coeff_Mul()
                lt = ca.SX(math.log(abs(float(coeff))))
                if rest != 1:
                    lt = lt + self.L(rest)
                (pos if coeff > 0 else neg).append(lt)
            lp = _lse(pos)
            if not neg:
                return lp
            return lp + ca.log(-ca.expm1(_lse(neg) - lp))
        raise NotImplementedError(f"log-domain form of {type(e).__name__}: {e}")

    def V(self, e):
        if isinstance(e, sp.Symbol):
            if e == C_SYM:
                return self.c_value
            return ca.exp(self.logs[e.name])
        if isinstance(e, sp.Rational):
            return ca.SX(float(e))
        if isinstance(e, sp.Add):
            return _fold(lambda a, b: a + b, [self.V(a) for a in e.args])
        if isinstance(e, sp.Mul):
            return _fold(lambda a, b: a * b, [self.V(a) for a in e.args])
        if isinstance(e, sp.Pow):
            b, p = e.args
            return self.V(b) ** float(p)
        if isinstance(e, sp.exp):
            return ca.exp(self.V(e.args[0]))
        if isinstance(e, sp.Min):
            return _fold(ca.fmin, [self.V(a) for a in e.args])
        if isinstance(e, sp.Max):
            return _fold(ca.fmax, [self.V(a) for a in e.args])
        raise NotImplementedError(f"value form of {type(e).__name__}: {e}")


def _fold(op, xs):
    out = xs[0]
    for x in xs[1:]:
        out = op(out, x)
    return out


def _lse(xs):
    if len(xs) == 1:
        return xs[0]
    m = _fold(ca.fmax, xs)
    return m + ca.log(_fold(lambda a, b: a + b, [ca.exp(x - m) for x in xs]))


@lru_cache(maxsize=None)
def _symbolic(chain: Chain):
    c = ca.SX.sym("c")
    logB = ca.SX.sym("logB", 4)
    B_nu = ca.SX.sym("B_nu")
    logS = ca.SX.sym("logS", 6)
    syms = chain.input_symbols
    logs = {C_SYM.name: ca.log(c), BNU_SYM.name: ca.log(B_nu)}
    for i, n in enumerate(BOUND_NAMES):
        logs[syms[n].name] = logB[i]
    if chain.with_sups:
        for i, n in enumerate(SUP_NAMES):
            logs[syms[f"sup_{n}"].name] = logS[i]
    b = _Builder(logs, c)
    out = []
    for step in chain.steps:
        if step.kind == "fixed_point":
            u = b.L(step.bracket[1])
            for _ in range(FIXED_POINT_ITERATIONS):
                logs[step.var.name] = u
                u = b.L(step.expr)
            logs.pop(step.var.name)
            val = u
        else:
            val = b.L(step.expr)
        logs[step.symbol.name] = val
        out.append(val)
    return c, logB, B_nu, logS, ca.vertcat(*out)


@lru_cache(maxsize=None)
def log_function(approach: str, variant: str = "printed", with_sups: bool = False) -> ca.Function:
    """CasADi Function (c, logB, B_nu, logS) -> logX (natural logs, chain order)."""
    chain = chain_for(approach, variant, with_sups)
    c, logB, B_nu, logS, out = _symbolic(chain)
    return ca.Function(f"log_constants_{approach.replace('-', '_')}_{variant}", [c, logB, B_nu, logS], [out],
                       ["c", "logB", "B_nu", "logS"], ["logX"])


@lru_cache(maxsize=None)
def jacobian_function(approach: str, variant: str = "printed", with_sups: bool = False) -> ca.Function:
    """CasADi Function (c, logB, B_nu, logS) -> (∂logX/∂logB, ∂logX/∂ln c, ∂logX/∂ln B_ν)."""
    chain = chain_for(approach, variant, with_sups)
    c, logB, B_nu, logS, out = _symbolic(chain)
    return ca.Function(f"elasticities_{approach.replace('-', '_')}_{variant}", [c, logB, B_nu, logS],
                       [ca.jacobian(out, logB), ca.jacobian(out, c) * c, ca.jacobian(out, B_nu) * B_nu],
                       ["c", "logB", "B_nu", "logS"], ["dlogB", "dlogc", "dlogBnu"])


def _args(bounds, B_nu, sups):
    logB = np.log(np.asarray([float(x) for x in bounds], dtype=float))
    logS = np.zeros(6) if sups is None else np.log(np.asarray([float(sups[k]) for k in SUP_NAMES]))
    return logB, float(B_nu), logS


def log_values(approach, c, bounds, B_nu, variant="printed", sups=None) -> dict[str, float]:
    """ln of every constant (double, log domain) at one c: name -> natural log."""
    check_inputs(approach, c, bounds, B_nu, variant, sups)
    chain = chain_for(approach, variant, sups is not None)
    logB, bnu, logS = _args(bounds, B_nu, sups)
    out = np.asarray(log_function(approach, variant, sups is not None)(float(c), logB, bnu, logS)).ravel()
    return dict(zip(chain.names, out.tolist()))


def log_sweep(approach, cs, bounds, B_nu, variant="printed", sups=None) -> dict[str, np.ndarray]:
    """ln of every constant for each c in ``cs`` (vectorised with Function.map)."""
    cs = np.asarray(cs, dtype=float).ravel()
    chain = chain_for(approach, variant, sups is not None)
    logB, bnu, logS = _args(bounds, B_nu, sups)
    f = log_function(approach, variant, sups is not None).map(cs.size)
    out = np.asarray(f(cs[None, :], logB, bnu, logS))
    return {n: out[i] for i, n in enumerate(chain.names)}


def elasticities(approach, c, bounds, B_nu, variant="printed", sups=None, names=("eps_star", "R0", "Omega0", "M")) -> dict:
    """∂ ln X / ∂ ln (B_β, B_βν, B_βx, B_βxν, c, B_ν) for each constant X in ``names``."""
    check_inputs(approach, c, bounds, B_nu, variant, sups)
    chain = chain_for(approach, variant, sups is not None)
    logB, bnu, logS = _args(bounds, B_nu, sups)
    dB, dc, dn = jacobian_function(approach, variant, sups is not None)(float(c), logB, bnu, logS)
    dB, dc, dn = np.asarray(dB), np.asarray(dc).ravel(), np.asarray(dn).ravel()
    out = {}
    for name in names:
        i = chain.names.index(name)
        row = {b: float(dB[i, j]) for j, b in enumerate(BOUND_NAMES)}
        row["c"] = float(dc[i])
        row["B_nu"] = float(dn[i])
        out[name] = row
    return out


def log_positive(name: str, v) -> float:
    """ln v for a positive number given as float or decimal string (may be below 1e-308)."""
    try:
        x = mpmath.mpf(v) if isinstance(v, str) else mpmath.mpf(float(v))
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a positive finite number, got {v!r}") from None
    if not (mpmath.isfinite(x) and x > 0):
        raise InputError(f"{name} must be a positive finite number, got {v!r}")
    return float(mpmath.log(x))


def default_c_range(approach: str) -> tuple[float, float]:
    return (1.0, 40.0) if approach == "gain-only" else (0.01, 40.0)


def optimal_c(approach, bounds, B_nu, variant="printed", sups=None, epsilon=None, c_range=None,
              n_grid: int = 200) -> OptimalC:
    """The c in ``c_range`` maximising Ω₀(c) (subject to ε < ε*(c) if ``epsilon`` is given).

    IPOPT on ln Ω₀ (and ln ε* - ln ε ≥ 0), started from the best point of an
    ``n_grid``-point log-spaced grid; the answer is re-evaluated exactly (Arb).
    """
    c_lo, c_hi = c_range or default_c_range(approach)
    check_inputs(approach, c_lo, bounds, B_nu, variant, sups)
    if not (math.isfinite(c_hi) and c_hi > c_lo):
        raise InputError(f"c_range must be (lo, hi) with hi > lo, got {c_range!r}")
    log_eps = None
    if epsilon is not None:
        log_eps = log_positive("epsilon", epsilon)
    chain = chain_for(approach, variant, sups is not None)
    i_om, i_eps = chain.names.index("Omega0"), chain.names.index("eps_star")
    logB, bnu, logS = _args(bounds, B_nu, sups)

    grid = np.geomspace(c_lo, c_hi, n_grid)
    sweep = log_sweep(approach, grid, bounds, B_nu, variant, sups)
    obj = sweep["Omega0"].copy()
    feasible = np.isfinite(obj)
    if epsilon is not None:
        feasible &= sweep["eps_star"] > log_eps
    if not feasible.any():
        return OptimalC(approach, variant, float("nan"), Quantity.none(), Quantity.none(), epsilon,
                        "infeasible on the grid: no c with ε < ε*(c)" if epsilon is not None else "no finite Ω₀ on the grid",
                        float("nan"), Quantity.none())
    j = int(np.argmax(np.where(feasible, obj, -np.inf)))
    grid_c, grid_obj = float(grid[j]), float(obj[j])

    x = ca.SX.sym("c")
    f = log_function(approach, variant, sups is not None)
    logX = f(x, logB, bnu, logS)
    nlp = {"x": x, "f": -logX[i_om]}
    lbg, ubg = [], []
    if epsilon is not None:
        nlp["g"] = logX[i_eps] - log_eps
        lbg, ubg = [0.0], [ca.inf]
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-12,
            "ipopt.max_iter": 200,
            "ipopt.bound_relax_factor": 0.0}
    solver = ca.nlpsol("optimal_c", "ipopt", nlp, opts)
    sol = solver(x0=grid_c, lbx=c_lo, ubx=c_hi, lbg=lbg, ubg=ubg)
    status = solver.stats()["return_status"]
    c_opt = min(max(float(sol["x"]), c_lo), c_hi)
    if not (-float(sol["f"]) >= grid_obj - 1e-9):
        status += " (worse than the grid: grid point kept)"
        c_opt = grid_c
    exact = constants(approach, c_opt, bounds, B_nu, variant, sups)
    if exact.failure is not None:
        return OptimalC(approach, variant, c_opt, Quantity.none(), Quantity.none(), epsilon,
                        status + f"; exact evaluation failed: {exact.failure.message()}", grid_c,
                        Quantity.from_log10(grid_obj / math.log(10)), exact)
    return OptimalC(approach, variant, c_opt, Quantity.of(exact.Omega0), Quantity.of(exact.eps_star), epsilon, status,
                    grid_c, Quantity.from_log10(grid_obj / math.log(10)), exact)
