"""Monotonicity of ε* and Ω₀ in each bound, and tightened vs printed, on a sampled grid.

Bigger bounds must never buy a better guarantee.  The full-kernel chain satisfies this
everywhere on the grid.  The gain-only chain does not (a finding, see the constants
report): at small bounds its ε* increases with B_β / B_βν because the second branch of
ε₂ (printed: e^{-c/2}√(c/(32R₁(2+Ω̄²))) = √(Ω̄²/(2+Ω̄²)); corrected: ∝ 1/√R₂) is active;
the tests pin that down instead of hiding it.
"""

from __future__ import annotations

import pytest

from workbench.constants import constants
from workbench.studies.constants import monotonicity_scan

BASES = [(5.0, 7.853981633974483, 48.05, 31.0), (0.1, 0.1, 0.1, 0.1), (2.0, 0.3, 9.0, 1.5)]
CS = (1.0, 2.0, 6.0)


@pytest.mark.parametrize("variant", ["printed", "corrected", "tightened"])
def test_full_kernel_is_monotone_in_every_bound(variant):
    for base in BASES:
        assert monotonicity_scan("full-kernel", variant, base, 0.1, CS) == []


@pytest.mark.parametrize("variant", ["printed", "corrected", "tightened"])
def test_gain_only_omega0_is_monotone_and_eps_star_breaks_only_via_eps2(variant):
    for base in BASES:
        for v in monotonicity_scan("gain-only", variant, base, 0.1, CS):
            assert v.constant == "eps_star"
            # at the smaller bounds ε* is ε₂'s own branch (ε₂ < ε₁), the branch that grows with the bounds
            r = constants("gain-only", v.c, v.bounds, 0.1, variant)
            assert r.eps_star.value == r.eps2.value
            assert float(r.eps2.value) < float(r.eps1.value)


def test_gain_only_violation_exists_at_small_bounds():
    """The finding itself: doubling B_β at B̆ = (0.1, 0.1, 0.1, 0.1), c = 1 raises ε* (printed).

    There ε* = ε₂ = Ω̄/√(2+Ω̄²) (printed, with R₁ = ce^{-c}/(32Ω̄²)), which vanishes as Ω̄ → 0.
    """
    a = constants("gain-only", 1.0, (0.1, 0.1, 0.1, 0.1), 0.1)
    b = constants("gain-only", 1.0, (0.2, 0.1, 0.1, 0.1), 0.1)
    assert b.eps_star.log10 > a.eps_star.log10
    om = float(a.Omega_bar.value)
    assert float(a.eps_star.value) == pytest.approx(om / (2 + om**2) ** 0.5, rel=1e-14)


@pytest.mark.parametrize("approach", ["full-kernel", "gain-only"])
def test_tightened_at_least_corrected(approach):
    for base in BASES:
        for c in CS:
            rc = constants(approach, c, base, 0.1, "corrected")
            rt = constants(approach, c, base, 0.1, "tightened")
            for n in ("eps_star", "Omega0"):
                assert rt[n].log10 >= rc[n].log10 - 1e-12, (base, c, n)
            assert rt.M.log10 <= rc.M.log10 + 1e-12


def test_tightened_at_least_printed_for_the_paper_plant():
    for approach in ("full-kernel", "gain-only"):
        for c in CS:
            rp = constants(approach, c, BASES[0], 0.1, "printed")
            rt = constants(approach, c, BASES[0], 0.1, "tightened")
            assert rt.eps_star.log10 >= rp.eps_star.log10 - 1e-12
            assert rt.Omega0.log10 >= rp.Omega0.log10 - 1e-12


# --- the scan itself can fail: a known violation is found, a known monotone case is clean ----


def test_scan_finds_the_known_gain_only_violation():
    """Gain-only ε* at c = 1, other bounds 0.1: 0.0865 → 0.0961 → 0.1156 for B_β = 0.01, 0.1, 0.2."""
    eps = [float(constants("gain-only", 1.0, (bb, 0.1, 0.1, 0.1), 0.1, "printed").eps_star.value)
           for bb in (0.01, 0.1, 0.2)]
    assert eps == pytest.approx([0.086513609535236, 0.096125362466733, 0.115584814777242], rel=1e-12)
    found = monotonicity_scan("gain-only", "printed", (0.1, 0.1, 0.1, 0.1), 0.1, (1.0,))
    hit = [v for v in found if v.constant == "eps_star" and "B_beta ×2" in v.what and v.bounds == (0.1, 0.1, 0.1, 0.1)]
    assert len(hit) == 1
    assert hit[0].log10_before == pytest.approx(-1.0171620095623688, abs=1e-12)   # log10 0.0961
    assert hit[0].log10_after == pytest.approx(-0.9370992186113246, abs=1e-12)    # log10 0.1156
    assert {v.what.split()[1] for v in found} == {"B_beta", "B_beta_nu", "B_beta_x", "B_beta_xnu"}


def test_scan_is_clean_on_a_case_checked_by_hand():
    """Full-kernel printed at the paper's bounds: ε* and Ω₀ fall when any bound doubles (checked
    directly here), and the scan agrees by returning nothing."""
    base = BASES[0]
    r0 = constants("full-kernel", 1.0, base, 0.1, "printed")
    strict = 0
    for i in range(4):
        big = list(base)
        big[i] *= 2
        r1 = constants("full-kernel", 1.0, big, 0.1, "printed")
        assert r1.eps_star.log10 <= r0.eps_star.log10 and r1.Omega0.log10 <= r0.Omega0.log10
        strict += (r1.eps_star.log10 < r0.eps_star.log10) + (r1.Omega0.log10 < r0.Omega0.log10)
    # ε* moves with B_β, B_βx and Ω₀ with B_β, B_βx, B_βxν (B_βν does not enter the printed chain),
    # so the comparison is not vacuous
    assert strict == 5
    assert monotonicity_scan("full-kernel", "printed", base, 0.1, (1.0,)) == []
