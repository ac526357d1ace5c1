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
                                                    (bad, {"plant": "other"}, 4)])
    assert [c.plants for c in cl][0] == "paper plant" and [c.word for c in cl] == ["holds", "violated"]
    assert cl[1].worst_at["plant"] == "other" and cl[1].samples == 4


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
            assert line.replace("\\|", "").count("|") == 9, line  # 8 cells
    assert "Lemma 4 (lemma:V_bound)" in md


def test_quick_run_json_is_one_object_and_findings_do_not_count(capsys):
    code = runner.main(["--quick", "--json"])
    out = json.loads(capsys.readouterr().out)
    claims = out["claims"]
    assert code == {"holds": 0, "violated": 1, "undecided": 2}[out["verdict"]]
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
