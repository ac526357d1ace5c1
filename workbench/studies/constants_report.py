"""Everything the ``constants`` report shows, computed (no drawing, no Markdown).

:func:`compute` runs, in the report's order, the bound check, the headline constants and
cross-checks at c = 1, the c-sweeps per plant, the bound sweeps, the order fits, the optimal
c, the elasticities, the tightening gains, the monotonicity scans, the Lemma 8 (`lemma:lyap_loc_estimate_pbc`) bracket and
the B_ν trade-off, and returns them in a frozen :class:`ConstantsReport`.  The report
module (:mod:`workbench.report.constants`) only tabulates and draws it.

Sizes: full = γ ∈ {3, 5} at B_ν = 0.1 and γ = 3 at B_ν = 0.5, 96 c-points per curve,
25 bound factors; ``quick`` = γ = 3, B_ν = 0.1 only, 24 c-points, 7 factors.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from .. import plants
from ..bounds import estimate_bounds
from ..constants import constants, cross_check, measured_sups, optimal_c
from ..constants.casadi_ import elasticities
from .constants import (
    bound_sweep, fit_order, full_kernel_R1_crossover, log10_sweep, monotonicity_scan, optimal_c_and_B_nu,
    printed_gain_only_bracket, tightened_vs_printed,
)

ISSUE_BOUNDS = ("5", "7.85398", "48.0155", "30.9529")
VARIANTS = ("printed", "corrected", "tightened")
APPROACHES = ("full-kernel", "gain-only")
HEADLINE = ("eps_star", "R0", "Psi0", "Omega0", "M", "delta", "rho")
FIT_NAMES = ("eps_star", "R0", "Psi0", "Omega0", "M")
LEMMA8_POINTS = (((0.1, 0.1, 0.1, 0.1), 100.0), ((0.05, 0.05, 0.05, 0.05), 100.0), ((0.1, 0.1, 0.1, 0.1), 0.1),
                 ((0.5, 0.5, 0.5, 0.5), 100.0))
EPSILONS = (1e-2, 1e-3)


def configs(quick: bool) -> list[tuple[float, float]]:
    """The (γ, B_ν) plants of the report."""
    if quick:
        return [(3.0, 0.1)]
    return [(3.0, 0.1), (5.0, 0.1), (3.0, 0.5)]


@dataclass(frozen=True)
class ConstantsReport:
    """The computed content of the constants report (see the field comments for keys)."""

    quick: bool
    configs: tuple                 # ((γ, B_ν), ...)
    plant_data: dict               # (γ, B_ν) -> (Bounds, measured sups dict)
    headline: dict                 # (approach, variant) -> ConstantsResult at c = 1, issue bounds, B_ν = 0.1
    gain_only_printed: object      # ConstantsResult, gain-only printed at c = 1 (issue bounds)
    cross_checks: dict             # (approach, variant) -> cross_check dict; ("gain-only", "tightened+sups") too
    n_c: int
    curves: dict                   # (γ, B_ν) -> {(approach, variant): (cs, log10 sweep dict)}
    curve_failures: dict           # (γ, B_ν) -> [(approach, variant, c, message)]
    factors: np.ndarray
    bounds3: tuple                 # measured upper bounds, γ = 3, B_ν = 0.1
    bound_data: dict               # approach -> bound_sweep result (printed, c = 1)
    windows: tuple
    fits: tuple                    # ((approach, variant, name, window, OrderFit), ...)
    r1_crossover: float | None
    optimal: dict                  # (γ, B_ν, approach, variant) -> optimal_c result
    constrained: tuple             # ((approach, ε, optimal_c result), ...)
    elasticity: dict               # (approach, variant) -> (c, elasticities dict)
    tightening: tuple              # ((γ, B_ν, approach, c, tightened_vs_printed dict), ...)
    tightening_go3: dict           # tightened_vs_printed rows, gain-only, c = 1, γ = 3, B_ν = 0.1
    mono_bases: tuple
    mono_cs: tuple
    violations: tuple              # monotonicity Violation records
    worse: tuple                   # ((approach, c, bounds, name, 'corrected'|'printed', log10 tightened, log10 other), ...)
    lemma9: tuple                  # ((bounds, B_ν, c, printed BracketCheck, corrected BracketCheck), ...)
    b_nus: np.ndarray
    b_nu_opt: dict                 # (approach, variant) -> BnuOptimum
    sharp: dict                    # (γ, B_ν) -> SharpCurve (Lemma S; the B_ν = 0.1 plants)
    seconds: float


@dataclass(frozen=True)
class SharpCurve:
    """Lemma S (docs/sharp_roa.md) for one plant: per approach, its ε-threshold and its region for
    the exact kernel at each c (``points``: approach -> ((c, b, log10 Ω₀, ε_lo, ε_hi), ...)), the
    tightened chain's log10 ε*(c) and Ω₀(c) at the same c (``tightened``: approach -> ((log10 ε*,
    log10 Ω₀), ...)), and the best region (``best``: approach -> (b, c, log10 Ω₀, ε-threshold at that c))."""

    cs: tuple
    points: dict
    tightened: dict
    best: dict


def sharp_curves(plant_data: dict, quick: bool) -> dict:
    """:class:`SharpCurve` of each B_ν = 0.1 plant (Lemma S's kernel cells are enclosed for B_ν = 0.1 only
    here: at B_ν = 0.5 they cost five times as much)."""
    from ..certify.sharp import kernel_cells, sharp_region
    from ..certify.sharp.chain import threshold

    cs = (0.5, 1.0, 2.0) if quick else (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0, 8.0)
    out = {}
    for (gamma, B_nu), (b, sups_p) in tqdm([kv for kv in plant_data.items() if kv[0][1] == 0.1],
                                          desc="constants: Lemma S", file=sys.stderr):
        plant = plants.chebyshev(gamma)
        cells = kernel_cells(plant, B_nu)
        bounds = tuple(float(x) for x in b.upper)
        points, tight, best = {}, {}, {}
        for ap in APPROACHES:
            ths = [threshold(cells, ap, c) for c in cs]
            points[ap] = tuple((t.c, t.b, t.Omega0_exact_kernel.log10, t.eps_lo, t.eps_hi) for t in ths)
            rows = []
            for c in cs:
                if ap == "gain-only" and c < 1.0:  # the paper's gain-only chain needs c ≥ 1 (Lemma 8); Lemma S does not
                    rows.append((float("nan"), float("nan")))
                    continue
                r = constants(ap, c, bounds, B_nu, "tightened", sups_p)
                rows.append((r.values["eps_star"].log10, r.values["Omega0"].log10) if r.failure is None
                            else (float("nan"), float("nan")))
            tight[ap] = tuple(rows)
            reg = sharp_region(plant, B_nu, ap, cells=cells)
            best[ap] = (reg.b, reg.c, reg.Omega0.log10, threshold(cells, ap, reg.c).eps_lo)
        out[(gamma, B_nu)] = SharpCurve(cs, points, tight, best)
    return out


def compute(quick: bool) -> ConstantsReport:
    """All of it (about a minute full size on the 2-core machine, seconds quick)."""
    t0 = time.perf_counter()
    n_c = 24 if quick else 96
    factors = np.geomspace(0.1, 10.0, 7 if quick else 25)

    plant_data = {}
    for gamma, B_nu in tqdm(configs(quick), desc="constants: bounds + sups", file=sys.stderr):
        p = plants.chebyshev(gamma)
        b = estimate_bounds(p, B_nu)
        plant_data[(gamma, B_nu)] = (b, measured_sups(p, B_nu, n=64 if quick else 128, m=21 if quick else 41))
    sups3 = plant_data[(3.0, 0.1)][1]

    headline = {(ap, v): constants(ap, 1.0, ISSUE_BOUNDS, "0.1", v) for ap in APPROACHES for v in VARIANTS}
    go = constants("gain-only", 1.0, ISSUE_BOUNDS, "0.1")
    ccs = {(ap, v): cross_check(ap, 1.0, ISSUE_BOUNDS, "0.1", v) for ap in APPROACHES for v in VARIANTS}
    ccs[("gain-only", "tightened+sups")] = cross_check("gain-only", 1.0, plant_data[(3.0, 0.1)][0].upper, 0.1,
                                                       "tightened", sups3)

    curves, curve_failures = {}, {}
    for (gamma, B_nu), (b, sups_p) in tqdm(plant_data.items(), desc="constants: c sweeps", file=sys.stderr):
        bounds = tuple(float(x) for x in b.upper)
        cv, fails = {}, []
        for ap in APPROACHES:
            cs = np.linspace(1.0 if ap == "gain-only" else 0.05, 10.0, n_c)
            for v in VARIANTS:
                ys = log10_sweep(ap, v, cs, bounds, B_nu, sups_p if v == "tightened" else None)
                fails += [(ap, v, c, m) for c, m in ys["failures"]]
                cv[(ap, v)] = (cs, ys)
        curves[(gamma, B_nu)] = cv
        curve_failures[(gamma, B_nu)] = fails

    bounds3 = tuple(float(x) for x in plant_data[(3.0, 0.1)][0].upper)
    bound_data = {ap: bound_sweep(ap, "printed", 1.0, bounds3, 0.1, factors) for ap in APPROACHES}

    windows = ((30.0, 150.0),) if quick else ((30.0, 150.0), (2000.0, 4000.0))
    fits = []
    for ap in APPROACHES:
        for v in (("printed",) if quick else VARIANTS):
            for n in FIT_NAMES:
                for w in windows:
                    f = fit_order(ap, v, n, bounds3, 0.1, c_range=w, n=12 if quick else 30,
                                  sups=sups3 if v == "tightened" else None)
                    fits.append((ap, v, n, w, f))
    cross = full_kernel_R1_crossover(bounds3, 0.1)

    opt = {}
    for (gamma, B_nu), (b, sups_p) in plant_data.items():
        bounds = tuple(float(x) for x in b.upper)
        for ap in APPROACHES:
            for v in VARIANTS:
                opt[(gamma, B_nu, ap, v)] = optimal_c(ap, bounds, B_nu, v, sups_p if v == "tightened" else None)
    constrained = tuple((ap, eps, optimal_c(ap, bounds3, 0.1, "tightened", sups3, epsilon=eps))
                        for ap in APPROACHES for eps in EPSILONS)

    elast = {}
    for ap in APPROACHES:
        for v in ("printed", "tightened"):
            o = opt[(3.0, 0.1, ap, v)]
            elast[(ap, v)] = (o.c, elasticities(ap, o.c, bounds3, 0.1, v, sups3 if v == "tightened" else None))

    tightening = []
    for (gamma, B_nu), (b, sups_p) in plant_data.items():
        bounds = tuple(float(x) for x in b.upper)
        for ap in APPROACHES:
            for c in sorted({1.0, round(opt[(gamma, B_nu, ap, 'printed')].c, 4)}):
                tightening.append((gamma, B_nu, ap, c, tightened_vs_printed(ap, c, bounds, B_nu, sups_p)))
    t_go3 = tightened_vs_printed("gain-only", 1.0, bounds3, 0.1, sups3)["rows"]

    bases = (bounds3, (0.1, 0.1, 0.1, 0.1), (2.0, 0.3, 9.0, 1.5))
    cs_mono = (1.0, 2.0, 5.0) if quick else (1.0, 1.5, 2.0, 3.0, 5.0, 8.0)
    viol = []
    for ap in APPROACHES:
        for v in VARIANTS:
            for base in bases:
                viol += monotonicity_scan(ap, v, base, 0.1, cs_mono)
    worse = []
    for ap in APPROACHES:
        for c in cs_mono:
            for base in bases:
                rp = constants(ap, c, base, 0.1, "printed")
                rc = constants(ap, c, base, 0.1, "corrected")
                rt = constants(ap, c, base, 0.1, "tightened")
                for n in ("eps_star", "Omega0"):
                    if rt.values[n].log10 < rc.values[n].log10 - 1e-12:
                        worse.append((ap, c, base, n, "corrected", rt.values[n].log10, rc.values[n].log10))
                    if rt.values[n].log10 < rp.values[n].log10 - 1e-12:
                        worse.append((ap, c, base, n, "printed", rt.values[n].log10, rp.values[n].log10))

    lemma9 = []
    for base, bnu in (*LEMMA8_POINTS, (bounds3, 0.1)):
        for c in (1.0, 2.0):
            lemma9.append((base, bnu, c, printed_gain_only_bracket(c, base, bnu, "printed"),
                           printed_gain_only_bracket(c, base, bnu, "corrected")))

    bnus = np.geomspace(0.02, 2.0, 4 if quick else 8)
    b_nu_opt = {(ap, v): optimal_c_and_B_nu(ap, plants.chebyshev(3.0), bnus, v)
                for ap in APPROACHES for v in ("printed", "tightened")}

    return ConstantsReport(
        quick=bool(quick), configs=tuple(configs(quick)), plant_data=plant_data, headline=headline,
        gain_only_printed=go, cross_checks=ccs, n_c=n_c, curves=curves, curve_failures=curve_failures,
        factors=factors, bounds3=bounds3, bound_data=bound_data, windows=windows, fits=tuple(fits),
        r1_crossover=cross, optimal=opt, constrained=constrained, elasticity=elast, tightening=tuple(tightening),
        tightening_go3=t_go3, mono_bases=bases, mono_cs=cs_mono, violations=tuple(viol), worse=tuple(worse),
        lemma9=tuple(lemma9), b_nus=bnus, b_nu_opt=b_nu_opt, sharp=sharp_curves(plant_data, quick),
        seconds=time.perf_counter() - t0,
    )


__all__ = ["APPROACHES", "ConstantsReport", "ISSUE_BOUNDS", "SharpCurve", "VARIANTS", "compute", "configs",
           "sharp_curves"]
