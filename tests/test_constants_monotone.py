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
