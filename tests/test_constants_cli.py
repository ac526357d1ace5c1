"""`workbench constants` end to end, the `constants` report and bench in quick mode."""

from __future__ import annotations

import json

import mpmath
import pytest

from workbench.cli import main

ISSUE = "5,7.85398,48.0155,30.9529"


def _run(capsys, argv):
    rc = main(argv)
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_issue_example_json(capsys):
    rc, out, _ = _run(capsys, ["constants", "--approach", "full-kernel", "--c", "1", "--bounds", ISSUE,
                               "--B-nu", "0.1", "--variant", "printed", "--json"])
    assert rc == 0
    d = json.loads(out)
    for key in ("approach", "variant", "c", "B_nu", "beta_bounds"):
        assert key in d
    assert d["beta_bounds"] == {"B_beta": 5.0, "B_beta_nu": 7.85398, "B_beta_x": 48.0155, "B_beta_xnu": 30.9529}
    for name in ("eps_star", "R0", "Psi0", "Omega0", "M", "delta", "rho", "R1", "eps1", "R2", "eps2", "R3",
                 "alpha", "k_nu_bar", "k_xnu_bar", "l_bar", "Omega_bar", "l_x_bar"):
        v = d[name]
        assert set(v) == {"value", "log10", "enclosure", "eq"}
        lo, hi = (float(x) for x in v["enclosure"])
        assert lo <= float(v["value"]) <= hi
        assert len(v["value"].split("e")[0].replace(".", "").lstrip("0")) >= 15
    assert d["eps_star"]["eq"] == "eq:eps_star" and d["R0"]["eq"] == "eq:R0_def"


def test_gain_only_value_below_double_range_is_a_string(capsys):
    rc, out, _ = _run(capsys, ["constants", "--approach", "gain-only", "--c", "1", "--bounds", ISSUE, "--json"])
    assert rc == 0
    d = json.loads(out)
    assert d["eps_star"]["eq"] == "eq:epsilon_start_pbc"
    # below double range: the decimal string carries it (float() of it would give 0.0)
    value = mpmath.mpf(d["eps_star"]["value"])
    assert value > 0 and float(mpmath.log10(value)) == pytest.approx(d["eps_star"]["log10"], abs=1e-12)
    lo, hi = (mpmath.mpf(v) for v in d["eps_star"]["enclosure"])
    assert 0 < lo <= value <= hi
    assert -326.5 < d["eps_star"]["log10"] < -325.5


def test_plant_sweep_tightened(capsys):
    rc, out, _ = _run(capsys, ["constants", "--plant", "chebyshev", "--gamma", "3", "--variant", "tightened",
                               "--c", "1:3:3", "--approach", "gain-only", "--json"])
    assert rc == 0
    d = json.loads(out)
    assert isinstance(d, list) and [x["c"] for x in d] == [1.0, 2.0, 3.0]
    assert set(d[0]["sups"]) == {"k", "k_nu", "k_x", "k_xnu", "l", "l_nu"}
    assert d[0]["beta_bounds"]["B_beta_x"] >= 48.05  # measured, not the issue's sampled 48.0155


def test_optimize_json(capsys):
    rc, out, _ = _run(capsys, ["constants", "--bounds", ISSUE, "--optimize", "--json"])
    assert rc == 0
    d = json.loads(out)
    assert 0.4 < d["optimum"]["c"] < 0.6
    assert d["constants_at_optimum"]["Omega0"]["log10"] == pytest.approx(d["optimum"]["Omega0"]["log10"])
    assert d["optimum"]["Omega0"]["value"] == d["constants_at_optimum"]["Omega0"]["value"]
    assert d["optimum"]["eps_star"]["value"] == d["constants_at_optimum"]["eps_star"]["value"]


def test_elasticities_flag_and_table(capsys):
    rc, out, _ = _run(capsys, ["constants", "--bounds", ISSUE, "--elasticities", "--json"])
    assert rc == 0 and "B_beta_x" in json.loads(out)["elasticities"]["Omega0"]
    rc, out, err = _run(capsys, ["constants", "--bounds", ISSUE])
    assert rc == 0 and "eps_star" in err and out == ""


@pytest.mark.parametrize("argv,match", [
    (["--c", "0"], "--c"),
    (["--c", "-1"], "--c"),
    (["--c", "nan"], "--c"),
    (["--c", "1:2"], "--c"),
    (["--approach", "gain-only", "--c", "0.5"], "c must be ≥ 1"),
    (["--bounds", "1,2,3"], "--bounds"),
    (["--bounds", "1,2,-3,4"], "--bounds"),
    (["--bounds", "1,2,x,4"], "--bounds"),
    (["--B-nu", "0"], "--B-nu"),
    (["--bounds", ISSUE, "--plant", "chebyshev"], "not both"),
])
def test_bad_arguments_exit_3_with_message(capsys, argv, match):
    if "--bounds" not in argv:
        argv = argv + ["--bounds", ISSUE]
    rc, out, err = _run(capsys, ["constants", *argv])
    assert rc == 3
    assert match in err and out == ""


def test_unknown_variant_exit_3(capsys):
    rc, _, _ = _run(capsys, ["constants", "--bounds", ISSUE, "--variant", "sloppy"])
    assert rc == 3


def test_report_quick(tmp_path, capsys):
    rc = main(["report", "constants", "--quick", "--out", str(tmp_path)])
    assert rc == 0
    md = (tmp_path / "constants.md").read_text()
    for section in ("## Errata", "## Claimed large-c orders", "## Optimal c", "## Elasticities", "## Findings",
                    "## Monotonicity", "eq:epsilon_start_pbc", "## The sharp chain (Lemma S)"):
        assert section in md
    assert len(list(tmp_path.glob("*.png"))) >= 2
    # Lemma S beside the tightened chain: its ε* is larger at every c where both exist, and its best
    # region is certified (the Arb bracket re-evaluated here by certify_region itself)
    table = md.split("## The sharp chain (Lemma S)")[1].split("| approach | best (b, c)")[0]
    rows = [line.split(" | ") for line in table.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert len(rows) == 3
    for r in rows:
        for sharp, tight in ((r[1], r[2]), (r[3], r[4])):
            if tight != "—":
                assert float(sharp) > float(tight), r


def test_bench_quick():
    from workbench.bench.constants import run

    table = run(quick=True)
    assert "optimal c" in table and "Arb sweep" in table


# ---------------------------------------------------------------------------------------------
# Hand-computed values from the paper's equations (mpmath, written from the LaTeX, not from the
# engine's sympy chains), compared with the CLI's decimal strings.
# ---------------------------------------------------------------------------------------------


def _paper_full_kernel(c, B, B_nu):
    """Theorem 3 as printed (Lemmas 5-7, eps = 1 in every eps-dependent bound)."""
    with mpmath.workdps(60):
        c, B_nu = mpmath.mpf(c), mpmath.mpf(B_nu)
        Bb, Bn, Bx, Bxn = (mpmath.mpf(v) for v in B)
        e = mpmath.e
        a = max(Bb, Bx, Bn, Bxn)                                              # eq:def_alpha
        knu = a * e**a * (1 + a)                                              # eq:k_nu_lyap
        kxnu = a * e**a * (1 + 2 * a) + a**2 * e**a * (a + 1)
        dbar = 1 + Bb                                                         # eq:delta_bound, eps = 1
        lbar = (Bb + dbar) * e**dbar                                          # eq:knux_lyap
        Om = (knu + 1) * (lbar + 1)
        Ox1 = lbar * (knu + 1) + (1 + lbar) * (kxnu + 1)
        Ox2 = knu + 1
        beta2 = lambda V: e**c * Om**2 * V + e**c * V * Om**2 * (1 + Bb + mpmath.sqrt(2 * V) * Om) ** 2
        lo, hi = mpmath.mpf(0), mpmath.mpf(1)                                 # R1 = beta2^{-1}(1/8), bisection
        while beta2(hi) < mpmath.mpf(1) / 8:
            hi *= 2
        for _ in range(400):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if beta2(mid) < mpmath.mpf(1) / 8 else (lo, mid)
        R1 = (lo + hi) / 2
        eps1 = min(1, 1 / mpmath.sqrt(2 + 4 * e**c * (1 + (1 + Bb + mpmath.sqrt(2 * R1) * Om) ** 2)))  # eq:eps_1
        R2 = min(R1, c * e**-c / (32 * Om**2))
        eps2 = min(eps1, mpmath.sqrt((c / 2 - 8 * e**c * Om**2 * R2)
                                     / (8 * Om**2 * e**c * R2 + 4 * (1 + Bb) ** 2 * (e**c - 1) / c)))  # eq:eps_2
        S = Ox1**2 + Ox2**2
        R3 = min(R2, c * e**-c / (64 * S))
        eps_star = min(eps2, mpmath.sqrt((c**2 / 2 - 16 * c * e**c * S * R3) / (e**c - 1)) / (2 * (1 + Bb + Bx)))
        R0 = min(R3, B_nu**2 / 2)                                             # eq:R0_def
        Psi0 = 2 * e**-c * R0                                                 # eq:Psi_0_def
        kbar = 1 + Bb * e**Bb                                                 # eq:khat_bound
        kxbar = 1 + (Bx + Bb**2 * e**Bb + Bx * Bb * e**Bb)                    # eq:khat_x_bound
        delta = 6 + 4 * kbar**2 + 4 * kxbar**2                                # Lemma 7
        lxbar = kxbar + kbar * lbar + kxbar * lbar                            # eq:lhat_x_bound
        rho = 7 + 4 * lbar**2 + 4 * lxbar**2                                  # eq:rho_def
        Omega0 = min(Psi0 / delta, B_nu**2)                                   # proof of Theorem 3
        M = rho * e**c * delta
        return {"eps_star": eps_star, "R0": R0, "Psi0": Psi0, "Omega0": Omega0, "M": M, "delta": delta, "rho": rho}


def _paper_gain_only(c, B, B_nu):
    """Theorem 5 as printed (Lemmas 8-10): ε* of eq:epsilon_start_pbc and R₀ of eq:R0_pbc_def."""
    with mpmath.workdps(60):
        c, B_nu = mpmath.mpf(c), mpmath.mpf(B_nu)
        Bb, Bn, Bx, Bxn = (mpmath.mpf(v) for v in B)
        e = mpmath.e
        a = max(Bb, Bx, Bn, Bxn)
        knu = a * e**a * (1 + a)
        kxnu = a * e**a * (1 + 2 * a) + a**2 * e**a * (a + 1)
        kbar = Bb * e**Bb                                                     # eq:bar_k_def
        lbar = kbar * e**kbar                                                 # eq:regular_lbar_def
        Om = knu * (1 + lbar)
        Ox1 = knu * lbar + kxnu * (1 + lbar)
        Gam = 1 + lbar
        R1 = c * e**-c / (32 * Om**2)
        eps1 = e ** (-c / 2) / Gam * mpmath.sqrt(c / 2 - 8 * Om**2 * e**c * R1)
        eps2 = min(eps1, e ** (-c / 2) * mpmath.sqrt(c / (32 * R1 * (2 + Om**2))))
        R2 = min(R1, c * e**-c / (32 * (knu**2 + Ox1**2)))
        eps_star = min(eps2, e ** (-c / 2) / (2 * Gam) * mpmath.sqrt(c / 2 - 8 * e**c * R2 * (knu**2 + Ox1**2)))
        R0 = min(R2, B_nu**2 / 8)
        return {"eps_star": eps_star, "R0": R0}


@pytest.mark.parametrize("approach, c, bounds", [
    ("full-kernel", "1", ISSUE), ("full-kernel", "0.5", ISSUE), ("full-kernel", "2", "0.1,0.1,0.1,0.1"),
    ("gain-only", "1", "0.1,0.1,0.1,0.1"), ("gain-only", "2", ISSUE), ("gain-only", "3", "2,0.3,9,1.5"),
])
def test_constants_match_hand_computed_paper_values(capsys, approach, c, bounds):
    rc, out, _ = _run(capsys, ["constants", "--approach", approach, "--c", c, "--bounds", bounds, "--B-nu", "0.1",
                               "--variant", "printed", "--json"])
    assert rc == 0
    d = json.loads(out)
    B = bounds.split(",")
    ref = (_paper_full_kernel if approach == "full-kernel" else _paper_gain_only)(c, B, "0.1")
    for name, want in ref.items():
        got = mpmath.mpf(d[name]["value"])
        assert abs(got / want - 1) < 1e-14, (name, d[name]["value"], mpmath.nstr(want, 17))
        lo, hi = (mpmath.mpf(v) for v in d[name]["enclosure"])
        assert lo <= want * (1 + mpmath.mpf(10) ** -30) and want * (1 - mpmath.mpf(10) ** -30) <= hi


def test_optimize_full_kernel_is_c_one_half_analytically(capsys):
    """Ω₀ = 2e^{-c}R₃/δ with R₃ = ce^{-c}/(64 S), S, δ free of c: Ω₀ ∝ c e^{-2c}, maximal at c = 1/2."""
    ref = _paper_full_kernel("1", ISSUE.split(","), "0.1")
    for cc in ("0.3", "1.7"):
        other = _paper_full_kernel(cc, ISSUE.split(","), "0.1")
        with mpmath.workdps(60):
            c0 = mpmath.mpf(cc)
            assert abs(other["Omega0"] / ref["Omega0"] / (c0 * mpmath.e ** (2 - 2 * c0)) - 1) < 1e-40
    rc, out, _ = _run(capsys, ["constants", "--bounds", ISSUE, "--optimize", "--c", "0.05:5", "--json"])
    assert rc == 0
    d = json.loads(out)
    assert d["optimum"]["c"] == pytest.approx(0.5, abs=1e-6)
    assert d["optimum"]["at_edge"] is None and d["optimum"]["feasible"] is True
    want = ref["Omega0"] * mpmath.mpf("0.5") * mpmath.e
    assert d["optimum"]["Omega0"]["log10"] == pytest.approx(float(mpmath.log10(want)), abs=1e-9)


def test_optimize_uses_c_as_search_range_and_warns_at_its_edge(capsys):
    rc, out, err = _run(capsys, ["constants", "--bounds", ISSUE, "--optimize", "--c", "1:10:91", "--json"])
    assert rc == 0
    d = json.loads(out)
    assert d["optimum"]["search_range"] == [1.0, 10.0] and d["optimum"]["grid_points"] == 91
    assert d["optimum"]["c"] == pytest.approx(1.0) and d["optimum"]["at_edge"] == "lower"
    assert "edge" in err and len(err.strip().splitlines()) == 1
    # the printed line says where the optimum sits (issue 43: it said only "Solve_Succeeded")
    rc, _, err = _run(capsys, ["constants", "--bounds", ISSUE, "--optimize", "--c", "1:10:91"])
    assert rc == 0 and "[Solve_Succeeded, at the lower end of the search range [1, 10];" in err
    rc, _, err = _run(capsys, ["constants", "--bounds", ISSUE, "--optimize", "--c", "0.05:5"])
    assert rc == 0 and "best c = 0.5" in err and "end of the search range" not in err


def test_a_vanishing_beta_derivative_is_named(capsys):
    """β = x + ν has β_xν ≡ 0: the bound B_βxν is 0, which the chains cannot take; the error names
    the β property (issue 43: it named only bounds[B_beta_xnu])."""
    rc, _, err = _run(capsys, ["constants", "--beta", "x+nu"])
    assert rc == 3 and "β_xν ≡ 0 (B_beta_xnu = 0)" in err and "--bounds" in err
    assert "β_x ≡ 0" not in err  # β_x = 1 is not the cause


def test_optimize_infeasible_gives_json_and_exit_1(capsys):
    rc, out, err = _run(capsys, ["constants", "--bounds", ISSUE, "--optimize", "--epsilon", "1", "--json"])
    assert rc == 1
    d = json.loads(out)
    assert d["optimum"]["feasible"] is False and "infeasible" in d["optimum"]["infeasible"]
    assert d["optimum"]["c"] is None


def test_log10_beyond_double_range_travels_as_a_string(capsys):
    rc, out, _ = _run(capsys, ["constants", "--approach", "gain-only", "--bounds", "704,1,1,1", "--json"])
    assert rc == 0
    d = json.loads(out)
    assert isinstance(d["M"]["log10"], str) and mpmath.mpf(d["M"]["log10"]) > 1.7e308
    assert isinstance(d["k_bar"]["log10"], float)
    # every log10 is finite: a float, or a string where the float would overflow
    for v in d.values():
        if isinstance(v, dict) and "log10" in v:
            assert isinstance(v["log10"], str) or abs(v["log10"]) < 1.8e308


def test_bounds_have_one_type(capsys):
    for argv in (["--bounds", ISSUE, "--json"], ["--bounds", ISSUE, "--optimize", "--json"],
                 ["--plant", "chebyshev", "--gamma", "3", "--json"]):
        rc, out, _ = _run(capsys, ["constants", *argv])
        assert rc == 0
        bb = json.loads(out)["beta_bounds"]
        assert list(bb) == ["B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu"], argv
        assert all(type(b) is float for b in bb.values()), argv


@pytest.mark.parametrize("argv, match", [
    (["--c", "1e-400"], "'1e-400'"),
    (["--c", "1e999"], "'1e999'"),
    (["--epsilon", "1e-3"], "--epsilon is used only with --optimize"),
    (["--c-range", "1:2"], "--c-range is used only with --optimize"),
    (["--optimize", "--c", "1"], "search range"),
    (["--optimize", "--c", "1:2", "--c-range", "1:2"], "once"),
    (["--optimize", "--elasticities"], "--elasticities"),
    (["--gamma", "3"], "--gamma"),
])
def test_ignored_or_unrepresentable_options_are_errors(capsys, argv, match):
    rc, out, err = _run(capsys, ["constants", "--bounds", ISSUE, *argv])
    assert rc == 3 and out == ""
    assert match in err and len(err.strip().splitlines()) == 1
