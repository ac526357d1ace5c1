"""The verdict of a certificate: [lower, upper] of the sum against the ε* ball (issue 19).

:func:`workbench.certify.certificate.sum_verdict` decides PASS iff upper < every point of
the ε* ball, FAIL iff lower ≥ every point of it, UNDECIDED otherwise.  The ball here has
exactly representable ends, so "just below" and "just above" are one ulp, compared exactly;
then the same cases on the real ε*(c) of both approaches and every variant through
:func:`_row`, a whole certificate that is UNDECIDED (exit 2, also through the CLI), and the
tightened chain, which must read the UPPER bounds of sup|β|, sup|β_ν| and of the kernel sups.
"""

from __future__ import annotations

import json
import math
from fractions import Fraction
from types import SimpleNamespace

import flint
import pytest

from workbench import plants
from workbench.certify import certificate
from workbench.certify.arith.arb_float import exact_arb, float_down, float_up, interval_ball
from workbench.certify.certificate import _row, sum_verdict
from workbench.certify.recipe import Budget, Recipe
from workbench.certify.search.branch_bound import Bound, SupBounds
from workbench.constants import constants
from workbench.constants.chain import APPROACHES, VARIANTS
from workbench.verdict import EXIT_FAIL, EXIT_PASS, EXIT_UNDECIDED, Verdict

PASS, FAIL, UNDECIDED = Verdict.PASS, Verdict.FAIL, Verdict.UNDECIDED

# ε* = 0.01 ± 2^-20: both ends are floats (0.01's ulp is 2^-59), so the comparisons are exact
MID, RAD = 0.01, 2.0**-20
LO_END, HI_END = MID - RAD, MID + RAD
EPS = interval_ball(LO_END, HI_END)  # exactly [LO_END, HI_END] (dyadic mid and radius)
assert Fraction(LO_END) == Fraction(MID) - Fraction(RAD) and Fraction(HI_END) == Fraction(MID) + Fraction(RAD)
assert EPS.lower() == exact_arb(LO_END) and EPS.upper() == exact_arb(HI_END)


def down(v):
    return math.nextafter(v, -math.inf)


def up(v):
    return math.nextafter(v, math.inf)


@pytest.mark.parametrize("lower, upper, expected", [
    # straddling the ball: neither decided
    (0.005, 0.02, UNDECIDED),
    (LO_END, HI_END, UNDECIDED),
    (down(LO_END), up(HI_END), UNDECIDED),
    (0.0, MID, UNDECIDED),  # upper inside the ball
    # upper just below the ball: PASS; at its lower end: not PASS (strict <)
    (0.0, down(LO_END), PASS),
    (down(LO_END), down(LO_END), PASS),
    (0.0, LO_END, UNDECIDED),
    (1e-300, 1e-300, PASS),
    # lower at or above the ball's upper end: FAIL; one ulp below: not FAIL
    (HI_END, HI_END, FAIL),
    (up(HI_END), 1.0, FAIL),
    (HI_END, math.inf, FAIL),
    (down(HI_END), 1.0, UNDECIDED),
    (down(HI_END), math.inf, UNDECIDED),
    (0.0, math.inf, UNDECIDED),
    # upper within 1 % above ε* (a 10 % optimistic upper would PASS these): not PASS
    (0.5 * MID, 1.001 * HI_END, UNDECIDED),
    (0.5 * MID, 1.005 * HI_END, UNDECIDED),
    (0.5 * MID, 1.0099 * HI_END, UNDECIDED),
    (1.001 * HI_END, 1.0099 * HI_END, FAIL),
    # ... and within 1 % below it: PASS
    (0.5 * MID, 0.999 * LO_END, PASS),
    (0.5 * MID, 0.991 * LO_END, PASS),
    # a lower bound far below does not make an upper above PASS, nor FAIL
    (1e-12, 2 * MID, UNDECIDED),
])
def test_sum_verdict_against_a_ball_with_exact_ends(lower, upper, expected):
    v, margin = sum_verdict(upper, lower, EPS)
    assert v is expected
    ref = lower if v is FAIL else upper
    if math.isfinite(ref) and ref > 0:
        assert margin == pytest.approx(math.log10(MID) - math.log10(ref), abs=1e-9)


def test_margin_sign_and_exit_codes():
    v, m = sum_verdict(MID / 10, 0.0, EPS)
    assert v is PASS and m == pytest.approx(1.0, abs=1e-6)
    v, m = sum_verdict(100 * MID, 10 * MID, EPS)
    assert v is FAIL and m == pytest.approx(-1.0, abs=1e-6)  # the FAIL margin is from the lower bound
    assert (PASS.exit_code, FAIL.exit_code, UNDECIDED.exit_code) == (EXIT_PASS, EXIT_FAIL, EXIT_UNDECIDED) == (0, 1, 2)


# ----------------------------------------------------------------------------- the real ε*(c)
PLANT = plants.exponential()
B_NU = 0.1
BOUNDS = ("1.2", "0.6", "1.0", "0.5")  # any upper bounds are valid hypotheses of the chain
SUPS = {"k": 1.3, "k_nu": 0.9, "k_x": 1.1, "k_xnu": 0.8, "l": 1.2, "l_nu": 0.6}


@pytest.fixture(scope="module", params=[(a, v) for a in APPROACHES for v in VARIANTS], ids=lambda p: f"{p[0]}-{p[1]}")
def chain(request):
    a, v = request.param
    c = 1.5
    r = constants(a, c, BOUNDS, repr(B_NU), v, SUPS if v == "tightened" else None)
    assert r.failure is None, (a, v, r.failure)
    return a, c, r


def test_row_verdicts_on_every_approach_and_variant(chain):
    a, c, r = chain
    eps = r.ball("eps_star")
    lo_end, hi_end = float_down(eps), float_up(eps)
    assert Fraction(lo_end) <= Fraction(hi_end)
    cases = [
        (0.0, down(lo_end), PASS),
        (0.5 * lo_end, 0.995 * lo_end, PASS),
        (0.5 * lo_end, 1.005 * hi_end, UNDECIDED),  # upper within 1 % above ε*
        (0.9 * lo_end, 1.1 * hi_end, UNDECIDED),
        (0.5 * lo_end, math.inf, UNDECIDED),
        (hi_end, hi_end, FAIL),
        (1.005 * hi_end, math.inf, FAIL),
        (down(lo_end) * 0.999, 1.0099 * hi_end, UNDECIDED),
    ]
    for lower, upper, expected in cases:
        row = _row(a, c, r, lower, upper, "budget")
        assert row.verdict is expected, (a, r.variant, lower, upper, row)
        assert row.verdict.exit_code == {PASS: 0, FAIL: 1, UNDECIDED: 2}[expected]
        assert row.eps_star_enclosure is not None
        if expected is PASS:
            assert row.margin_decades > 0
        if expected is UNDECIDED and not math.isfinite(upper):
            assert row.margin_decades is None and row.reason == "budget"


def test_best_row_of_an_undecided_approach_is_an_undecided_row():
    """Margins are measured from the upper bound (PASS, UNDECIDED) or the lower one (FAIL), so
    they do not compare across verdicts: with the sum's lower bound just above ε* at a large c
    (FAIL there, margin ≈ −0.02) and its upper far above ε* at c = 1.5 (UNDECIDED, margin ≈ −3),
    the approach is UNDECIDED and its best row must be the c = 1.5 row, not the FAIL one
    (which had the larger margin and was shown on γ ∈ [7.75, 8])."""
    from workbench.certify.certificate import best_rows, verdict_rows

    a = "full-kernel"
    r1 = constants(a, 1.5, BOUNDS, repr(B_NU), "printed", None)
    r2 = constants(a, 10.0, BOUNDS, repr(B_NU), "printed", None)
    assert r1.failure is None and r2.failure is None
    e1, e2 = r1.ball("eps_star"), r2.ball("eps_star")
    lower, upper = 1.05 * float_up(e2), 1000.0 * float_up(e1)
    assert lower < float_down(e1), "the test needs ε*(1.5) above the lower bound"
    rows = verdict_rows({(a, 1.5): r1, (a, 10.0): r2}, {a: (lower, upper)}, {})
    assert [p.verdict for p in rows] == [UNDECIDED, FAIL]
    assert rows[1].margin_decades > rows[0].margin_decades  # why the verdict must come first
    chosen = best_rows(rows, (a,), {})[a]
    assert chosen is rows[0] and chosen.verdict is UNDECIDED
    # every row FAIL: the best is the FAIL row closest to passing; one PASS: that row
    fail_only = verdict_rows({(a, 1.5): r1, (a, 10.0): r2}, {a: (2.0 * float_up(e1), 3.0 * float_up(e1))}, {})
    assert [p.verdict for p in fail_only] == [FAIL, FAIL]
    assert best_rows(fail_only, (a,), {})[a] is max(fail_only, key=lambda p: p.margin_decades)
    one_pass = verdict_rows({(a, 1.5): r1, (a, 10.0): r2}, {a: (lower, 0.5 * float_down(e1))}, {})
    assert [p.verdict for p in one_pass] == [PASS, FAIL]
    assert best_rows(one_pass, (a,), {})[a] is one_pass[0]
    # no sound upper bound (inf): the UNDECIDED row has no margin, so no row can stand for the
    # UNDECIDED approach, and the FAIL row must not
    no_upper = verdict_rows({(a, 1.5): r1, (a, 10.0): r2}, {a: (lower, math.inf)}, {})
    assert [p.verdict for p in no_upper] == [UNDECIDED, FAIL] and no_upper[0].margin_decades is None
    assert best_rows(no_upper, (a,), {})[a] is None


def test_row_of_a_failed_chain_is_fail():
    r = SimpleNamespace(failure=SimpleNamespace(message=lambda: "negative radicand"))
    row = _row("full-kernel", 1.0, r, 0.0, 0.0)
    assert row.verdict is FAIL and "no ε*" in row.reason


# ----------------------------------------------------------------------------- whole certificates
def _small_model():
    import torch

    from workbench.operator.model import DeepONet, ModelConfig, OperatorModel

    torch.manual_seed(0)
    cfg = ModelConfig(branch=(101, 4, 4), trunk=(1, 4, 4), activation="tanh")
    return OperatorModel(cfg, DeepONet(cfg), {})


def _small_recipe():
    return Recipe.default("tanh", PLANT, start=(4, 2))


_RB: dict = {}  # rigorous sup|β| bounds per call (the slow part of a certificate)


class _Spy:
    """Stand-ins for the search: sup|β| bounds and kernel sups with lower ≠ upper, and the
    network's sums placed around the ε* that the certificate computes."""

    def __init__(self, monkeypatch, place):
        from workbench.certify.search import beta_sups

        self.place = place  # eps ball -> (lower, upper) of every sum
        self.eps = []
        self.sups_seen = []
        real_rb = beta_sups.rigorous_bounds
        real_constants = certificate.constants

        def rigorous_bounds(*a, **kw):
            key = repr((a, sorted(kw.items())))
            if key not in _RB:
                _RB[key] = real_rb(*a, **kw)
            rb = _RB[key]
            # lower ends far below the upper ones: a chain reading .lower would see these
            for s in rb.sups.values():
                object.__setattr__(s, "lower", s.upper / 4)  # SupBound is a frozen dataclass
            self.rb = rb
            return rb

        def constants_spy(a, c, bounds, B_nu, variant, sups):
            r = real_constants(a, c, bounds, B_nu, variant, sups)
            self.sups_seen.append(None if sups is None else dict(sups))
            if r.failure is None:
                self.eps.append(r.ball("eps_star"))
            return r

        def sup_bounds(kern, net, nu_range, *, terms, sums, **kw):
            if not sums:  # the tightened chain's kernel sups (network = 0)
                tb = {t: Bound(lower=0.25 * (i + 1), upper=1.0 + i, argmax=(0.5, 0.0))
                      for i, t in enumerate(terms)}
                self.ks = SupBounds(tb, {}, 1, (), 2, True, 0.0)
                return self.ks
            lo, hi = place(self.eps)
            tb = {t: Bound(lo / 4, hi / 4, (0.5, 0.0)) for t in terms}
            sb = {s: Bound(lo, hi, (0.5, 0.0)) for s in sums}
            return SupBounds(tb, sb, 1, (), 2, False, 0.0, stopped="budget")

        monkeypatch.setattr(beta_sups, "rigorous_bounds", rigorous_bounds)
        monkeypatch.setattr(certificate, "constants", constants_spy)
        monkeypatch.setattr(certificate, "sup_bounds", sup_bounds)


def _straddle(eps_list):
    lo = min(float_down(e) for e in eps_list)
    hi = max(float_up(e) for e in eps_list)
    return 0.5 * lo, 2.0 * hi


def test_tightened_chain_reads_upper_bounds(monkeypatch):
    spy = _Spy(monkeypatch, _straddle)
    cert = certificate.certify(_small_model(), PLANT, B_NU, ("full-kernel",), (1.0,), "tightened",
                               budget=Budget(60.0, 300), recipe=_small_recipe())
    want = {t: spy.ks.terms[t].upper for t in ("k", "k_nu", "k_x", "k_xnu")}
    want["l"] = spy.rb.sups["beta"].upper
    want["l_nu"] = spy.rb.sups["beta_nu"].upper
    assert spy.rb.sups["beta"].lower < want["l"] and spy.ks.terms["k"].lower < want["k"]
    assert cert.tightened_sups == want
    assert spy.sups_seen and all(s == want for s in spy.sups_seen)


@pytest.mark.parametrize("variant", ["printed", "tightened"])
def test_an_undecided_certificate_exits_2(monkeypatch, variant):
    _Spy(monkeypatch, _straddle)
    cert = certificate.certify(_small_model(), PLANT, B_NU, ("full-kernel", "gain-only"), (1.0, 2.0), variant,
                               budget=Budget(60.0, 300), recipe=_small_recipe())
    assert cert.verdict is UNDECIDED and cert.exit_code == EXIT_UNDECIDED
    assert {p.verdict for p in cert.per_c} == {UNDECIDED}
    js = cert.to_json()
    assert js["verdict"] == "UNDECIDED" and all(p["verdict"] == "UNDECIDED" for p in js["per_c"])


@pytest.mark.parametrize("place, expected", [
    (lambda e: (0.0, down(min(float_down(x) for x in e))), PASS),
    (lambda e: (max(float_up(x) for x in e), 1.0), FAIL),
    (lambda e: (0.5 * min(float_down(x) for x in e), 1.005 * max(float_up(x) for x in e)), UNDECIDED),
], ids=["just-below", "just-above", "within-1%"])
def test_certificate_verdict_at_the_edges_of_the_ball(monkeypatch, place, expected):
    _Spy(monkeypatch, place)
    cert = certificate.certify(_small_model(), PLANT, B_NU, ("gain-only",), (1.0, 2.0), "corrected",
                               budget=Budget(60.0, 300), recipe=_small_recipe())
    assert cert.verdict is expected and cert.exit_code == expected.exit_code


def test_cli_exit_code_of_an_undecided_certificate(monkeypatch, tmp_path, capsys):
    from workbench.cli import main
    from workbench.operator.io import save_model

    path = tmp_path / "net"
    save_model(_small_model(), path)
    _Spy(monkeypatch, _straddle)
    rc = main(["certify", str(path), "--plant", "exponential", "--B-nu", "0.1", "--c", "1", "--approach",
               "full-kernel", "--max-cells", "300", "--json"])
    assert rc == EXIT_UNDECIDED == 2
    assert json.loads(capsys.readouterr().out)["verdict"] == "UNDECIDED"
