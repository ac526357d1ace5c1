"""Constants engine: hand-checked values, Arb vs mpmath vs CasADi, failures and bad input."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from scipy.optimize import brentq

from workbench.constants import chain_for, constants, optimal_c
from workbench.constants.casadi_ import elasticities, log_sweep, log_values
from workbench.constants.chain import BOUND_NAMES
from workbench.constants.evaluate import run_mpmath
from workbench.errors import InputError
from workbench.verdict import Verdict

PAPER = ("5", "7.85398", "48.0155", "30.9529")
SMALL = (0.1, 0.1, 0.1, 0.1)


def _full_kernel_by_hand(c, B, Bnu):
    """Theorem 3's chain recomputed in double, straight from the paper, ε = 1."""
    Bb, Bbn, Bbx, Bbxn = B
    e = math.exp
    a = max(Bb, Bbx, Bbn, Bbxn)
    knu = a * e(a) * (1 + a)
    kxnu = a * e(a) * (1 + 2 * a) + a**2 * e(a) * (a + 1)
    db, dbx = 1 + Bb, 1 + Bb + Bbx
    lb = (Bb + db) * e(db)
    Om, Om1, Om2 = (knu + 1) * (lb + 1), lb * (knu + 1) + (1 + lb) * (kxnu + 1), knu + 1

    def beta2(V):
        return e(c) * Om**2 * V + e(c) * V * Om**2 * (1 + Bb + math.sqrt(2 * V) * Om) ** 2

    R1 = brentq(lambda V: beta2(V) - 0.125, 0.0, 1.0, xtol=1e-300, rtol=1e-15)
    eps1 = min(1.0, 1 / math.sqrt(2 + 4 * e(c) * (1 + (1 + Bb + math.sqrt(2 * R1) * Om) ** 2)))
    R2 = min(R1, c * e(-c) / (32 * Om**2))
    eps2 = min(eps1, math.sqrt((c / 2 - 8 * e(c) * Om**2 * R2) / (8 * Om**2 * e(c) * R2 + 4 * (1 + Bb) ** 2 * (e(c) - 1) / c)))
    R3 = min(R2, c * e(-c) / (64 * (Om1**2 + Om2**2)))
    eps_star = min(eps2, math.sqrt((c**2 / 2 - 16 * c * e(c) * (Om1**2 + Om2**2) * R3) / (e(c) - 1)) / (2 * (1 + Bb + Bbx)))
    R0 = min(R3, Bnu**2 / 2)
    Psi0 = 2 * e(-c) * R0
    kb = 1 + Bb * e(Bb)
    kxb = 1 + Bbx + Bb**2 * e(Bb) + Bbx * Bb * e(Bb)
    delta = 6 + 4 * kb**2 + 4 * kxb**2
    lxb = kxb + kb * lb + kxb * lb
    rho = 7 + 4 * lb**2 + 4 * lxb**2
    return dict(alpha=a, k_nu_bar=knu, k_xnu_bar=kxnu, l_bar=lb, Omega_bar=Om, Omega_x1_bar=Om1, Omega_x2_bar=Om2,
                R1=R1, eps1=eps1, R2=R2, eps2=eps2, R3=R3, eps_star=eps_star, R0=R0, Psi0=Psi0, k_bar=kb,
                k_x_bar=kxb, delta=delta, l_x_bar=lxb, rho=rho, Omega0=min(Psi0 / delta, Bnu**2), M=rho * e(c) * delta)


def _gain_only_by_hand(c, B, Bnu, corrected=False):
    """Theorem 5's chain recomputed in double, straight from the paper (c ≥ 1)."""
    Bb, Bbn, Bbx, Bbxn = B
    e = math.exp
    kb = Bb * e(Bb)
    lb = kb * e(kb)
    a = max(Bb, Bbx, Bbn, Bbxn)
    knu = a * e(a) * (1 + a)
    lnu = knu * (1 + lb) * e(kb)
    kxnu = a * e(a) * (1 + 2 * a) + a**2 * e(a) * (a + 1)
    Om, Om1, G, G1 = knu * (1 + lb), knu * lb + kxnu * (1 + lb), 1 + lb, None
    G1 = 1 + lb + lnu + Om * (1 + lb)
    R1 = c * e(-c) / (32 * Om**2)
    eps1 = e(-c / 2) / G * math.sqrt(c / 2 - 8 * Om**2 * e(c) * R1)
    R2 = min(R1, c * e(-c) / (32 * (knu**2 + Om1**2)))
    if corrected:
        eps2 = min(eps1, math.sqrt((c / 16 - 2 * e(c) * Om**2 * R2) / (4 * e(c) * G1**2 * R2)))
    else:
        eps2 = min(eps1, e(-c / 2) * math.sqrt(c / (32 * R1 * (2 + Om**2))))
    eps_star = min(eps2, e(-c / 2) / (2 * G) * math.sqrt(c / 2 - 8 * e(c) * R2 * (knu**2 + Om1**2)))
    R0 = min(R2, Bnu**2 / 8)
    Psi0 = 2 * e(-c) * R0 / c
    kxb = Bbx * (1 + kb) + Bb * kb
    lxb = kxb + lb * kb + kxb * lb
    delta = 6 + 4 * kb**2 + 4 * kxb**2
    rho = 6 + 8 * lb**2  # as printed: valid for both variants (the l̄_x² "erratum" was not one)
    M = (4 if corrected else 1) * rho * delta * c * e(c)
    return dict(k_bar=kb, l_bar=lb, k_nu_bar=knu, l_nu_bar=lnu, k_xnu_bar=kxnu, Omega_bar=Om, Omega_x1_bar=Om1,
                Gamma_bar=G, Gamma1_bar=G1, R1=R1, eps1=eps1, eps2=eps2, R2=R2, eps_star=eps_star, R0=R0, Psi0=Psi0,
                k_x_bar=kxb, l_x_bar=lxb, delta=delta, rho=rho, Omega0=min(Bnu**2, Psi0 / delta), M=M)


@pytest.mark.parametrize("c", [1.0, 2.5])
def test_full_kernel_matches_hand_computation(c):
    r = constants("full-kernel", c, SMALL, 1.0)
    assert r.ok
    for name, v in _full_kernel_by_hand(c, SMALL, 1.0).items():
        assert float(r[name].value) == pytest.approx(v, rel=1e-11), name


@pytest.mark.parametrize("variant,corrected", [("printed", False), ("corrected", True)])
@pytest.mark.parametrize("c", [1.0, 3.0])
def test_gain_only_matches_hand_computation(variant, corrected, c):
    r = constants("gain-only", c, SMALL, 1.0, variant)
    assert r.ok
    for name, v in _gain_only_by_hand(c, SMALL, 1.0, corrected).items():
        assert float(r[name].value) == pytest.approx(v, rel=1e-11), name


def test_full_kernel_corrected_equals_printed():
    a = constants("full-kernel", 1.3, PAPER, 0.1, "printed")
    b = constants("full-kernel", 1.3, PAPER, 0.1, "corrected")
    assert {k: v.value for k, v in a.values.items()} == {k: v.value for k, v in b.values.items()}


def test_R1_root_check_encloses_one_eighth():
    for bounds, c in [(SMALL, 0.05), (PAPER, 1.0), (PAPER, 30.0)]:
        r = constants("full-kernel", c, bounds, 0.1)
        b = r.ball("beta2_R1")
        assert b.contains(__import__("flint").arb(1) / 8)
        assert b.rad() < b.mid() * 1e-30


def test_paper_gain_only_eps_star_is_about_1e_minus_326():
    r = constants("gain-only", 1, PAPER, 0.1)
    assert r.ok
    assert -327 < r.eps_star.log10 < -325
    # far outside double range, yet an enclosure with many correct bits
    assert r.Omega0.log10 < -700 and r.M.log10 > 600
    assert all(v.correct_bits >= 50 for v in r.values.values())


@pytest.mark.parametrize("approach", ["full-kernel", "gain-only"])
@pytest.mark.parametrize("variant", ["printed", "corrected", "tightened"])
@pytest.mark.parametrize("bounds,B_nu,c", [(PAPER, 0.1, 1.0), (SMALL, 1.0, 2.0), ((2.0, 0.3, 9.0, 1.5), 0.5, 7.0)])
def test_arb_encloses_mpmath_and_casadi_agrees(approach, variant, bounds, B_nu, c):
    r = constants(approach, c, bounds, B_nu, variant)
    assert r.ok
    chain = chain_for(approach, variant)
    nums = {"c": c, "B_nu": B_nu, **dict(zip(("B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu"), bounds))}
    mp_vals, failure = run_mpmath(chain, nums)
    assert failure is None
    lv = log_values(approach, c, [float(b) for b in bounds], B_nu, variant)
    with mpmath.workdps(60):
        for name, ball in r.balls.items():
            mid, rad = mpmath.mpf(ball.mid().str(60, radius=False, more=True)), mpmath.mpf(ball.rad().str(20, radius=False, more=True))
            assert abs(mp_vals[name] - mid) <= rad + abs(mid) * mpmath.mpf(10) ** -50, name
            ln = mpmath.log(mp_vals[name])
            assert abs(lv[name] - float(ln)) <= 1e-8 * max(1.0, abs(float(ln))), name


@pytest.mark.parametrize("approach", ["full-kernel", "gain-only"])
def test_cross_check_with_measured_sups(approach):
    from workbench.constants import cross_check

    sups = {"k": 9.2, "k_nu": 32.5, "k_x": 29.3, "k_xnu": 151.5, "l": 5.0, "l_nu": 7.854}
    for c in (1.0, 4.0):
        cc = cross_check(approach, c, PAPER, "0.1", "tightened", sups)
        assert cc["mpmath_in_enclosure"] and cc["max_rel_log_casadi"] <= 1e-8, cc


def test_bounds_object_is_accepted():
    from workbench.bounds import estimate_bounds
    from workbench.plants import chebyshev

    b = estimate_bounds(chebyshev(3.0), 0.1)
    r = constants("full-kernel", 1.0, b, 0.1)
    assert r.to_json()["beta_bounds"] == b.upper.to_json() == dict(zip(BOUND_NAMES, b.upper))
    assert r.beta_bounds == b.upper and r.beta_bounds.B_beta_x == b.upper[2]
    again = constants("full-kernel", 1.0, r.to_json()["beta_bounds"], 0.1)  # the JSON object reads back
    assert again.beta_bounds == r.beta_bounds and again.Omega0.value == r.Omega0.value
    with pytest.warns(DeprecationWarning, match="beta_bounds"):
        assert r.bounds == r.beta_bounds
    with pytest.raises(InputError, match="exactly the keys"):
        constants("full-kernel", 1.0, {"B_beta": 1, "B_beta_nu": 1, "B_beta_x": 1}, 0.1)


def test_tightened_with_sups_uses_the_smaller_bound():
    sups = {"k": 1.0, "k_nu": 1.0, "k_x": 1.0, "k_xnu": 1.0, "l": 5.0, "l_nu": 7.85398}
    a = constants("gain-only", 1.0, PAPER, 0.1, "tightened")
    b = constants("gain-only", 1.0, PAPER, 0.1, "tightened", sups=sups)
    assert float(b.k_nu_bar.value) == 1.0 and float(b.k_bar.value) == 1.0
    assert b.eps_star.log10 >= a.eps_star.log10 and b.Omega0.log10 > a.Omega0.log10
    lv = log_values("gain-only", 1.0, [float(x) for x in PAPER], 0.1, "tightened", sups)
    assert lv["Omega0"] / math.log(10) == pytest.approx(b.Omega0.log10, rel=1e-10)


def test_zero_radicand_is_reported_as_undecided_not_nan():
    # corrected gain-only ε₂ needs R₂ < R₁; with sup|k_xν| tiny, Ω̄_x1 < Ω̄, so R₂ = R₁ and the
    # radicand c/16 - 2e^cΩ̄²R₂ is exactly 0: a ball around 0 is never taken as > 0.
    sups = {"k": 0.01, "k_nu": 1.0, "k_x": 0.01, "k_xnu": 1e-9, "l": 0.01, "l_nu": 0.01}
    r = constants("gain-only", 1.0, SMALL, 1.0, "tightened", sups=sups)
    assert not r.ok
    assert r.failure.step == "eps2" and r.failure.status is Verdict.UNDECIDED
    assert "c/16" in r.failure.inequality
    assert "eps_star" not in r.values and "R2" in r.values
    js = r.to_json()
    assert js["status"] == "undecided" and js["failure"]["step"] == "eps2"
    assert r.precision_bits == 2048  # it tried every precision before giving up


def test_negative_radicand_is_reported_by_step_and_inequality():
    import sympy as sp

    from workbench.constants.chain import Chain, Step, c, sym
    from workbench.constants.evaluate import run_arb

    x, y = sym("x"), sym("y")
    ch = Chain("test", "printed", False, (
        Step("x", x, 1 - c, "eq:x", "x = 1 - c"),
        Step("y", y, sp.sqrt(x) + 1, "eq:y", "y = √x + 1"),
    ))
    values, failure, _ = run_arb(ch, {"c": 2.0})
    assert failure is not None and failure.step == "x" and failure.status is Verdict.FAIL  # x = -1 ≤ 0
    values, failure, _ = run_arb(ch, {"c": 0.5})
    assert failure is None and float(values["y"].mid()) == pytest.approx(1 + math.sqrt(0.5))
    ch2 = Chain("test", "printed", False, (Step("y", y, sp.sqrt(1 - c) + 2, "eq:y", "y"),))
    values, failure, _ = run_arb(ch2, {"c": 3.0})
    assert failure.step == "y" and failure.status is Verdict.FAIL and "radicand" in failure.inequality
    values, failure = run_mpmath(ch2, {"c": 3.0})
    assert failure.step == "y" and failure.status is Verdict.FAIL


@pytest.mark.parametrize("kwargs,match", [
    (dict(approach="full-kernel", c=0.0), "c must be"),
    (dict(approach="full-kernel", c=-1.0), "c must be"),
    (dict(approach="full-kernel", c=float("nan")), "c must be"),
    (dict(approach="gain-only", c=0.5), "c must be ≥ 1"),
    (dict(approach="full-kernel", c=1.0, bounds=(1, -1, 1, 1)), "bounds"),
    (dict(approach="full-kernel", c=1.0, bounds=(1, float("nan"), 1, 1)), "bounds"),
    (dict(approach="full-kernel", c=1.0, bounds=(1, 1, 1)), "bounds must be the 4"),
    (dict(approach="full-kernel", c=1.0, B_nu=0.0), "B_nu"),
    (dict(approach="full-kernel", c=1.0, B_nu=float("inf")), "B_nu"),
    (dict(approach="full-kernel", c=1.0, variant="sloppy"), "variant"),
    (dict(approach="half-kernel", c=1.0), "approach"),
    (dict(approach="full-kernel", c=1.0, sups={"k": 1.0}), "sups are only used"),
    (dict(approach="full-kernel", c=1.0, variant="tightened", sups={"k": 1.0}), "exactly the keys"),
    (dict(approach="full-kernel", c="abc"), "c must be"),
])
def test_bad_input_is_a_clear_error(kwargs, match):
    args = dict(bounds=SMALL, B_nu=1.0, variant="printed", sups=None)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        constants(args.pop("approach"), args.pop("c"), args.pop("bounds"), args.pop("B_nu"), **args)


def test_elasticities_match_finite_differences_of_exact_values():
    B = (2.0, 0.3, 9.0, 1.5)
    el = elasticities("gain-only", 3.0, B, 0.5, "corrected")
    h = 1e-6
    for j, name in enumerate(("B_beta", "B_beta_x")):
        idx = (0, 2)[j]
        up = list(B); up[idx] *= math.exp(h)
        dn = list(B); dn[idx] *= math.exp(-h)
        for X in ("eps_star", "Omega0"):
            fd = (constants("gain-only", 3.0, up, 0.5, "corrected")[X].log10
                  - constants("gain-only", 3.0, dn, 0.5, "corrected")[X].log10) * math.log(10) / (2 * h)
            assert el[X][name] == pytest.approx(fd, rel=1e-5, abs=1e-6), (X, name)


def test_sweep_matches_pointwise():
    cs = np.array([0.5, 1.0, 4.0])
    sw = log_sweep("full-kernel", cs, [float(b) for b in PAPER], 0.1)
    for i, c in enumerate(cs):
        assert sw["Omega0"][i] == pytest.approx(log_values("full-kernel", c, [float(b) for b in PAPER], 0.1)["Omega0"], rel=1e-14)


def test_optimal_c_is_not_beaten_by_a_fine_grid():
    B = [float(b) for b in PAPER]
    for approach in ("full-kernel", "gain-only"):
        o = optimal_c(approach, B, 0.1, "corrected")
        lo = 0.01 if approach == "full-kernel" else 1.0
        grid = np.linspace(lo, 12.0, 2001)
        best = max(log_sweep(approach, grid, B, 0.1, "corrected")["Omega0"]) / math.log(10)
        assert o.Omega0.log10 >= best - 1e-9
        assert o.constants.Omega0.log10 == pytest.approx(o.Omega0.log10)


def test_optimal_c_with_accuracy_constraint():
    B = [float(b) for b in PAPER]
    free = optimal_c("full-kernel", B, 0.1, "printed")
    grid = np.geomspace(0.01, 40.0, 4001)
    sw = log_sweep("full-kernel", grid, B, 0.1, "printed")
    top = max(sw["eps_star"]) / math.log(10)
    assert free.eps_star.log10 < top - 0.05  # ε* is not monotone in c: the free optimum is not the ε*-best c
    log_eps = top - 0.03
    o = optimal_c("full-kernel", B, 0.1, "printed", epsilon=10**log_eps)
    assert o.eps_star.log10 >= log_eps - 1e-9
    assert o.Omega0.log10 <= free.Omega0.log10
    feasible = sw["eps_star"] / math.log(10) > log_eps
    assert o.Omega0.log10 >= max(sw["Omega0"][feasible]) / math.log(10) - 1e-9
    infeasible = optimal_c("full-kernel", B, 0.1, "printed", epsilon=10 ** (top + 0.1))
    assert math.isnan(infeasible.c) and "infeasible" in infeasible.solver_status
    assert infeasible.Omega0.log10 == -math.inf and infeasible.to_json()["Omega0"] is None


def test_optimal_c_names_its_quantities_as_json_does():
    """``OptimalC.Omega0`` is ``{"value", "log10"}`` in Python and JSON; the old names still work, with a warning."""
    o = optimal_c("full-kernel", [float(b) for b in PAPER], 0.1, "printed")
    assert o.Omega0.value == o.constants.Omega0.value and o.Omega0.log10 == o.constants.Omega0.log10
    j = o.to_json()
    assert j["Omega0"] == {"value": o.Omega0.value, "log10": o.Omega0.log10}
    assert j["eps_star"] == {"value": o.eps_star.value, "log10": o.eps_star.log10}
    assert j["grid_check"]["Omega0"]["log10"] == pytest.approx(o.grid_Omega0.log10)
    assert float(j["grid_check"]["Omega0"]["value"]) == pytest.approx(10 ** o.grid_Omega0.log10, rel=1e-10)
    assert not any(k.startswith("log10") for k in j) and "log10_Omega0" not in j["grid_check"]
    for old, new in (("log10_Omega0", o.Omega0.log10), ("log10_eps_star", o.eps_star.log10),
                     ("grid_log10_Omega0", o.grid_Omega0.log10)):
        with pytest.warns(DeprecationWarning, match=old):
            assert getattr(o, old) == new


def test_printed_gain_only_constants_violate_the_restored_bracket():
    """Finding: with Γ̄₁² restored in eq. I21_bound_pbc, the printed (R₀, ε*) make the w_x(0)² bracket
    negative at small bounds and large B_ν; the corrected ε* brings it to exactly 0 (boundary)."""
    from workbench.studies.constants import printed_gain_only_bracket

    p = printed_gain_only_bracket(1.0, SMALL, 100.0, "printed")
    q = printed_gain_only_bracket(1.0, SMALL, 100.0, "corrected")
    assert p.verdict is Verdict.FAIL
    assert q.verdict is not Verdict.FAIL  # exactly 0 up to rounding: ε₂ is defined by equality
    # recompute the printed bracket in double from the hand-computed chain
    h = _gain_only_by_hand(1.0, SMALL, 100.0, corrected=False)
    val = 1 / 16 - math.e * h["R0"] * (4 * h["eps_star"] ** 2 * h["Gamma1_bar"] ** 2 + 2 * h["Omega_bar"] ** 2)
    assert val < 0 and float(p.value.split()[0].strip("[")) == pytest.approx(val, rel=1e-6)
