"""Computations behind the constants report: sweeps, asymptotic orders, monotonicity,
tightening gains, printed-vs-measured bounds.  No plotting here (see report/constants.py).

Every number is an exact (Arb) evaluation through ``constants``; CasADi is used only for
elasticities and the optimisation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..constants.api import constants
from ..constants.chain import BOUND_NAMES
from ..constants.result import Quantity
from ..verdict import Verdict

KEY = ("eps_star", "R0", "Omega0", "M")

# The paper's claimed orders as c → ∞: constant = O(c^p e^{b c}) → (b, p)
CLAIMS = {
    "full-kernel": {
        "eps_star": ((-0.5, 0.0), "ε* = O(e^{-c/2}) (Theorem 3, Lemma 4 `lemma:V_bound`)"),
        "R0": ((-1.0, 1.0), "R₀ = O(c e^{-c}) (Lemma 4 `lemma:V_bound`)"),
        "Psi0": ((-2.0, 1.0), "Ψ₀ = O(c e^{-2c}) (Lemma 5 `lemma:local_stability_target`)"),
        "Omega0": ((-2.0, 1.0), "Ω₀ = O(c e^{-2c}) (Theorem 3)"),
        "M": ((1.0, 0.0), "M = f(B̆) e^c (Theorem 3)"),
    },
    "gain-only": {
        "eps_star": ((-0.5, 0.0), "ε* = O(e^{-c/2}) (Theorem 5, Lemma 8 `lemma:lyap_loc_estimate_pbc`)"),
        "R0": ((-1.0, 1.0), "R₀ = O(c e^{-c}) (Lemma 8 `lemma:lyap_loc_estimate_pbc`)"),
        "Psi0": ((-2.0, 0.0), "Ψ₀ = O(e^{-2c}) (Lemma 9 `lemma:loc_exp_stability_target_pbc`)"),
        "Omega0": ((-2.0, 0.0), "Ω₀ = O(e^{-2c}) (Theorem 5)"),
        "M": ((1.0, 1.0), "M = f(B̆) c e^c (Theorem 5)"),
    },
}


def log10_sweep(approach, variant, cs, bounds, B_nu, sups=None, names=KEY) -> dict[str, np.ndarray]:
    """Exact log₁₀ of each constant in ``names`` for every c (NaN where a step failed)."""
    out = {n: np.full(len(cs), np.nan) for n in names}
    failures = []
    for i, c in enumerate(cs):
        r = constants(approach, float(c), bounds, B_nu, variant, sups)
        if r.failure is not None:
            failures.append((float(c), r.failure.message()))
        for n in names:
            if n in r.values:
                out[n][i] = r.values[n].log10
    out["failures"] = failures
    return out


def bound_sweep(approach, variant, c, bounds, B_nu, factors, sups=None, names=KEY) -> dict[str, dict[str, np.ndarray]]:
    """log₁₀ of each constant when one bound B_i is scaled by each factor (others fixed)."""
    res = {}
    for i, b in enumerate(BOUND_NAMES):
        cols = {n: np.full(len(factors), np.nan) for n in names}
        for j, f in enumerate(factors):
            B = [float(x) for x in bounds]
            B[i] *= float(f)
            r = constants(approach, c, B, B_nu, variant, sups)
            for n in names:
                if n in r.values:
                    cols[n][j] = r.values[n].log10
        res[b] = cols
    return res


@dataclass(frozen=True)
class OrderFit:
    """Fit of ln X = a + b c + p ln c over large c, against the paper's claim (b₀, p₀)."""

    approach: str
    variant: str
    name: str
    claim: str
    claimed: tuple[float, float]
    b: float
    p: float
    max_residual: float
    c_range: tuple[float, float]
    verdict: str


def fit_order(approach, variant, name, bounds, B_nu, c_range=(30.0, 150.0), n=40, sups=None) -> OrderFit:
    """Fit the large-c order of constant ``name`` and compare with the paper's claim."""
    lo = max(c_range[0], 1.0 if approach == "gain-only" else c_range[0])
    cs = np.linspace(lo, c_range[1], n)
    y = log10_sweep(approach, variant, cs, bounds, B_nu, sups, names=(name,))[name] * math.log(10)
    A = np.column_stack([np.ones_like(cs), cs, np.log(cs)])
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = float(np.max(np.abs(A @ coef - y)))
    (b0, p0), claim = CLAIMS[approach][name]
    b, p = float(coef[1]), float(coef[2])
    tol_b, tol_p = 1e-3, 0.05
    if b < b0 - tol_b:
        verdict = f"holds, not tight: decays faster (e^{{{b:.3f}c}})"
    elif abs(b - b0) <= tol_b:
        if abs(p - p0) <= tol_p:
            verdict = "holds, tight"
        elif p < p0:
            verdict = f"holds, not tight: actual order c^{p:.2f} e^{{{b0:g}c}}"
        else:
            verdict = f"stated O-bound false: actual order c^{p:.2f} e^{{{b0:g}c}}" + _direction(name)
    else:
        verdict = f"stated O-bound false: actual rate e^{{{b:.3f}c}}" + _direction(name)
    return OrderFit(approach, variant, name, claim, (b0, p0), b, p, resid, (float(cs[0]), float(cs[-1])), verdict)


def _direction(name: str) -> str:
    return " (larger than stated: better for the guarantee)" if name != "M" else " (larger overshoot than stated)"


@dataclass(frozen=True)
class Violation:
    """A guarantee that improves when a bound gets larger (or tightened < printed)."""

    approach: str
    variant: str
    constant: str
    what: str
    c: float
    bounds: tuple
    log10_before: float
    log10_after: float


def monotonicity_scan(approach, variant, base_bounds, B_nu, cs, factors=(0.5, 2.0), names=("eps_star", "Omega0")) -> list[Violation]:
    """Check that ε* and Ω₀ do not increase when any single bound increases.

    For every c in ``cs``, every bound i and every factor f: compare the constant at
    B and at B with B_i·f (f > 1) or B_i/f... (pairs ordered so the second is larger).
    """
    out = []
    for c in cs:
        for i, b in enumerate(BOUND_NAMES):
            for f in factors:
                small = [float(x) for x in base_bounds]
                large = list(small)
                if f > 1:
                    large[i] *= f
                else:
                    small[i] *= f
                r1 = constants(approach, c, small, B_nu, variant)
                r2 = constants(approach, c, large, B_nu, variant)
                for n in names:
                    if n in r1.values and n in r2.values and r2.values[n].log10 > r1.values[n].log10 + 1e-12:
                        out.append(Violation(approach, variant, n, f"increasing {b} ×{large[i] / small[i]:g} increases {n}",
                                             float(c), tuple(small), r1.values[n].log10, r2.values[n].log10))
    return out


def tightened_vs_printed(approach, c, bounds, B_nu, sups=None, names=("eps_star", "R0", "Omega0", "M")) -> dict:
    """Orders of magnitude gained by ``corrected`` and ``tightened`` over ``printed``.

    Returns name → {"printed": log10, "corrected": log10, "tightened": log10,
    "gain_tightened": log10(tightened/printed) (sign flipped for M, where smaller is better)}.
    """
    rs = {v: constants(approach, c, bounds, B_nu, v, sups if v == "tightened" else None)
          for v in ("printed", "corrected", "tightened")}
    out = {}
    for n in names:
        row = {v: (rs[v].values[n].log10 if n in rs[v].values else float("nan")) for v in rs}
        sign = -1.0 if n == "M" else 1.0
        row["gain_tightened"] = sign * (row["tightened"] - row["printed"])
        row["gain_corrected"] = sign * (row["corrected"] - row["printed"])
        out[n] = row
    failures = {v: r.failure.message() for v, r in rs.items() if r.failure is not None}
    return {"rows": out, "failures": failures}


@dataclass(frozen=True)
class BracketCheck:
    """The corrected w_x(0,t)² bracket of Lemma 8 (`lemma:lyap_loc_estimate_pbc`) evaluated at the printed (R₀, ε*).

    value = c/16 - e^c R₀ (4 ε*² Γ̄₁² + 2 Ω̄²) (Arb ball); ``verdict``: PASS if value > 0,
    FAIL if value < 0, UNDECIDED if the ball contains 0.  If it fails, the printed ε* is not justified by the proof as written.
    """

    c: float
    bounds: tuple
    value: str
    verdict: Verdict
    printed_eps_star: object  # workbench.constants.Quantity (value, log10)
    corrected_eps_star: object


def printed_gain_only_bracket(c, bounds, B_nu, variant: str = "printed") -> BracketCheck:
    """Does the gain-only (R₀, ε*) of ``variant`` satisfy the corrected bracket of eq. `wx0_pbc_final_bound`?"""
    import flint

    from ..balls import arb_precision, current_precision, decide_less

    r = constants("gain-only", c, bounds, B_nu, variant)
    rc = constants("gain-only", c, bounds, B_nu, "corrected")
    with arb_precision(max(current_precision(), r.precision_bits)):
        cc = flint.arb(float(c))
        val = cc / 16 - cc.exp() * r.ball("R0") * (4 * r.ball("eps_star") ** 2 * r.ball("Gamma1_bar") ** 2
                                                  + 2 * r.ball("Omega_bar") ** 2)
        holds = decide_less(flint.arb(0), val)
        if holds is False and val.contains(0):
            holds = None
        text = val.str(8)
    return BracketCheck(float(c), tuple(float(b) for b in bounds), text, Verdict.from_decision(holds),
                        Quantity.of(r.eps_star), Quantity.of(rc.eps_star))


@dataclass(frozen=True)
class BnuOptimum:
    """Best (c, B_ν) for a plant: B̆ (and sups) re-measured at every B_ν of the grid."""

    approach: str
    variant: str
    rows: tuple  # (B_nu, c*, Ω₀, ε*, status), Ω₀ and ε* as Quantity (value, log10)
    best_B_nu: float
    best_c: float
    best_Omega0: object  # workbench.constants.Quantity


def optimal_c_and_B_nu(approach, plant, B_nus, variant="printed") -> BnuOptimum:
    """Maximise Ω₀ over c (IPOPT) for each B_ν in ``B_nus``, with B̆ = estimate_bounds(plant, B_ν).

    With B̆ fixed, Ω₀ is nondecreasing in B_ν (R₀ = min(R₃, B_ν²/2)), so B_ν is only a
    real trade-off through the plant: larger B_ν means larger sups of β and its derivatives.
    """
    from ..bounds import estimate_bounds
    from ..constants.casadi_ import optimal_c
    from ..constants.sups import measured_sups

    rows = []
    for B_nu in B_nus:
        b = estimate_bounds(plant, float(B_nu))
        bounds = b.upper
        sups = measured_sups(plant, float(B_nu), n=64, m=21) if variant == "tightened" else None
        o = optimal_c(approach, bounds, float(B_nu), variant, sups)
        rows.append((float(B_nu), o.c, o.Omega0, o.eps_star, o.solver_status))
    best = max(rows, key=lambda r: r[2].log10)
    return BnuOptimum(approach, variant, tuple(rows), best[0], best[1], best[2])


def full_kernel_R1_crossover(bounds, B_nu, c_lo: float = 1.0, c_hi: float = 5000.0, iterations: int = 40) -> float | None:
    """The c beyond which R₃ = R₁ = β₂⁻¹(1/8) (~e^{-c}) instead of c e^{-c}/(64(Ω̄_x1²+Ω̄_x2²)).

    Past it R₀, Ψ₀, Ω₀ lose the factor c of the orders claimed in Lemma 4 (`lemma:V_bound`), Lemma 5 (`lemma:local_stability_target`) and
    Theorem 3.  Bisection on which branch is active (None if it does not switch in range).
    """
    def r1_active(c):
        r = constants("full-kernel", c, bounds, B_nu)
        return r.R3.value == r.R1.value

    if r1_active(c_lo) or not r1_active(c_hi):
        return None
    lo, hi = c_lo, c_hi
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if r1_active(mid) else (mid, hi)
    return hi
