"""The family study's choice of the certified Ω₀ next to a simulated γ (workbench.studies.family)."""

from __future__ import annotations

import pytest

from workbench.certify.certificate import FORMAT_VERSION
from workbench.studies.family import FamilyLoop, certified_region


def _box(lo, hi, verdict, log10_omega, c=1.5):
    best = {"c": c, "verdict": verdict, "eps_star": {"value": "0.001", "log10": -3.0},
            "Omega0_certified": {"value": f"1e{log10_omega}", "log10": float(log10_omega)}}
    cert = {"format_version": FORMAT_VERSION, "best": {"full-kernel": best},
            "sums": {"full-kernel": {"lower": 1e-6, "upper": 1e-4}}}
    return {"range": [lo, hi], "certificate": cert}


CERT = {"boxes": [_box(3.0, 3.5, "PASS", -80), _box(3.5, 4.0, "PASS", -90, c=2.0), _box(4.0, 4.5, "UNDECIDED", -95),
                  _box(4.5, 5.0, "PASS", -400)]}


@pytest.mark.parametrize("gamma, want", [
    (3.0, ((3.0, 3.5), -80.0, 1.5)),
    (3.25, ((3.0, 3.5), -80.0, 1.5)),
    (3.5, ((3.0, 3.5), -80.0, 1.5)),  # on a cut: both boxes hold, the larger Ω₀ is shown
    (3.75, ((3.5, 4.0), -90.0, 2.0)),
    (4.0, ((3.5, 4.0), -90.0, 2.0)),  # the UNDECIDED neighbour certifies nothing
    (4.25, (None, None, None)),
    (4.75, ((4.5, 5.0), -400.0, 1.5)),  # below double range: compared by log10
    (5.5, (None, None, None)),
])
def test_the_certified_region_is_the_best_pass_box_holding_gamma(gamma, want):
    box, om, c = certified_region(CERT, gamma)
    assert (box, None if om is None else om["log10"], c) == want


def test_the_ratio_in_decades_is_exact_in_log10():
    lp = FamilyLoop(3.0, "const", "gs-exact", 0.3, 0.1, (3.0, 3.5), {"value": "1e-80", "log10": -80.0}, 1.5)
    assert lp.ratio_decades == -1.0 + 80.0
    assert FamilyLoop(3.0, "const", "gs-exact", None, None, None, None, None).ratio_decades is None
