"""The checker is checked: a deliberately false claim is `violated`, a true one `holds`, a
borderline one (a bound attained within the error) `undecided` — never `holds`."""

import json

import flint
import numpy as np
import pytest

import proofs_numeric
from proofs_numeric import Decision, LEMMAS, cite, decide_ball, decide_le, grouped
from proofs_numeric import __main__ as runner
from proofs_numeric import _common, _norms, agmon, lemma1_kernel_bounds, lemma4_8_brackets
from workbench import plants
from workbench.verdict import Verdict


# ----------------------------------------------------------------------------- verdict machinery
def test_decide_le_three_valued():
    b = np.array([1.0, 2.0])
    assert decide_le(np.array([0.5, 1.0]), 0.1, b).verdict is Verdict.PASS
    assert decide_le(np.array([0.95, 1.0]), 0.1, b).verdict is Verdict.UNDECIDED   # straddles
    assert decide_le(np.array([1.2, 1.0]), 0.1, b).verdict is Verdict.FAIL
    assert Verdict.UNDECIDED.claim_word == "undecided"


def test_attained_is_not_holds():
    # equality, even with a zero error bar, is undecided: "attained" never passes as holds
    d = decide_le(np.array([1.0]), 0.0, np.array([1.0]))
    assert d.verdict is Verdict.UNDECIDED and d.tightness == 1.0
    d = decide_le(np.array([1.0 - 1e-9]), 1e-12, np.array([1.0]))
    assert d.verdict is Verdict.PASS and d.tightness > 0.999


def test_decide_le_points_at_the_counterexample():
    m = np.array([[0.1, 0.2, 3.0], [0.1, 2.5, 0.1]])
    d = decide_le(m, 0.01, np.ones_like(m))
    assert d.verdict is Verdict.FAIL and d.index == (0, 2) and d.measured == 3.0


def test_decide_ball_at_any_magnitude():
    huge = flint.arb(10) ** 651
    d = decide_ball(12.75, 0.01, huge)
    assert d.verdict is Verdict.PASS and d.log10_tightness == pytest.approx(np.log10(12.75) - 651)
    assert decide_ball(2.0, 0.1, flint.arb(1)).verdict is Verdict.FAIL
    assert decide_ball(1.0, 0.1, flint.arb(1)).verdict is Verdict.UNDECIDED


def test_grouped_separates_the_paper_plant():
    ok = Decision(Verdict.PASS, 0.5, (), 0.5, 0.0, 1.0)
    bad = Decision(Verdict.FAIL, 2.0, (), 2.0, 0.0, 1.0)
    cl = grouped("eq:x", cite("lemma_k_knu"), "s", [(ok, {"plant": proofs_numeric.PAPER_PLANT}, 3),
                                                    (bad, {"plant": "other"}, 4)],
                 evaluated="printed", role="conclusion", hypotheses="h")
    assert [c.plants for c in cl][0] == "paper plant" and [c.word for c in cl] == ["holds", "violated"]
    assert cl[1].worst_at["plant"] == "other" and cl[1].samples == 4 and cl[1].cases == 1


# ----------------------------------------------------------------------------- what was evaluated, where
def _claim(**kw):
    base = dict(label="eq:x", lemma=cite("lemma_k_knu"), statement="s", verdict=Verdict.FAIL, tightness=2.0,
                worst_at={}, samples=1, evaluated="printed", role="conclusion", inside_hypotheses=True,
                hypotheses="h")
    base.update(kw)
    return proofs_numeric.Claim(**base)


def test_only_a_conclusion_inside_its_hypotheses_is_violated():
    assert _claim().word == "violated" and not _claim().finding
    out = _claim(inside_hypotheses=False)
    assert out.word == "fails outside hypotheses" and out.finding
    assert out.to_json()["verdict"] == "fails outside hypotheses" and out.to_json()["inside_hypotheses"] is False
    step = _claim(role="proof step")
    assert step.word == "step fails" and not step.finding
    # a passing claim outside the hypotheses is still flagged as a finding
    assert _claim(verdict=Verdict.PASS, inside_hypotheses=False).word == "holds"
    # the overall verdict ignores findings, and names a failing step as such
    assert proofs_numeric.overall_word([_claim(verdict=Verdict.PASS), out]) == "holds"
    assert proofs_numeric.overall([_claim(verdict=Verdict.PASS), out]) is Verdict.PASS
    assert proofs_numeric.overall_word([_claim(verdict=Verdict.PASS), step]) == "step fails"
    assert proofs_numeric.overall_word([step, _claim()]) == "violated"


@pytest.mark.parametrize("bad", [dict(inside_hypotheses=None), dict(inside_hypotheses="yes"), dict(evaluated=""),
                                 dict(evaluated="guessed"), dict(role="lemma"), dict(hypotheses=" "), dict(cases=0)])
def test_a_claim_must_say_what_and_where(bad):
    with pytest.raises((TypeError, ValueError)):
        _claim(**bad)


def test_grouped_splits_cases_outside_the_hypotheses():
    bad = Decision(Verdict.FAIL, 2.0, (), 2.0, 0.0, 1.0)
    ok = Decision(Verdict.PASS, 0.5, (), 0.5, 0.0, 1.0)
    cl = grouped("eq:x", cite("lemma_k_knu"), "s", [(ok, {"plant": "a"}, 1),
                                                    (bad, {"plant": "b", "outside_because": "Ω(u₀) > Ω₀"}, 1)],
                 evaluated="printed", role="conclusion", hypotheses="Ω(u₀) ≤ Ω₀")
    words = {c.id: c.word for c in cl}
    assert words == {"eq:x@others": "holds", "eq:x@others:outside": "fails outside hypotheses"}
    out = [c for c in cl if c.finding][0]
    assert "NOT satisfied here: Ω(u₀) > Ω₀" in out.hypotheses


def _abstract_lemma8_constants():
    from workbench.constants import constants

    name, b, B_nu = lemma4_8_brackets.ABSTRACT[0]
    assert b == (0.1, 0.1, 0.1, 0.1) and B_nu == 100.0
    return constants("gain-only", 1.0, b, B_nu, "printed").balls


def _paper_formulas_lemma8(mp):
    """Lemma 8's printed constants at B̆ = (0.1, 0.1, 0.1, 0.1), B_ν = 100, c = 1, typed from the LaTeX
    (independent of the constants engine)."""
    B = mp.mpf("0.1")
    Bnu, c = mp.mpf(100), mp.mpf(1)
    kb = B * mp.e**B
    lb = kb * mp.e**kb
    knu = B * mp.e**B * (1 + B)                          # α = max(B̆) = B
    lnu = knu * (1 + lb) * mp.e**kb
    kxnu = B * mp.e**B * (1 + 2 * B) + B**2 * mp.e**B * (B + 1)
    Om, Ox1, G = knu * (1 + lb), knu * lb + kxnu * (1 + lb), 1 + lb
    G1 = 1 + lb + lnu + Om * (1 + lb)
    ec = mp.e**c
    R1 = c / ec / (32 * Om**2)
    e1 = mp.e ** (-c / 2) / G * mp.sqrt(c / 2 - 8 * Om**2 * ec * R1)
    e2 = min(e1, mp.e ** (-c / 2) * mp.sqrt(c / (32 * R1 * (2 + Om**2))))
    R2 = min(R1, c / ec / (32 * (knu**2 + Ox1**2)))
    es = min(e2, mp.e ** (-c / 2) / (2 * G) * mp.sqrt(c / 2 - 8 * ec * R2 * (knu**2 + Ox1**2)))
    R0 = min(R2, Bnu**2 / 8)
    return dict(c=c, ec=ec, Om=Om, G1=G1, R0=R0, es=es)


def test_lemma8_repaired_eps_star_is_the_largest_that_works():
    from workbench.balls import arb_precision

    with arb_precision(256):
        C = _abstract_lemma8_constants()
        c = flint.arb(1)
        slack = lemma4_8_brackets.wx0_corrected(C, c)
        ew, rep = lemma4_8_brackets.repaired_eps_star(C, c)
        assert rep < C["eps_star"]                       # the printed ε* is too large here
        assert slack(C["R0"], C["eps_star"]) < 0          # ... the re-derived bracket fails at it
        assert slack(C["R0"], rep) >= 0                   # the repaired ε* makes it ≥ 0 at V = R₀
        assert slack(C["R0"], rep * (1 + flint.arb("1e-6"))) < 0   # and is the largest that does
        d = lemma4_8_brackets.wx0_diagnostics(C, c)
    # independent check: the paper's formulas typed in mpmath, not the constants engine
    import mpmath

    with mpmath.workdps(50):
        k = _paper_formulas_lemma8(mpmath)
        c_, ec, Om, G1, R0, es = (k[n] for n in ("c", "ec", "Om", "G1", "R0", "es"))
        ew_mp = mpmath.sqrt((c_ / 16 - 2 * ec * Om**2 * R0) / (4 * ec * G1**2 * R0))
        assert float(d["repaired_eps_star"]) == pytest.approx(float(ew_mp), rel=1e-12)
        assert d["eps_w_over_eps_star"] == pytest.approx(float(ew_mp / es), rel=1e-12)
        assert float(c_ / 16 - 2 * ec * es**2 * R0 * (2 + Om**2)) > 0   # the printed bracket holds there
        assert float(flint.arb(d["slack_printed"].split("+/-")[0].strip("[ ")).mid()) == pytest.approx(
            float(c_ / 16 - 2 * ec * es**2 * R0 * (2 + Om**2)), abs=1e-5)
    assert d["repair_needed"] and 0 < d["eps_w_over_eps_star"] < 1 and 0 < d["V_max_over_R0"] < 1


def test_lemma8_failure_is_a_step_not_a_violation():
    claims = {c.id: c for c in lemma4_8_brackets.check(quick=True)}
    bad = claims["eq:wx0_pbc_final_bound:gain-only:printed:derived@others"]
    assert bad.word == "step fails" and bad.role == "proof step" and bad.evaluated == "re-derived"
    assert bad.inside_hypotheses and bad.worst_at["plant"].startswith("abstract B̆ = (0.1, 0.1, 0.1, 0.1)")
    printed = claims["eq:wx0_pbc_final_bound:gain-only:printed@others"]
    assert printed.word == "holds" and printed.evaluated == "printed"
    assert claims["eq:wx0_pbc_final_bound:gain-only:corrected:derived@others"].evaluated == "corrected"
    assert not any(c.word == "violated" for c in claims.values())
    # the constants at the worst point are quantities named as everywhere (docs/vocabulary.md)
    for name in ("R0", "eps_star"):
        q = bad.worst_at[name]
        assert set(q) == {"value", "log10"} and float(q["value"]) == pytest.approx(10 ** q["log10"], rel=1e-12)
    assert not any(k in bad.worst_at for k in ("log10_R0", "log10_eps_star"))


def test_numbering_matches_the_latex():
    assert LEMMAS["lemma:V_bound"] == 4 and LEMMAS["lemma_l_bound"] == 7
    assert LEMMAS["lemma:lyap_loc_estimate_pbc"] == 8 and LEMMAS["lemma:equiv_norm_target_base_pbc"] == 10
    assert cite("theorem:loc_stability_base_exact_k") == "Theorem 5 (theorem:loc_stability_base_exact_k)"


# ----------------------------------------------------------------------------- on real objects
@pytest.fixture(scope="module")
def paper_kernel():
    case = _common.cases(True)[0]
    B, Bnu, Bx, Bxnu = _common.bounds_of(case, True).upper
    nus = np.linspace(-0.1, 0.1, 5)
    pk = _common.point_kernel(case.plant, nus, 64)
    return pk, lemma1_kernel_bounds._bounds(B, Bnu, Bx, Bxnu, pk.x[None, :])


def test_lemma1_true_false_and_borderline_on_the_paper_kernel(paper_kernel):
    pk, bounds = paper_kernel
    _, _, kb = bounds["k"]
    assert decide_le(np.abs(pk.values["k"]), pk.errors["k"], kb).verdict is Verdict.PASS
    # deliberately false: a tenth of Lemma 1's bound (the true bound is used to ~24 % on this plant)
    assert decide_le(np.abs(pk.values["k"]), pk.errors["k"], 0.1 * kb).verdict is Verdict.FAIL
    # borderline: k_ν(0, 0) = -β_ν(0, 0) meets α_ν = B_βν exactly (to rounding)
    _, _, knub = bounds["k_nu"]
    d = decide_le(np.abs(pk.values["k_nu"]), pk.errors["k_nu"], np.broadcast_to(knub, pk.values["k_nu"].shape))
    assert d.verdict is Verdict.UNDECIDED and d.index[1] == 0 and d.tightness == pytest.approx(1.0)


def test_lemma1_module_verdicts():
    claims = {c.id: c for c in lemma1_kernel_bounds.check(quick=True)}
    assert claims["eq:k_bound@paper"].word == "holds"
    assert claims["eq:knu_bound_1@paper"].word == "undecided"
    assert claims["eq:knu_bound_1@paper"].worst_at["x"] == 0.0
    assert claims["eq:l_def_exact_k@paper"].word == "holds"
    for c in claims.values():
        assert set(c.to_json()) >= {"label", "lemma", "verdict", "tightness", "worst_at", "samples"}


def test_norm_ratio_sup_is_exact_for_the_identity_map():
    # k = 0: u = w, so Ω(u)/Ψ(w) = 1 for every gain-only state: bound 1 is attained (undecided),
    # 0.9 is violated, 1.1 holds
    N = 32
    d, r, _, _ = _norms.ratios(np.zeros(N + 1), 1.0 / N, gain_only=True)
    assert r == pytest.approx(1.0, abs=1e-12) and d == pytest.approx(1.0, abs=1e-12)
    assert decide_le(r, 1e-12, 0.9).verdict is Verdict.FAIL
    assert decide_le(r, 1e-12, 1.0).verdict is Verdict.UNDECIDED
    assert decide_le(r, 1e-12, 1.1).verdict is Verdict.PASS


def test_norm_sup_dominates_random_states():
    p = plants.chebyshev(3.0)
    N = 48
    from workbench import kernels

    k = kernels.solve_kernel(p, [0.05], N).k[0]
    d, r, _, w_star = _norms.ratios(k, 1.0 / N, gain_only=True)
    st = np.random.default_rng(1).normal(size=(20, N + 1)).cumsum(axis=1) / N
    sd, sr = _norms.state_ratios(k, 1.0 / N, np.vstack([st, w_star]), gain_only=True)
    assert np.max(sr) == pytest.approx(r, rel=1e-9) and np.all(sr[:-1] <= r * (1 + 1e-12))
    # the printed gain-only ρ (6 + 8l̄²) with the exact l̄ = B_β = 5 holds; the derived 3 + 3l̄² too
    assert r < 3 + 3 * 25 < 6 + 8 * 25


def test_corrected_gain_only_rho_is_the_printed_one():
    from workbench.constants import ERRATA, constants

    b = (5.0, 7.853981633974483, 48.05, 31.0)
    p, c = constants("gain-only", 1, b, 0.1, "printed"), constants("gain-only", 1, b, 0.1, "corrected")
    assert p.rho.value == c.rho.value
    assert c.M.log10 == pytest.approx(p.M.log10 + np.log10(4))
    e = [x for x in ERRATA if x.eq == "lemma:equiv_norm_target_base_pbc" and x.in_corrected]
    assert e and e[0].affects == "none" and "valid" in e[0].corrected


def test_brackets_false_true_and_closed_corner():
    case = _common.cases(True)[0]
    C = _common.constants_of(case, True, "full-kernel", "printed", 1.0).balls
    Bb, _, Bbx, _ = (flint.arb(x) for x in _common.bounds_of(case, True).upper)
    from workbench.balls import arb_precision

    with arb_precision(256):
        allowed, fn = lemma4_8_brackets._full(C, Bb, Bbx, flint.arb(1))["eq:V2_final_bound"]
        d, where, n = lemma4_8_brackets._decide(allowed, fn, C["R0"], C["eps_star"], {"plant": case.name})
        assert d.verdict is Verdict.PASS and n == 20
        # at the closed corner ε = ε*, V = R₀ the bracket is met with equality by construction
        corner = allowed - fn(C["R0"], C["eps_star"])
        assert corner.contains(0) and corner.rad() < 1e-30
        # deliberately false: twice ε*
        d2, _, _ = lemma4_8_brackets._decide(allowed, fn, C["R0"], 2 * C["eps_star"], {"plant": case.name})
        assert d2.verdict is Verdict.FAIL


def test_agmon_claims_hold():
    claims = agmon.check(quick=True)
    assert [c.word for c in claims] == ["holds", "holds"]
    assert claims[0].tightness > 0.999  # sharp in the limit λ → ∞


# ----------------------------------------------------------------------------- runner and report
def test_runner_json_and_exit_codes(capsys):
    code = runner.main(["--quick", "--json", "--only", "agmon"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["verdict"] == "holds"
    c = out["claims"][0]
    assert {"label", "lemma", "verdict", "tightness", "worst_at", "samples"} <= set(c)
    assert c["lemma"] == "Lemma 4 (lemma:V_bound)"
    assert runner.main(["--bogus"]) == 3
    assert runner.main(["--only", "nosuchmodule"]) == 3


def test_runner_exit_code_2_on_undecided(capsys):
    assert runner.main(["--quick", "--only", "lemma1_kernel_bounds"]) == 2
    assert "undecided" in capsys.readouterr().out


def test_report_escapes_pipes_and_writes_the_file(tmp_path, monkeypatch):
    from workbench.report import REPORTS
    from workbench.report import proofs as report

    assert REPORTS["proofs"] == "workbench.report.proofs"
    monkeypatch.setattr(proofs_numeric, "MODULES", ["proofs_numeric.agmon", "proofs_numeric.lemma1_kernel_bounds"])
    files = report.write(tmp_path, quick=True)
    md = (tmp_path / "proofs_numeric.md").read_text()
    assert files[0].name == "proofs_numeric.md" and any(f.suffix == ".png" for f in files)
    assert "\\|k\\|" in md  # |k| inside a cell is escaped
    for line in md.splitlines():
        if line.startswith("| `eq:"):
            assert line.replace("\\|", "").count("|") == 13, line  # 12 cells
    assert "Lemma 4 (lemma:V_bound)" in md
    # the summary table shows what was evaluated, the role, the cases and the hypotheses flag
    assert "| id | lemma | evaluated | role | objects | cases | inside hyp. |" in md


def test_quick_run_json_is_one_object_and_findings_do_not_count(capsys):
    code = runner.main(["--quick", "--json"])
    out = json.loads(capsys.readouterr().out)
    claims = out["claims"]
    assert code == {"holds": 0, "violated": 1, "step fails": 1, "undecided": 2}[out["verdict"]]
    # nothing outside its hypotheses is reported as violated, and every claim says what and where
    for c in claims:
        assert c["evaluated"] in proofs_numeric.EVALUATED and c["role"] in proofs_numeric.ROLES and c["hypotheses"]
        assert c["finding"] is (not c["inside_hypotheses"])
        if not c["inside_hypotheses"]:
            assert c["verdict"] in ("holds", "undecided", "fails outside hypotheses"), c["id"]
    # the decay-bound study runs on at least five initial shapes, outside the hypotheses
    far = [c for c in claims if c["id"].endswith(":outside-Omega0")]
    assert len(far) == 2 and all(c["cases"] >= 5 and not c["inside_hypotheses"] for c in far)
    ids = [c["id"] for c in claims]
    assert len(ids) == len(set(ids))
    paper = {c["id"]: c for c in claims if c["plants"] == "paper plant"}
    # the paper plant: Lemma 1's k_ν bound is attained at x = 0 (undecided), the rest of the core holds
    assert paper["eq:knu_bound_1@paper"]["verdict"] == "undecided"
    for key in ("eq:k_bound@paper", "eq:K_Lipschitz@paper", "eq:omega_norm_bound_pbc:printed-sharp-lbar@paper",
                "eq:omega_norm_bound_pbc:derived@paper", "eq:V2_final_bound:full-kernel:printed@paper",
                "lemma:V_bound:trajectories@paper", "theorem:loc_stability_base:trajectories@paper"):
        assert paper[key]["verdict"] == "holds", key
    findings = [c for c in claims if c["finding"]]
    assert findings and out["verdict"] == proofs_numeric.combine_word(
        [c["verdict"] for c in claims if not c["finding"]])
